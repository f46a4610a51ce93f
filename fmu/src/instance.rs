//! One FMU instance: the co-simulation state machine, the variables' values and the stepping,
//! in safe Rust. The C boundary (`fmi2.rs`) turns pointers into slices and calls these
//! methods; the physics is `agrivib_model`'s.
//!
//! Everything that an FMU state must restore is in [`InstanceData`]: a snapshot is a clone of
//! it (the model is shared through an `Arc`, the simulator's discretisation cache is a pure
//! cache), and the serialized form writes the same fields.

use crate::logging::{Category, Logger, Status};
use crate::variables::{calculated, Access, Calculated, Causality, Source, VariableTable};
use agrivib_model::response::natural_frequencies;
use agrivib_model::simulation::road_substep_travel;
use agrivib_model::simulation::OutputRows;
use agrivib_model::state_space::{Input, State, INPUT_COUNT, OUTPUT_COUNT};
use agrivib_model::{Model, Parameters, Stepper, PARAMETER_TABLE};
use std::path::PathBuf;
use std::sync::Arc;

/// A communication point matches the instance's time within this, relative to max(1 s, |t|):
/// importers send `start + n h`, which differs from the sum of the steps in the last bits
/// (1e-9 is 4.5 million ulps at 1 s; the state error it could admit is |ẋ|·1e-9 s).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// The most exact sub-steps one fmi2DoStep may take (`simulation::substep_count`: one per
/// 1/32 m of travel on the built-in road, one per eighth of a block edge over a block). One
/// sub-step costs about 2.5 µs (measured: 960 000 sub-steps in 2.4 s on a busy 2-core
/// machine), so this bounds a step to a few seconds of work: a longer step (a high speed with
/// a long communication step) is refused with the longest step that would be accepted,
/// rather than running for minutes where it cannot be cancelled.
pub const MAX_SUBSTEPS_PER_STEP: usize = 1_000_000;

/// The tolerance of a time comparison at `t`, s.
pub fn time_tolerance(t: f64) -> f64 {
    TIME_TOLERANCE * t.abs().max(1.0)
}

/// The states of the FMI 2.0 co-simulation state machine that this FMU can be in
/// (`fmi2DoStep` is synchronous and never discards: no stepInProgress, stepFailed,
/// stepCanceled; nothing here is fatal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    Terminated = 8,
    Error = 16,
}

impl Mode {
    pub fn from_code(code: u8) -> Option<Mode> {
        [
            Mode::Instantiated,
            Mode::InitializationMode,
            Mode::StepComplete,
            Mode::Terminated,
            Mode::Error,
        ]
        .into_iter()
        .find(|m| *m as u8 == code)
    }
}

/// Sets of modes in which a function may be called (bit masks of [`Mode`]).
pub mod allowed {
    use super::Mode::*;
    pub const ANY: u8 = Instantiated as u8
        | InitializationMode as u8
        | StepComplete as u8
        | Terminated as u8
        | Error as u8;
    pub const INSTANTIATED: u8 = Instantiated as u8;
    pub const INITIALIZATION: u8 = InitializationMode as u8;
    pub const STEP_COMPLETE: u8 = StepComplete as u8;
    /// getters: after instantiation, in every state (in error for diagnosis)
    pub const GET: u8 =
        InitializationMode as u8 | StepComplete as u8 | Terminated as u8 | Error as u8;
    /// setters and fmi2SetRealInputDerivatives (per-variable rules come on top)
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepComplete as u8;
    /// fmi2GetFMUstate: not in error (an erroneous state is not worth returning to)
    pub const GET_STATE: u8 =
        Instantiated as u8 | InitializationMode as u8 | StepComplete as u8 | Terminated as u8;
    /// fmi2GetStatus family
    pub const STATUS: u8 = StepComplete as u8 | Terminated as u8;
    /// fmi2CancelStep: only while a step is in progress, which never happens here
    pub const NONE: u8 = 0;
}

/// A running simulation after initialisation.
#[derive(Debug, Clone)]
pub struct Run {
    /// the linear or the unilateral stepper, as `tyre_contact` asks
    pub simulator: Stepper,
    /// the calculated parameters, in value-reference order
    pub calculated: Vec<f64>,
}

