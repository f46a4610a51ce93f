//! What the FMU's compliance suites share (`fmu_interface.rs`, `fmu_state_machine.rs`,
//! `fmu_values.rs`, `fmu_steps.rs`, `fmu_states.rs`, `fmu_lifecycle.rs`): the packaged binary
//! loaded once per test process, its model description, instances, and the comparison helpers.

#![allow(dead_code)]

use agrivib_model::state_space::INPUT_COUNT;
use agrivib_model::{Model, Parameters};
use agrivib_tests::fmi::{self, Instance, Library, ModelDescription};
use std::sync::Arc;

pub fn lib() -> &'static Library {
    fmi::library()
}

pub fn md() -> &'static ModelDescription {
    fmi::model_description()
}

pub fn instance(name: &str) -> Instance<'static> {
    Instance::new(lib(), md(), name)
}

/// An initialised instance (start 0, no stop time) with parameters.
pub fn running(parameters: &[(&str, f64)]) -> Instance<'static> {
    let i = instance("running");
    i.initialize(0.0, None, parameters);
    i
}

pub fn outputs_of(i: &Instance) -> Vec<f64> {
    i.get_reals(&md().vrs_of("output")).expect("outputs")
}

pub fn input_vrs() -> Vec<u32> {
    md().vrs_of("input")
}

/// Relative difference of two vectors: max |a - b| / max |b| (or absolute if b is zero).
pub fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// The 22 states (displacements then velocities) through the outputs.
pub fn states_of(i: &Instance) -> Vec<f64> {
    let dofs = [
        "z_a", "alpha", "theta_1", "theta_2", "z_w1", "z_w2", "beta_1", "beta_2", "z_e", "alpha_e",
        "theta_e",
    ];
    let mut names: Vec<String> = dofs.iter().map(|d| d.to_string()).collect();
    names.extend(dofs.iter().map(|d| format!("{d}_dot")));
    let vrs: Vec<u32> = names.iter().map(|n| md().vr(n)).collect();
    i.get_reals(&vrs).unwrap()
}

pub fn model(p: &Parameters) -> Arc<Model> {
    Arc::new(Model::new(p).unwrap())
}

/// Inputs of the comparison runs at step k.
pub fn wavy_input(k: usize) -> Vec<f64> {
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
