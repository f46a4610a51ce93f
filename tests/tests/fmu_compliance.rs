//! FMI 2.0 compliance of the packaged FMU, through its binary, as an importer drives it:
//! symbols, instantiation, the state machine, values, stepping, FMU states, logging,
//! threads and leaks; and its numbers against the model in process and against an
//! independent exact solution.

use agrivib_model::state_space::{Input, INPUT_COUNT, OUTPUT_COUNT, STATE_COUNT};
use agrivib_model::{Model, Parameters, Simulator};
use agrivib_tests::fmi::{
    self, Callbacks, Instance, Library, ModelDescription, DISCARD, ERROR, OK,
};
use std::ffi::{c_char, c_int, CString};
use std::ptr;
use std::sync::{Arc, RwLock, RwLockReadGuard};

fn lib() -> &'static Library {
    fmi::library()
}

/// The leak test measures the resident set of this process: it runs alone (write lock) while
/// every other test holds a read lock.
static EXCLUSIVE: RwLock<()> = RwLock::new(());

fn shared() -> RwLockReadGuard<'static, ()> {
    EXCLUSIVE.read().unwrap_or_else(|e| e.into_inner())
}

fn md() -> &'static ModelDescription {
    fmi::model_description()
}

fn instance(name: &str) -> Instance<'static> {
    Instance::new(lib(), md(), name)
}

/// An initialised instance (start 0, no stop time) with parameters.
fn running(parameters: &[(&str, f64)]) -> Instance<'static> {
    let i = instance("running");
    i.initialize(0.0, None, parameters);
    i
}

fn outputs_of(i: &Instance) -> Vec<f64> {
    i.get_reals(&md().vrs_of("output")).expect("outputs")
}

fn input_vrs() -> Vec<u32> {
    md().vrs_of("input")
}

/// Relative difference of two vectors: max |a - b| / max |b| (or absolute if b is zero).
fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// The 22 states (displacements then velocities) through the outputs.
fn states_of(i: &Instance) -> Vec<f64> {
    let dofs = [
        "z_a", "alpha", "theta_1", "theta_2", "z_w1", "z_w2", "beta_1", "beta_2", "z_e", "alpha_e",
        "theta_e",
    ];
    let mut names: Vec<String> = dofs.iter().map(|d| d.to_string()).collect();
    names.extend(dofs.iter().map(|d| format!("{d}_dot")));
    let vrs: Vec<u32> = names.iter().map(|n| md().vr(n)).collect();
    i.get_reals(&vrs).unwrap()
}

fn model(p: &Parameters) -> Arc<Model> {
    Arc::new(Model::new(p).unwrap())
}

// ---- packaging and symbols -------------------------------------------------------------

#[test]
fn the_archive_has_the_fmi_layout_and_the_committed_model_description() {
    let _shared = shared();
    let u = fmi::unpacked();
    for entry in [
        "modelDescription.xml",
        "binaries/linux64/AgriVehicle11Dof.so",
        "documentation/index.html",
    ] {
        assert!(
            u.entries.iter().any(|e| e == entry),
            "{entry} missing: {:?}",
            u.entries
        );
    }
    assert!(u.entries.iter().all(|e| !e.contains('\\')));
    let committed =
        std::fs::read_to_string(fmi::workspace().join("modelDescription/modelDescription.xml"))
            .expect("modelDescription/modelDescription.xml");
    // The packaged copy carries generationDateAndTime (the commit time); the committed one
    // is the same document undated.
    let packaged = match u.model_description.find(" generationDateAndTime=\"") {
        Some(at) => {
            let end = at + 24 + u.model_description[at + 24..].find('"').unwrap() + 1;
            format!(
                "{}{}",
                &u.model_description[..at],
                &u.model_description[end..]
            )
        }
        None => u.model_description.clone(),
    };
    assert_eq!(
        packaged, committed,
        "the packaged modelDescription.xml is not the committed one: run `cargo xtask fmu`"
    );
    for v in &md().variables {
        assert!(
            u.documentation
                .contains(&format!("<code>{}</code>", v.name)),
            "documentation lacks {}",
            v.name
        );
        assert!(
            v.description.as_deref().is_some_and(|d| !d.is_empty()),
            "{}",
            v.name
        );
    }
    assert_eq!(md().vrs_of("input").len(), INPUT_COUNT);
    assert_eq!(md().vrs_of("output").len(), OUTPUT_COUNT);
    assert_eq!(md().names_of("calculatedParameter").len(), 13);
}

