//! The C boundary: the 25 common and 9 co-simulation `fmi2*` functions of FMI 2.0, and
//! nothing else unmangled.
//!
//! Each function checks its pointers, checks that the call is allowed in the instance's state
//! (the standard's co-simulation state table, see `fmu/README.md`), and runs its body inside
//! `catch_unwind`: a panic never crosses the boundary, it becomes `fmi2Error` with a log
//! message. Every `fmi2Error` puts the instance in the error state, from which only
//! `fmi2Reset`, `fmi2SetFMUstate` and `fmi2FreeInstance` lead out.
//!
//! The entry points are split by concern: `lifecycle` (inquiry, creation, initialisation,
//! reset), `values` (get/set and directional derivatives), `states` (FMU states and their
//! serialization), `cosim` (input and output derivatives, stepping, status); this module
//! holds the C types and the checked plumbing every entry point shares (`call`, the
//! one-entry-at-a-time C arrays).
//!
//! The safety contract of every function is the FMI 2.0 standard's: pointers are those the
//! standard describes (arrays of the given length, NUL-terminated strings, an
//! `fmi2Component` returned by `fmi2Instantiate` and not yet freed).
#![allow(non_snake_case, clippy::missing_safety_doc)]

pub(crate) use crate::capi::*;
use crate::instance::{allowed, Instance, InstanceData, Mode, Run};
use crate::logging::{Category, Logger, LoggerCallback, Status};
use crate::serialization;
use crate::uri::{parse_resource_location, Location};
use crate::variables::{Access, VariableTable};
use std::ffi::{c_char, c_int, c_void};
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

mod cosim;
mod lifecycle;
mod states;
mod values;
