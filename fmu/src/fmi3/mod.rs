//! The C boundary of the FMI 3.0 co-simulation FMU: every function `fmi3Functions.h` declares.
//!
//! The same core as FMI 2.0 (`Instance`, its state machine, values, derivatives and
//! serialization), with FMI 3.0's names and types on top. Each function checks its pointers,
//! checks that the call is allowed in the instance's state and runs its body inside
//! `catch_unwind`; every `fmi3Error` is logged and puts the instance in the error state, from
//! which only `fmi3Reset`, `fmi3SetFMUState` and `fmi3FreeInstance` lead out.
//!
//! States: Instantiated, InitializationMode, StepMode (the core's `StepComplete`), Terminated
//! and the error state. There is no Event Mode (`hasEventMode = false`: an instantiation with
//! `eventModeUsed` is refused) and no Configuration Mode (no structural parameters). The Model
//! Exchange, Scheduled Execution, clock and event functions are exported, log why and return
//! fmi3Error.
//!
//! The files: `lifecycle` (creation, initialisation, termination, reset, logging), `values`
//! (getters, setters, dependencies, directional and adjoint derivatives), `states` (FMU
//! states and their serialization), `cosim` (fmi3DoStep with intermediate update and early
//! return, output derivatives), `unsupported` (what a co-simulation FMU without events does
//! not provide).
#![allow(non_snake_case, clippy::missing_safety_doc)]

pub(crate) use crate::capi::*;
use crate::instance::{allowed, Instance, InstanceData, Mode};
use crate::logging::{Category, LogMessageCallback, Logger, Status};
use std::ffi::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

pub type Fmi3Instance = *mut c_void;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3ValueReference = u32;
pub type Fmi3Float64 = f64;
/// fmi3Boolean is C's `bool`
pub type Fmi3Boolean = bool;
pub type Fmi3String = *const c_char;
pub type Fmi3Byte = u8;
pub type Fmi3Binary = *const u8;
pub type Fmi3Clock = bool;
/// fmi3DependencyKind and fmi3IntervalQualifier are C enums
pub type Fmi3Enum = std::ffi::c_int;

/// fmi3IntermediateUpdateCallback
pub type IntermediateUpdateCallback = unsafe extern "C" fn(
    instance_environment: *mut c_void,
    intermediate_update_time: f64,
    intermediate_variable_set_requested: bool,
    intermediate_variable_get_allowed: bool,
    intermediate_step_finished: bool,
    can_return_early: bool,
    early_return_requested: *mut bool,
    early_return_time: *mut f64,
);

/// Marks memory that this library handed out (distinct from the FMI 2.0 layer's marks).
const INSTANCE_MAGIC: u64 = 0x4147_5633_3149_4e53;
const STATE_MAGIC: u64 = 0x4147_5633_3153_5441;
const FREED: u64 = 0xdead_dead_dead_dead;

/// What an instance holds beside the core: the importer's intermediate-update callback and
/// whether it allowed early return.
pub(crate) struct Session {
    pub environment: *mut c_void,
    pub intermediate_update: Option<IntermediateUpdateCallback>,
    pub early_return_allowed: bool,
}

/// Reached through a raw pointer only, so that a call made from inside the
/// intermediate-update callback (while fmi3DoStep holds the instance) is refused and logged
/// without touching the instance.
pub(crate) struct Guard {
    pub busy: bool,
    pub logger: Logger,
}

#[repr(C)]
pub(crate) struct Handle {
    magic: u64,
    guard: *mut Guard,
    pub session: Session,
    pub instance: Instance,
}

#[repr(C)]
pub(crate) struct Snapshot {
    magic: u64,
    pub data: InstanceData,
}

/// The FMI 3.0 name of a state of the core's state machine.
pub(crate) fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Instantiated => "Instantiated",
        Mode::InitializationMode => "InitializationMode",
        Mode::StepComplete => "StepMode",
        Mode::Terminated => "Terminated",
        Mode::Error => "the error state",
    }
}

/// The core's messages name FMI 2.0 functions where the two standards agree on the rule
/// (fmi2ExitInitializationMode, fmi2DoStep); an FMI 3.0 importer reads its own names.
fn fmi3_text(message: &str) -> String {
    message
        .replace("fmi2ExitInitializationMode", "fmi3ExitInitializationMode")
        .replace("fmi2DoStep", "fmi3DoStep")
        .replace("step-complete mode", "Step Mode")
}

