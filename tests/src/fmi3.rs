//! An FMI 3.0 importer harness for the packaged `AgriVehicle11Dof-fmi3.fmu`: unzip it, load
//! its binary with libloading, resolve the functions the suites call, read the value
//! references and the instantiationToken from its modelDescription.xml, and drive
//! co-simulation instances with a logger and an intermediate-update callback that records
//! every call and can ask for early return.
//!
//! The FMU is `$AGRIVIB_FMU3` (set by `cargo xtask test`), else
//! `<workspace>/target/fmu/AgriVehicle11Dof-fmi3.fmu`; a missing FMU is a failure.

use crate::fmi::{workspace, TempDir};
use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

pub use crate::fmi::{ERROR, OK};

pub type Instance3 = *mut c_void;
pub type FmuState = *mut c_void;

pub type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
pub type IntermediateUpdate =
    unsafe extern "C" fn(*mut c_void, f64, bool, bool, bool, bool, *mut bool, *mut f64);

/// Every function `fmi3Functions.h` (FMI 3.0) declares.
pub const FMI3_FUNCTIONS: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

crate::c_functions! {
    get_version: "fmi3GetVersion" => fn() -> *const c_char;
    instantiate: "fmi3InstantiateCoSimulation" => fn(*const c_char, *const c_char, *const c_char, bool, bool, bool, bool, *const u32, usize, *mut c_void, Option<LogMessage>, Option<IntermediateUpdate>) -> Instance3;
    instantiate_me: "fmi3InstantiateModelExchange" => fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<LogMessage>) -> Instance3;
    free_instance: "fmi3FreeInstance" => fn(Instance3);
    enter_initialization_mode: "fmi3EnterInitializationMode" => fn(Instance3, bool, f64, f64, bool, f64) -> c_int;
    exit_initialization_mode: "fmi3ExitInitializationMode" => fn(Instance3) -> c_int;
    enter_event_mode: "fmi3EnterEventMode" => fn(Instance3) -> c_int;
    enter_step_mode: "fmi3EnterStepMode" => fn(Instance3) -> c_int;
    terminate: "fmi3Terminate" => fn(Instance3) -> c_int;
    reset: "fmi3Reset" => fn(Instance3) -> c_int;
    get_float64: "fmi3GetFloat64" => fn(Instance3, *const u32, usize, *mut f64, usize) -> c_int;
    set_float64: "fmi3SetFloat64" => fn(Instance3, *const u32, usize, *const f64, usize) -> c_int;
    get_int32: "fmi3GetInt32" => fn(Instance3, *const u32, usize, *mut i32, usize) -> c_int;
    get_int64: "fmi3GetInt64" => fn(Instance3, *const u32, usize, *mut i64, usize) -> c_int;
    set_int64: "fmi3SetInt64" => fn(Instance3, *const u32, usize, *const i64, usize) -> c_int;
    get_boolean: "fmi3GetBoolean" => fn(Instance3, *const u32, usize, *mut bool, usize) -> c_int;
    set_boolean: "fmi3SetBoolean" => fn(Instance3, *const u32, usize, *const bool, usize) -> c_int;
    get_fmu_state: "fmi3GetFMUState" => fn(Instance3, *mut FmuState) -> c_int;
    set_fmu_state: "fmi3SetFMUState" => fn(Instance3, FmuState) -> c_int;
    free_fmu_state: "fmi3FreeFMUState" => fn(Instance3, *mut FmuState) -> c_int;
    serialized_size: "fmi3SerializedFMUStateSize" => fn(Instance3, FmuState, *mut usize) -> c_int;
    serialize: "fmi3SerializeFMUState" => fn(Instance3, FmuState, *mut u8, usize) -> c_int;
    deserialize: "fmi3DeserializeFMUState" => fn(Instance3, *const u8, usize, *mut FmuState) -> c_int;
    directional: "fmi3GetDirectionalDerivative" => fn(Instance3, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) -> c_int;
    adjoint: "fmi3GetAdjointDerivative" => fn(Instance3, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) -> c_int;
    do_step: "fmi3DoStep" => fn(Instance3, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int;
    set_time: "fmi3SetTime" => fn(Instance3, f64) -> c_int;
    output_derivatives: "fmi3GetOutputDerivatives" => fn(Instance3, *const u32, usize, *const i32, *mut f64, usize) -> c_int;
    number_of_dependencies: "fmi3GetNumberOfVariableDependencies" => fn(Instance3, u32, *mut usize) -> c_int;
    dependencies: "fmi3GetVariableDependencies" => fn(Instance3, u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize) -> c_int;
}

