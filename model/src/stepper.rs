//! One stepper for either tyre contact: the linear [`Simulator`] (`tyre_contact = 0`, the
//! paper's) or the unilateral [`ContactSimulator`] (`tyre_contact = 1`), chosen by the
//! parameter, with the API the FMU and the runs use.

use crate::contact::{is_unilateral, ContactMask, ContactSimulator, ALL_ON};
use crate::simulation::{Model, OutputRows, Simulator, StepError};
use crate::state_space::{Input, State};
use std::sync::Arc;

/// The stepper a parameter set asks for.
// One per run or FMU instance: its size does not matter, and both variants stay inline (no
// indirection on the linear path).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Stepper {
    Linear(Simulator),
    Unilateral(ContactSimulator),
}

impl Stepper {
    /// At rest in static equilibrium at time 0.
    pub fn new(model: Arc<Model>) -> Self {
        if is_unilateral(model.parameters()) {
            Stepper::Unilateral(ContactSimulator::new(model))
        } else {
            Stepper::Linear(Simulator::new(model))
        }
    }

    pub fn model(&self) -> &Arc<Model> {
        match self {
            Stepper::Linear(s) => s.model(),
            Stepper::Unilateral(s) => s.model(),
        }
    }

    pub fn state(&self) -> &State {
        match self {
            Stepper::Linear(s) => s.state(),
            Stepper::Unilateral(s) => s.state(),
        }
    }

    /// Time since the start, s.
    pub fn time(&self) -> f64 {
        match self {
            Stepper::Linear(s) => s.time(),
            Stepper::Unilateral(s) => s.time(),
        }
    }

    /// The wheels on the road (bit i: wheel i + 1; all with linear tyres).
    pub fn contact(&self) -> ContactMask {
        match self {
            Stepper::Linear(_) => ALL_ON,
            Stepper::Unilateral(s) => s.contact(),
        }
    }

    /// Restores a state and time, the contact configuration kept (a rollback within a step,
    /// or a new time base).
    pub fn restore(&mut self, state: State, time: f64) {
        match self {
            Stepper::Linear(s) => s.restore(state, time),
            Stepper::Unilateral(s) => {
                let contact = s.contact();
                s.restore(state, time, contact)
            }
        }
    }

    /// Sets the contact configuration (unilateral tyres only; linear tyres are always on).
    pub fn set_contact(&mut self, contact: ContactMask) {
        if let Stepper::Unilateral(s) = self {
            s.set_contact(contact);
        }
    }

    /// Restores a state and time with the contact that they and the inputs `external` give
    /// (a state read back from bytes, which hold no configuration: the contact is a function
    /// of the state and the inputs).
    pub fn resume(&mut self, state: State, time: f64, external: &Input) {
        self.restore(state, time);
        if let Stepper::Unilateral(s) = self {
            let contact = s.contact_now(external);
            s.set_contact(contact);
        }
    }

    pub fn step(&mut self, h: f64, external: &Input, slope: &Input) -> Result<(), StepError> {
        match self {
            Stepper::Linear(s) => s.step(h, external, slope),
            Stepper::Unilateral(s) => s.step(h, external, slope),
        }
    }

    /// All outputs now (see [`Simulator::outputs_into`]).
    pub fn outputs_into(&self, external: &Input, y: &mut [f64]) {
        match self {
            Stepper::Linear(s) => s.outputs_into(external, y),
            Stepper::Unilateral(s) => s.outputs_into(external, y),
        }
    }

    /// The outputs of `rows` now (see [`Simulator::selected_outputs_into`]).
    pub fn selected_outputs_into(&self, external: &Input, rows: &OutputRows, y: &mut [f64]) {
        match self {
            Stepper::Linear(s) => s.selected_outputs_into(external, rows, y),
            Stepper::Unilateral(s) => s.selected_outputs_into(external, rows, y),
        }
    }

    /// The inputs the outputs are computed from now, for [`Stepper::selected_output`] (see
    /// [`Simulator::output_inputs`]).
    pub fn output_inputs(&self, external: &Input) -> Input {
        match self {
            Stepper::Linear(s) => s.output_inputs(external),
            Stepper::Unilateral(s) => s.output_inputs(external),
        }
    }

    /// Row `k` of `rows` now, from `u` = [`Stepper::output_inputs`]: the value that
    /// [`Stepper::selected_outputs_into`] gives it, bit for bit, at the cost of one row (an
    /// FMU computes only the outputs that are read).
    pub fn selected_output(&self, rows: &OutputRows, k: usize, u: &Input) -> f64 {
        match self {
            Stepper::Linear(s) => rows.evaluate_row(k, s.state(), u),
            Stepper::Unilateral(s) => s
                .off_road_output(rows.channels()[k])
                .unwrap_or_else(|| rows.evaluate_row(k, s.state(), u)),
        }
    }
}
