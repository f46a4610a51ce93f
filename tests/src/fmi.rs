//! An FMI 2.0 importer harness for the packaged FMU: unzip `AgriVehicle11Dof.fmu`, load its
//! binary with libloading, resolve all 34 functions, read the value references from its
//! modelDescription.xml, and drive instances, as an importer does.
//!
//! The FMU is `$AGRIVIB_FMU` (set by `cargo xtask test` and `cargo xtask bench`), else
//! `<workspace>/target/fmu/AgriVehicle11Dof.fmu`; a missing FMU is a failure with a message,
//! never a silent skip.

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

pub const OK: i32 = 0;
pub const WARNING: i32 = 1;
pub const DISCARD: i32 = 2;
pub const ERROR: i32 = 3;
pub const FATAL: i32 = 4;

pub const MODEL_EXCHANGE: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

pub const DO_STEP_STATUS: c_int = 0;
pub const PENDING_STATUS: c_int = 1;
pub const LAST_SUCCESSFUL_TIME: c_int = 2;
pub const TERMINATED: c_int = 3;

pub const MODEL_IDENTIFIER: &str = "AgriVehicle11Dof";

/// The logger as the FMU calls it: variadic C.
pub type LoggerVariadic =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerVariadic>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

pub type Component = *mut c_void;
pub type FmuState = *mut c_void;

crate::c_functions! {
    get_types_platform: "fmi2GetTypesPlatform" => fn() -> *const c_char;
    get_version: "fmi2GetVersion" => fn() -> *const c_char;
    set_debug_logging: "fmi2SetDebugLogging" => fn(Component, c_int, usize, *const *const c_char) -> c_int;
    instantiate: "fmi2Instantiate" => fn(*const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions, c_int, c_int) -> Component;
    free_instance: "fmi2FreeInstance" => fn(Component);
    setup_experiment: "fmi2SetupExperiment" => fn(Component, c_int, f64, f64, c_int, f64) -> c_int;
    enter_initialization_mode: "fmi2EnterInitializationMode" => fn(Component) -> c_int;
    exit_initialization_mode: "fmi2ExitInitializationMode" => fn(Component) -> c_int;
    terminate: "fmi2Terminate" => fn(Component) -> c_int;
    reset: "fmi2Reset" => fn(Component) -> c_int;
    get_real: "fmi2GetReal" => fn(Component, *const u32, usize, *mut f64) -> c_int;
    get_integer: "fmi2GetInteger" => fn(Component, *const u32, usize, *mut c_int) -> c_int;
    get_boolean: "fmi2GetBoolean" => fn(Component, *const u32, usize, *mut c_int) -> c_int;
    get_string: "fmi2GetString" => fn(Component, *const u32, usize, *mut *const c_char) -> c_int;
    set_real: "fmi2SetReal" => fn(Component, *const u32, usize, *const f64) -> c_int;
    set_integer: "fmi2SetInteger" => fn(Component, *const u32, usize, *const c_int) -> c_int;
    set_boolean: "fmi2SetBoolean" => fn(Component, *const u32, usize, *const c_int) -> c_int;
    set_string: "fmi2SetString" => fn(Component, *const u32, usize, *const *const c_char) -> c_int;
    get_fmu_state: "fmi2GetFMUstate" => fn(Component, *mut FmuState) -> c_int;
    set_fmu_state: "fmi2SetFMUstate" => fn(Component, FmuState) -> c_int;
    free_fmu_state: "fmi2FreeFMUstate" => fn(Component, *mut FmuState) -> c_int;
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" => fn(Component, FmuState, *mut usize) -> c_int;
    serialize_fmu_state: "fmi2SerializeFMUstate" => fn(Component, FmuState, *mut c_char, usize) -> c_int;
    deserialize_fmu_state: "fmi2DeSerializeFMUstate" => fn(Component, *const c_char, usize, *mut FmuState) -> c_int;
    get_directional_derivative: "fmi2GetDirectionalDerivative" => fn(Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> c_int;
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => fn(Component, *const u32, usize, *const c_int, *const f64) -> c_int;
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => fn(Component, *const u32, usize, *const c_int, *mut f64) -> c_int;
    do_step: "fmi2DoStep" => fn(Component, f64, f64, c_int) -> c_int;
    cancel_step: "fmi2CancelStep" => fn(Component) -> c_int;
    get_status: "fmi2GetStatus" => fn(Component, c_int, *mut c_int) -> c_int;
    get_real_status: "fmi2GetRealStatus" => fn(Component, c_int, *mut f64) -> c_int;
    get_integer_status: "fmi2GetIntegerStatus" => fn(Component, c_int, *mut c_int) -> c_int;
    get_boolean_status: "fmi2GetBooleanStatus" => fn(Component, c_int, *mut c_int) -> c_int;
    get_string_status: "fmi2GetStringStatus" => fn(Component, c_int, *mut *const c_char) -> c_int;
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the workspace")
        .to_path_buf()
}

/// The packaged FMU: `$AGRIVIB_FMU` or `target/fmu/AgriVehicle11Dof.fmu`.
pub fn fmu_path() -> PathBuf {
    let path = std::env::var_os("AGRIVIB_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/fmu/AgriVehicle11Dof.fmu"));
    assert!(
        path.exists(),
        "the packaged FMU {} does not exist: run `cargo xtask fmu` first (or set AGRIVIB_FMU)",
        path.display()
    );
    path
}

