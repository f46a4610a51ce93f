//! Stepping and derivatives of the packaged FMI 3.0 FMU: directional derivatives against
//! finite differences, adjoint derivatives as their exact transpose, the intermediate-update
//! callback at every internal sub-step, early return at the requested time with the state of
//! a run stopped there, and the results against the FMI 2.0 FMU's.

use agrivib_model::simulation::substep_count;
use agrivib_model::Parameters;
use agrivib_tests::fmi;
use agrivib_tests::fmi3::{
    model_description as md3, Instance, Options, ERROR, OK, PLAIN, WITH_UPDATES,
};

/// Both FMUs integrate the same equations exactly; sub-stepping and rounding differ in the
/// last bits only.
const SAME_RUN: f64 = 1e-12;

/// The built-in grade-D road (sub-stepped: 3 sub-steps per 0.01 s at 30 km/h).
const ROAD: [(&str, f64); 2] = [("road_grade", 4.0), ("engine_excitation", 1.0)];
const H: f64 = 0.01;

fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn road_substeps(h: f64) -> usize {
    let mut p = Parameters::default();
    for (name, value) in ROAD {
        p.set(name, value).unwrap();
    }
    substep_count(&p, h)
}

fn outputs() -> Vec<u32> {
    md3().vrs_of("output")
}

fn inputs() -> Vec<u32> {
    md3().vrs_of("input")
}