impl Run {
    /// A run of `model` from `state` at `time` (s since the start), with the contact that
    /// the state and the inputs give (unilateral tyres; an FMU state's bytes hold no contact
    /// configuration, and at the start a road input below a tyre's static deflection lifts
    /// it at once).
    pub fn resumed(model: Arc<Model>, state: State, time: f64, inputs: &Input) -> Run {
        let calculated = calculated_values(&model);
        let mut simulator = Stepper::new(model);
        simulator.resume(state, time, inputs);
        Run {
            simulator,
            calculated,
        }
    }
}

/// Everything an FMU state restores.
#[derive(Debug, Clone)]
pub struct InstanceData {
    pub mode: Mode,
    pub parameters: Parameters,
    /// from fmi2SetupExperiment, s
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// the external inputs at the current time
    pub inputs: Input,
    /// their first time derivatives (fmi2SetRealInputDerivatives), per second
    pub slopes: Input,
    /// the simulation, from fmi2ExitInitializationMode on
    pub run: Option<Run>,
}

impl InstanceData {
    pub fn new() -> Self {
        InstanceData {
            mode: Mode::Instantiated,
            parameters: Parameters::default(),
            start_time: 0.0,
            stop_time: None,
            inputs: Input::zeros(),
            slopes: Input::zeros(),
            run: None,
        }
    }

    /// The time of the instance (start time plus the simulated time), s.
    pub fn time(&self) -> f64 {
        match &self.run {
            Some(run) => self.start_time + run.simulator.time(),
            None => self.start_time,
        }
    }
}

impl Default for InstanceData {
    fn default() -> Self {
        Self::new()
    }
}

/// The calculated parameters of a model.
pub fn calculated_values(model: &Model) -> Vec<f64> {
    let p = model.parameters();
    let f_n = natural_frequencies(&model.space.vehicle);
    (0..crate::variables::CALCULATED_COUNT)
        .map(|k| match calculated(k) {
            Calculated::EngineFrequency => p.engine_frequency(),
            Calculated::MotorFrequency => p.motor_frequency(),
            Calculated::NaturalFrequency(i) => f_n[i],
            Calculated::StaticLoad(i) => model.space.vehicle.static_loads[i],
        })
        .collect()
}

/// Whether two parameter sets are the same bit for bit (so a model can be reused).
pub fn same_parameters(a: &Parameters, b: &Parameters) -> bool {
    (0..PARAMETER_TABLE.len()).all(|i| a.get_index(i).to_bits() == b.get_index(i).to_bits())
}

/// Why a call failed: the message for the log.
pub type CallError = String;

/// One instance of the FMU.
pub struct Instance {
    pub logger: Logger,
    pub table: VariableTable,
    pub guid: String,
    /// the resource folder from fmuResourceLocation (the FMU has no resources; kept for logs)
    pub resource_directory: Option<PathBuf>,
    pub data: InstanceData,
    /// a model built before initialisation ended (for getters in initialization mode), and
    /// the parameters it was built from
    pending_model: Option<(Parameters, Arc<Model>)>,
    /// The outputs at the current time and inputs, computed when read (an importer that
    /// reads 4 of the 45 pays for 4): `outputs[i]` is current while bit i of `outputs_known`
    /// is set. Every change of time, inputs, parameters or state clears the bits.
    outputs: Vec<f64>,
    outputs_known: u64,
    /// the inputs the outputs are computed from (the external inputs with the built-in
    /// sources at this time), once per change
    output_inputs: Option<Input>,
    /// every output's row of the running model (built once per model)
    output_rows: Option<(Arc<Model>, OutputRows)>,
}

/// A read of at least this many outputs not yet computed computes all of them at once.
const ALL_OUTPUTS_AT_ONCE: usize = 8;

// One bit per output in `outputs_known`.
const _: () = assert!(OUTPUT_COUNT <= 64);

impl Instance {
    pub fn new(logger: Logger, table: VariableTable, resource_directory: Option<PathBuf>) -> Self {
        let guid = table.guid();
        Instance {
            logger,
            table,
            guid,
            resource_directory,
            data: InstanceData::new(),
            pending_model: None,
            outputs: vec![0.0; OUTPUT_COUNT],
            outputs_known: 0,
            output_inputs: None,
            output_rows: None,
        }
    }