/// A folder that is removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "agrivib-{tag}-{}-{}-{nanos}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).expect("create a temporary folder");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The FMU unzipped: its files as an importer sees them.
pub struct Unpacked {
    pub dir: TempDir,
    pub library: PathBuf,
    pub model_description: String,
    pub documentation: String,
    /// every entry name of the archive
    pub entries: Vec<String>,
}

/// Unzips the FMU into a new temporary folder.
pub fn unpack(fmu: &Path) -> Unpacked {
    let file = std::fs::File::open(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
    let mut archive = zip::ZipArchive::new(file).expect("the .fmu is a zip archive");
    let dir = TempDir::new("fmu");
    let mut entries = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).expect("a zip entry");
        let name = entry.name().expect("a UTF-8 entry name").to_string();
        entries.push(name.clone());
        let target = dir.0.join(&name);
        if name.ends_with('/') {
            std::fs::create_dir_all(&target).unwrap();
            continue;
        }
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        std::fs::write(&target, bytes).unwrap();
    }
    let read = |p: &str| {
        std::fs::read_to_string(dir.0.join(p)).unwrap_or_else(|e| panic!("{p} in the FMU: {e}"))
    };
    let model_description = read("modelDescription.xml");
    let documentation = read("documentation/index.html");
    let library = dir
        .0
        .join(format!("binaries/linux64/{MODEL_IDENTIFIER}.so"));
    assert!(
        library.exists(),
        "the FMU has no binaries/linux64/{MODEL_IDENTIFIER}.so"
    );
    Unpacked {
        dir,
        library,
        model_description,
        documentation,
        entries,
    }
}

/// The FMU unpacked once per test process.
pub fn unpacked() -> &'static Unpacked {
    static UNPACKED: OnceLock<Unpacked> = OnceLock::new();
    UNPACKED.get_or_init(|| unpack(&fmu_path()))
}

/// The library loaded once per test process (tests that load and unload load their own).
pub fn library() -> &'static Library {
    static LIBRARY: OnceLock<Library> = OnceLock::new();
    LIBRARY.get_or_init(|| Library::load(&unpacked().library).expect("load the FMU binary"))
}

/// The model description read once per test process.
pub fn model_description() -> &'static ModelDescription {
    static MD: OnceLock<ModelDescription> = OnceLock::new();
    MD.get_or_init(|| ModelDescription::parse(&unpacked().model_description))
}

/// A loaded FMU binary with its functions.
pub struct Library {
    pub f: Functions,
    // Dropped last: the function pointers above point into it.
    _lib: libloading::Library,
}