/// The packaged FMI 3.0 FMU: `$AGRIVIB_FMU3` or `target/fmu/AgriVehicle11Dof-fmi3.fmu`.
pub fn fmu3_path() -> PathBuf {
    let path = std::env::var_os("AGRIVIB_FMU3")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/fmu/AgriVehicle11Dof-fmi3.fmu"));
    assert!(
        path.exists(),
        "the packaged FMI 3.0 FMU {} does not exist: run `cargo xtask fmu` first (or set \
         AGRIVIB_FMU3)",
        path.display()
    );
    path
}

/// The FMU unzipped: its files as an importer sees them.
pub struct Unpacked {
    pub dir: TempDir,
    pub library: PathBuf,
    pub model_description: String,
    pub entries: Vec<String>,
}

pub fn unpack(fmu: &Path) -> Unpacked {
    let file = std::fs::File::open(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
    let mut archive = zip::ZipArchive::new(file).expect("the .fmu is a zip archive");
    let dir = TempDir::new("fmu3");
    let mut entries = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).expect("a zip entry");
        let name = entry.name().expect("a UTF-8 entry name").to_string();
        entries.push(name.clone());
        let target = dir.0.join(&name);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        std::fs::write(&target, bytes).unwrap();
    }
    let model_description = std::fs::read_to_string(dir.0.join("modelDescription.xml"))
        .expect("modelDescription.xml in the FMU");
    let library = dir.0.join("binaries/x86_64-linux/AgriVehicle11Dof.so");
    assert!(
        library.exists(),
        "the FMU has no binaries/x86_64-linux/AgriVehicle11Dof.so"
    );
    Unpacked {
        dir,
        library,
        model_description,
        entries,
    }
}

pub fn unpacked() -> &'static Unpacked {
    static UNPACKED: OnceLock<Unpacked> = OnceLock::new();
    UNPACKED.get_or_init(|| unpack(&fmu3_path()))
}

pub struct Library {
    pub f: Functions,
    _lib: libloading::Library,
}

pub fn library() -> &'static Library {
    static LIBRARY: OnceLock<Library> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        // SAFETY: loading the FMU runs no initialisers beyond the Rust runtime's.
        let lib = unsafe { libloading::Library::new(&unpacked().library) }.expect("load the FMU");
        let f = Functions::resolve(&lib).expect("resolve the fmi3 functions");
        Library { f, _lib: lib }
    })
}

/// One variable of the FMI 3.0 modelDescription.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: String,
    /// Float64, Int32, Boolean, Enumeration
    pub kind: String,
}

#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub token: String,
    pub variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(tag[start..end].to_string())
}

impl ModelDescription {
    pub fn parse(xml: &str) -> ModelDescription {
        let root = &xml[xml.find("<fmiModelDescription").expect("root")..];
        let token = attribute(&root[..root.find('>').unwrap()], "instantiationToken")
            .expect("instantiationToken");
        let body =
            &xml[xml.find("<ModelVariables>").unwrap()..xml.find("</ModelVariables>").unwrap()];
        let mut variables = Vec::new();
        for tag in body.split('<').skip(1) {
            let kind = tag.split([' ', '/', '>']).next().unwrap().to_string();
            if kind.starts_with('/') || kind.starts_with('!') || kind.is_empty() {
                continue;
            }
            if let Some(name) = attribute(tag, "name") {
                variables.push(Variable {
                    name,
                    value_reference: attribute(tag, "valueReference").unwrap().parse().unwrap(),
                    causality: attribute(tag, "causality").unwrap_or_else(|| "local".into()),
                    kind,
                });
            }
        }
        let by_name = variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        ModelDescription {
            token,
            variables,
            by_name,
        }
    }

