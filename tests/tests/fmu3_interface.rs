//! The packaged FMI 3.0 FMU through its binary as an importer loads it: archive and exports,
//! the variables against the FMI 2.0 FMU's, instantiation, the state machine's refusals,
//! independent instances, and FMU states (get/set, serialized, versioned and checked).

use agrivib_tests::fmi;
use agrivib_tests::fmi3::{self, model_description as md3, Instance, ERROR, OK, PLAIN};
use std::ffi::CString;
use std::ptr;

#[test]
fn the_archive_has_the_fmi3_layout_and_exports_every_fmi3_function_only() {
    let u = fmi3::unpacked();
    for entry in [
        "modelDescription.xml",
        "binaries/x86_64-linux/AgriVehicle11Dof.so",
    ] {
        assert!(
            u.entries.iter().any(|e| e == entry),
            "{entry}: {:?}",
            u.entries
        );
    }
    assert!(u.model_description.contains("fmiVersion=\"3.0\""));
    let mut expected: Vec<String> = fmi3::FMI3_FUNCTIONS.iter().map(|s| s.to_string()).collect();
    expected.sort();
    expected.dedup();
    assert_eq!(
        expected.len(),
        fmi3::FMI3_FUNCTIONS.len(),
        "no name listed twice"
    );
    assert_eq!(fmi::exported_symbols(&u.library), expected);
    let version = unsafe { std::ffi::CStr::from_ptr((fmi3::library().f.get_version)()) };
    assert_eq!(version.to_str().unwrap(), "3.0");
}

#[test]
fn the_variables_are_the_fmi2_fmu_s_with_fmi3_types_plus_time() {
    let two = fmi::model_description();
    let three = md3();
    assert_eq!(three.variables.len(), two.variables.len() + 1);
    let time = three.variable("time");
    assert_eq!(
        (time.value_reference, time.causality.as_str()),
        (0, "independent")
    );
    for v in &two.variables {
        let w = three.variable(&v.name);
        assert_eq!(w.value_reference, v.value_reference, "{}", v.name);
        assert_eq!(w.causality, v.causality, "{}", v.name);
        let kind = match v.kind.as_str() {
            "Real" => "Float64",
            "Integer" => "Int32",
            other => other,
        };
        assert_eq!(w.kind, kind, "{}", v.name);
    }
    assert_ne!(three.token, two.guid, "its own instantiationToken");
}

#[test]
fn instantiation_checks_its_arguments_and_other_interfaces_are_refused() {
    let f = fmi3::library().f;
    let env = Box::new(fmi3::Environment::default());
    let envp = &*env as *const fmi3::Environment as *mut std::ffi::c_void;
    let name = CString::new("x").unwrap();
    let wrong = CString::new(fmi::model_description().guid.as_str()).unwrap();
    let token = CString::new(md3().token.as_str()).unwrap();
    let log: fmi3::LogMessage = fmi3::log_message;
    unsafe {
        let c = (f.instantiate)(
            name.as_ptr(),
            wrong.as_ptr(),
            ptr::null(),
            false,
            false,
            false,
            false,
            ptr::null(),
            0,
            envp,
            Some(log),
            None,
        );
        assert!(c.is_null(), "the FMI 2.0 GUID is not the token");
        let c = (f.instantiate)(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            true,
            false,
            ptr::null(),
            0,
            envp,
            Some(log),
            None,
        );
        assert!(c.is_null(), "eventModeUsed refused");
        let vr = 4000u32;
        let c = (f.instantiate)(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            false,
            false,
            &vr,
            1,
            envp,
            Some(log),
            None,
        );
        assert!(c.is_null(), "required intermediate variables refused");
        let c = (f.instantiate_me)(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            false,
            false,
            envp,
            Some(log),
        );
        assert!(c.is_null(), "no Model Exchange");
    }
    let log = env.log.lock().unwrap().clone();
    for part in [
        "instantiationToken",
        "eventModeUsed",
        "nRequiredIntermediateVariables",
        "co-simulation only",
    ] {
        assert!(
            log.iter().any(|(s, _, m)| *s == ERROR && m.contains(part)),
            "{part}: {log:?}"
        );
    }
}