impl Library {
    pub fn load(path: &Path) -> Result<Library, String> {
        // SAFETY: loading the FMU runs no initialisers beyond the Rust runtime's.
        let lib = unsafe { libloading::Library::new(path) }.map_err(|e| e.to_string())?;
        let f = Functions::resolve(&lib)?;
        Ok(Library { f, _lib: lib })
    }
}

/// One ScalarVariable of the modelDescription.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    /// Real, Integer, Boolean, String, Enumeration
    pub kind: String,
    pub start: Option<String>,
    pub unit: Option<String>,
    pub description: Option<String>,
}

/// What the harness reads of the modelDescription (a small scanner, not an XML library).
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub guid: String,
    pub variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(
        tag[start..end]
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&apos;", "'")
            .replace("&amp;", "&"),
    )
}

impl ModelDescription {
    pub fn parse(xml: &str) -> ModelDescription {
        let root_start = xml.find("<fmiModelDescription").expect("root element");
        let root_end = xml[root_start..].find('>').unwrap() + root_start;
        let guid = attribute(&xml[root_start..root_end], "guid").expect("guid");
        let mut variables = Vec::new();
        let mut rest = xml;
        while let Some(at) = rest.find("<ScalarVariable ") {
            let block_end = rest[at..].find("</ScalarVariable>").expect("closed") + at;
            let block = &rest[at..block_end];
            let tag_end = block.find('>').unwrap();
            let tag = &block[..tag_end];
            let inner = block[tag_end + 1..].trim();
            let kind_end = inner[1..].find([' ', '/', '>']).unwrap() + 1;
            let kind = inner[1..kind_end].to_string();
            let type_tag = &inner[..inner.find('>').unwrap()];
            variables.push(Variable {
                name: attribute(tag, "name").unwrap(),
                value_reference: attribute(tag, "valueReference").unwrap().parse().unwrap(),
                causality: attribute(tag, "causality").unwrap_or_else(|| "local".into()),
                variability: attribute(tag, "variability").unwrap_or_else(|| "continuous".into()),
                initial: attribute(tag, "initial"),
                kind,
                start: attribute(type_tag, "start"),
                unit: attribute(type_tag, "unit"),
                description: attribute(tag, "description"),
            });
            rest = &rest[block_end..];
        }
        let by_name = variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        ModelDescription {
            guid,
            variables,
            by_name,
        }
    }

    pub fn variable(&self, name: &str) -> &Variable {
        let i = self
            .by_name
            .get(name)
            .unwrap_or_else(|| panic!("no variable `{name}` in the modelDescription"));
        &self.variables[*i]
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.variable(name).value_reference
    }

    /// Value references of every variable of a causality, in document order.
    pub fn vrs_of(&self, causality: &str) -> Vec<u32> {
        self.variables
            .iter()
            .filter(|v| v.causality == causality)
            .map(|v| v.value_reference)
            .collect()
    }

    pub fn names_of(&self, causality: &str) -> Vec<String> {
        self.variables
            .iter()
            .filter(|v| v.causality == causality)
            .map(|v| v.name.clone())
            .collect()
    }
}

/// A message the FMU logged.
#[derive(Debug, Clone)]
pub struct LogMessage {
    pub instance: String,
    pub status: i32,
    pub category: String,
    pub message: String,
}

/// Where an instance's messages go (the componentEnvironment).
#[derive(Default)]
pub struct LogSink {
    pub messages: Mutex<Vec<LogMessage>>,
    /// echo messages to stderr (AGRIVIB_FMU_LOG=1)
    echo: bool,
}