    pub fn variable(&self, name: &str) -> &Variable {
        &self.variables[*self
            .by_name
            .get(name)
            .unwrap_or_else(|| panic!("no variable `{name}`"))]
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.variable(name).value_reference
    }

    pub fn vrs_of(&self, causality: &str) -> Vec<u32> {
        self.variables
            .iter()
            .filter(|v| v.causality == causality)
            .map(|v| v.value_reference)
            .collect()
    }
}

pub fn model_description() -> &'static ModelDescription {
    static MD: OnceLock<ModelDescription> = OnceLock::new();
    MD.get_or_init(|| ModelDescription::parse(&unpacked().model_description))
}

/// One call of the intermediate-update callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    pub time: f64,
    pub set_requested: bool,
    pub get_allowed: bool,
    pub step_finished: bool,
    pub can_return_early: bool,
}

/// The instance environment: the log, the intermediate updates, and when to ask for early
/// return (at the `n`th call, 0-based, with the time given).
#[derive(Default)]
pub struct Environment {
    pub log: Mutex<Vec<(c_int, String, String)>>,
    pub updates: Mutex<Vec<Update>>,
    pub early_return: Mutex<Option<(usize, f64)>>,
    /// when set, the callback calls fmi3GetFloat64(time) on this instance (an address) and
    /// records the status in `reentry_status`
    pub call_back_into: Mutex<Option<usize>>,
    pub reentry_status: Mutex<Vec<c_int>>,
}

/// The harness's fmi3LogMessageCallback: the message goes to the environment's log.
///
/// # Safety
///
/// `env` is an [`Environment`]; `category` and `message` are NUL-terminated or NULL (the FMU
/// calls it so).
pub unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let env = &*(env as *const Environment);
    let read = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    env.log
        .lock()
        .unwrap()
        .push((status, read(category), read(message)));
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn intermediate_update(
    env: *mut c_void,
    time: f64,
    set_requested: bool,
    get_allowed: bool,
    step_finished: bool,
    can_return_early: bool,
    early_return_requested: *mut bool,
    early_return_time: *mut f64,
) {
    let env = &*(env as *const Environment);
    let mut updates = env.updates.lock().unwrap();
    let n = updates.len();
    updates.push(Update {
        time,
        set_requested,
        get_allowed,
        step_finished,
        can_return_early,
    });
    drop(updates);
    if let Some(instance) = *env.call_back_into.lock().unwrap() {
        let mut value = f64::NAN;
        let status = (library().f.get_float64)(instance as Instance3, &0, 1, &mut value, 1);
        env.reentry_status.lock().unwrap().push(status);
    }
    if let Some((at, tau)) = *env.early_return.lock().unwrap() {
        if at == n {
            *early_return_requested = true;
            *early_return_time = tau;
        }
    }
}

/// How an instance is made.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    pub intermediate_update: bool,
    pub early_return_allowed: bool,
}

pub const PLAIN: Options = Options {
    intermediate_update: false,
    early_return_allowed: false,
};
pub const WITH_UPDATES: Options = Options {
    intermediate_update: true,
    early_return_allowed: true,
};

/// What fmi3DoStep returned.
#[derive(Debug, Clone, Copy)]
pub struct Step {
    pub status: c_int,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// One co-simulation instance with its environment.
pub struct Instance {
    pub f: Functions,
    pub c: Instance3,
    pub env: Box<Environment>,
}

impl Instance {
    pub fn new(name: &str, options: Options) -> Instance {
        let f = library().f;
        let env = Box::new(Environment::default());
        let name = CString::new(name).unwrap();
        let token = CString::new(model_description().token.as_str()).unwrap();
        let resources = CString::new(format!("{}/resources/", unpacked().dir.0.display())).unwrap();
        // SAFETY: arguments as fmi3FunctionTypes.h describes; env outlives the instance.
        let c = unsafe {
            (f.instantiate)(
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                false,
                false,
                options.early_return_allowed,
                std::ptr::null(),
                0,
                &*env as *const Environment as *mut c_void,
                Some(log_message),
                options
                    .intermediate_update
                    .then_some(intermediate_update as IntermediateUpdate),
            )
        };
        assert!(
            !c.is_null(),
            "fmi3InstantiateCoSimulation failed: {:?}",
            env.log.lock().unwrap()
        );
        Instance { f, c, env }
    }