#[test]
fn the_lifecycle_runs_and_resets() {
    let i = Instance::new("life", PLAIN);
    assert_eq!(i.enter_initialization(0.5, Some(2.0)), OK);
    assert_eq!(unsafe { (i.f.exit_initialization_mode)(i.c) }, OK);
    let time = md3().vr("time");
    assert_eq!(i.get(&[time]).unwrap(), vec![0.5]);
    let s = i.step_ok(0.5, 0.25);
    assert!(!s.early_return);
    assert_eq!(s.last_successful_time, 0.75);
    assert_eq!(i.get(&[time]).unwrap(), vec![0.75]);
    // past the stop time: refused, logged
    assert_eq!(i.step(0.75, 2.0).status, ERROR);
    assert!(i.logged(&["stop time"]));
    assert_eq!(unsafe { (i.f.reset)(i.c) }, OK);
    assert_eq!(i.enter_initialization(0.0, None), OK);
    assert_eq!(unsafe { (i.f.exit_initialization_mode)(i.c) }, OK);
    i.step_ok(0.0, 0.1);
    assert_eq!(unsafe { (i.f.terminate)(i.c) }, OK);
    assert!(
        i.outputs().iter().all(|v| v.is_finite()),
        "outputs readable when terminated"
    );
}

#[test]
fn illegal_calls_are_logged_and_refused() {
    let out = md3().vrs_of("output");
    // in Instantiated: no step, no getter
    let i = Instance::new("sm", PLAIN);
    assert_eq!(i.step(0.0, 0.1).status, ERROR);
    assert!(i.logged(&["fmi3DoStep", "illegal call sequence", "Instantiated"]));
    assert_eq!(unsafe { (i.f.reset)(i.c) }, OK);
    assert_eq!(i.get(&out), Err(ERROR));
    // in StepMode: parameters fixed, no event or configuration mode, no ME function
    type Call = fn(&Instance) -> i32;
    let cases: [(&str, Call); 4] = [
        ("fixed", |i| i.set(&[md3().vr("K1")], &[1.0])),
        ("no Event Mode", |i| unsafe { (i.f.enter_event_mode)(i.c) }),
        ("no Event Mode", |i| unsafe { (i.f.enter_step_mode)(i.c) }),
        ("co-simulation only", |i| unsafe {
            (i.f.set_time)(i.c, 1.0)
        }),
    ];
    for (part, call) in cases {
        let i = Instance::running("sm", PLAIN, &[]);
        assert_eq!(call(&i), ERROR, "{part}");
        assert!(i.logged(&[part]), "{part}: {:?}", i.messages());
        // an error leaves the instance in the error state until fmi3Reset
        assert_eq!(i.step(0.0, 0.1).status, ERROR);
        assert_eq!(unsafe { (i.f.reset)(i.c) }, OK);
    }
    // types, counts and references
    let i = Instance::running("types", PLAIN, &[]);
    let grade = md3().vr("road_grade");
    let mut as_int32 = [0i32];
    assert_eq!(
        unsafe { (i.f.get_int32)(i.c, &grade, 1, as_int32.as_mut_ptr(), 1) },
        ERROR
    );
    assert!(i.logged(&["road_grade", "Enumeration", "Int32"]));
    let i = Instance::running("types", PLAIN, &[]);
    let mut as_int64 = [7i64];
    assert_eq!(
        unsafe { (i.f.get_int64)(i.c, &grade, 1, as_int64.as_mut_ptr(), 1) },
        OK
    );
    assert_eq!(as_int64[0], 0, "no random road by default");
    let mut two = [0.0; 2];
    assert_eq!(
        unsafe { (i.f.get_float64)(i.c, out.as_ptr(), 1, two.as_mut_ptr(), 2) },
        ERROR
    );
    assert!(i.logged(&["nValues = 2"]));
    let i = Instance::running("types", PLAIN, &[]);
    assert_eq!(i.get(&[9999]), Err(ERROR));
    assert!(i.logged(&["no variable has value reference 9999"]));
    assert_eq!(i.step(5.0, 0.1).status, ERROR, "after an error");
}

#[test]
fn instances_are_independent() {
    let a = Instance::running("a", PLAIN, &[("engine_excitation", 1.0)]);
    let b = Instance::running("b", PLAIN, &[]);
    for k in 0..50 {
        a.step_ok(k as f64 * 0.01, 0.01);
    }
    // b, never stepped, is still at rest: a's steps did not move it
    assert!(b.outputs().iter().zip(a.outputs()).any(|(x, y)| *x != y));
    let at_rest = Instance::running("rest", PLAIN, &[]);
    assert_eq!(b.outputs(), at_rest.outputs());
    let c = Instance::running("c", PLAIN, &[("engine_excitation", 1.0)]);
    drop(b);
    for k in 0..50 {
        c.step_ok(k as f64 * 0.01, 0.01);
    }
    assert_eq!(
        a.outputs(),
        c.outputs(),
        "the same inputs and parameters, the same run"
    );
}

