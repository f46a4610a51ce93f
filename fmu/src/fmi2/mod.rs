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

use crate::instance::{allowed, calculated_values, Instance, InstanceData, Mode, Run};
use crate::logging::{Category, Logger, LoggerCallback, Status};
use crate::serialization;
use crate::uri::{parse_resource_location, Location};
use crate::variables::{Access, VariableTable};
use agrivib_model::Stepper;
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

mod cosim;
mod lifecycle;
mod states;
mod values;
