//! Unilateral tyre contact through the packaged FMU (issue 16, step 4): the `tyre_contact`
//! parameter appended to the variable table, any communication step exact through lift-offs,
//! and the model in process.

mod fmu_support;

use agrivib_model::parameters::parameter_index;
use agrivib_model::state_space::Input;
use agrivib_model::{Parameters, Stepper};
use agrivib_tests::fmi::OK;
use fmu_support::*;

/// The motors at the wheel-hop frequency (80 rpm × 3 pole pairs: 8 Hz) with 100 kN: the
/// wheels leave and meet the road again and again.
const BOUNCING: [(&str, f64); 4] = [
    ("tyre_contact", 1.0),
    ("motor_excitation", 1.0),
    ("motor_speed", 80.0),
    ("motor_force", 100e3),
];

fn totals() -> Vec<u32> {
    (1..=6)
        .map(|i| md().vr(&format!("F_tyre_total_{i}")))
        .collect()
}

#[test]
fn tyre_contact_is_an_integer_parameter_appended_to_the_table() {
    let v = md().variable("tyre_contact");
    assert_eq!(v.kind, "Integer");
    assert_eq!(v.causality, "parameter");
    assert_eq!(v.start.as_deref(), Some("0"));
    let index = parameter_index("tyre_contact").unwrap();
    assert_eq!(v.value_reference, 1000 + index as u32);
    // appended right after tyre_contact_length: every earlier reference is where it was
    assert_eq!(md().vr("tyre_contact_length") + 1, v.value_reference);
    // 0 and 1 only, refused by name otherwise
    let i = instance("bad");
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_initialization(), OK);
    assert_ne!(i.set_parameter("tyre_contact", 2.0), OK);
    assert!(
        i.callbacks.logged(&["`tyre_contact` = 2"]),
        "{:?}",
        i.callbacks.messages()
    );
}

#[test]
fn one_half_second_step_equals_500_steps_of_1_ms_through_lift_offs() {
    // Both walk exact configurations and locate each switch to 1e-9 s on their own piece
    // grids, so they differ by the jump of the acceleration at a switch times that placement
    // (about 1e-8 m/s against velocities of 1 m/s): 1e-7 of the outputs' size.
    let long = running(&BOUNCING);
    let short = running(&BOUNCING);
    long.step_ok(0.0, 0.5);
    let mut lifted = 0;
    let mut was_lifted = false;
    for k in 0..500 {
        short.step_ok(k as f64 * 1e-3, 1e-3);
        let loads = short.get_reals(&totals()).unwrap();
        assert!(loads.iter().all(|&f| f >= 0.0), "a tyre pulls: {loads:?}");
        let now = loads.contains(&0.0);
        if now && !was_lifted {
            lifted += 1;
        }
        was_lifted = now;
    }
    assert!(lifted >= 3, "{lifted} lift-offs");
    let e = relative(&outputs_of(&long), &outputs_of(&short));
    assert!(e < 1e-7, "{e:e}");
}

#[test]
fn stepping_equals_the_model_in_process() {
    // The same steps in process through the model's stepper: to rounding (1e-12, as the
    // linear FMU's suite), the contact and the total loads included.
    let i = running(&BOUNCING);
    let mut p = Parameters::default();
    for (name, v) in BOUNCING {
        p.set(name, v).unwrap();
    }
    let mut sim = Stepper::new(model(&p));
    let h = 1.0 / 512.0;
    let mut worst = 0.0_f64;
    let mut y = vec![0.0; outputs_of(&i).len()];
    for k in 0..512 {
        i.step_ok(k as f64 * h, h);
        let x = *sim.state();
        sim.restore(x, k as f64 * h);
        sim.step(h, &Input::zeros(), &Input::zeros()).unwrap();
        sim.outputs_into(&Input::zeros(), &mut y);
        worst = worst.max(relative(&outputs_of(&i), &y));
    }
    assert!(worst < 1e-12, "FMU and model differ by {worst:e}");
    assert!(sim.contact() != 0);
}
