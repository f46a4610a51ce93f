//! Stepping through the packaged binary against the model in process and against an
//! independent exact solution: variable steps, stop time, long steps, input derivatives.

mod fmu_support;

use agrivib_model::state_space::{Input, INPUT_COUNT, STATE_COUNT};
use agrivib_model::{Model, Parameters, Simulator};
use agrivib_tests::fmi::{ERROR, OK};
use fmu_support::*;

// ---- stepping --------------------------------------------------------------------------

#[test]
fn stepping_equals_the_model_in_process() {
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
