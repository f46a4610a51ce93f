//! The transfer functions ([`agrivib_model::transfer`]) against the ratio of a simulated sine
//! response: the stepper that every part of the project shares is driven by a sine on one
//! input from rest, and once the start-up transient has decayed, each output's sine
//! (amplitude and phase, by a least-squares fit of `a sin ωt + b cos ωt`) over the input's
//! is the transfer function at that frequency. Checked at natural frequencies (where an error
//! in a mode's frequency or damping shows most) and between them.
//!
//! Two drives:
//! - the built-in engine tone, integrated exactly by the stepper (no hold): the ratio equals
//!   `H_F_engine` to the transient left after the settle time and rounding;
//! - an external sine on a coupling port or the road (each wheel delayed by its axle's
//!   distance over the speed), sampled and held first-order between the samples: the
//!   piecewise-linear input differs from the sine by about `(ωh)²/12` (the hold's gain
//!   `sinc²(f h)`), 3e-5 at 8 Hz and 2560 Hz, which bounds the tolerance from below.

use agrivib_model::output_index;
use agrivib_model::simulation::Simulator;
use agrivib_model::state_space::{Input, CAB_FORCE, ROAD_DISPLACEMENT, ROAD_VELOCITY};
use agrivib_model::transfer::{transfer_functions, TransferInput};
use agrivib_model::{Model, Parameters, StateSpace};
use num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

const FS: f64 = 2560.0;
/// The slowest mode decays at about 1/s (ζ ≈ 0.1 at 1.5 Hz): after 60 s its start-up
/// transient is e^-60 of where it began.
const SETTLE_S: f64 = 60.0;
/// Fitted over the last 10 s (15 periods of the lowest frequency checked).
const FIT_S: f64 = 10.0;
/// Bounce and pitch outputs (the engine and the cab port are on the centre line, so they
/// move no roll) ...
const OUTPUTS: [&str; 5] = ["a_cab", "z_a", "F_tyre_1", "a_hitch", "a_susp_fl"];
/// ... and roll, which one track's road drives.
const ROAD_OUTPUTS: [&str; 6] = [
    "a_cab",
    "z_a",
    "F_tyre_1",
    "a_hitch",
    "a_susp_fl",
    "theta_1_ddot",
];

/// `(a, b)` of the least-squares fit `y ≈ a sin ωt + b cos ωt`, as the phasor `a + j b` of
/// `sin` (`|H| sin(ωt + arg H)`).
fn sine_phasor(times: &[f64], y: &[f64], f: f64) -> Complex64 {
    let w = 2.0 * PI * f;
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&t, &v) in times.iter().zip(y) {
        let (s, c) = (w * t).sin_cos();
        ss += s * s;
        sc += s * c;
        cc += c * c;
        ys += v * s;
        yc += v * c;
    }
    let det = ss * cc - sc * sc;
    Complex64::new((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det)
}

/// Simulates from rest with external inputs `u(t)` (FOH between samples) and returns the
/// fitted phasor of each of `outputs` at `f`.
fn simulated_phasors(
    p: &Parameters,
    f: f64,
    outputs: &[&str],
    external: impl Fn(f64) -> Input,
) -> Vec<Complex64> {
    let model = Arc::new(Model::new(p).unwrap());
    let mut sim = Simulator::new(model);
    let rows: Vec<usize> = outputs.iter().map(|n| output_index(n).unwrap()).collect();
    let h = 1.0 / FS;
    let steps = ((SETTLE_S + FIT_S) * FS).round() as usize;
    let first_fit = (SETTLE_S * FS).round() as usize;
    let mut times = Vec::new();
    let mut values = vec![Vec::new(); rows.len()];
    for k in 0..=steps {
        let t = k as f64 * h;
        let u = external(t);
        if k >= first_fit {
            let y = sim.outputs(&u);
            times.push(t);
            for (v, &r) in values.iter_mut().zip(&rows) {
                v.push(y[r]);
            }
        }
        if k < steps {
            let slope = (external(t + h) - u) / h;
            sim.step(h, &u, &slope).unwrap();
        }
    }
    values.iter().map(|y| sine_phasor(&times, y, f)).collect()
}

fn transfer(p: &Parameters, input: TransferInput, f: f64, outputs: &[&str]) -> Vec<Complex64> {
    let ss = StateSpace::new(p).unwrap();
    let rows: Vec<usize> = outputs.iter().map(|n| output_index(n).unwrap()).collect();
    transfer_functions(&ss, &[input], &rows, &[f])
        .remove(0)
        .into_iter()
        .map(|h| h[0])
        .collect()
}

