//! The switch search (`model/src/contact.rs`, `ContactSimulator::locate`) against a
//! bisection of the exact solution to 1e-14 s, on many switches: every located switch time
//! must be within `SWITCH_TIME_TOLERANCE` of the true one.
//!
//! The reference: from the state before a step that located exactly one switch, the
//! simulator is restored and stepped by τ alone; a switch happens in `[0, τ]` exactly when
//! τ is past the first switch (its end state is the exact solution, so its end test sees
//! the contact change). Bisecting τ to 1e-14 s gives the switch time to that, plus the
//! rounding of the deflection and load there (about 1e-18 m against rates of 1e-2 m/s and
//! more: 1e-16 s). No road, so that a step of any length sees the same inputs: the tones
//! are exact at any time, the road's hold is not (it is the chord over each sub-step).

use agrivib_model::contact::{ContactSimulator, SWITCH_TIME_TOLERANCE};
use agrivib_model::simulation::Model;
use agrivib_model::state_space::{Input, State};
use agrivib_model::vehicle::{rigid_vertical_translation, DOF_COUNT};
use agrivib_model::Parameters;
use std::sync::Arc;

/// The bisection's resolution, s.
const REFERENCE_RESOLUTION: f64 = 1e-14;

/// Steps `sim` by `h` for `duration` s; for each step that located exactly one switch, the
/// distance of the located time from the bisected one. Returns the distances, s.
fn located_against_bisection(mut sim: ContactSimulator, h: f64, duration: f64) -> Vec<f64> {
    let zero = Input::zeros();
    let mut reference = sim.clone();
    let mut distances = Vec::new();
    while sim.time() < duration {
        let (x0, t0, mask0, n0) = (*sim.state(), sim.time(), sim.contact(), sim.switches());
        sim.step(h, &zero, &zero).unwrap();
        if sim.switches() != n0 + 1 {
            continue;
        }
        let located = sim.last_switch_time().unwrap();
        let switched_by = |reference: &mut ContactSimulator, tau: f64| {
            reference.restore(x0, t0, mask0);
            let before = reference.switches();
            reference.step(tau, &zero, &zero).unwrap();
            reference.switches() > before
        };
        let (mut lo, mut hi) = (0.0, h);
        assert!(switched_by(&mut reference, hi));
        while hi - lo > REFERENCE_RESOLUTION {
            let mid = 0.5 * (lo + hi);
            if switched_by(&mut reference, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        distances.push((located - (t0 + hi)).abs());
    }
    distances
}

fn check(distances: &[f64], at_least: usize) {
    assert!(distances.len() >= at_least, "{} switches", distances.len());
    let worst = distances.iter().fold(0.0f64, |m, &d| m.max(d));
    // the located time is a sum `ta + k unit` and the reference `t0 + τ`: 1e-15 s of rounding
    assert!(
        worst <= SWITCH_TIME_TOLERANCE + REFERENCE_RESOLUTION + 1e-15,
        "worst {worst:e} s over {} switches",
        distances.len()
    );
}

#[test]
fn switches_of_wheels_hopping_on_the_motors_are_located_to_the_tolerance() {
    // The motors at 8 Hz (80 rpm, the wheel-hop frequency) with 100 kN and the engine tone:
    // the wheels leave and meet the road again and again.
    let p = Parameters {
        tyre_contact: 1.0,
        motor_excitation: 1.0,
        motor_speed: 80.0,
        motor_force: 100e3,
        engine_excitation: 1.0,
        ..Default::default()
    };
    let sim = ContactSimulator::new(Arc::new(Model::new(&p).unwrap()));
    check(&located_against_bisection(sim, 1e-3, 3.0), 40);
}

#[test]
fn landings_of_a_dropped_vehicle_are_located_to_the_tolerance() {
    // Lifted 0.1 m (every tyre off) and dropped with both tones on, at long steps (2.5 ms:
    // the search starts from long detection pieces).
    let p = Parameters {
        tyre_contact: 1.0,
        engine_excitation: 1.0,
        motor_excitation: 1.0,
        ..Default::default()
    };
    let mut sim = ContactSimulator::new(Arc::new(Model::new(&p).unwrap()));
    let mut x = State::zeros();
    x.fixed_rows_mut::<DOF_COUNT>(0)
        .copy_from(&(rigid_vertical_translation() * 0.1));
    sim.restore(x, 0.0, 0);
    check(&located_against_bisection(sim, 2.5e-3, 2.0), 6);
}