    pub fn log(&self, status: Status, category: Category, message: &str) {
        self.logger.log(status, category, message);
    }

    pub fn event(&self, message: &str) {
        self.logger.log(Status::Ok, Category::Events, message);
    }

    /// Replaces everything an FMU state holds (fmi2SetFMUstate, fmi2DeSerializeFMUstate).
    pub fn restore(&mut self, data: InstanceData) {
        self.data = data;
        self.forget_outputs();
    }

    /// The model of the current parameters: the running one, or one built on demand.
    pub(crate) fn model(&mut self) -> Result<Arc<Model>, CallError> {
        if let Some(run) = &self.data.run {
            return Ok(run.simulator.model().clone());
        }
        if let Some((p, model)) = &self.pending_model {
            if same_parameters(p, &self.data.parameters) {
                return Ok(model.clone());
            }
        }
        let model = Arc::new(Model::new(&self.data.parameters).map_err(|e| e.to_string())?);
        self.pending_model = Some((self.data.parameters, model.clone()));
        Ok(model)
    }

    /// A model for `parameters`, reusing the instance's when they are the same.
    pub fn model_for(&mut self, parameters: &Parameters) -> Result<Arc<Model>, CallError> {
        if let Some(run) = &self.data.run {
            if same_parameters(run.simulator.model().parameters(), parameters) {
                return Ok(run.simulator.model().clone());
            }
        }
        if let Some((p, model)) = &self.pending_model {
            if same_parameters(p, parameters) {
                return Ok(model.clone());
            }
        }
        Ok(Arc::new(Model::new(parameters).map_err(|e| e.to_string())?))
    }