fn assert_close(
    got: &[Complex64],
    want: &[Complex64],
    outputs: &[&str],
    tolerance: f64,
    what: &str,
) {
    for ((g, w), name) in got.iter().zip(want).zip(outputs) {
        assert!(w.norm() > 0.0, "{what}: {name} does not respond");
        let error = (g - w).norm() / w.norm();
        assert!(
            error <= tolerance,
            "{what}: {name} simulated {g} vs transfer function {w} (relative error {error:.2e})"
        );
    }
}

fn natural_frequencies() -> Vec<f64> {
    let v = agrivib_model::Vehicle::new(&Parameters::default()).unwrap();
    agrivib_model::response::natural_frequencies(&v).to_vec()
}

#[test]
fn the_engine_tone_is_the_engine_transfer_function_times_its_phasor() {
    // 1e-7: the exact tone leaves only the transient (e^-60) and the fit's rounding.
    let f_n = natural_frequencies();
    for f in [f_n[0], f_n[3], f_n[7], 5.0] {
        let base = Parameters::default();
        let p = Parameters {
            engine_excitation: 1.0,
            // f = speed · order · cylinders / (60 · strokes)
            engine_speed: f * 60.0 * base.engine_strokes
                / (base.engine_order * base.engine_cylinders),
            engine_phase: 0.4,
            ..base
        };
        assert!((p.engine_frequency() - f).abs() < 1e-9 * f);
        let simulated = simulated_phasors(&p, f, &OUTPUTS, |_| Input::zeros());
        let phasor = Complex64::from_polar(p.engine_force, p.engine_phase);
        let want: Vec<Complex64> =
            transfer(&p, TransferInput::parse("F_engine").unwrap(), f, &OUTPUTS)
                .iter()
                .map(|h| h * phasor)
                .collect();
        assert_close(
            &simulated,
            &want,
            &OUTPUTS,
            1e-7,
            &format!("engine at {f} Hz"),
        );
    }
}

/// Tolerance of an external sine held first-order: 20 times the hold's error `(ωh)²/12` of
/// the input at `f`. An output that is small beside the direct feedthrough of the input
/// (`a_hitch` under `F_cab` near 6.5 Hz) shows the hold's error amplified: measured 8.2
/// times `(ωh)²/12` there. At 8 Hz the tolerance is 6e-4,
/// three orders below what a wrong delay, sign or mode does (O(1) changes).
fn hold_tolerance(f: f64) -> f64 {
    20.0 * (2.0 * PI * f / FS).powi(2) / 12.0 + 1e-7
}

#[test]
fn a_sine_on_the_cab_port_is_the_f_cab_transfer_function() {
    let f_n = natural_frequencies();
    for f in [f_n[0], f_n[4], 8.0] {
        let p = Parameters::default();
        let w = 2.0 * PI * f;
        let simulated = simulated_phasors(&p, f, &OUTPUTS, |t| {
            let mut u = Input::zeros();
            u[CAB_FORCE] = 1000.0 * (w * t).sin();
            u
        });
        let want: Vec<Complex64> =
            transfer(&p, TransferInput::parse("F_cab").unwrap(), f, &OUTPUTS)
                .iter()
                .map(|h| h * 1000.0)
                .collect();
        assert_close(
            &simulated,
            &want,
            &OUTPUTS,
            hold_tolerance(f),
            &format!("F_cab at {f} Hz"),
        );
    }
}

#[test]
fn a_sine_road_on_the_left_track_is_the_road_left_transfer_function() {
    // Wheel i meets the profile d_i / u after the front wheel: q_i(t) = A sin ω(t − d_i/u),
    // its velocity A ω cos ω(t − d_i/u).
    let f_n = natural_frequencies();
    for f in [f_n[0], f_n[2], 6.0] {
        let p = Parameters {
            speed: 20.0 / 3.6,
            ..Parameters::default()
        };
        let w = 2.0 * PI * f;
        let amplitude = 0.01;
        let simulated = simulated_phasors(&p, f, &ROAD_OUTPUTS, |t| {
            let mut u = Input::zeros();
            for i in [1, 3, 5] {
                let phase = w * (t - p.axle_distance(i) / p.speed);
                u[ROAD_DISPLACEMENT + i - 1] = amplitude * phase.sin();
                u[ROAD_VELOCITY + i - 1] = amplitude * w * phase.cos();
            }
            u
        });
        let want: Vec<Complex64> = transfer(&p, TransferInput::RoadLeft, f, &ROAD_OUTPUTS)
            .iter()
            .map(|h| h * amplitude)
            .collect();
        assert_close(
            &simulated,
            &want,
            &ROAD_OUTPUTS,
            hold_tolerance(f),
            &format!("road_left at {f} Hz"),
        );
    }
}
