//! The C boundary: the 25 common and 9 co-simulation `fmi2*` functions of FMI 2.0, and
//! nothing else unmangled.
//!
//! Each function checks its pointers, checks that the call is allowed in the instance's state
//! (the standard's co-simulation state table, see `fmu/README.md`), and runs its body inside
//! `catch_unwind`: a panic never crosses the boundary, it becomes `fmi2Error` with a log
//! message. Every `fmi2Error` puts the instance in the error state, from which only
//! `fmi2Reset`, `fmi2SetFMUstate` and `fmi2FreeInstance` lead out.
//!
//! The safety contract of every function is the FMI 2.0 standard's: pointers are those the
//! standard describes (arrays of the given length, NUL-terminated strings, an
//! `fmi2Component` returned by `fmi2Instantiate` and not yet freed).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::instance::{allowed, calculated_values, Instance, InstanceData, Mode, Run};
use crate::logging::{Category, Logger, LoggerCallback, Status};
use crate::serialization;
use crate::uri::{parse_resource_location, Location};
use crate::variables::{Access, VariableTable};
use agrivib_model::Simulator;
use std::ffi::{c_char, c_int, c_void, CStr};
use std::fmt::Display;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

pub type Fmi2Component = *mut c_void;
pub type Fmi2FmuState = *mut c_void;
pub type Fmi2ValueReference = u32;
pub type Fmi2Real = f64;
pub type Fmi2Integer = c_int;
/// fmi2Boolean is a C int (0 false, non-zero true)
pub type Fmi2Boolean = c_int;
pub type Fmi2String = *const c_char;
pub type Fmi2Byte = c_char;

/// fmi2Type
const FMI2_CO_SIMULATION: c_int = 1;
/// fmi2StatusKind
const DO_STEP_STATUS: c_int = 0;
const PENDING_STATUS: c_int = 1;
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED: c_int = 3;

/// fmi2CallbackFunctions
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerCallback>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

/// Marks memory that this library handed out, so that a stale or foreign pointer is refused
/// rather than used (as far as reading one word of it can tell).
const INSTANCE_MAGIC: u64 = 0x4147_5631_3149_4e53;
const STATE_MAGIC: u64 = 0x4147_5631_3153_5441;
const FREED: u64 = 0xdead_dead_dead_dead;

#[repr(C)]
struct Handle {
    magic: u64,
    instance: Instance,
}

#[repr(C)]
struct Snapshot {
    magic: u64,
    data: InstanceData,
}

/// Entries of an argument array shown in a `logCalls` message.
const LOGGED_ENTRIES: usize = 24;

fn list<T: Display>(values: &[T]) -> String {
    let mut s: Vec<String> = values
        .iter()
        .take(LOGGED_ENTRIES)
        .map(|v| v.to_string())
        .collect();
    if values.len() > LOGGED_ENTRIES {
        s.push(format!("... ({} in all)", values.len()));
    }
    format!("[{}]", s.join(", "))
}

/// A C array argument of `n` entries, read one entry at a time and never turned into a
/// slice: the count is the caller's word, so entries are read only as far as the checks
/// reach (a bad reference ends the call before anything past it is read).
#[derive(Clone, Copy)]
struct CArray<T> {
    p: *const T,
    n: usize,
}

impl<T: Copy> CArray<T> {
    /// NULL is an error unless `n` is 0.
    fn new(p: *const T, n: usize, what: &str) -> Result<Self, String> {
        if n != 0 && p.is_null() {
            Err(format!("{what} is NULL"))
        } else {
            Ok(CArray { p, n })
        }
    }

    /// Entry k < n.
    fn get(&self, k: usize) -> T {
        assert!(k < self.n, "entry {k} of an array of {}", self.n);
        // SAFETY: the caller passed an array of n entries (the FMI contract), k < n.
        unsafe { self.p.add(k).read() }
    }
}

/// An output array of `n` entries, written one entry at a time.
#[derive(Clone, Copy)]
struct CArrayMut<T> {
    p: *mut T,
    n: usize,
}

impl<T> CArrayMut<T> {
    fn new(p: *mut T, n: usize, what: &str) -> Result<Self, String> {
        if n != 0 && p.is_null() {
            Err(format!("{what} is NULL"))
        } else {
            Ok(CArrayMut { p, n })
        }
    }

