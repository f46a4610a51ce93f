//! FMI 2.0's state machine through the packaged binary: every call outside its states is an
//! illegal call sequence, errors lead only to reset, set state or free, null pointers are errors
//! and the status inquiries have defined results.

mod fmu_support;

use agrivib_tests::fmi::{self, Instance, DISCARD, ERROR, OK};
use fmu_support::*;
use std::ffi::c_char;
use std::ptr;

// ---- the state machine -----------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    Instantiated,
    Initialization,
    StepComplete,
    Terminated,
    Error,
}

const STATES: [State; 5] = [
    State::Instantiated,
    State::Initialization,
    State::StepComplete,
    State::Terminated,
    State::Error,
];

fn in_state(s: State) -> Instance<'static> {
    let i = instance("state");
    match s {
        State::Instantiated => {}
        State::Initialization => {
            assert_eq!(i.enter_initialization(), OK);
        }
        State::StepComplete => i.initialize(0.0, None, &[]),
        State::Terminated => {
            i.initialize(0.0, None, &[]);
            assert_eq!(i.terminate(), OK);
        }
        State::Error => {
            i.initialize(0.0, None, &[]);
            assert_eq!(i.step(0.0, -1.0), ERROR);
        }
    }
    i.callbacks.clear();
    i
}

type Call = fn(&Instance) -> i32;

/// A state of another instance, for the FMU-state functions (any instance may use it).
fn with_foreign_state(f: impl FnOnce(fmi::FmuState) -> i32) -> i32 {
    let other = running(&[]);
    let mut s = other.get_state();
    let status = f(s);
    assert_eq!(other.free_state(&mut s), OK);
    status
}