/// The logger the FMU calls. Rust cannot define a C-variadic function, so this one takes the
/// one argument that follows the format (the FMU always passes `"%s"` and one string) and
/// is passed as the variadic type: on x86-64 System V and AArch64 Linux the first six
/// integer/pointer arguments of a variadic call go in the same registers as a plain call's.
unsafe extern "C" fn logger(
    environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let read = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    let format = read(format);
    let message = if format == "%s" {
        read(message)
    } else {
        format!("<format `{format}`, not %s>")
    };
    let sink = &*(environment as *const LogSink);
    let entry = LogMessage {
        instance: read(instance_name),
        status,
        category: read(category),
        message,
    };
    if sink.echo {
        eprintln!(
            "[{}] {} {}: {}",
            entry.instance, entry.status, entry.category, entry.message
        );
    }
    sink.messages.lock().unwrap().push(entry);
}

/// The harness's logger as the FMU's callback type.
pub fn logger_callback() -> LoggerVariadic {
    type Plain = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    // SAFETY: see `logger`.
    unsafe { std::mem::transmute::<Plain, LoggerVariadic>(logger as Plain) }
}

/// Callbacks (with a log sink) that outlive the instance they are given to.
pub struct Callbacks {
    pub sink: Box<LogSink>,
    pub functions: Box<CallbackFunctions>,
}

impl Callbacks {
    pub fn new(with_logger: bool) -> Callbacks {
        let sink = Box::new(LogSink {
            messages: Mutex::new(Vec::new()),
            echo: std::env::var_os("AGRIVIB_FMU_LOG").is_some(),
        });
        let functions = Box::new(CallbackFunctions {
            logger: with_logger.then(logger_callback),
            allocate_memory: Some(libc_calloc),
            free_memory: Some(libc_free),
            step_finished: None,
            component_environment: &*sink as *const LogSink as *mut c_void,
        });
        Callbacks { sink, functions }
    }

    pub fn messages(&self) -> Vec<LogMessage> {
        self.sink.messages.lock().unwrap().clone()
    }

    pub fn clear(&self) {
        self.sink.messages.lock().unwrap().clear();
    }

    /// Whether some message contains every one of `parts`.
    pub fn logged(&self, parts: &[&str]) -> bool {
        self.messages()
            .iter()
            .any(|m| parts.iter().all(|p| m.message.contains(p)))
    }
}

unsafe extern "C" fn libc_calloc(n: usize, size: usize) -> *mut c_void {
    extern "C" {
        fn calloc(n: usize, size: usize) -> *mut c_void;
    }
    calloc(n, size)
}

unsafe extern "C" fn libc_free(p: *mut c_void) {
    extern "C" {
        fn free(p: *mut c_void);
    }
    free(p)
}

/// The resource location an importer passes: the unpacked FMU's `resources` folder.
pub fn resource_uri(dir: &Path) -> String {
    format!("file://{}/resources", dir.display())
}

/// One instance, freed when dropped.
pub struct Instance<'a> {
    pub lib: &'a Library,
    pub c: Component,
    pub callbacks: Callbacks,
    pub md: &'a ModelDescription,
}

// The FMU allows an instance to be driven from any one thread at a time.
unsafe impl Send for Instance<'_> {}