#[test]
fn exports_the_34_functions_and_nothing_else() {
    let _shared = shared();
    let mut expected: Vec<String> = fmi::SYMBOLS.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(expected.len(), 34);
    assert_eq!(fmi::exported_symbols(&fmi::unpacked().library), expected);
    // and they resolve (Library::load resolves every one)
    let f = lib().f;
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr((f.get_version)())
                .to_str()
                .unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr((f.get_types_platform)())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

// ---- instantiation ---------------------------------------------------------------------

fn try_instantiate(
    callbacks: Option<&Callbacks>,
    name: Option<&str>,
    kind: c_int,
    guid: Option<&str>,
    uri: Option<&str>,
) -> fmi::Component {
    let name = name.map(|n| CString::new(n).unwrap());
    let guid = guid.map(|g| CString::new(g).unwrap());
    let uri = uri.map(|u| CString::new(u).unwrap());
    let p = |s: &Option<CString>| s.as_ref().map_or(ptr::null(), |s| s.as_ptr());
    unsafe {
        (lib().f.instantiate)(
            p(&name),
            kind,
            p(&guid),
            p(&uri),
            callbacks.map_or(ptr::null(), |c| &*c.functions),
            0,
            0,
        )
    }
}

#[test]
fn instantiate_refuses_bad_arguments_with_a_message() {
    let _shared = shared();
    let guid = md().guid.as_str();
    let uri = fmi::resource_uri(&fmi::unpacked().dir.0);
    let cases: [(Option<&str>, c_int, Option<&str>, &str); 5] = [
        (
            Some("x"),
            fmi::CO_SIMULATION,
            Some("{00000000-0000-0000-0000-000000000000}"),
            "GUID",
        ),
        (Some("x"), fmi::CO_SIMULATION, None, "GUID"),
        (Some(""), fmi::CO_SIMULATION, Some(guid), "instanceName"),
        (None, fmi::CO_SIMULATION, Some(guid), "instanceName"),
        (Some("x"), fmi::MODEL_EXCHANGE, Some(guid), "co-simulation"),
    ];
    for (name, kind, g, expected) in cases {
        let cb = Callbacks::new(true);
        let c = try_instantiate(Some(&cb), name, kind, g, Some(&uri));
        assert!(c.is_null(), "{name:?} {kind} {g:?} was accepted");
        assert!(
            cb.logged(&[expected]),
            "no message about {expected}: {:?}",
            cb.messages()
        );
    }
    // no callbacks at all: refused, no crash
    assert!(try_instantiate(None, Some("x"), fmi::CO_SIMULATION, Some(guid), Some(&uri)).is_null());
    // no logger: works, silently
    let cb = Callbacks::new(false);
    let c = try_instantiate(
        Some(&cb),
        Some("x"),
        fmi::CO_SIMULATION,
        Some(guid),
        Some(&uri),
    );
    assert!(!c.is_null());
    unsafe {
        assert_eq!((lib().f.do_step)(c, 0.0, 0.1, 0), ERROR); // illegal, logged nowhere
        (lib().f.free_instance)(c);
    }
}

#[test]
fn resource_locations_in_every_form_importers_send() {
    let _shared = shared();
    let guid = md().guid.as_str();
    let dir = fmi::unpacked().dir.0.display().to_string();
    let good = [
        format!("file://{dir}/resources"),
        format!("file://{dir}/resources/"),
        format!("file:{dir}/resources"),
        format!("file://localhost{dir}/resources/"),
        format!("file://{}/resources", dir.replace('-', "%2D")),
        "file:///nonexistent/folder%20with%20space/".to_string(),
        String::new(),
    ];
    for uri in &good {
        let cb = Callbacks::new(true);
        let c = try_instantiate(
            Some(&cb),
            Some("x"),
            fmi::CO_SIMULATION,
            Some(guid),
            Some(uri),
        );
        assert!(!c.is_null(), "{uri} refused: {:?}", cb.messages());
        unsafe { (lib().f.free_instance)(c) };
    }
    let cb = Callbacks::new(true);
    let c = try_instantiate(Some(&cb), Some("x"), fmi::CO_SIMULATION, Some(guid), None);
    assert!(!c.is_null(), "NULL resource location refused");
    unsafe { (lib().f.free_instance)(c) };
    for uri in [
        "http://example.org/resources",
        "file://elsewhere/tmp/resources",
        "file:///tmp/%zz",
        "file:relative/resources",
        "resources",
    ] {
        let cb = Callbacks::new(true);
        let c = try_instantiate(
            Some(&cb),
            Some("x"),
            fmi::CO_SIMULATION,
            Some(guid),
            Some(uri),
        );
        assert!(c.is_null(), "{uri} accepted");
        assert!(
            cb.logged(&["fmuResourceLocation"]),
            "{uri}: {:?}",
            cb.messages()
        );
    }
}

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
    let _shared = shared();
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
    let _shared = shared();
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
    let _shared = shared();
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
    let _shared = shared();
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

// ---- values ----------------------------------------------------------------------------

#[test]
fn nan_and_infinite_values_are_refused_with_the_variable_named() {
    let _shared = shared();
    for (phase, name, value) in [
        ("step", "z_road_3", f64::NAN),
        ("step", "F_engine", f64::NEG_INFINITY),
        ("init", "K7", f64::NAN),
        ("init", "v_road_2", f64::INFINITY),
    ] {
        let i = instance("nan");
        if phase == "step" {
            i.initialize(0.0, None, &[]);
        } else {
            assert_eq!(i.enter_initialization(), OK);
        }
        assert_eq!(
            i.set_reals(&[i.vr(name)], &[value]),
            ERROR,
            "{name} = {value}"
        );
        assert!(
            i.callbacks.logged(&[name]),
            "{name}: {:?}",
            i.callbacks.messages()
        );
    }
    let i = running(&[]);
    assert_eq!(
        i.set_derivatives(&[i.vr("F_engine")], &[1], &[f64::NAN]),
        ERROR
    );
    assert!(i.callbacks.logged(&["F_engine"]));
    let i = running(&[]);
    assert_eq!(i.step(f64::NAN, 0.1), ERROR);
    let i = running(&[]);
    assert_eq!(i.step(0.0, f64::NAN), ERROR);
}

#[test]
fn invalid_parameters_are_refused_with_the_parameter_and_value_named() {
    let _shared = shared();
    // a value that breaks its own rule: refused at the set
    for (name, value, shown) in [
        ("K1", 0.0, "`K1` = 0"),
        ("C7", -5.0, "`C7` = -5"),
        ("engine_cylinders", 0.0, "`engine_cylinders` = 0"),
        ("road_grade", 9.0, "`road_grade` = 9"),
    ] {
        let i = instance("bad");
        assert_eq!(i.enter_initialization(), OK);
        assert_eq!(i.set_parameter(name, value), ERROR, "{name} = {value}");
        assert!(
            i.callbacks.logged(&[shown]),
            "{name}: {:?}",
            i.callbacks.messages()
        );
    }
    // rules between parameters: refused at fmi2ExitInitializationMode
    for (settings, shown) in [
        (
            vec![("road_n_min", 2.0), ("road_n_max", 1.0)],
            "`road_n_max` = 1",
        ),
        (vec![("road_grade", 4.0), ("speed", 0.0)], "`speed` = 0"),
    ] {
        let i = instance("bad");
        assert_eq!(i.enter_initialization(), OK);
        for (name, value) in &settings {
            assert_eq!(i.set_parameter(name, *value), OK);
        }
        assert_eq!(i.exit_initialization(), ERROR);
        assert!(
            i.callbacks.logged(&["fmi2ExitInitializationMode", shown]),
            "{:?}",
            i.callbacks.messages()
        );
        // fixed after reset
        assert_eq!(i.reset(), OK);
        i.initialize(0.0, None, &[]);
    }
    // a fixed parameter after initialisation, a calculated parameter, an output: not settable
    for name in ["K1", "f_n_1", "a_cab"] {
        let i = running(&[]);
        assert_eq!(i.set_reals(&[i.vr(name)], &[1.0]), ERROR, "{name}");
        assert!(i.callbacks.logged(&[name]));
    }
    // the wrong type, an unknown reference
    let i = running(&[]);
    let vr = [i.vr("F_engine")];
    assert_eq!(
        unsafe { (lib().f.set_integer)(i.c, vr.as_ptr(), 1, &1) },
        ERROR
    );
    let i = running(&[]);
    assert_eq!(i.get_reals(&[999_999]), Err(ERROR));
    assert!(i.callbacks.logged(&["999999"]));
    let i = running(&[]);
    let text = CString::new("x").unwrap();
    unsafe {
        assert_eq!((lib().f.set_string)(i.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(
            (lib().f.set_string)(i.c, vr.as_ptr(), 1, &text.as_ptr()),
            ERROR
        );
    }
}

#[test]
fn a_batch_with_one_bad_value_changes_nothing() {
    let _shared = shared();
    let i = instance("batch");
    assert_eq!(i.enter_initialization(), OK);
    let vrs = [i.vr("K1"), i.vr("K2")];
    assert_eq!(i.set_reals(&vrs, &[5e5, -1.0]), ERROR);
    // in the error state values can still be read: K1 kept its value
    assert_eq!(i.get("K1"), 400e3);
}

#[test]
fn typed_parameters_and_calculated_parameters() {
    let _shared = shared();
    let i = instance("typed");
    assert_eq!(i.enter_initialization(), OK);
    // defaults readable in initialization mode, with the calculated parameters
    assert_eq!(i.get_integer("road_grade"), Ok(0));
    assert_eq!(i.get_integer("road_seed"), Ok(1));
    assert_eq!(i.get_boolean("motor_excitation"), Ok(0));
    assert!((i.get("engine_frequency") - 37.5).abs() < 1e-12);
    assert!((i.get("motor_frequency") - 120.0).abs() < 1e-12);
    let spec = [
        1.519, 1.992, 3.515, 3.856, 6.528, 6.528, 8.022, 8.136, 8.665, 10.29, 12.05,
    ];
    for (k, f) in spec.iter().enumerate() {
        let got = i.get(&format!("f_n_{}", k + 1));
        assert!((got - f).abs() < 6e-3, "f_n_{}: {got} vs {f}", k + 1);
    }
    assert_eq!(i.set_parameter("road_grade", 4.0), OK);
    assert_eq!(i.set_parameter("engine_excitation", 1.0), OK);
    assert_eq!(i.set_parameter("engine_speed", 2000.0), OK);
    assert_eq!(i.set_parameter("road_seed", 12345.0), OK);
    assert!((i.get("engine_frequency") - 50.0).abs() < 1e-12);
    assert_eq!(i.exit_initialization(), OK);
    assert_eq!(i.get_integer("road_grade"), Ok(4));
    assert_eq!(i.get_integer("road_seed"), Ok(12345));
    assert_eq!(i.get_boolean("engine_excitation"), Ok(1));
    assert!((i.get("engine_frequency") - 50.0).abs() < 1e-12);
    // types are checked: road_grade is not a Real
    assert_eq!(i.get_reals(&[i.vr("road_grade")]), Err(ERROR));
}

#[test]
fn outputs_feed_the_inputs_through_at_once() {
    let _shared = shared();
    let i = running(&[]);
    i.step_ok(0.0, 0.1);
    let before = outputs_of(&i);
    let vrs = input_vrs();
    let u: Vec<f64> = (0..INPUT_COUNT)
        .map(|k| 1e-3 * (k as f64 + 1.0) + if k >= 12 { 500.0 } else { 0.0 })
        .collect();
    assert_eq!(i.set_reals(&vrs, &u), OK);
    let after = outputs_of(&i);
    let mut sim = Simulator::new(model(&Parameters::default()));
    sim.step(0.1, &Input::zeros(), &Input::zeros()).unwrap();
    assert_eq!(sim.outputs(&Input::zeros()), before);
    assert_eq!(sim.outputs(&Input::from_column_slice(&u)), after);
    assert_ne!(before[0], after[0], "a_cab does not feel the inputs");
    assert_eq!(i.get_reals(&vrs).unwrap(), u);
}

// ---- stepping --------------------------------------------------------------------------

/// Inputs of the comparison runs at step k.
fn wavy_input(k: usize) -> Vec<f64> {
    (0..INPUT_COUNT)
        .map(|j| {
            let scale = if j >= 12 {
                300.0
            } else if j >= 6 {
                0.02
            } else {
                0.005
            };
            scale * (0.37 * k as f64 + j as f64).sin()
        })
        .collect()
}

#[test]
fn stepping_equals_the_model_in_process() {
    let _shared = shared();
    let parameters = [
        ("engine_excitation", 1.0),
        ("motor_excitation", 1.0),
        ("block_1_height", 0.05),
        ("block_1_position", 1.0),
        ("speed", 5.0),
    ];
    let mut p = Parameters::default();
    for (name, v) in parameters {
        p.set(name, v).unwrap();
    }
    let i = running(&parameters);
    let mut sim = Simulator::new(model(&p));
    let vrs = input_vrs();
    let h = 1.0 / 2560.0;
    let mut worst = 0.0_f64;
    for k in 0..2560 {
        let u = wavy_input(k);
        assert_eq!(i.set_reals(&vrs, &u), OK);
        i.step_ok(k as f64 * h, h);
        let u = Input::from_column_slice(&u);
        // the FMU takes the importer's communication point k h as its time (no drift of the
        // sum of steps); the reference does the same
        let x = *sim.state();
        sim.restore(x, k as f64 * h);
        sim.step(h, &u, &Input::zeros()).unwrap();
        worst = worst.max(relative(&outputs_of(&i), &sim.outputs(&u)));
    }
    assert!(worst < 1e-12, "FMU and model differ by {worst:e}");
}

#[test]
fn variable_steps_tolerant_points_and_a_start_time() {
    let _shared = shared();
    // the same run with the start at 0 and at 100 s: sources are functions of the time since
    // the start, so the outputs are the same
    let parameters = [("engine_excitation", 1.0), ("motor_excitation", 1.0)];
    let a = instance("a");
    a.initialize(0.0, None, &parameters);
    let b = instance("b");
    b.initialize(100.0, None, &parameters);
    let steps = [1e-3, 2.5e-4, 0.1, 1.0 / 2560.0, 0.03, 1e-6, 0.5];
    let (mut ta, mut tb) = (0.0, 100.0);
    for (k, h) in steps.iter().cycle().take(40).enumerate() {
        // an importer's point: start + sum of steps, perturbed in its last digits
        let noise = if k % 2 == 0 { 1e-13 } else { -2e-13 };
        a.step_ok(ta + noise, *h);
        b.step_ok(tb + noise, *h);
        ta += h;
        tb += h;
        let (ya, yb) = (outputs_of(&a), outputs_of(&b));
        // 100 + t rounds t to ~1e-14 s; a 120 Hz tone turns that into ~1e-11 relative
        assert!(
            relative(&yb, &ya) < 1e-8,
            "step {k}: {:e}",
            relative(&yb, &ya)
        );
    }
    // a point that is not the instance's time is refused
    assert_eq!(a.step(ta + 1e-6, 0.1), ERROR);
    assert!(a.callbacks.logged(&["currentCommunicationPoint"]));
    assert_eq!(b.step(tb, 0.0), ERROR);
    assert!(b.callbacks.logged(&["communicationStepSize"]));
}

#[test]
fn the_stop_time_is_enforced() {
    let _shared = shared();
    let i = instance("stop");
    i.initialize(0.0, Some(1.0), &[]);
    let h = 0.1;
    for k in 0..10 {
        i.step_ok(k as f64 * h, h); // 10 × 0.1 ends at 0.9999999999999999..1.0000000000000002
    }
    assert_eq!(i.step(1.0, 1e-3), ERROR);
    assert!(i.callbacks.logged(&["stop time"]));
    let i = instance("stop");
    i.initialize(0.0, Some(1.0), &[]);
    assert_eq!(i.step(0.0, 1.5), ERROR);
    // a stop time before the start
    let i = instance("stop");
    assert_eq!(i.setup(2.0, Some(1.0)), ERROR);
}

#[test]
fn a_ten_second_step_is_finite_and_equals_ten_thousand_steps() {
    let _shared = shared();
    let parameters = [("engine_excitation", 1.0), ("motor_excitation", 1.0)];
    let long = running(&parameters);
    let short = running(&parameters);
    let u = wavy_input(3);
    assert_eq!(long.set_reals(&input_vrs(), &u), OK);
    assert_eq!(short.set_reals(&input_vrs(), &u), OK);
    long.step_ok(0.0, 10.0);
    for k in 0..10_000 {
        short.step_ok(k as f64 * 1e-3, 1e-3);
    }
    let (yl, ys) = (states_of(&long), states_of(&short));
    assert!(yl.iter().all(|v| v.is_finite()));
    assert!(relative(&yl, &ys) < 1e-9, "{:e}", relative(&yl, &ys));
}

#[test]
fn results_do_not_depend_on_the_communication_step() {
    let _shared = shared();
    let parameters = [("engine_excitation", 1.0), ("motor_excitation", 1.0)];
    let u = wavy_input(5);
    let run = |h: f64| {
        let i = running(&parameters);
        assert_eq!(i.set_reals(&input_vrs(), &u), OK);
        let n = (1.0 / h).round() as usize;
        for k in 0..n {
            i.step_ok(k as f64 * h, h);
        }
        states_of(&i)
    };
    let reference = run(1.0);
    for h in [1.0 / 2560.0, 1e-3, 0.01, 0.25] {
        let y = run(h);
        assert!(
            relative(&y, &reference) < 1e-9,
            "h = {h}: {:e}",
            relative(&y, &reference)
        );
    }
}

// ---- input derivatives -----------------------------------------------------------------

/// The exact response to `u(t) = u0 + s t` from rest, computed independently of the model's
/// stepper: particular solution `x_p = p + q t` with `A q + B s = 0`, `A p + B u0 = q`, plus
/// the homogeneous solution `e^{A t} (x0 - x_p(0))` (nalgebra's matrix exponential of A alone).
fn ramp_solution(m: &Model, u0: &Input, s: &Input, t: f64) -> Vec<f64> {
    use nalgebra::{DMatrix, DVector};
    let a = DMatrix::from_fn(STATE_COUNT, STATE_COUNT, |r, c| m.space.a[(r, c)]);
    let b = DMatrix::from_fn(STATE_COUNT, INPUT_COUNT, |r, c| m.space.b[(r, c)]);
    let u0 = DVector::from_column_slice(u0.as_slice());
    let s = DVector::from_column_slice(s.as_slice());
    let lu = a.clone().lu();
    let q = -lu.solve(&(&b * &s)).unwrap();
    let p = lu.solve(&(&q - &b * &u0)).unwrap();
    let homogeneous = (&a * t).exp() * (-&p);
    let x = &p + &q * t + homogeneous;
    x.iter().copied().collect()
}

#[test]
fn input_derivatives_give_the_exact_solution_for_ramps() {
    let _shared = shared();
    let vrs = [
        md().vr("F_engine"),
        md().vr("z_road_3"),
        md().vr("F_motor_1"),
    ];
    let u0 = [100.0, 0.002, -50.0];
    let slope = [400.0, 0.01, 250.0];
    let ramp = |steps: usize, h: f64| {
        let i = running(&[]);
        assert_eq!(i.set_reals(&vrs, &u0), OK);
        assert_eq!(i.set_derivatives(&vrs, &[1, 1, 1], &slope), OK);
        // value and derivative hold until set again: the ramp continues step after step
        for k in 0..steps {
            i.step_ok(k as f64 * h, h);
        }
        (states_of(&i), i.get_reals(&vrs).unwrap())
    };
    let (one, inputs_after) = ramp(1, 1.0);
    let (many, _) = ramp(1000, 1e-3);
    assert!(
        relative(&one, &many) < 1e-9,
        "1 × 1 s vs 1000 × 1 ms: {:e}",
        relative(&one, &many)
    );
    for k in 0..3 {
        assert!((inputs_after[k] - (u0[k] + slope[k])).abs() < 1e-12 * (u0[k] + slope[k]).abs());
    }
    // against the independent solution
    let m = model(&Parameters::default());
    let mut u = Input::zeros();
    let mut s = Input::zeros();
    for (k, name) in ["F_engine", "z_road_3", "F_motor_1"].iter().enumerate() {
        let j = md()
            .names_of("input")
            .iter()
            .position(|n| n == name)
            .unwrap();
        u[j] = u0[k];
        s[j] = slope[k];
    }
    let exact = ramp_solution(&m, &u, &s, 1.0);
    assert!(
        relative(&one, &exact) < 1e-9,
        "vs e^At: {:e}",
        relative(&one, &exact)
    );
    // late, when the start transient has died away, the response is the quasi-static
    // particular solution p + q t
    let i = running(&[]);
    assert_eq!(i.set_reals(&vrs, &u0), OK);
    assert_eq!(i.set_derivatives(&vrs, &[1, 1, 1], &slope), OK);
    for k in 0..3 {
        i.step_ok(k as f64 * 10.0, 10.0);
    }
    let late = states_of(&i);
    let exact = ramp_solution(&m, &u, &s, 30.0);
    assert!(
        relative(&late, &exact) < 1e-9,
        "at 30 s: {:e}",
        relative(&late, &exact)
    );
    // without derivatives the input is held: a different answer
    let held = {
        let i = running(&[]);
        assert_eq!(i.set_reals(&vrs, &u0), OK);
        i.step_ok(0.0, 1.0);
        states_of(&i)
    };
    assert!(relative(&held, &one) > 1e-3);
}

#[test]
fn input_derivatives_of_other_orders_or_variables_are_refused() {
    let _shared = shared();
    for (name, order) in [("F_engine", 0), ("F_engine", 2), ("a_cab", 1), ("K1", 1)] {
        let i = running(&[]);
        assert_eq!(
            i.set_derivatives(&[i.vr(name)], &[order], &[1.0]),
            ERROR,
            "{name} {order}"
        );
        assert!(i.callbacks.logged(&[name]));
    }
}

// ---- FMU states ------------------------------------------------------------------------

fn run_and_record(i: &Instance, from: usize, steps: usize, h: f64) -> Vec<Vec<f64>> {
    let vrs = input_vrs();
    (from..from + steps)
        .map(|k| {
            assert_eq!(i.set_reals(&vrs, &wavy_input(k)), OK);
            assert_eq!(i.set_derivatives(&vrs[..1], &[1], &[0.01 * k as f64]), OK);
            i.step_ok(k as f64 * h, h);
            outputs_of(i)
        })
        .collect()
}

const STATE_PARAMETERS: [(&str, f64); 5] = [
    ("engine_excitation", 1.0),
    ("motor_excitation", 1.0),
    ("road_grade", 3.0),
    ("road_seed", 7.0),
    ("speed", 4.0),
];

#[test]
fn get_and_set_state_roll_back_bit_exactly() {
    let _shared = shared();
    let i = running(&STATE_PARAMETERS);
    let h = 1.0 / 2560.0;
    run_and_record(&i, 0, 100, h);
    let mut saved = i.get_state();
    let first = run_and_record(&i, 100, 200, h);
    assert_eq!(i.set_state(saved), OK);
    let again = run_and_record(&i, 100, 200, h);
    assert_eq!(first, again, "rollback is not bit-exact");
    // the same state once more, and a state overwritten in place
    assert_eq!(i.set_state(saved), OK);
    run_and_record(&i, 100, 50, h);
    let before = saved;
    assert_eq!(unsafe { (lib().f.get_fmu_state)(i.c, &mut saved) }, OK);
    assert_eq!(saved, before, "a given state is updated in place");
    let tail = run_and_record(&i, 150, 150, h);
    assert_eq!(i.set_state(saved), OK);
    assert_eq!(run_and_record(&i, 150, 150, h), tail);
    assert_eq!(&first[50..], &tail[..]);
    // rolling back across terminate
    assert_eq!(i.terminate(), OK);
    assert_eq!(i.set_state(saved), OK);
    i.step_ok(150.0 * h, h);
    assert_eq!(i.free_state(&mut saved), OK);
    assert!(saved.is_null());
}

#[test]
fn a_serialized_state_continues_in_a_fresh_instance() {
    let _shared = shared();
    let h = 1.0 / 2560.0;
    let i = running(&STATE_PARAMETERS);
    run_and_record(&i, 0, 100, h);
    let mut state = i.get_state();
    let bytes = i.serialize(state);
    let expected = run_and_record(&i, 100, 200, h);

    // a fresh instance, never initialised, other parameters set
    let fresh = instance("fresh");
    assert_eq!(fresh.enter_initialization(), OK);
    assert_eq!(fresh.set_parameter("K1", 1e6), OK);
    let mut restored = fresh.deserialize(&bytes).expect("deserialize");
    assert_eq!(fresh.set_state(restored), OK);
    assert_eq!(fresh.get_integer("road_grade"), Ok(3));
    assert_eq!(fresh.get("K1"), 400e3);
    assert_eq!(run_and_record(&fresh, 100, 200, h), expected);
    // deserializing into an existing state overwrites it
    let s = unsafe {
        (lib().f.deserialize_fmu_state)(
            fresh.c,
            bytes.as_ptr() as *const c_char,
            bytes.len(),
            &mut restored,
        )
    };
    assert_eq!(s, OK);
    assert_eq!(fresh.set_state(restored), OK);
    assert_eq!(run_and_record(&fresh, 100, 200, h), expected);
    // serialization is deterministic
    assert_eq!(fresh.serialize(restored), bytes);
    fresh.free_state(&mut restored);
    i.free_state(&mut state);
    // a state serialized before initialisation
    let early = instance("early");
    assert_eq!(early.enter_initialization(), OK);
    assert_eq!(early.set_parameter("Me", 900.0), OK);
    let mut s0 = early.get_state();
    let b0 = early.serialize(s0);
    let other = instance("other");
    let mut r0 = other.deserialize(&b0).unwrap();
    assert_eq!(other.set_state(r0), OK);
    assert_eq!(other.get("Me"), 900.0);
    assert_eq!(other.exit_initialization(), OK);
    early.free_state(&mut s0);
    other.free_state(&mut r0);
}

#[test]
fn truncated_altered_or_foreign_buffers_are_refused() {
    let _shared = shared();
    let i = running(&STATE_PARAMETERS);
    i.step_ok(0.0, 0.01);
    let state = i.get_state();
    let bytes = i.serialize(state);
    let refused = |buffer: &[u8], what: &str| {
        let j = instance("refuse");
        assert_eq!(j.deserialize(buffer), Err(ERROR), "{what} accepted");
        assert!(
            j.callbacks.logged(&["fmi2DeSerializeFMUstate"]),
            "{what}: no message {:?}",
            j.callbacks.messages()
        );
    };
    for n in [
        0,
        1,
        8,
        27,
        40,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        refused(&bytes[..n], &format!("truncated to {n}"));
    }
    let mut padded = bytes.clone();
    padded.push(0);
    refused(&padded, "padded");
    for k in [0, 9, 13, 30, 100, bytes.len() / 2, bytes.len() - 1] {
        let mut altered = bytes.clone();
        altered[k] ^= 0x04;
        refused(&altered, &format!("byte {k} altered"));
    }
    let foreign: Vec<u8> = (0..bytes.len()).map(|k| (k * 31 + 7) as u8).collect();
    refused(&foreign, "foreign bytes");
    // a state of another build: same layout, other GUID hash, valid checksum
    let mut other_build = bytes.clone();
    other_build[12] ^= 0xff;
    let body = other_build.len() - 8;
    let checksum = fnv1a64(&other_build[..body]);
    other_build[body..].copy_from_slice(&checksum.to_le_bytes());
    refused(&other_build, "another build's state");
    let j = instance("refuse");
    assert!(j.deserialize(&other_build).is_err());
    assert!(j.callbacks.logged(&["GUID"]));
    // serializing into a buffer of the wrong size
    let mut small = vec![0u8; bytes.len() - 1];
    let s = unsafe {
        (lib().f.serialize_fmu_state)(i.c, state, small.as_mut_ptr() as *mut c_char, small.len())
    };
    assert_eq!(s, ERROR);
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

// ---- logging ---------------------------------------------------------------------------

#[test]
fn debug_logging_follows_the_categories() {
    let _shared = shared();
    let i = Instance::with_logging(lib(), md(), "log", false);
    i.initialize(0.0, None, &[]);
    i.step_ok(0.0, 0.1);
    assert!(!i
        .callbacks
        .messages()
        .iter()
        .any(|m| m.category == "logCalls"));
    assert_eq!(i.set_debug_logging(true, &["logCalls"]), OK);
    i.step_ok(0.1, 0.1);
    let msgs = i.callbacks.messages();
    let call = msgs
        .iter()
        .find(|m| m.message.starts_with("fmi2DoStep("))
        .expect("logCalls");
    assert_eq!(call.category, "logCalls");
    assert_eq!(call.instance, "log");
    assert_eq!(call.status, OK);
    assert!(!msgs.iter().any(|m| m.category == "logEvents"));
    // everything on, then everything off: even errors are then silent
    assert_eq!(i.set_debug_logging(true, &[]), OK);
    assert_eq!(i.terminate(), OK);
    assert!(i
        .callbacks
        .messages()
        .iter()
        .any(|m| m.category == "logEvents"));
    assert_eq!(i.set_debug_logging(false, &["logAll"]), OK);
    i.callbacks.clear();
    assert_eq!(i.step(0.2, 0.1), ERROR);
    assert!(i.callbacks.messages().is_empty());
    // an unknown category is an error
    let j = running(&[]);
    assert_eq!(j.set_debug_logging(true, &["logNoSuchThing"]), ERROR);
    assert!(j.callbacks.logged(&["logNoSuchThing"]));
    let error = &j.callbacks.messages()[0];
    assert_eq!(
        (error.status, error.category.as_str()),
        (ERROR, "logStatusError")
    );
    // declared categories are the modelDescription's
    let xml = &fmi::unpacked().model_description;
    for c in [
        "logEvents",
        "logCalls",
        "logStatusWarning",
        "logStatusDiscard",
        "logStatusError",
        "logStatusFatal",
        "logAll",
    ] {
        assert!(xml.contains(&format!("<Category name=\"{c}\"")), "{c}");
        assert_eq!(j.set_debug_logging(true, &[c]), OK, "{c}");
    }
}

#[test]
fn reset_returns_to_the_start_values() {
    let _shared = shared();
    let i = instance("reset");
    let fresh = instance("fresh");
    i.initialize(0.0, Some(5.0), &[("engine_excitation", 1.0), ("K1", 5e5)]);
    assert_eq!(i.set_reals(&[i.vr("F_engine")], &[10.0]), OK);
    assert_eq!(i.set_derivatives(&[i.vr("F_engine")], &[1], &[10.0]), OK);
    i.step_ok(0.0, 1.0);
    assert_eq!(i.reset(), OK);
    assert_eq!(i.enter_initialization(), OK);
    assert_eq!(i.get("K1"), 400e3);
    assert_eq!(i.get("F_engine"), 0.0);
    assert_eq!(i.get_boolean("engine_excitation"), Ok(0));
    assert_eq!(i.exit_initialization(), OK);
    fresh.initialize(0.0, None, &[]);
    assert_eq!(i.set_reals(&[i.vr("F_motor_2")], &[3.0]), OK);
    assert_eq!(fresh.set_reals(&[i.vr("F_motor_2")], &[3.0]), OK);
    // no stop time any more, no derivative any more
    i.step_ok(0.0, 7.0);
    fresh.step_ok(0.0, 7.0);
    assert_eq!(outputs_of(&i), outputs_of(&fresh));
}

// ---- instances, threads, leaks ---------------------------------------------------------

/// Outputs after `steps` steps of a run whose engine speed is `rpm`.
fn solo_run(rpm: f64, steps: usize) -> Vec<f64> {
    let i = running(&[("engine_excitation", 1.0), ("engine_speed", rpm)]);
    for k in 0..steps {
        assert_eq!(i.set_reals(&input_vrs(), &wavy_input(k)), OK);
        i.step_ok(k as f64 * 1e-3, 1e-3);
    }
    outputs_of(&i)
}

#[test]
fn many_instances_are_independent_interleaved_and_on_threads() {
    let _shared = shared();
    let speeds = [900.0, 1200.0, 1500.0, 1800.0, 2100.0, 2400.0];
    let steps = 300;
    let alone: Vec<Vec<f64>> = speeds.iter().map(|&s| solo_run(s, steps)).collect();
    // interleaved in one thread
    let instances: Vec<Instance> = speeds
        .iter()
        .map(|&s| running(&[("engine_excitation", 1.0), ("engine_speed", s)]))
        .collect();
    for k in 0..steps {
        for i in &instances {
            assert_eq!(i.set_reals(&input_vrs(), &wavy_input(k)), OK);
            i.step_ok(k as f64 * 1e-3, 1e-3);
        }
    }
    for (i, expected) in instances.iter().zip(&alone) {
        assert_eq!(&outputs_of(i), expected);
    }
    // on threads at once, each with its own instances
    let handles: Vec<_> = speeds
        .iter()
        .map(|&s| {
            std::thread::spawn(move || (0..3).map(|_| solo_run(s, steps)).collect::<Vec<_>>())
        })
        .collect();
    for (h, expected) in handles.into_iter().zip(&alone) {
        for got in h.join().expect("a thread panicked") {
            assert_eq!(&got, expected);
        }
    }
}

#[test]
fn hundreds_of_instantiate_free_and_load_unload_cycles_leak_nothing() {
    let _alone = EXCLUSIVE.write().unwrap_or_else(|e| e.into_inner());
    // A private copy of the binary, so that unloading really unmaps it (the shared one stays
    // loaded by the other tests).
    let dir = fmi::TempDir::new("leak");
    let copy = dir.0.join("AgriVehicle11Dof.so");
    std::fs::copy(&fmi::unpacked().library, &copy).unwrap();
    let cycle = |lib: &Library| {
        let i = Instance::new(lib, md(), "cycle");
        i.initialize(0.0, None, &[("engine_excitation", 1.0)]);
        i.step_ok(0.0, 1e-3);
        let mut s = i.get_state();
        let bytes = i.serialize(s);
        let mut r = i.deserialize(&bytes).unwrap();
        i.free_state(&mut s);
        i.free_state(&mut r);
        assert_eq!(i.step(0.5, 1.0), ERROR); // an error message, too
    };
    let lib = Library::load(&copy).unwrap();
    for _ in 0..20 {
        cycle(&lib); // warm up the allocator
    }
    let before = fmi::resident_kb();
    for _ in 0..300 {
        cycle(&lib);
    }
    drop(lib);
    for _ in 0..200 {
        let lib = Library::load(&copy).unwrap();
        cycle(&lib);
    }
    let after = fmi::resident_kb();
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    assert!(
        !maps.contains(&copy.display().to_string()),
        "the library is still mapped after its last unload"
    );
    // One cycle holds ~0.5 MB (model, discretisations, states); a leak of even a tenth of that
    // per cycle would add > 25 MB over 500 cycles. 16 MB leaves room for the allocator and
    // for the other tests running in this process at the same time.
    let growth = after.saturating_sub(before);
    assert!(
        growth < 16 * 1024,
        "resident set grew by {growth} kB over 500 cycles"
    );
}

#[test]
fn a_panic_inside_is_never_a_crash() {
    let _shared = shared();
    // Nothing in the interface panics on purpose; hostile input must end as fmi2Error.
    let i = running(&[]);
    let huge = 1e300;
    assert_eq!(i.step(0.0, huge), ERROR);
    assert!(i.callbacks.logged(&["communicationStepSize"]) || i.callbacks.logged(&["refused"]));
    let i = running(&[]);
    let garbage = [0u8; 64];
    let mut s: fmi::FmuState = garbage.as_ptr() as fmi::FmuState;
    assert_eq!(unsafe { (lib().f.free_fmu_state)(i.c, &mut s) }, ERROR);
}