/// Every function, called with valid arguments: the states the standard's table allows it in,
/// and what it returns there (fmi2Error for the two functions this FMU does not provide,
/// fmi2Discard for status kinds it has no answer to). fmi2FreeInstance is called in every
/// state by the instances' drop; fmi2GetVersion and fmi2GetTypesPlatform take no instance.
fn calls() -> Vec<(&'static str, Call, Vec<State>, i32)> {
    use State::*;
    let all = STATES.to_vec();
    let get = vec![Initialization, StepComplete, Terminated, Error];
    let set = vec![Instantiated, Initialization, StepComplete];
    let before_run = vec![Instantiated, Initialization];
    let status = vec![StepComplete, Terminated];
    vec![
        (
            "fmi2SetupExperiment",
            |i| i.setup(0.0, None),
            vec![Instantiated],
            OK,
        ),
        (
            "fmi2EnterInitializationMode",
            |i| i.enter_initialization(),
            vec![Instantiated],
            OK,
        ),
        (
            "fmi2ExitInitializationMode",
            |i| i.exit_initialization(),
            vec![Initialization],
            OK,
        ),
        ("fmi2Terminate", |i| i.terminate(), vec![StepComplete], OK),
        ("fmi2DoStep", |i| i.step(0.0, 1e-3), vec![StepComplete], OK),
        ("fmi2Reset", |i| i.reset(), all.clone(), OK),
        (
            "fmi2SetDebugLogging",
            |i| i.set_debug_logging(true, &[]),
            all.clone(),
            OK,
        ),
        (
            "fmi2GetReal",
            |i| i.get_reals(&[i.vr("a_cab")]).err().unwrap_or(OK),
            get.clone(),
            OK,
        ),
        (
            "fmi2GetInteger",
            |i| i.get_integer("road_seed").err().unwrap_or(OK),
            get.clone(),
            OK,
        ),
        (
            "fmi2GetBoolean",
            |i| i.get_boolean("engine_excitation").err().unwrap_or(OK),
            get.clone(),
            OK,
        ),
        (
            "fmi2GetString",
            |i| unsafe { (i.lib.f.get_string)(i.c, ptr::null(), 0, ptr::null_mut()) },
            get.clone(),
            OK,
        ),
        (
            "fmi2SetReal",
            |i| i.set_reals(&[i.vr("F_engine")], &[1.0]),
            set.clone(),
            OK,
        ),
        // fixed parameters: the setters are allowed in step-complete mode, the variables not
        (
            "fmi2SetInteger",
            |i| i.set_parameter("road_seed", 3.0),
            before_run.clone(),
            OK,
        ),
        (
            "fmi2SetBoolean",
            |i| i.set_parameter("motor_excitation", 1.0),
            before_run.clone(),
            OK,
        ),
        (
            "fmi2SetString",
            |i| unsafe { (i.lib.f.set_string)(i.c, ptr::null(), 0, ptr::null()) },
            set.clone(),
            OK,
        ),
        (
            "fmi2SetRealInputDerivatives",
            |i| i.set_derivatives(&[i.vr("F_engine")], &[1], &[1.0]),
            set.clone(),
            OK,
        ),
        (
            "fmi2GetFMUstate",
            |i| {
                let mut s: fmi::FmuState = ptr::null_mut();
                let status = unsafe { (i.lib.f.get_fmu_state)(i.c, &mut s) };
                if !s.is_null() {
                    i.free_state(&mut s);
                }
                status
            },
            vec![Instantiated, Initialization, StepComplete, Terminated],
            OK,
        ),
        (
            "fmi2SetFMUstate",
            |i| with_foreign_state(|s| i.set_state(s)),
            all.clone(),
            OK,
        ),
        (
            "fmi2FreeFMUstate",
            |i| {
                let mut none: fmi::FmuState = ptr::null_mut();
                i.free_state(&mut none)
            },
            all.clone(),
            OK,
        ),
        (
            "fmi2SerializedFMUstateSize",
            |i| {
                with_foreign_state(|s| {
                    let mut size = 0;
                    unsafe { (i.lib.f.serialized_fmu_state_size)(i.c, s, &mut size) }
                })
            },
            all.clone(),
            OK,
        ),
        (
            "fmi2SerializeFMUstate",
            |i| {
                with_foreign_state(|s| {
                    let mut size = 0;
                    unsafe { (i.lib.f.serialized_fmu_state_size)(i.c, s, &mut size) };
                    let mut buffer = vec![0 as c_char; size];
                    unsafe { (i.lib.f.serialize_fmu_state)(i.c, s, buffer.as_mut_ptr(), size) }
                })
            },
            all.clone(),
            OK,
        ),
        (
            "fmi2DeSerializeFMUstate",
            |i| {
                let other = running(&[]);
                let mut s = other.get_state();
                let bytes = other.serialize(s);
                other.free_state(&mut s);
                match i.deserialize(&bytes) {
                    Ok(mut state) => {
                        i.free_state(&mut state);
                        OK
                    }
                    Err(status) => status,
                }
            },
            all.clone(),
            OK,
        ),
        (
            "fmi2GetDirectionalDerivative",
            |i| unsafe {
                let (unknown, known, dv) = ([i.vr("a_cab")], [i.vr("F_engine")], [1.0]);
                let mut out = [0.0];
                (i.lib.f.get_directional_derivative)(
                    i.c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    dv.as_ptr(),
                    out.as_mut_ptr(),
                )
            },
            get.clone(),
            OK,
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |i| unsafe {
                let (vr, order) = ([i.vr("a_cab")], [1]);
                let mut out = [0.0];
                (i.lib.f.get_real_output_derivatives)(
                    i.c,
                    vr.as_ptr(),
                    1,
                    order.as_ptr(),
                    out.as_mut_ptr(),
                )
            },
            vec![StepComplete, Terminated, Error],
            OK,
        ),
        (
            "fmi2GetStatus",
            |i| {
                let mut v = 0;
                unsafe { (i.lib.f.get_status)(i.c, fmi::DO_STEP_STATUS, &mut v) }
            },
            status.clone(),
            DISCARD,
        ),
        (
            "fmi2GetRealStatus",
            |i| {
                let mut t = 0.0;
                unsafe { (i.lib.f.get_real_status)(i.c, fmi::LAST_SUCCESSFUL_TIME, &mut t) }
            },
            status.clone(),
            OK,
        ),
        (
            "fmi2GetIntegerStatus",
            |i| {
                let mut n = 0;
                unsafe { (i.lib.f.get_integer_status)(i.c, fmi::DO_STEP_STATUS, &mut n) }
            },
            status.clone(),
            DISCARD,
        ),
        (
            "fmi2GetBooleanStatus",
            |i| {
                let mut b = 7;
                unsafe { (i.lib.f.get_boolean_status)(i.c, fmi::TERMINATED, &mut b) }
            },
            status.clone(),
            OK,
        ),
        (
            "fmi2GetStringStatus",
            |i| {
                let mut text: *const c_char = ptr::null();
                unsafe { (i.lib.f.get_string_status)(i.c, fmi::PENDING_STATUS, &mut text) }
            },
            status.clone(),
            DISCARD,
        ),
        (
            "fmi2CancelStep",
            |i| unsafe { (i.lib.f.cancel_step)(i.c) },
            vec![],
            OK,
        ),
    ]
}

#[test]
fn every_call_outside_its_states_is_an_illegal_call_sequence() {
    let table = calls();
    // 34 functions: these 30, fmi2Instantiate, fmi2FreeInstance (every drop) and the two
    // inquiries without an instance, fmi2GetVersion and fmi2GetTypesPlatform (elsewhere)
    assert_eq!(table.len() + 4, 34);
    for (name, call, allowed, expected) in table {
        for state in STATES {
            let i = in_state(state);
            let status = call(&i);
            if allowed.contains(&state) {
                assert_eq!(
                    status,
                    expected,
                    "{name} in {state:?}: {:?}",
                    i.callbacks.messages()
                );
                if expected == ERROR {
                    assert!(i.callbacks.logged(&[name, "not provided"]));
                }
            } else {
                assert_eq!(status, ERROR, "{name} in {state:?} was accepted");
                let why = if name == "fmi2CancelStep" {
                    "no step is in progress"
                } else if state == State::StepComplete
                    && (name == "fmi2SetInteger" || name == "fmi2SetBoolean")
                {
                    "fixed"
                } else {
                    "illegal call sequence"
                };
                assert!(
                    i.callbacks.logged(&[name, why]),
                    "{name} in {state:?}: {:?}",
                    i.callbacks.messages()
                );
                // an error leaves the instance in the error state
                assert_eq!(i.step(0.0, 1e-3), ERROR);
                assert_eq!(i.enter_initialization(), ERROR);
            }
        }
    }
}