    /// Initialised at `start` (no stop time) with parameters set in Instantiated.
    pub fn running(name: &str, options: Options, parameters: &[(&str, f64)]) -> Instance {
        let i = Instance::new(name, options);
        for (p, v) in parameters {
            let md = model_description();
            let var = md.variable(p);
            let s = match var.kind.as_str() {
                "Float64" => i.set(&[var.value_reference], &[*v]),
                "Boolean" => unsafe {
                    (i.f.set_boolean)(i.c, &var.value_reference, 1, &(*v != 0.0), 1)
                },
                "Enumeration" => unsafe {
                    (i.f.set_int64)(i.c, &var.value_reference, 1, &(*v as i64), 1)
                },
                k => panic!("parameter type {k}"),
            };
            assert_eq!(s, OK, "set {p}: {:?}", i.messages());
        }
        assert_eq!(i.enter_initialization(0.0, None), OK);
        assert_eq!(
            unsafe { (i.f.exit_initialization_mode)(i.c) },
            OK,
            "{:?}",
            i.messages()
        );
        i
    }

    pub fn enter_initialization(&self, start: f64, stop: Option<f64>) -> c_int {
        unsafe {
            (self.f.enter_initialization_mode)(
                self.c,
                false,
                0.0,
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn set(&self, vrs: &[u32], values: &[f64]) -> c_int {
        unsafe {
            (self.f.set_float64)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    pub fn get(&self, vrs: &[u32]) -> Result<Vec<f64>, c_int> {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            (self.f.get_float64)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        if s == OK {
            Ok(out)
        } else {
            Err(s)
        }
    }

    pub fn outputs(&self) -> Vec<f64> {
        self.get(&model_description().vrs_of("output"))
            .expect("outputs")
    }

    pub fn step(&self, t: f64, h: f64) -> Step {
        let (mut event, mut terminate, mut early) = (true, true, true);
        let mut last = f64::NAN;
        let status = unsafe {
            (self.f.do_step)(
                self.c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if status == OK {
            assert!(!event && !terminate, "no events and no termination request");
        }
        Step {
            status,
            early_return: early,
            last_successful_time: last,
        }
    }

    pub fn step_ok(&self, t: f64, h: f64) -> Step {
        let s = self.step(t, h);
        assert_eq!(s.status, OK, "fmi3DoStep({t}, {h}): {:?}", self.messages());
        s
    }

    pub fn get_state(&self) -> FmuState {
        let mut s: FmuState = std::ptr::null_mut();
        assert_eq!(unsafe { (self.f.get_fmu_state)(self.c, &mut s) }, OK);
        s
    }

    // The state is an opaque handle the FMU checks; this side never dereferences it.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&self, state: FmuState) -> Vec<u8> {
        let mut size = 0;
        assert_eq!(
            unsafe { (self.f.serialized_size)(self.c, state, &mut size) },
            OK
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            unsafe { (self.f.serialize)(self.c, state, bytes.as_mut_ptr(), size) },
            OK
        );
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuState, c_int> {
        let mut s: FmuState = std::ptr::null_mut();
        let status = unsafe { (self.f.deserialize)(self.c, bytes.as_ptr(), bytes.len(), &mut s) };
        if status == OK {
            Ok(s)
        } else {
            Err(status)
        }
    }

    pub fn free_state(&self, state: &mut FmuState) -> c_int {
        unsafe { (self.f.free_fmu_state)(self.c, state) }
    }

    pub fn messages(&self) -> Vec<(c_int, String, String)> {
        self.env.log.lock().unwrap().clone()
    }

    /// Whether some message contains every one of `parts`.
    pub fn logged(&self, parts: &[&str]) -> bool {
        self.messages()
            .iter()
            .any(|(_, _, m)| parts.iter().all(|p| m.contains(p)))
    }

    pub fn updates(&self) -> Vec<Update> {
        self.env.updates.lock().unwrap().clone()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { (self.f.free_instance)(self.c) }
    }
}