fn directional(i: &Instance, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> Vec<f64> {
    let mut out = vec![f64::NAN; unknowns.len()];
    let s = unsafe {
        (i.f.directional)(
            i.c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            seed.len(),
            out.as_mut_ptr(),
            out.len(),
        )
    };
    assert_eq!(s, OK, "{:?}", i.messages());
    out
}

fn adjoint(i: &Instance, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> Vec<f64> {
    let mut out = vec![f64::NAN; knowns.len()];
    let s = unsafe {
        (i.f.adjoint)(
            i.c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            seed.len(),
            out.as_mut_ptr(),
            out.len(),
        )
    };
    assert_eq!(s, OK, "{:?}", i.messages());
    out
}

/// The Jacobian ∂outputs/∂inputs, column by column from unit seeds.
fn jacobian(i: &Instance) -> Vec<Vec<f64>> {
    let (y, u) = (outputs(), inputs());
    (0..u.len())
        .map(|j| directional(i, &y, &[u[j]], &[1.0]))
        .collect()
}

#[test]
fn directional_derivatives_are_the_finite_differences_of_the_outputs() {
    let i = Instance::running("dd", PLAIN, &[("engine_excitation", 1.0)]);
    for k in 0..20 {
        i.step_ok(k as f64 * H, H);
    }
    let u = inputs();
    let base: Vec<f64> = (0..u.len())
        .map(|j| 0.002 * (j as f64 + 1.0).sin())
        .collect();
    assert_eq!(i.set(&u, &base), OK);
    let y0 = i.outputs();
    let columns = jacobian(&i);
    let mut nonzero = 0;
    for (j, column) in columns.iter().enumerate() {
        // a step that moves the outputs well above rounding: 1 mm, 1 cm/s, 100 N
        let delta = match j {
            0..=5 => 1e-3,
            6..=11 => 1e-2,
            _ => 100.0,
        };
        let mut shifted = base.clone();
        shifted[j] += delta;
        assert_eq!(i.set(&u, &shifted), OK);
        let y1 = i.outputs();
        assert_eq!(i.set(&u, &base), OK);
        let scale = y0.iter().chain(&y1).fold(1.0_f64, |m, v| m.max(v.abs()));
        for (r, &d) in column.iter().enumerate() {
            let fd = (y1[r] - y0[r]) / delta;
            // linear outputs: the difference quotient is exact up to rounding of the outputs
            assert!(
                (fd - d).abs() <= 1e-9 * scale / delta,
                "output {r}, input {j}: {fd} vs {d}"
            );
            nonzero += usize::from(d != 0.0);
        }
    }
    assert!(
        nonzero > 50,
        "the feedthrough is not empty ({nonzero} entries)"
    );
}

#[test]
fn adjoint_derivatives_are_the_exact_transpose_of_the_directional_ones() {
    let i = Instance::running("adj", PLAIN, &[]);
    i.step_ok(0.0, H);
    let (y, u) = (outputs(), inputs());
    let columns = jacobian(&i);
    for (r, &out) in y.iter().enumerate() {
        let row = adjoint(&i, &[out], &u, &[1.0]);
        let expected: Vec<f64> = columns.iter().map(|c| c[r]).collect();
        assert_eq!(row, expected, "row {r} of the Jacobian");
    }
    // v · (J w) = (Jᵀ v) · w for arbitrary seeds
    let w: Vec<f64> = (0..u.len()).map(|j| (0.7 * j as f64).cos()).collect();
    let v: Vec<f64> = (0..y.len()).map(|r| (1.3 * r as f64 + 0.2).sin()).collect();
    let jw = directional(&i, &y, &u, &w);
    let jtv = adjoint(&i, &y, &u, &v);
    let left: f64 = v.iter().zip(&jw).map(|(a, b)| a * b).sum();
    let right: f64 = jtv.iter().zip(&w).map(|(a, b)| a * b).sum();
    assert!(
        (left - right).abs() <= SAME_RUN * left.abs().max(right.abs()),
        "{left} vs {right}"
    );
    // counts are checked: the seed has one entry per unknown
    let mut out = [0.0; 2];
    let s = unsafe {
        (i.f.adjoint)(
            i.c,
            y.as_ptr(),
            2,
            u.as_ptr(),
            2,
            w.as_ptr(),
            1,
            out.as_mut_ptr(),
            2,
        )
    };
    assert_eq!(s, ERROR);
    assert!(i.logged(&["nSeed = 1"]));
}

#[test]
fn the_intermediate_update_is_called_at_each_substep_and_changes_nothing() {
    let n = road_substeps(H);
    assert!(n >= 2, "the road sub-steps a step of {H} s ({n})");
    let with = Instance::running("with", WITH_UPDATES, &ROAD);
    let plain = Instance::running("plain", PLAIN, &ROAD);
    let two = fmi::Instance::new(fmi::library(), fmi::model_description(), "fmi2");
    two.initialize(0.0, None, &ROAD);
    let vrs = fmi::model_description().vrs_of("output");
    let steps = 40;
    for k in 0..steps {
        let t = k as f64 * H;
        let s = with.step_ok(t, H);
        assert!(!s.early_return);
        plain.step_ok(t, H);
        two.step_ok(t, H);
    }
    let updates = with.updates();
    assert_eq!(updates.len(), steps * n, "one call per sub-step");
    for (m, u) in updates.iter().enumerate() {
        let (k, sub) = (m / n, m % n);
        let expected = k as f64 * H + (sub + 1) as f64 * H / n as f64;
        assert!(
            (u.time - expected).abs() <= 1e-12,
            "call {m}: {} vs {expected}",
            u.time
        );
        assert!(
            u.step_finished && !u.set_requested && !u.get_allowed,
            "{u:?}"
        );
        assert_eq!(u.can_return_early, sub + 1 < n, "call {m}");
    }
    assert!(plain.updates().is_empty());
    let (a, b) = (with.get(&vrs).unwrap(), plain.get(&vrs).unwrap());
    let c = two.get_reals(&vrs).unwrap();
    assert!(
        relative(&a, &b) <= SAME_RUN,
        "sub-stepped vs one step: {}",
        relative(&a, &b)
    );
    assert!(
        relative(&b, &c) <= SAME_RUN,
        "FMI 3.0 vs FMI 2.0: {}",
        relative(&b, &c)
    );
    assert!(b.iter().any(|v| *v != 0.0));
}

/// A run to 0.1 s, then early return requested at the callback's call `call` (counted from
/// that step) for time 0.1 + `at` sub-steps.
fn early_run(options: Options, call: usize, at: f64) -> (Instance, f64) {
    let n = road_substeps(H);
    let i = Instance::running("early", options, &ROAD);
    for k in 0..10 {
        i.step_ok(k as f64 * H, H);
    }
    let dt = H / n as f64;
    *i.env.early_return.lock().unwrap() = Some((10 * n + call, 0.1 + at * dt));
    (i, dt)
}

/// The reference: steps of one sub-step each (no sub-stepping inside the FMU) to `times`.
fn stopped_there(times: &[f64]) -> Instance {
    let i = Instance::running("reference", PLAIN, &ROAD);
    for k in 0..10 {
        i.step_ok(k as f64 * H, H);
    }
    let mut t = 0.1;
    for &next in times {
        assert_eq!(
            road_substeps(next - t),
            1,
            "one sub-step from {t} to {next}"
        );
        i.step_ok(t, next - t);
        t = next;
    }
    i
}

#[test]
fn early_return_stops_exactly_at_the_requested_time() {
    let (i, dt) = early_run(WITH_UPDATES, 1, 2.4);
    let s = i.step_ok(0.1, H);
    assert!(s.early_return, "{:?}", i.messages());
    let tau = 0.1 + 2.4 * dt;
    assert!(
        (s.last_successful_time - tau).abs() <= 1e-15,
        "{}",
        s.last_successful_time
    );
    assert_eq!(i.get(&[0]).unwrap(), vec![s.last_successful_time]);
    let reference = stopped_there(&[0.1 + dt, 0.1 + 2.0 * dt, tau]);
    let d = relative(&i.outputs(), &reference.outputs());
    assert!(d <= SAME_RUN, "state at the returned time: {d}");
    // the old end is no longer the instance's time; the rest of the step is
    assert_eq!(i.step(0.1, H).status, ERROR);
    let (i, _) = early_run(WITH_UPDATES, 1, 2.4);
    i.step_ok(0.1, H);
    i.step_ok(s.last_successful_time, 0.11 - s.last_successful_time);
    reference.step_ok(tau, 0.11 - tau);
    assert!(relative(&i.outputs(), &reference.outputs()) <= SAME_RUN);
}

#[test]
fn early_return_before_the_substep_s_end_returns_there_and_is_ignored_when_not_allowed() {
    // asked at the first sub-step's end for a time already passed: returns there
    let (i, dt) = early_run(WITH_UPDATES, 0, 0.5);
    let s = i.step_ok(0.1, H);
    assert!(s.early_return);
    assert!((s.last_successful_time - (0.1 + dt)).abs() <= 1e-15);
    let reference = stopped_there(&[0.1 + dt]);
    assert!(relative(&i.outputs(), &reference.outputs()) <= SAME_RUN);
    // not allowed at instantiation: never offered, and a request is ignored
    let not_allowed = Options {
        intermediate_update: true,
        early_return_allowed: false,
    };
    let (i, _) = early_run(not_allowed, 0, 0.5);
    let s = i.step_ok(0.1, H);
    assert!(!s.early_return);
    assert!((s.last_successful_time - 0.11).abs() <= 1e-15);
    assert!(i.updates().iter().all(|u| !u.can_return_early));
}

#[test]
fn a_call_from_the_intermediate_update_callback_is_refused_and_logged() {
    let i = Instance::running("reentry", WITH_UPDATES, &ROAD);
    *i.env.call_back_into.lock().unwrap() = Some(i.c as usize);
    i.step_ok(0.0, H);
    let statuses = i.env.reentry_status.lock().unwrap().clone();
    assert_eq!(statuses, vec![ERROR; road_substeps(H)]);
    assert!(
        i.logged(&["fmi3GetFloat64", "intermediate-update callback"]),
        "{:?}",
        i.messages()
    );
    // the step itself went through, and the instance is usable afterwards
    *i.env.call_back_into.lock().unwrap() = None;
    assert_eq!(i.get(&[0]).unwrap(), vec![H]);
    i.step_ok(H, H);
}

#[test]
fn output_derivatives_are_the_fmi2_fmu_s() {
    // the engine and motor tones, no road (output derivatives need a smooth input)
    let p = [("engine_excitation", 1.0), ("motor_excitation", 1.0)];
    let three = Instance::running("dy", PLAIN, &p);
    let two = fmi::Instance::new(fmi::library(), fmi::model_description(), "dy2");
    two.initialize(0.0, None, &p);
    for k in 0..7 {
        three.step_ok(k as f64 * H, H);
        two.step_ok(k as f64 * H, H);
    }
    let y = outputs();
    for order in [1, 2] {
        let orders = vec![order; y.len()];
        let mut got = vec![f64::NAN; y.len()];
        let s = unsafe {
            (three.f.output_derivatives)(
                three.c,
                y.as_ptr(),
                y.len(),
                orders.as_ptr(),
                got.as_mut_ptr(),
                got.len(),
            )
        };
        assert_eq!(s, OK, "{:?}", three.messages());
        let mut want = vec![f64::NAN; y.len()];
        let s = unsafe {
            (two.lib.f.get_real_output_derivatives)(
                two.c,
                y.as_ptr(),
                y.len(),
                orders.as_ptr(),
                want.as_mut_ptr(),
            )
        };
        assert_eq!(s, OK);
        assert!(
            relative(&got, &want) <= SAME_RUN,
            "order {order}: {}",
            relative(&got, &want)
        );
        assert!(want.iter().any(|v| *v != 0.0));
    }
    // order 3 is past maxOutputDerivativeOrder
    let mut out = [0.0];
    let s =
        unsafe { (three.f.output_derivatives)(three.c, y.as_ptr(), 1, &3, out.as_mut_ptr(), 1) };
    assert_eq!(s, ERROR);
    assert!(three.logged(&["orders 1 to 2"]));
}