#[test]
fn after_an_error_only_reset_set_state_and_free_lead_out() {
    let i = running(&[("engine_excitation", 1.0)]);
    i.step_ok(0.0, 0.01);
    let saved = i.get_state();
    let y_saved = outputs_of(&i);
    let nan = f64::NAN;
    assert_eq!(i.set_reals(&[i.vr("F_engine")], &[nan]), ERROR);
    // error state: stepping, setting, initialising and terminating are refused
    assert_eq!(i.step(0.01, 0.01), ERROR);
    assert_eq!(i.set_reals(&[i.vr("F_engine")], &[1.0]), ERROR);
    assert_eq!(i.terminate(), ERROR);
    assert_eq!(i.setup(0.0, None), ERROR);
    let mut s: fmi::FmuState = ptr::null_mut();
    assert_eq!(unsafe { (lib().f.get_fmu_state)(i.c, &mut s) }, ERROR);
    // values can still be read for diagnosis
    assert!(i.get_reals(&[i.vr("a_cab")]).is_ok());
    // set-state leads out, to exactly the saved state
    assert_eq!(i.set_state(saved), OK);
    assert_eq!(outputs_of(&i), y_saved);
    i.step_ok(0.01, 0.01);
    // reset leads out to the instantiated state
    assert_eq!(i.set_reals(&[i.vr("F_engine")], &[f64::INFINITY]), ERROR);
    assert_eq!(i.reset(), OK);
    i.initialize(0.0, None, &[]);
    i.step_ok(0.0, 0.01);
    let mut saved = saved;
    assert_eq!(i.free_state(&mut saved), OK);
    assert!(saved.is_null());
}

#[test]
fn null_pointers_are_errors_not_crashes() {
    let f = lib().f;
    let null = ptr::null_mut();
    unsafe {
        assert_eq!((f.do_step)(null, 0.0, 1.0, 0), ERROR);
        assert_eq!((f.get_real)(null, ptr::null(), 0, ptr::null_mut()), ERROR);
        assert_eq!((f.set_debug_logging)(null, 1, 0, ptr::null()), ERROR);
        assert_eq!((f.reset)(null), ERROR);
        assert_eq!((f.cancel_step)(null), ERROR);
        (f.free_instance)(null);
    }
    let i = running(&[]);
    unsafe {
        assert_eq!((f.get_real)(i.c, ptr::null(), 0, ptr::null_mut()), OK); // nvr = 0
        assert_eq!((f.get_real)(i.c, ptr::null(), 2, ptr::null_mut()), ERROR);
    }
    assert_eq!(i.reset(), OK);
    i.initialize(0.0, None, &[]);
    unsafe {
        assert_eq!((f.get_fmu_state)(i.c, ptr::null_mut()), ERROR);
        assert_eq!(i.reset(), OK);
        assert_eq!((f.set_fmu_state)(i.c, ptr::null_mut()), ERROR);
        assert_eq!(i.reset(), OK);
        let mut none: fmi::FmuState = ptr::null_mut();
        assert_eq!((f.free_fmu_state)(i.c, &mut none), OK); // freeing NULL is a no-op
        assert_eq!(
            (f.deserialize_fmu_state)(i.c, ptr::null(), 10, &mut none),
            ERROR
        );
        assert_eq!(i.reset(), OK);
        i.initialize(0.0, None, &[]);
        assert_eq!(
            (f.get_real_status)(i.c, fmi::LAST_SUCCESSFUL_TIME, ptr::null_mut()),
            ERROR
        );
    }
}

#[test]
fn status_inquiries_and_cancel_step_have_defined_results() {
    let i = running(&[]);
    i.step_ok(0.0, 0.25);
    let f = lib().f;
    unsafe {
        let mut t = 0.0;
        assert_eq!(
            (f.get_real_status)(i.c, fmi::LAST_SUCCESSFUL_TIME, &mut t),
            OK
        );
        assert_eq!(t, 0.25);
        let mut b = 7;
        assert_eq!((f.get_boolean_status)(i.c, fmi::TERMINATED, &mut b), OK);
        assert_eq!(b, 0);
        let mut s = 7;
        assert_eq!((f.get_status)(i.c, fmi::DO_STEP_STATUS, &mut s), DISCARD);
        let mut text: *const c_char = ptr::null();
        assert_eq!(
            (f.get_string_status)(i.c, fmi::PENDING_STATUS, &mut text),
            DISCARD
        );
        let mut n = 0;
        assert_eq!(
            (f.get_integer_status)(i.c, fmi::DO_STEP_STATUS, &mut n),
            DISCARD
        );
        // a discard of an inquiry changes nothing
        i.step_ok(0.25, 0.25);
        assert_eq!((f.cancel_step)(i.c), ERROR);
        assert!(i
            .callbacks
            .logged(&["fmi2CancelStep", "no step is in progress"]));
    }
}