impl<'a> Instance<'a> {
    /// Instantiates with the right GUID, a logger, logging off.
    pub fn new(lib: &'a Library, md: &'a ModelDescription, name: &str) -> Instance<'a> {
        Self::with_logging(lib, md, name, false)
    }

    pub fn with_logging(
        lib: &'a Library,
        md: &'a ModelDescription,
        name: &str,
        logging_on: bool,
    ) -> Instance<'a> {
        let callbacks = Callbacks::new(true);
        let name_c = CString::new(name).unwrap();
        let guid = CString::new(md.guid.clone()).unwrap();
        let uri = CString::new(resource_uri(&unpacked().dir.0)).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            (lib.f.instantiate)(
                name_c.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks.functions,
                0,
                c_int::from(logging_on),
            )
        };
        assert!(
            !c.is_null(),
            "fmi2Instantiate failed: {:?}",
            callbacks.messages()
        );
        Instance {
            lib,
            c,
            callbacks,
            md,
        }
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.md.vr(name)
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> i32 {
        unsafe {
            (self.lib.f.setup_experiment)(
                self.c,
                0,
                0.0,
                start,
                c_int::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization(&self) -> i32 {
        unsafe { (self.lib.f.enter_initialization_mode)(self.c) }
    }

    pub fn exit_initialization(&self) -> i32 {
        unsafe { (self.lib.f.exit_initialization_mode)(self.c) }
    }

    /// Sets a parameter by name through the setter of its type.
    pub fn set_parameter(&self, name: &str, value: f64) -> i32 {
        let v = self.md.variable(name);
        let vr = [v.value_reference];
        unsafe {
            match v.kind.as_str() {
                "Real" => (self.lib.f.set_real)(self.c, vr.as_ptr(), 1, &value),
                "Integer" | "Enumeration" => {
                    (self.lib.f.set_integer)(self.c, vr.as_ptr(), 1, &(value as c_int))
                }
                "Boolean" => {
                    (self.lib.f.set_boolean)(self.c, vr.as_ptr(), 1, &c_int::from(value != 0.0))
                }
                other => panic!("no setter for {other}"),
            }
        }
    }

    /// setup (start, stop), initialization mode, parameters, exit: asserts each is OK.
    pub fn initialize(&self, start: f64, stop: Option<f64>, parameters: &[(&str, f64)]) {
        assert_eq!(self.setup(start, stop), OK);
        assert_eq!(self.enter_initialization(), OK);
        for (name, value) in parameters {
            assert_eq!(self.set_parameter(name, *value), OK, "set {name}");
        }
        assert_eq!(
            self.exit_initialization(),
            OK,
            "fmi2ExitInitializationMode: {:?}",
            self.callbacks.messages()
        );
    }

    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> i32 {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.lib.f.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> Result<Vec<f64>, i32> {
        let mut out = vec![f64::NAN; vrs.len()];
        let status =
            unsafe { (self.lib.f.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        if status == OK {
            Ok(out)
        } else {
            Err(status)
        }
    }

    pub fn get(&self, name: &str) -> f64 {
        self.get_reals(&[self.vr(name)]).unwrap_or_else(|s| {
            panic!(
                "fmi2GetReal({name}) -> {s}: {:?}",
                self.callbacks.messages()
            )
        })[0]
    }

    pub fn get_integer(&self, name: &str) -> Result<c_int, i32> {
        let vr = [self.vr(name)];
        let mut out = 0;
        let s = unsafe { (self.lib.f.get_integer)(self.c, vr.as_ptr(), 1, &mut out) };
        if s == OK {
            Ok(out)
        } else {
            Err(s)
        }
    }

    pub fn get_boolean(&self, name: &str) -> Result<c_int, i32> {
        let vr = [self.vr(name)];
        let mut out = 0;
        let s = unsafe { (self.lib.f.get_boolean)(self.c, vr.as_ptr(), 1, &mut out) };
        if s == OK {
            Ok(out)
        } else {
            Err(s)
        }
    }

    pub fn set_derivatives(&self, vrs: &[u32], orders: &[c_int], values: &[f64]) -> i32 {
        unsafe {
            (self.lib.f.set_real_input_derivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        }
    }

    pub fn step(&self, t: f64, h: f64) -> i32 {
        unsafe { (self.lib.f.do_step)(self.c, t, h, 1) }
    }

    /// Steps and asserts OK.
    pub fn step_ok(&self, t: f64, h: f64) {
        let s = self.step(t, h);
        assert_eq!(
            s,
            OK,
            "fmi2DoStep({t}, {h}): {:?}",
            self.callbacks.messages()
        );
    }

    pub fn get_state(&self) -> FmuState {
        let mut state: FmuState = std::ptr::null_mut();
        let s = unsafe { (self.lib.f.get_fmu_state)(self.c, &mut state) };
        assert_eq!(s, OK, "fmi2GetFMUstate: {:?}", self.callbacks.messages());
        state
    }

    // The state is an opaque handle the FMU checks; this side never dereferences it.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&self, state: FmuState) -> i32 {
        unsafe { (self.lib.f.set_fmu_state)(self.c, state) }
    }

    pub fn free_state(&self, state: &mut FmuState) -> i32 {
        unsafe { (self.lib.f.free_fmu_state)(self.c, state) }
    }

    /// Serializes a state (asserts OK).
    // The state is an opaque handle the FMU checks; this side never dereferences it.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&self, state: FmuState) -> Vec<u8> {
        let mut size = 0usize;
        let s = unsafe { (self.lib.f.serialized_fmu_state_size)(self.c, state, &mut size) };
        assert_eq!(s, OK);
        let mut bytes = vec![0u8; size];
        let s = unsafe {
            (self.lib.f.serialize_fmu_state)(self.c, state, bytes.as_mut_ptr() as *mut c_char, size)
        };
        assert_eq!(s, OK, "{:?}", self.callbacks.messages());
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuState, i32> {
        let mut state: FmuState = std::ptr::null_mut();
        let s = unsafe {
            (self.lib.f.deserialize_fmu_state)(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut state,
            )
        };
        if s == OK {
            Ok(state)
        } else {
            Err(s)
        }
    }

    pub fn reset(&self) -> i32 {
        unsafe { (self.lib.f.reset)(self.c) }
    }

    pub fn terminate(&self) -> i32 {
        unsafe { (self.lib.f.terminate)(self.c) }
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> i32 {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        unsafe {
            (self.lib.f.set_debug_logging)(
                self.c,
                c_int::from(on),
                pointers.len(),
                if pointers.is_empty() {
                    std::ptr::null()
                } else {
                    pointers.as_ptr()
                },
            )
        }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { (self.lib.f.free_instance)(self.c) }
    }
}

/// Resident set size of this process, kB (from /proc/self/status).
pub fn resident_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("VmRSS in /proc/self/status")
}

/// The names of the functions and objects an ELF shared library defines and exports
/// (its dynamic symbol table), to check that it exports the 34 fmi2 functions and nothing else.
pub fn exported_symbols(path: &Path) -> Vec<String> {
    let b = std::fs::read(path).expect("read the library");
    assert_eq!(&b[..4], b"\x7fELF", "not an ELF file");
    assert_eq!(b[4], 2, "not a 64-bit ELF file");
    let u16_at = |o: usize| u16::from_le_bytes(b[o..o + 2].try_into().unwrap()) as usize;
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as usize;
    let u64_at = |o: usize| u64::from_le_bytes(b[o..o + 8].try_into().unwrap()) as usize;
    let shoff = u64_at(0x28);
    let shentsize = u16_at(0x3a);
    let shnum = u16_at(0x3c);
    let section = |i: usize| {
        let o = shoff + i * shentsize;
        // (type, offset, size, link, entsize)
        (
            u32_at(o + 4),
            u64_at(o + 0x18),
            u64_at(o + 0x20),
            u32_at(o + 0x28),
            u64_at(o + 0x38),
        )
    };
    const SHT_DYNSYM: usize = 11;
    let (_, offset, size, link, entsize) = (0..shnum)
        .map(section)
        .find(|s| s.0 == SHT_DYNSYM)
        .expect("a dynamic symbol table");
    let (_, str_offset, _, _, _) = section(link);
    let mut names = Vec::new();
    for k in 0..size / entsize {
        let o = offset + k * entsize;
        let name = u32_at(o);
        let info = b[o + 4];
        let shndx = u16_at(o + 6);
        let (bind, kind) = (info >> 4, info & 0xf);
        // defined (section index not UNDEF), global or weak, function or object
        if shndx != 0 && (bind == 1 || bind == 2) && (kind == 1 || kind == 2) {
            let start = str_offset + name;
            let end = b[start..].iter().position(|&c| c == 0).unwrap() + start;
            names.push(String::from_utf8_lossy(&b[start..end]).into_owned());
        }
    }
    names.sort();
    names
}