    // ---- lifecycle -------------------------------------------------------------------

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        if !start.is_finite() {
            return Err(format!("startTime = {start} is not finite"));
        }
        if let Some(stop) = stop {
            if !stop.is_finite() || stop < start {
                return Err(format!(
                    "stopTime = {stop} must be finite and >= startTime = {start}"
                ));
            }
        }
        self.data.start_time = start;
        self.data.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) {
        self.data.mode = Mode::InitializationMode;
        self.event("entered initialization mode");
    }

    /// Builds the model (which validates the parameters) and starts the simulation at rest.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        let model = self.model()?;
        self.pending_model = None;
        // At rest in static equilibrium, with the contact the inputs set during
        // initialisation give.
        self.data.run = Some(Run::resumed(model, State::zeros(), 0.0, &self.data.inputs));
        self.data.mode = Mode::StepComplete;
        self.forget_outputs();
        self.event(&format!(
            "initialised: start time {} s{}",
            self.data.start_time,
            self.data
                .stop_time
                .map(|s| format!(", stop time {s} s"))
                .unwrap_or_default()
        ));
        Ok(())
    }

    pub fn terminate(&mut self) {
        self.data.mode = Mode::Terminated;
        self.event("terminated");
    }

    /// Back to the state after fmi2Instantiate (the logging settings are kept).
    pub fn reset(&mut self) {
        self.data = InstanceData::new();
        self.pending_model = None;
        self.forget_outputs();
        self.event("reset to the instantiated state");
    }

    // ---- values ----------------------------------------------------------------------

    pub(crate) fn lookup(
        &self,
        vr: u32,
        access: Access,
    ) -> Result<&crate::variables::Variable, CallError> {
        let v = self
            .table
            .get(vr)
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        if v.kind.access() != access {
            return Err(format!(
                "variable `{}` (value reference {vr}) is not of type {}",
                v.name,
                access.name()
            ));
        }
        Ok(v)
    }

    /// Checks that `vr(k)` for k in 0..n is a variable of the family `access` (and, when
    /// `setting`, one that may be set now), reading each reference once, in order, and
    /// stopping at the first bad one: nothing is allocated and no value is read, so a count
    /// larger than the caller's arrays is refused at its first bad reference. Returns whether
    /// an output is among them.
    fn check_references(
        &self,
        n: usize,
        vr: &impl Fn(usize) -> u32,
        access: Access,
        setting: bool,
    ) -> Result<bool, CallError> {
        let mut any_output = false;
        for k in 0..n {
            let v = self.lookup(vr(k), access)?;
            any_output |= matches!(v.source, Source::Output(_));
            if setting {
                match v.causality {
                    Causality::Input => {}
                    Causality::Parameter if self.data.mode == Mode::StepComplete => {
                        return Err(format!(
                            "parameter `{}` is fixed: it can be set only before \
                             fmi2ExitInitializationMode",
                            v.name
                        ));
                    }
                    Causality::Parameter => {}
                    _ => {
                        return Err(format!(
                            "variable `{}` has causality {} and cannot be set",
                            v.name,
                            v.causality.name()
                        ))
                    }
                }
            }
        }
        Ok(any_output)
    }

    /// Values of the variables `vrs` (all of the family `access`), as f64.
    pub fn get(&mut self, vrs: &[u32], access: Access, out: &mut [f64]) -> Result<(), CallError> {
        self.get_with(vrs.len(), |k| vrs[k], access, |k, v| out[k] = v)
    }

    /// Values of the variables `vr(k)`, k in 0..n, handed to `write(k, value)`: every reference
    /// is checked before the first value is written.
    pub fn get_with(
        &mut self,
        n: usize,
        vr: impl Fn(usize) -> u32,
        access: Access,
        mut write: impl FnMut(usize, f64),
    ) -> Result<(), CallError> {
        if self.check_references(n, &vr, access, false)? {
            let unknown = (0..n)
                .filter(|&k| {
                    matches!(self.lookup(vr(k), access).map(|v| v.source),
                        Ok(Source::Output(i)) if self.outputs_known & (1 << i) == 0)
                })
                .count();
            if unknown >= ALL_OUTPUTS_AT_ONCE {
                self.all_outputs()?;
            }
            // An output asked for that is not finite (an input so large that the response
            // overflows) is an error that names it, before any value is written.
            for k in 0..n {
                if let Source::Output(i) = self.lookup(vr(k), access)?.source {
                    self.current_output(i)?;
                    self.check_output_finite(i)?;
                }
            }
        }
        let mut before_run: Option<Vec<f64>> = None;
        for k in 0..n {
            let source = self.lookup(vr(k), access)?.source;
            let value = match source {
                Source::Parameter(i) => self.data.parameters.get_index(i),
                Source::Input(i) => self.data.inputs[i],
                Source::Calculated(i) => match &self.data.run {
                    Some(run) => run.calculated[i],
                    None => {
                        if before_run.is_none() {
                            before_run = Some(calculated_values(&*self.model()?));
                        }
                        before_run.as_ref().expect("computed above")[i]
                    }
                },
                Source::Output(i) => self.outputs[i],
            };
            write(k, value);
        }
        Ok(())
    }

    /// The time, the inputs, the parameters or the state changed: no output is current.
    fn forget_outputs(&mut self) {
        self.outputs_known = 0;
        self.output_inputs = None;
    }

    /// Makes every output current: one product of all the rows, cheaper than row by row
    /// when many are read (the same values, bit for bit: `selected_output` is the same sum).
    fn all_outputs(&mut self) -> Result<(), CallError> {
        if let Some(run) = &self.data.run {
            run.simulator
                .outputs_into(&self.data.inputs, &mut self.outputs);
            self.outputs_known = u64::MAX;
            Ok(())
        } else {
            self.current_output(0)
        }
    }

    /// Makes output `i` current at the current time with the current inputs (direct
    /// feedthrough: a set input shows at once), computing it once per change.
    fn current_output(&mut self, i: usize) -> Result<(), CallError> {
        if self.outputs_known & (1 << i) != 0 {
            return Ok(());
        }
        let Some(run) = &self.data.run else {
            // before initialisation ends: all of them at rest at the start time (rarely read)
            let simulator = Stepper::new(self.model()?);
            simulator.outputs_into(&self.data.inputs, &mut self.outputs);
            self.outputs_known = u64::MAX;
            return Ok(());
        };
        let model = run.simulator.model();
        if !matches!(&self.output_rows, Some((m, _)) if Arc::ptr_eq(m, model)) {
            let all: Vec<usize> = (0..OUTPUT_COUNT).collect();
            self.output_rows = Some((model.clone(), OutputRows::new(&model.space, &all)));
        }
        let u = *self
            .output_inputs
            .get_or_insert_with(|| run.simulator.output_inputs(&self.data.inputs));
        let (_, rows) = self.output_rows.as_ref().expect("built above");
        self.outputs[i] = run.simulator.selected_output(rows, i, &u);
        self.outputs_known |= 1 << i;
        Ok(())
    }

    /// Fails naming output `r` when its current value is not finite.
    fn check_output_finite(&self, r: usize) -> Result<(), CallError> {
        if self.outputs[r].is_finite() {
            return Ok(());
        }
        let name = self
            .table
            .variables
            .iter()
            .find(|v| v.source == Source::Output(r))
            .map_or("?", |v| v.name.as_str());
        Err(format!(
            "output `{name}` = {} is not finite at t = {} s: the inputs or the state \
             overflow the model's range",
            self.outputs[r],
            self.data.time()
        ))
    }

    /// Fails naming the first output that is not finite, when the state is not (a step
    /// whose state overflowed); with a finite state the outputs are computed when read, and
    /// one that overflows is named then.
    fn check_state_finite(&mut self) -> Result<(), CallError> {
        let finite = self
            .data
            .run
            .as_ref()
            .is_none_or(|run| run.simulator.state().iter().all(|x| x.is_finite()));
        if finite {
            return Ok(());
        }
        for r in 0..OUTPUT_COUNT {
            self.current_output(r)?;
            self.check_output_finite(r)?;
        }
        Err(format!(
            "the state is not finite at t = {} s: the inputs overflow the model's range",
            self.data.time()
        ))
    }

    /// Sets the variables `vrs` to `values`: all or nothing. Parameters (before the end of
    /// initialisation) are checked against their own rule at once; the rules between
    /// parameters are checked at fmi2ExitInitializationMode.
    pub fn set(&mut self, vrs: &[u32], access: Access, values: &[f64]) -> Result<(), CallError> {
        let n = vrs.len().min(values.len());
        self.set_with(n, |k| vrs[k], access, |k| values[k])
    }

    /// Sets the variables `vr(k)` to `value(k)`, k in 0..n: every reference (and whether it
    /// may be set now) is checked before the first value is read; then the values are
    /// checked and applied, all or nothing (the staging copies are of fixed size).
    pub fn set_with(
        &mut self,
        n: usize,
        vr: impl Fn(usize) -> u32,
        access: Access,
        value: impl Fn(usize) -> f64,
    ) -> Result<(), CallError> {
        self.check_references(n, &vr, access, true)?;
        let mut inputs = self.data.inputs;
        let mut parameters: Option<Parameters> = None;
        for k in 0..n {
            let v = self.lookup(vr(k), access)?;
            let value = value(k);
            match v.source {
                Source::Input(i) => {
                    if !value.is_finite() {
                        return Err(format!("input `{}` = {value} is not finite", v.name));
                    }
                    inputs[i] = value;
                }
                Source::Parameter(_) => {
                    parameters
                        .get_or_insert(self.data.parameters)
                        .set(&v.name, value)
                        .map_err(|e| e.to_string())?;
                }
                _ => return Err(format!("variable `{}` cannot be set", v.name)),
            }
        }
        self.data.inputs = inputs;
        if let Some(p) = parameters {
            self.data.parameters = p;
        }
        self.forget_outputs();
        Ok(())
    }

    /// fmi2SetRealInputDerivatives: first derivatives of inputs, per second. Like the values,
    /// they hold until they are set again (FMI 2.0: "the same restrictions as fmi2SetReal";
    /// set "with respect to the beginning of a communication step").
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), CallError> {
        let n = vrs.len().min(orders.len()).min(values.len());
        self.set_input_derivatives_with(n, |k| vrs[k], |k| orders[k], |k| values[k])
    }

    /// As [`Self::set_input_derivatives`] for `vr(k)`, `order(k)`, `value(k)`, k in 0..n:
    /// every reference is checked (a Real input) before the first order or value is read.
    pub fn set_input_derivatives_with(
        &mut self,
        n: usize,
        vr: impl Fn(usize) -> u32,
        order: impl Fn(usize) -> i32,
        value: impl Fn(usize) -> f64,
    ) -> Result<(), CallError> {
        for k in 0..n {
            let v = self.lookup(vr(k), Access::Real)?;
            if !matches!(v.source, Source::Input(_)) {
                return Err(format!(
                    "variable `{}` is not an input: it has no input derivative",
                    v.name
                ));
            }
        }
        let mut slopes = self.data.slopes;
        for k in 0..n {
            let v = self.lookup(vr(k), Access::Real)?;
            let Source::Input(i) = v.source else {
                return Err(format!("variable `{}` is not an input", v.name));
            };
            let (order, value) = (order(k), value(k));
            if order != 1 {
                return Err(format!(
                    "derivative order {order} of input `{}`: only order 1 is supported",
                    v.name
                ));
            }
            if !value.is_finite() {
                return Err(format!(
                    "derivative of input `{}` = {value} is not finite",
                    v.name
                ));
            }
            slopes[i] = value;
        }
        self.data.slopes = slopes;
        Ok(())
    }

    // ---- stepping --------------------------------------------------------------------

    /// fmi2DoStep: from `point` (the instance's time within [`time_tolerance`]) over `h` > 0,
    /// with the inputs varying as `inputs + slopes τ`.
    pub fn do_step(&mut self, point: f64, h: f64) -> Result<(), CallError> {
        let now = self.data.time();
        if !point.is_finite() || (point - now).abs() > time_tolerance(now) {
            return Err(format!(
                "currentCommunicationPoint = {point} s is not the instance's time {now} s \
                 (tolerance {:e} s)",
                time_tolerance(now)
            ));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!(
                "communicationStepSize = {h} s must be finite and > 0"
            ));
        }
        if let Some(stop) = self.data.stop_time {
            if point + h > stop + time_tolerance(stop) {
                return Err(format!(
                    "a step from {point} s over {h} s ends past the stop time {stop} s"
                ));
            }
        }
        // The inputs at the end of the step, where the outputs will be read: finite or refused.
        let mut inputs_after = self.data.inputs;
        for i in 0..INPUT_COUNT {
            if self.data.slopes[i] != 0.0 {
                inputs_after[i] += self.data.slopes[i] * h;
                if !inputs_after[i].is_finite() {
                    return Err(format!(
                        "input `{}` = {} with derivative {} /s would reach {} at the end of a \
                         step of {h} s",
                        self.input_name(i),
                        self.data.inputs[i],
                        self.data.slopes[i],
                        inputs_after[i]
                    ));
                }
            }
        }
        let start = self.data.start_time;
        let run = self
            .data
            .run
            .as_mut()
            .ok_or("no simulation in step-complete mode")?;
        let substeps = run.simulator.model().substeps(h);
        if substeps > MAX_SUBSTEPS_PER_STEP {
            let p = run.simulator.model().parameters();
            let longest = h * MAX_SUBSTEPS_PER_STEP as f64 / substeps as f64;
            return Err(format!(
                "a step of {h} s at speed {} m/s takes {substeps} exact sub-steps on the built-in \
                 road (one per {} m of travel), more than the limit of {MAX_SUBSTEPS_PER_STEP} \
                 per fmi2DoStep: take communication steps of at most {longest:.6e} s",
                p.speed,
                road_substep_travel(p).unwrap_or(f64::INFINITY)
            ));
        }
        let (state_before, time_before) = (*run.simulator.state(), run.simulator.time());
        let contact_before = run.simulator.contact();
        // Take the importer's time, so that rounding in the sum of steps never accumulates.
        if point != now {
            run.simulator.restore(state_before, point - start);
        }
        run.simulator
            .step(h, &self.data.inputs, &self.data.slopes)
            .map_err(|e| format!("step from {point} s over {h} s refused: {e}"))?;
        let inputs_before = self.data.inputs;
        // The inputs follow their ramps to the new communication point.
        self.data.inputs = inputs_after;
        self.forget_outputs();
        let checked = self.check_state_finite();
        if let Err(e) = checked {
            // Leave the instance where the step started, for diagnosis.
            self.data.inputs = inputs_before;
            if let Some(run) = self.data.run.as_mut() {
                run.simulator.restore(state_before, time_before);
                run.simulator.set_contact(contact_before);
            }
            self.forget_outputs();
            return Err(format!("step from {point} s over {h} s refused: {e}"));
        }
        Ok(())
    }

    /// The name of input `i` (its position in `u`).
    fn input_name(&self, i: usize) -> &str {
        self.table
            .variables
            .iter()
            .find(|v| v.source == Source::Input(i))
            .map_or("?", |v| v.name.as_str())
    }
}