    fn set(&self, k: usize, value: T) {
        assert!(k < self.n, "entry {k} of an array of {}", self.n);
        // SAFETY: the caller passed an array of n entries (the FMI contract), k < n.
        unsafe { self.p.add(k).write(value) }
    }
}

/// The value references of a call for a `logCalls` message, and how many of them lead the
/// array as valid references: at most [`LOGGED_ENTRIES`], none past the first reference that
/// is no variable (so that logging reads no further than the checks do).
fn logged_references(inst: &Instance, vr: *const Fmi2ValueReference, n: usize) -> (String, usize) {
    let Ok(vrs) = CArray::new(vr, n, "vr") else {
        return ("NULL".into(), 0);
    };
    let mut shown = Vec::new();
    let mut valid = 0;
    for k in 0..n.min(LOGGED_ENTRIES) {
        let r = vrs.get(k);
        shown.push(r.to_string());
        if inst.table.get(r).is_none() {
            break;
        }
        valid = k + 1;
    }
    if n > shown.len() {
        shown.push(format!("... ({n} in all)"));
    }
    (format!("[{}]", shown.join(", ")), valid)
}

/// The first `count` entries of an argument array for a `logCalls` message.
fn logged_values<T: Copy + Display>(p: *const T, count: usize) -> String {
    match CArray::new(p, count, "") {
        Ok(values) => list(&(0..count).map(|k| values.get(k)).collect::<Vec<_>>()),
        Err(_) => "NULL".into(),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

unsafe fn handle<'a>(c: Fmi2Component) -> Option<&'a mut Handle> {
    if c.is_null() {
        return None;
    }
    let h = &mut *(c as *mut Handle);
    (h.magic == INSTANCE_MAGIC).then_some(h)
}

/// Runs one call on an instance: state check, the body, panics caught, errors logged.
unsafe fn call(
    c: Fmi2Component,
    function: &str,
    allowed_modes: u8,
    describe: impl FnOnce(&Instance) -> String,
    body: impl FnOnce(&mut Instance) -> Result<Status, String>,
) -> Status {
    let Some(h) = handle(c) else {
        return Status::Error;
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let instance = &mut h.instance;
        if instance.logger.enabled(Category::Calls) {
            instance.log(
                Status::Ok,
                Category::Calls,
                &format!("{function}({})", describe(instance)),
            );
        }
        let mode = instance.data.mode;
        if mode as u8 & allowed_modes == 0 {
            return Err(format!(
                "illegal call sequence: not allowed in state {mode:?}"
            ));
        }
        body(instance)
    }));
    let instance = &mut h.instance;
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            instance.data.mode = Mode::Error;
            instance.log(
                Status::Error,
                Category::Error,
                &format!("{function}: {message}"),
            );
            Status::Error
        }
        Err(payload) => {
            instance.data.mode = Mode::Error;
            let message = panic_message(payload.as_ref());
            // Logging itself must not panic out of here.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                instance.log(
                    Status::Error,
                    Category::Error,
                    &format!("{function}: internal error (panic: {message})"),
                )
            }));
            Status::Error
        }
    }
}

/// An argument array of length `n`; NULL is an error unless `n` is 0.
unsafe fn array<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(format!("{what} is NULL"))
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn array_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(format!("{what} is NULL"))
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
    }
}