#[test]
fn states_roll_back_and_serialize_with_their_own_token() {
    let p = [("engine_excitation", 1.0)];
    let i = Instance::running("s", PLAIN, &p);
    i.step_ok(0.0, 0.05);
    let mut state = i.get_state();
    i.step_ok(0.05, 0.05);
    let after = i.outputs();
    assert_eq!(unsafe { (i.f.set_fmu_state)(i.c, state) }, OK);
    i.step_ok(0.05, 0.05);
    assert_eq!(i.outputs(), after, "rolled back bit-exactly");
    // serialized into a fresh instance: the same continuation
    let bytes = i.serialize(state);
    let fresh = Instance::new("t", PLAIN);
    let mut restored = fresh.deserialize(&bytes).expect("deserialize");
    assert_eq!(unsafe { (fresh.f.set_fmu_state)(fresh.c, restored) }, OK);
    fresh.step_ok(0.05, 0.05);
    assert_eq!(fresh.outputs(), after);
    // damaged or foreign buffers are refused
    let j = Instance::new("u", PLAIN);
    let mut altered = bytes.clone();
    altered[40] ^= 1;
    assert_eq!(j.deserialize(&altered), Err(ERROR));
    assert!(j.logged(&["corrupt"]));
    let j = Instance::new("v", PLAIN);
    assert_eq!(j.deserialize(&bytes[..bytes.len() - 1]), Err(ERROR));
    let mut version = bytes.clone();
    version[8] += 1;
    let j = Instance::new("w", PLAIN);
    assert_eq!(j.deserialize(&version), Err(ERROR));
    assert!(j.logged(&["format version"]));
    // a state of the FMI 2.0 FMU (same layout, the GUID's hash) is not this FMU's
    let two = fmi::library();
    let k = fmi::Instance::new(two, fmi::model_description(), "fmi2");
    k.initialize(0.0, None, &p);
    let s2 = k.get_state();
    let bytes2 = k.serialize(s2);
    let j = Instance::new("x", PLAIN);
    assert_eq!(j.deserialize(&bytes2), Err(ERROR));
    assert!(j.logged(&["instantiationToken"]), "{:?}", j.messages());
    assert_eq!(fresh.free_state(&mut restored), OK);
    assert_eq!(i.free_state(&mut state), OK);
    assert!(state.is_null());
}

/// `<Output valueReference="r" dependencies="a b ..."/>` of the modelDescription, by reference.
fn declared_dependencies() -> Vec<(u32, Vec<u32>)> {
    let xml = &fmi3::unpacked().model_description;
    xml.split("<Output ")
        .skip(1)
        .map(|tag| {
            let tag = &tag[..tag.find("/>").unwrap()];
            let value = |name: &str| {
                let key = format!("{name}=\"");
                let start = tag.find(&key).unwrap() + key.len();
                tag[start..start + tag[start..].find('"').unwrap()].to_string()
            };
            let deps = value("dependencies")
                .split_whitespace()
                .map(|d| d.parse().unwrap())
                .collect();
            (value("valueReference").parse().unwrap(), deps)
        })
        .collect()
}

#[test]
fn variable_dependencies_are_those_of_the_model_structure() {
    let i = Instance::running("deps", PLAIN, &[]);
    let declared = declared_dependencies();
    assert_eq!(declared.len(), md3().vrs_of("output").len());
    let mut linked = 0;
    for (vr, deps) in declared {
        let mut n = usize::MAX;
        assert_eq!(unsafe { (i.f.number_of_dependencies)(i.c, vr, &mut n) }, OK);
        assert_eq!(n, deps.len(), "output {vr}");
        let (mut element, mut independents) = (vec![9; n], vec![0u32; n]);
        let (mut element_in, mut kinds) = (vec![9; n], vec![0; n]);
        let s = unsafe {
            (i.f.dependencies)(
                i.c,
                vr,
                element.as_mut_ptr(),
                independents.as_mut_ptr(),
                element_in.as_mut_ptr(),
                kinds.as_mut_ptr(),
                n,
            )
        };
        assert_eq!(s, OK);
        assert_eq!(independents, deps, "output {vr}");
        // scalars (element index 0), linear with fixed factors (fmi3Fixed = 2)
        assert!(element.iter().chain(&element_in).all(|&e| e == 0));
        assert!(kinds.iter().all(|&k| k == 2));
        linked += n;
    }
    assert!(linked > 0, "some output feeds through");
    // a wrong count is refused
    let vr = md3().vr("a_cab");
    let mut none = [0usize; 1];
    let s = unsafe {
        (i.f.dependencies)(
            i.c,
            vr,
            none.as_mut_ptr(),
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
            0,
        )
    };
    assert_eq!(s, ERROR);
    assert!(i.logged(&["nDependencies = 0"]));
}