unsafe fn handle<'a>(c: Fmi3Instance, function: &str) -> Option<&'a mut Handle> {
    if c.is_null() {
        return None;
    }
    let raw = c as *mut Handle;
    if ptr::addr_of!((*raw).magic).read() != INSTANCE_MAGIC {
        return None;
    }
    let guard = ptr::addr_of!((*raw).guard).read();
    if (*guard).busy {
        (*guard).logger.log(
            Status::Error,
            Category::Error,
            &format!(
                "{function}: illegal call sequence: called from the intermediate-update \
                 callback, where this FMU offers no variable to get or set"
            ),
        );
        return None;
    }
    Some(&mut *raw)
}

/// Marks the instance busy while `f` runs (the intermediate-update callback may call back).
pub(crate) fn while_busy<R>(guard: *mut Guard, f: impl FnOnce() -> R) -> R {
    // SAFETY: the guard lives as long as the handle, which outlives the call.
    unsafe { (*guard).busy = true };
    let r = f();
    unsafe { (*guard).busy = false };
    r
}

/// Runs one call on an instance: state check, the body, panics caught, errors logged.
pub(crate) unsafe fn call(
    c: Fmi3Instance,
    function: &str,
    allowed_modes: u8,
    describe: impl FnOnce(&Instance) -> String,
    body: impl FnOnce(&mut Instance, &Session, *mut Guard) -> Result<Status, String>,
) -> Status {
    let Some(h) = handle(c, function) else {
        return Status::Error;
    };
    let guard = h.guard;
    let Handle {
        session, instance, ..
    } = h;
    let result = catch_unwind(AssertUnwindSafe(|| {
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
                "illegal call sequence: not allowed in {}",
                mode_name(mode)
            ));
        }
        body(instance, session, guard)
    }));
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            instance.data.mode = Mode::Error;
            instance.log(
                Status::Error,
                Category::Error,
                &format!("{function}: {}", fmi3_text(&message)),
            );
            Status::Error
        }
        Err(payload) => {
            instance.data.mode = Mode::Error;
            let message = panic_message(payload.as_ref());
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

/// A call this FMU does not provide: logged and refused with fmi3Error.
pub(crate) unsafe fn unsupported(c: Fmi3Instance, function: &str, why: &str) -> Status {
    call(
        c,
        function,
        allowed::ANY,
        |_| String::new(),
        |_, _, _| Err(why.to_string()),
    )
}

pub(crate) unsafe fn snapshot<'a>(p: Fmi3FmuState) -> Result<&'a mut Snapshot, String> {
    if p.is_null() {
        return Err("FMUState is NULL".into());
    }
    let s = &mut *(p as *mut Snapshot);
    if s.magic == STATE_MAGIC {
        Ok(s)
    } else {
        Err("FMUState is not a live FMU state of this FMU".into())
    }
}

/// Stores `data` in `*out`: a new state when `*out` is NULL, else the one it points to.
pub(crate) unsafe fn store_state(out: *mut Fmi3FmuState, data: InstanceData) -> Result<(), String> {
    if out.is_null() {
        return Err("FMUState pointer is NULL".into());
    }
    if (*out).is_null() {
        *out = Box::into_raw(Box::new(Snapshot {
            magic: STATE_MAGIC,
            data,
        })) as Fmi3FmuState;
    } else {
        snapshot(*out)?.data = data;
    }
    Ok(())
}

/// Frees a state made by [`store_state`].
pub(crate) unsafe fn free_snapshot(s: &mut Snapshot) {
    s.magic = FREED;
    drop(Box::from_raw(s as *mut Snapshot));
}

/// A new handle for an instance.
pub(crate) fn new_handle(
    instance: Instance,
    session: Session,
    guard_logger: Logger,
) -> Fmi3Instance {
    let guard = Box::into_raw(Box::new(Guard {
        busy: false,
        logger: guard_logger,
    }));
    Box::into_raw(Box::new(Handle {
        magic: INSTANCE_MAGIC,
        guard,
        session,
        instance,
    })) as Fmi3Instance
}

/// fmi3FreeInstance's work.
pub(crate) unsafe fn free_handle(c: Fmi3Instance) {
    let Some(h) = handle(c, "fmi3FreeInstance") else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        h.instance
            .log(Status::Ok, Category::Calls, "fmi3FreeInstance()");
        h.magic = FREED;
        let h = Box::from_raw(h as *mut Handle);
        drop(Box::from_raw(h.guard));
    }));
}

/// An output pointer of a call; NULL is an error.
pub(crate) unsafe fn output<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, String> {
    if p.is_null() {
        Err(format!("{what} is NULL"))
    } else {
        Ok(&mut *p)
    }
}

/// The logger of an instance being created (for refusals before there is an instance).
pub(crate) fn creation_logger(
    log_message: Option<LogMessageCallback>,
    environment: *mut c_void,
    name: &str,
    logging_on: bool,
) -> Logger {
    Logger::new_fmi3(log_message, environment, name, logging_on)
}

mod cosim;
mod lifecycle;
mod states;
mod unsupported;
mod values;