unsafe fn text(p: *const c_char) -> Option<String> {
    (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
}

unsafe fn snapshot<'a>(p: Fmi2FmuState) -> Result<&'a mut Snapshot, String> {
    if p.is_null() {
        return Err("FMUstate is NULL".into());
    }
    let s = &mut *(p as *mut Snapshot);
    if s.magic == STATE_MAGIC {
        Ok(s)
    } else {
        Err("FMUstate is not a live FMU state of this FMU".into())
    }
}

fn new_snapshot(data: InstanceData) -> Fmi2FmuState {
    Box::into_raw(Box::new(Snapshot {
        magic: STATE_MAGIC,
        data,
    })) as Fmi2FmuState
}

/// Stores `data` in `*out`: a new state when `*out` is NULL, else the one it points to.
unsafe fn store_state(out: *mut Fmi2FmuState, data: InstanceData) -> Result<(), String> {
    if out.is_null() {
        return Err("FMUstate pointer is NULL".into());
    }
    if (*out).is_null() {
        *out = new_snapshot(data);
    } else {
        snapshot(*out)?.data = data;
    }
    Ok(())
}

// ---- inquiry ---------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Status {
    call(
        c,
        "fmi2SetDebugLogging",
        allowed::ANY,
        |_| format!("loggingOn={logging_on}, nCategories={n_categories}"),
        |inst| {
            let pointers = CArray::new(categories, n_categories, "categories")?;
            // Each name checked as it is read; repeated names kept once (so the list stays
            // as short as the set of categories, whatever the count).
            let mut names: Vec<String> = Vec::new();
            for k in 0..n_categories {
                let name = text(pointers.get(k)).ok_or("a category is NULL")?;
                crate::logging::check_category(&name)?;
                if !names.contains(&name) {
                    names.push(name);
                }
            }
            inst.logger.set_debug_logging(logging_on != 0, &names)?;
            Ok(Status::Ok)
        },
    )
}

// ---- creation and destruction ----------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    catch_unwind(AssertUnwindSafe(|| {
        instantiate(
            instance_name,
            fmu_type,
            fmu_guid,
            fmu_resource_location,
            functions,
            logging_on != 0,
        )
    }))
    .unwrap_or(ptr::null_mut())
}

unsafe fn instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    logging_on: bool,
) -> Fmi2Component {
    if functions.is_null() {
        return ptr::null_mut();
    }
    let functions = &*functions;
    let name = text(instance_name);
    let logger = Logger::new(
        functions.logger,
        functions.component_environment,
        name.as_deref().unwrap_or(""),
        logging_on,
    );
    let refuse = |message: String| {
        logger.log(
            Status::Error,
            Category::Error,
            &format!("fmi2Instantiate: {message}"),
        );
        ptr::null_mut()
    };
    let name = match name {
        Some(n) if !n.is_empty() => n,
        Some(_) => return refuse("instanceName is empty".into()),
        None => return refuse("instanceName is NULL".into()),
    };
    if fmu_type != FMI2_CO_SIMULATION {
        return refuse(format!(
            "fmuType {fmu_type} is not supported: this FMU is for co-simulation only (fmi2CoSimulation = 1)"
        ));
    }
    let table = VariableTable::new();
    let guid = table.guid();
    match text(fmu_guid) {
        Some(g) if g == guid => {}
        Some(g) => {
            return refuse(format!(
                "fmuGUID `{g}` does not match this binary's `{guid}` (modelDescription.xml of another build?)"
            ))
        }
        None => return refuse("fmuGUID is NULL".into()),
    }
    let location = match text(fmu_resource_location) {
        None => Location::None,
        Some(l) => match parse_resource_location(&l) {
            Ok(location) => location,
            Err(e) => return refuse(e),
        },
    };
    let resource_directory = match location {
        Location::None => None,
        Location::Directory(d) => Some(d),
        Location::BarePath(d) => {
            logger.log(
                Status::Warning,
                Category::Warning,
                &format!(
                    "fmi2Instantiate: fmuResourceLocation `{}` is a path, not a file URI; accepted",
                    d.display()
                ),
            );
            Some(d)
        }
    };
    let instance = Instance::new(logger, table, resource_directory);
    instance.event(&format!(
        "instantiated `{name}` (resources: {})",
        instance
            .resource_directory
            .as_ref()
            .map(|d| d.display().to_string())
            .unwrap_or_else(|| "none".into())
    ));
    Box::into_raw(Box::new(Handle {
        magic: INSTANCE_MAGIC,
        instance,
    })) as Fmi2Component
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let Some(h) = handle(c) else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        h.instance
            .log(Status::Ok, Category::Calls, "fmi2FreeInstance()");
        h.magic = FREED;
        drop(Box::from_raw(h as *mut Handle));
    }));
}

// ---- initialisation, termination, reset ------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2SetupExperiment",
        allowed::INSTANTIATED,
        |_| {
            format!(
                "toleranceDefined={tolerance_defined}, tolerance={tolerance}, startTime={start_time}, \
                 stopTimeDefined={stop_time_defined}, stopTime={stop_time}"
            )
        },
        |inst| {
            // The integration is exact: a tolerance has nothing to control.
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2EnterInitializationMode",
        allowed::INSTANTIATED,
        |_| String::new(),
        |inst| {
            inst.enter_initialization_mode();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2ExitInitializationMode",
        allowed::INITIALIZATION,
        |_| String::new(),
        |inst| {
            inst.exit_initialization_mode()?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2Terminate",
        allowed::STEP_COMPLETE,
        |_| String::new(),
        |inst| {
            inst.terminate();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2Reset",
        allowed::ANY,
        |_| String::new(),
        |inst| {
            inst.reset();
            Ok(Status::Ok)
        },
    )
}

// ---- getters and setters ---------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Real,
) -> Status {
    get_converted(c, "fmi2GetReal", Access::Real, vr, nvr, value, |v| v)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Integer,
) -> Status {
    get_converted(c, "fmi2GetInteger", Access::Integer, vr, nvr, value, |v| {
        v as Fmi2Integer
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Status {
    get_converted(c, "fmi2GetBoolean", Access::Boolean, vr, nvr, value, |v| {
        Fmi2Boolean::from(v != 0.0)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Status {
    // There are no String variables: every reference is refused, at the first one.
    get_converted(c, "fmi2GetString", Access::String, vr, nvr, value, |_| {
        ptr::null()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Real,
) -> Status {
    set_converted(c, "fmi2SetReal", Access::Real, vr, nvr, value, |v| v)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Integer,
) -> Status {
    set_converted(c, "fmi2SetInteger", Access::Integer, vr, nvr, value, |v| {
        v as f64
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2Boolean,
) -> Status {
    set_converted(c, "fmi2SetBoolean", Access::Boolean, vr, nvr, value, |v| {
        if v != 0 {
            1.0
        } else {
            0.0
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Status {
    // There are no String variables: every reference is refused, at the first one (and no
    // string is read; a logCalls message shows the pointers as addresses).
    let pointers = value as *const usize;
    set_converted(
        c,
        "fmi2SetString",
        Access::String,
        vr,
        nvr,
        pointers,
        |_| 0.0,
    )
}

/// fmi2Get<Real|Integer|Boolean|String>: every reference checked before the first value is
/// written, values (held as f64) converted to the C type one at a time (nothing allocated).
unsafe fn get_converted<T>(
    c: Fmi2Component,
    function: &str,
    access: Access,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> Status {
    call(
        c,
        function,
        allowed::GET,
        |inst| format!("vr={}", logged_references(inst, vr, nvr).0),
        |inst| {
            let vrs = CArray::new(vr, nvr, "vr")?;
            let out = CArrayMut::new(value, nvr, "value")?;
            inst.get_with(nvr, |k| vrs.get(k), access, |k, v| out.set(k, convert(v)))?;
            Ok(Status::Ok)
        },
    )
}

/// fmi2Set<Real|Integer|Boolean|String>: every reference checked before the first value is
/// read, then the C values converted one at a time to the f64 the instance holds.
unsafe fn set_converted<T: Copy + Display>(
    c: Fmi2Component,
    function: &str,
    access: Access,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const T,
    convert: impl Fn(T) -> f64,
) -> Status {
    call(
        c,
        function,
        allowed::SET,
        |inst| {
            let (refs, valid) = logged_references(inst, vr, nvr);
            format!("vr={refs}, value={}", logged_values(value, valid))
        },
        |inst| {
            let vrs = CArray::new(vr, nvr, "vr")?;
            let values = CArray::new(value, nvr, "value")?;
            inst.set_with(nvr, |k| vrs.get(k), access, |k| convert(values.get(k)))?;
            Ok(Status::Ok)
        },
    )
}

// ---- FMU states ------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Status {
    call(
        c,
        "fmi2GetFMUstate",
        allowed::GET_STATE,
        |_| String::new(),
        |inst| {
            store_state(state, inst.data.clone())?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Status {
    call(
        c,
        "fmi2SetFMUstate",
        allowed::ANY,
        |_| String::new(),
        |inst| {
            let data = snapshot(state)?.data.clone();
            inst.restore(data);
            inst.event(&format!(
                "FMU state restored: state {:?} at time {} s",
                inst.data.mode,
                inst.data.time()
            ));
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Status {
    call(
        c,
        "fmi2FreeFMUstate",
        allowed::ANY,
        |_| String::new(),
        |_| {
            if state.is_null() {
                return Err("FMUstate pointer is NULL".into());
            }
            if (*state).is_null() {
                return Ok(Status::Ok);
            }
            let s = snapshot(*state)?;
            s.magic = FREED;
            drop(Box::from_raw(s as *mut Snapshot));
            *state = ptr::null_mut();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Status {
    call(
        c,
        "fmi2SerializedFMUstateSize",
        allowed::ANY,
        |_| String::new(),
        |inst| {
            let s = snapshot(state)?;
            if size.is_null() {
                return Err("size is NULL".into());
            }
            *size = serialization::encode(&s.data, &inst.guid).len();
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    serialized_state: *mut Fmi2Byte,
    size: usize,
) -> Status {
    call(
        c,
        "fmi2SerializeFMUstate",
        allowed::ANY,
        |_| format!("size={size}"),
        |inst| {
            let s = snapshot(state)?;
            let bytes = serialization::encode(&s.data, &inst.guid);
            if size != bytes.len() {
                return Err(format!(
                    "size = {size}, but the state serializes to {} bytes \
                     (fmi2SerializedFMUstateSize)",
                    bytes.len()
                ));
            }
            let out = array_mut(serialized_state as *mut u8, size, "serializedState")?;
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    serialized_state: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Status {
    call(
        c,
        "fmi2DeSerializeFMUstate",
        allowed::ANY,
        |_| format!("size={size}"),
        |inst| {
            // The header first: a size that disagrees with the length it declares is refused
            // before the whole buffer is read.
            if size >= serialization::HEADER_BYTES && !serialized_state.is_null() {
                let header = std::slice::from_raw_parts(
                    serialized_state as *const u8,
                    serialization::HEADER_BYTES,
                );
                if let Some(declared) = serialization::declared_length(header) {
                    if declared != size as u64 {
                        return Err(format!(
                            "serialized state is {size} bytes, its header says {declared} \
                             (truncated or padded)"
                        ));
                    }
                }
            }
            let bytes = array(serialized_state as *const u8, size, "serializedState")?;
            let decoded = serialization::decode(bytes, &inst.guid)?;
            let mut data = decoded.data;
            if let Some(r) = decoded.run {
                let model = inst.model_for(&data.parameters)?;
                let mut simulator = Simulator::new(model.clone());
                simulator.restore(r.state, r.time);
                data.run = Some(Run {
                    simulator,
                    calculated: calculated_values(&model),
                });
            }
            store_state(state, data)?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    unknown: *const Fmi2ValueReference,
    n_unknown: usize,
    known: *const Fmi2ValueReference,
    n_known: usize,
    dv_known: *const Fmi2Real,
    dv_unknown: *mut Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2GetDirectionalDerivative",
        allowed::GET,
        |inst| {
            let (known_refs, valid) = logged_references(inst, known, n_known);
            format!(
                "vUnknown_ref={}, vKnown_ref={known_refs}, dvKnown={}",
                logged_references(inst, unknown, n_unknown).0,
                logged_values(dv_known, valid)
            )
        },
        |inst| {
            let unknowns = CArray::new(unknown, n_unknown, "vUnknown_ref")?;
            let knowns = CArray::new(known, n_known, "vKnown_ref")?;
            let seeds = CArray::new(dv_known, n_known, "dvKnown")?;
            let out = CArrayMut::new(dv_unknown, n_unknown, "dvUnknown")?;
            inst.directional_derivative_with(
                n_unknown,
                |i| unknowns.get(i),
                n_known,
                |j| knowns.get(j),
                |j| seeds.get(j),
                |i, v| out.set(i, v),
            )?;
            Ok(Status::Ok)
        },
    )
}

// ---- co-simulation ---------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    order: *const Fmi2Integer,
    value: *const Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2SetRealInputDerivatives",
        allowed::SET,
        |inst| {
            let (refs, valid) = logged_references(inst, vr, nvr);
            format!(
                "vr={refs}, order={}, value={}",
                logged_values(order, valid),
                logged_values(value, valid)
            )
        },
        |inst| {
            let vrs = CArray::new(vr, nvr, "vr")?;
            let orders = CArray::new(order, nvr, "order")?;
            let values = CArray::new(value, nvr, "value")?;
            inst.set_input_derivatives_with(
                nvr,
                |k| vrs.get(k),
                |k| orders.get(k),
                |k| values.get(k),
            )?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    order: *const Fmi2Integer,
    value: *mut Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2GetRealOutputDerivatives",
        allowed::STEP_COMPLETE | Mode::Terminated as u8 | Mode::Error as u8,
        |inst| {
            let (refs, valid) = logged_references(inst, vr, nvr);
            format!("vr={refs}, order={}", logged_values(order, valid))
        },
        |inst| {
            let vrs = CArray::new(vr, nvr, "vr")?;
            let orders = CArray::new(order, nvr, "order")?;
            let out = CArrayMut::new(value, nvr, "value")?;
            inst.output_derivatives_with(
                nvr,
                |k| vrs.get(k),
                |k| orders.get(k),
                |k, v| out.set(k, v),
            )?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Status {
    call(
        c,
        "fmi2DoStep",
        allowed::STEP_COMPLETE,
        |_| {
            format!(
                "currentCommunicationPoint={current_communication_point}, \
                 communicationStepSize={communication_step_size}, \
                 noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}"
            )
        },
        |inst| {
            inst.do_step(current_communication_point, communication_step_size)?;
            Ok(Status::Ok)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Status {
    call(
        c,
        "fmi2CancelStep",
        allowed::ANY,
        |_| String::new(),
        |_| Err("illegal call sequence: no step is in progress (fmi2DoStep is synchronous)".into()),
    )
}

/// A status inquiry this FMU has no answer to: fmi2Discard, state unchanged.
fn not_available(inst: &Instance, function: &str, kind: c_int) -> Result<Status, String> {
    inst.log(
        Status::Discard,
        Category::Discard,
        &format!(
            "{function}: status kind {} is not available here (fmi2DoStep is synchronous and \
             never returns fmi2Pending or fmi2Discard)",
            kind_name(kind)
        ),
    );
    Ok(Status::Discard)
}

fn kind_name(kind: c_int) -> String {
    match kind {
        DO_STEP_STATUS => "fmi2DoStepStatus".into(),
        PENDING_STATUS => "fmi2PendingStatus".into(),
        LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime".into(),
        TERMINATED => "fmi2Terminated".into(),
        other => format!("{other} (unknown)"),
    }
}

unsafe fn output<'a, T>(p: *mut T) -> Result<&'a mut T, String> {
    if p.is_null() {
        Err("value is NULL".into())
    } else {
        Ok(&mut *p)
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Status,
) -> Status {
    call(
        c,
        "fmi2GetStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            output(value)?;
            not_available(inst, "fmi2GetStatus", kind)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Real,
) -> Status {
    call(
        c,
        "fmi2GetRealStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            let out = output(value)?;
            if kind == LAST_SUCCESSFUL_TIME {
                *out = inst.data.time();
                Ok(Status::Ok)
            } else {
                not_available(inst, "fmi2GetRealStatus", kind)
            }
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Integer,
) -> Status {
    call(
        c,
        "fmi2GetIntegerStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            output(value)?;
            not_available(inst, "fmi2GetIntegerStatus", kind)
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Status {
    call(
        c,
        "fmi2GetBooleanStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            let out = output(value)?;
            if kind == TERMINATED {
                // The slave never asks to end the simulation.
                *out = 0;
                Ok(Status::Ok)
            } else {
                not_available(inst, "fmi2GetBooleanStatus", kind)
            }
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2String,
) -> Status {
    call(
        c,
        "fmi2GetStringStatus",
        allowed::STATUS,
        |_| format!("s={kind}"),
        |inst| {
            output(value)?;
            not_available(inst, "fmi2GetStringStatus", kind)
        },
    )
}
