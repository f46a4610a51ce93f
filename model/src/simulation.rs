//! Time stepping of the model with its built-in sources: the one stepper that the FMU, the
//! server and the CLI share, so that the same parameters and seed give the same numbers
//! everywhere.
//!
//! Within a step the built-in engine and motor forces are integrated exactly (harmonic
//! generator states, see [`crate::exact`]). The built-in road is not a finite sum one can
//! generate that way, so the step is cut into sub-steps no longer than [`ROAD_SUBSTEP_LENGTH`]
//! of road travel (and an eighth of a block edge), over which the road displacement and
//! velocity vary linearly between their exact values (first-order hold, integrated exactly).

use crate::exact::{sin_cos, DiscretisationCache, HarmonicInputs, HarmonicSources, Harmonics};
use crate::parameters::{ParameterError, Parameters};
use crate::road::{RandomRoad, Road, RoadProfileKey};
use crate::state_space::{
    Input, State, StateSpace, ENGINE_FORCE, INPUT_COUNT, MOTOR_FORCE, OUTPUT_COUNT,
    ROAD_DISPLACEMENT, ROAD_VELOCITY, STATE_COUNT, TYRE_TOTAL_OUTPUT,
};
use crate::vehicle::WHEEL_COUNT;
use std::f64::consts::PI;
use std::sync::Arc;

#[path = "simulation_run.rs"]
mod sampled;
pub use sampled::{run, run_observed, TimeSeries, PROGRESS_EVERY_SUBSTEPS};

/// Longest road travel per sub-step, m: the road grid step, so the hold interpolates between
/// points no further apart than the profile is resolved.
pub const ROAD_SUBSTEP_LENGTH: f64 = crate::road::ROAD_GRID_STEP;
/// Sub-steps per block edge at least, so that a raised-cosine edge is followed closely.
pub const SUBSTEPS_PER_BLOCK_EDGE: f64 = 8.0;
/// Longest allowed step, s (the numerical contract's upper end is 10 s; beyond it sub-step
/// counts and exponentials of very stiff blocks are not worth supporting).
pub const MAX_STEP: f64 = 1000.0;

/// Longest road travel per sub-step for a parameter set, m (`None` when no road is on): the
/// road grid step, and an eighth of a block edge while a block is on.
pub fn road_substep_travel(p: &Parameters) -> Option<f64> {
    if !p.road_is_on() {
        return None;
    }
    let mut travel = ROAD_SUBSTEP_LENGTH;
    if p.block_1_height != 0.0 || p.block_2_height != 0.0 {
        travel = travel.min(p.block_edge / SUBSTEPS_PER_BLOCK_EDGE);
    }
    Some(travel)
}

/// Number of exact sub-steps a step of length h is cut into (1 without a road).
pub fn substep_count(p: &Parameters, h: f64) -> usize {
    match road_substep_travel(p) {
        Some(travel) => (h * p.speed / travel).ceil().max(1.0) as usize,
        None => 1,
    }
}

/// Everything fixed for a run: the state-space model, the built-in sources, the road.
#[derive(Debug)]
pub struct Model {
    pub space: StateSpace,
    pub sources: HarmonicSources,
    pub road: Option<Road>,
}

impl Model {
    /// Builds the model of a parameter set; refuses an invalid one.
    pub fn new(p: &Parameters) -> Result<Model, ParameterError> {
        Model::with_road_profile(p, |key| Arc::new(key.build()))
    }

    /// [`Model::new`] with the random road profile from `profile(key)` (a cache's; see
    /// [`Road::with_random`]), called only when the parameters are valid and the grade is not
    /// none.
    pub fn with_road_profile(
        p: &Parameters,
        profile: impl FnOnce(&RoadProfileKey) -> Arc<RandomRoad>,
    ) -> Result<Model, ParameterError> {
        let space = StateSpace::new(p)?;
        let mut to_inputs = HarmonicInputs::zeros();
        if p.engine_excitation != 0.0 {
            // F sin(ωt + φ) = F cos φ · sin ωt + F sin φ · cos ωt
            to_inputs[(ENGINE_FORCE, 0)] = p.engine_force * p.engine_phase.cos();
            to_inputs[(ENGINE_FORCE, 1)] = p.engine_force * p.engine_phase.sin();
        }
        if p.motor_excitation != 0.0 {
            for i in 1..=WHEEL_COUNT {
                to_inputs[(MOTOR_FORCE + i - 1, 2)] = p.motor_force * p.motor_phase(i).cos();
                to_inputs[(MOTOR_FORCE + i - 1, 3)] = p.motor_force * p.motor_phase(i).sin();
            }
        }
        let sources = HarmonicSources {
            engine_omega: 2.0 * PI * p.engine_frequency(),
            motor_omega: 2.0 * PI * p.motor_frequency(),
            to_inputs,
        };
        let road = Road::with_random(p, profile);
        Ok(Model {
            space,
            sources,
            road,
        })
    }

    pub fn parameters(&self) -> &Parameters {
        &self.space.vehicle.parameters
    }

    /// The built-in sources' inputs (road and forces) at time `t` since the start.
    pub fn source_inputs(&self, t: f64) -> Input {
        let mut u = self.sources.inputs_at(t);
        if let Some(road) = &self.road {
            let (q, qd) = road.wheel_inputs(t);
            for i in 0..WHEEL_COUNT {
                u[ROAD_DISPLACEMENT + i] = q[i];
                u[ROAD_VELOCITY + i] = qd[i];
            }
        }
        u
    }

    /// Number of sub-steps a step of length h is cut into.
    pub fn substeps(&self, h: f64) -> usize {
        substep_count(self.parameters(), h)
    }
}

/// Why a step was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("step length {0} s must be finite and in (0, {MAX_STEP}]")]
    BadStep(f64),
    #[error("input {index} = {value} is not finite")]
    BadInput { index: usize, value: f64 },
}

/// The built-in sources at one time: the generator states of the tones that are on (the
/// others 0: their input columns are 0) and the road under each wheel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SourcesAt {
    /// time since the start, s (NaN: nothing held)
    pub(crate) time: f64,
    pub(crate) harmonics: Harmonics,
    /// road displacement under each wheel, m
    pub(crate) road: [f64; WHEEL_COUNT],
    /// road vertical velocity under each wheel, m/s
    pub(crate) road_velocity: [f64; WHEEL_COUNT],
}

impl SourcesAt {
    pub(crate) const NONE: SourcesAt = SourcesAt {
        time: f64::NAN,
        harmonics: Harmonics::new(0.0, 0.0, 0.0, 0.0),
        road: [0.0; WHEEL_COUNT],
        road_velocity: [0.0; WHEEL_COUNT],
    };

    /// The road as inputs (0 but at the road's places).
    pub(crate) fn road_inputs(&self) -> Input {
        let mut u = Input::zeros();
        for i in 0..WHEEL_COUNT {
            u[ROAD_DISPLACEMENT + i] = self.road[i];
            u[ROAD_VELOCITY + i] = self.road_velocity[i];
        }
        u
    }
}

/// A running simulation: the model, the state and the time since the start.
///
/// Each step evaluates the road and the tones once per sub-step boundary and keeps the values
/// at its end for the next step and for the outputs, so a run of steps evaluates the sources
/// once a sample; the step's products are one pass over the columns of `[Φ G Γ0 Γ1]`
/// ([`crate::exact::accumulate_columns`]).
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Arc<Model>,
    state: State,
    time: f64,
    cache: DiscretisationCache,
    /// whether the engine tone and the motor tone reach any input
    tones_on: [bool; 2],
    /// two slots of sources: `sources[current]` at the end of the last step, the other
    /// filled by the next (no copies)
    sources: [SourcesAt; 2],
    current: usize,
    /// the last step length, s, and its sub-step count
    substeps: (f64, usize),
}

impl Simulator {
    /// At rest in static equilibrium at time 0.
    pub fn new(model: Arc<Model>) -> Self {
        Simulator {
            tones_on: tones_on(&model),
            model,
            state: State::zeros(),
            time: 0.0,
            cache: DiscretisationCache::default(),
            sources: [SourcesAt::NONE; 2],
            current: 0,
            substeps: (f64::NAN, 1),
        }
    }

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// Time since the start, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Restores a state and time (rollback).
    pub fn restore(&mut self, state: State, time: f64) {
        self.state = state;
        self.time = time;
    }

    /// The sources now, from the last step's end when it is now.
    fn sources_now(&self) -> SourcesAt {
        let mut at = self.sources[self.current];
        if at.time != self.time {
            fill_sources(&self.model, self.tones_on, self.time, &mut at);
        }
        at
    }

    /// Advances by `h` with external inputs `external + τ slope` over the step (τ from its
    /// start; `slope` zero for a held input), added to the built-in sources.
    pub fn step(&mut self, h: f64, external: &Input, slope: &Input) -> Result<(), StepError> {
        if !(h > 0.0 && h <= MAX_STEP) {
            return Err(StepError::BadStep(h));
        }
        if !all_finite(external.as_slice()) || !all_finite(slope.as_slice()) {
            for (index, &value) in external.iter().chain(slope.iter()).enumerate() {
                if !value.is_finite() {
                    return Err(StepError::BadInput {
                        index: index % external.len(),
                        value,
                    });
                }
            }
        }
        let n = substep_count_kept(&self.model, &mut self.substeps, h);
        let dt = h / n as f64;
        let per_dt = 1.0 / dt;
        let start = self.time;
        if self.sources[self.current].time != start {
            fill_sources(
                &self.model,
                self.tones_on,
                start,
                &mut self.sources[self.current],
            );
        }
        for k in 0..n {
            let ta = start + k as f64 * dt;
            let tb = start + (k + 1) as f64 * dt;
            let (a, b) = (self.current, 1 - self.current);
            fill_sources(&self.model, self.tones_on, tb, &mut self.sources[b]);
            let (at, next) = (&self.sources[a], &self.sources[b]);
            let (u0, du) = substep_inputs(
                external,
                slope,
                ta - start,
                self.model.road.is_some().then_some((at, next, per_dt)),
            );
            let model = &self.model;
            let d = self
                .cache
                .get_ref(&model.space.a, &model.space.b, &model.sources, dt);
            d.step_fused_in_place(&mut self.state, &at.harmonics, &u0, &du);
            self.current = b;
        }
        self.time = start + h;
        Ok(())
    }

    /// The inputs now: `external` plus the built-in sources.
    fn inputs_now(&self, external: &Input) -> Input {
        let at = self.sources_now();
        external + (self.model.sources.to_inputs * at.harmonics + at.road_inputs())
    }

    /// All outputs now, with the external inputs `external` (the values held over the step
    /// just finished, or newly set) added to the built-in sources at this time.
    pub fn outputs(&self, external: &Input) -> Vec<f64> {
        let mut y = vec![0.0; OUTPUT_COUNT];
        self.outputs_into(external, &mut y);
        y
    }

    /// All outputs now (as [`Simulator::outputs`]), written into `y` (length
    /// [`OUTPUT_COUNT`]).
    pub fn outputs_into(&self, external: &Input, y: &mut [f64]) {
        let u = self.inputs_now(external);
        self.model.space.outputs_into(&self.state, &u, y);
    }

    /// The outputs of `rows` now, written into `y` (one value a row, in the rows' order):
    /// the same values as [`Simulator::outputs_into`] at those indices, at the cost of the
    /// rows asked for.
    pub fn selected_outputs_into(&self, external: &Input, rows: &OutputRows, y: &mut [f64]) {
        let u = self.inputs_now(external);
        rows.evaluate_into(&self.state, &u, y);
    }

    /// The inputs the outputs are computed from now: `external` plus the built-in sources at
    /// this time (for [`OutputRows::evaluate_row`], one output at a time).
    pub fn output_inputs(&self, external: &Input) -> Input {
        self.inputs_now(external)
    }

    /// Discretisations held in the cache (for tests of the cache).
    pub fn cached_step_lengths(&self) -> usize {
        self.cache.len()
    }
}

/// A sub-step's inputs as the exact step holds them, `τ` s after the step's start:
/// `u0 = external + slope τ + road(ta)` and `du = slope + (road(tb) − road(ta)) / dt`, the road
/// (when there is one) given by its values at the sub-step's ends and `1 / dt`.
#[inline]
pub(crate) fn substep_inputs(
    external: &Input,
    slope: &Input,
    tau: f64,
    road: Option<(&SourcesAt, &SourcesAt, f64)>,
) -> ([f64; INPUT_COUNT], [f64; INPUT_COUNT]) {
    let mut u0 = [0.0; INPUT_COUNT];
    let mut du = [0.0; INPUT_COUNT];
    for i in 0..INPUT_COUNT {
        u0[i] = external[i] + slope[i] * tau;
        du[i] = slope[i];
    }
    if let Some((at, next, per_dt)) = road {
        for i in 0..WHEEL_COUNT {
            let (d, v) = (ROAD_DISPLACEMENT + i, ROAD_VELOCITY + i);
            u0[d] += at.road[i];
            u0[v] += at.road_velocity[i];
            du[d] += (next.road[i] - at.road[i]) * per_dt;
            du[v] += (next.road_velocity[i] - at.road_velocity[i]) * per_dt;
        }
    }
    (u0, du)
}

/// The sub-step count of step length `h` (`Model::substeps`), kept in `kept` with its length
/// for the next step of the same length: it needs a division and a ceil.
#[inline]
pub(crate) fn substep_count_kept(model: &Model, kept: &mut (f64, usize), h: f64) -> usize {
    if h != kept.0 {
        *kept = (h, model.substeps(h));
    }
    kept.1
}

/// Whether the engine tone and the motor tone reach any input (their columns of the sources'
/// input matrix are not all 0).
pub(crate) fn tones_on(model: &Model) -> [bool; 2] {
    let s = &model.sources.to_inputs;
    let on = |j: usize| {
        s.column(j)
            .iter()
            .chain(s.column(j + 1).iter())
            .any(|v| *v != 0.0)
    };
    [on(0), on(2)]
}

/// Writes the sources at time `t` into `at`: the same values as `Model::source_inputs` (the
/// tones `exact::sin_cos(ω t)` of those on, the road `Road::wheel_inputs(t)`).
#[inline]
pub(crate) fn fill_sources(model: &Model, tones_on: [bool; 2], t: f64, at: &mut SourcesAt) {
    let sources = &model.sources;
    at.time = t;
    if tones_on[0] {
        (at.harmonics[0], at.harmonics[1]) = sin_cos(sources.engine_omega * t);
    }
    if tones_on[1] {
        (at.harmonics[2], at.harmonics[3]) = sin_cos(sources.motor_omega * t);
    }
    if let Some(road) = &model.road {
        (at.road, at.road_velocity) = road.wheel_inputs(t);
    }
}

/// Whether every value is finite, without a branch a value: a value is NaN or infinite when
/// its exponent bits are all ones, and then adding one to the exponent carries into the sign
/// bit.
#[inline]
pub(crate) fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let carries = values
        .iter()
        .fold(0u64, |acc, v| acc | ((v.to_bits() & EXPONENT) + (1 << 52)));
    carries >> 63 == 0
}

/// Some rows of the output equation `y = C x + D u`, so that a run computes only the outputs
/// it records. Row k gives the same value as `StateSpace::outputs_into` at `channels[k]`:
/// `Σ_j C_ij x_j` and `Σ_j D_ij u_j` are summed in the same order (j ascending), then added
/// (and the static load added to a total tyre load). The coefficients are held a column at a
/// time, the rows side by side, so that the rows' sums advance together (vector lanes across
/// the rows, each row's sum still in the order of j); a column that is 0 in every row is left
/// out (its terms are ±0 and change no sum but the sign of a zero).
#[derive(Debug, Clone)]
pub struct OutputRows {
    channels: Vec<usize>,
    /// (j, C's column j over the rows) of the columns not all 0
    state_columns: Vec<(usize, Vec<f64>)>,
    /// (j, D's column j over the rows) of the columns not all 0
    input_columns: Vec<(usize, Vec<f64>)>,
    /// (row, constant part) of the rows with one (the total tyre loads)
    static_parts: Vec<(usize, f64)>,
}

impl OutputRows {
    /// The rows of the outputs `channels` (indices of [`crate::state_space::output_table`]).
    ///
    /// # Panics
    /// If a channel is not below [`OUTPUT_COUNT`].
    pub fn new(space: &StateSpace, channels: &[usize]) -> Self {
        for &c in channels {
            assert!(
                c < OUTPUT_COUNT,
                "output index {c} is not below {OUTPUT_COUNT}"
            );
        }
        let columns = |count: usize, m: &dyn Fn(usize, usize) -> f64| -> Vec<(usize, Vec<f64>)> {
            (0..count)
                .map(|j| (j, channels.iter().map(|&c| m(c, j)).collect::<Vec<f64>>()))
                .filter(|(_, column)| column.iter().any(|&v| v != 0.0))
                .collect()
        };
        OutputRows {
            channels: channels.to_vec(),
            state_columns: columns(STATE_COUNT, &|c, j| space.c[(c, j)]),
            input_columns: columns(INPUT_COUNT, &|c, j| space.d[(c, j)]),
            static_parts: channels
                .iter()
                .enumerate()
                .filter(|(_, &c)| c >= TYRE_TOTAL_OUTPUT)
                .map(|(k, &c)| (k, space.static_output(c)))
                .collect(),
        }
    }

    /// The output indices, in the rows' order.
    pub fn channels(&self) -> &[usize] {
        &self.channels
    }

    pub fn len(&self) -> usize {
        self.channels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// `y[k] = C[channels[k]] x + D[channels[k]] u`.
    #[inline]
    pub fn evaluate_into(&self, x: &State, u: &Input, y: &mut [f64]) {
        let rows = self.channels.len();
        let mut from_state = [0.0; OUTPUT_COUNT];
        let mut from_inputs = [0.0; OUTPUT_COUNT];
        // At most OUTPUT_COUNT rows unless a channel is asked twice: then by parts.
        for start in (0..rows).step_by(OUTPUT_COUNT) {
            let part = start..rows.min(start + OUTPUT_COUNT);
            let (fs, fi) = (
                &mut from_state[..part.len()],
                &mut from_inputs[..part.len()],
            );
            fs.fill(0.0);
            fi.fill(0.0);
            for (j, column) in &self.state_columns {
                let v = x[*j];
                for (s, c) in fs.iter_mut().zip(&column[part.clone()]) {
                    *s += c * v;
                }
            }
            for (j, column) in &self.input_columns {
                let v = u[*j];
                for (s, d) in fi.iter_mut().zip(&column[part.clone()]) {
                    *s += d * v;
                }
            }
            for ((y, s), i) in y[part].iter_mut().zip(fs.iter()).zip(fi.iter()) {
                *y = s + i;
            }
        }
        for &(k, part) in &self.static_parts {
            y[k] += part;
        }
    }

    /// Row `k` alone: `y[k]` of [`OutputRows::evaluate_into`], bit for bit (the same sums in
    /// the same order), at the cost of one row.
    #[inline]
    pub fn evaluate_row(&self, k: usize, x: &State, u: &Input) -> f64 {
        let mut from_state = 0.0;
        for (j, column) in &self.state_columns {
            from_state += column[k] * x[*j];
        }
        let mut from_inputs = 0.0;
        for (j, column) in &self.input_columns {
            from_inputs += column[k] * u[*j];
        }
        let mut y = from_state + from_inputs;
        if let Some(&(_, part)) = self.static_parts.iter().find(|&&(j, _)| j == k) {
            y += part;
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lift_off::LiftOffTally;
    use crate::response::FrequencyResponse;
    use crate::state_space::{output_index, ENGINE_FORCE};
    use crate::vehicle::DOF_COUNT;

    fn model(p: Parameters) -> Arc<Model> {
        Arc::new(Model::new(&p).unwrap())
    }

    fn relative(a: &State, b: &State) -> f64 {
        (a - b).amax() / b.amax()
    }

    fn some_input() -> Input {
        Input::from_fn(|i, _| match i {
            0..=5 => 0.01 * (i as f64 + 1.0),
            6..=11 => 0.02 * (i as f64 - 8.0),
            12..=18 => 500.0 * (i as f64 - 14.0),
            // the coupling ports (F_cab, F_hitch) off: these tests are of the paper's inputs
            _ => 0.0,
        })
    }

    #[test]
    fn one_long_step_equals_many_short_ones() {
        // MODEL.md: any h gives the exact solution; 1 × 2 s against 2000 × 1 ms, with a held
        // input, a ramp and both built-in tones on. 1e-9 relative is the bound; the
        // two paths differ only by rounding in 2000 products.
        let p = Parameters {
            engine_excitation: 1.0,
            motor_excitation: 1.0,
            ..Default::default()
        };
        let m = model(p);
        let u = some_input();
        let slope = u * 0.3;
        let mut long = Simulator::new(m.clone());
        long.step(2.0, &u, &slope).unwrap();
        let mut short = Simulator::new(m);
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            short.step(1e-3, &(u + slope * t), &slope).unwrap();
        }
        assert!(
            relative(long.state(), short.state()) < 1e-9,
            "{}",
            relative(long.state(), short.state())
        );
    }

    #[test]
    fn any_step_length_is_stable_and_reaches_the_static_solution() {
        let m = model(Parameters::default());
        let u = some_input();
        let v = &m.space.vehicle;
        let q = u.fixed_rows::<6>(ROAD_DISPLACEMENT).into_owned();
        let fd = u.fixed_rows::<6>(MOTOR_FORCE).into_owned();
        let rhs = v.road_stiffness * q + v.motor_input * fd + v.engine_input * u[ENGINE_FORCE];
        let y_static = v.stiffness.lu().solve(&rhs).unwrap();
        for h in [1e-6_f64, 1e-3, 0.1, 1.0, 10.0] {
            let mut sim = Simulator::new(m.clone());
            let mut u_held = u;
            // road velocity zero: a static input
            for i in 0..6 {
                u_held[ROAD_VELOCITY + i] = 0.0;
            }
            let steps = (200.0 / h).min(2e5_f64) as usize;
            for _ in 0..steps {
                sim.step(h, &u_held, &Input::zeros()).unwrap();
            }
            if h >= 1e-3 {
                let y = sim.state().fixed_rows::<DOF_COUNT>(0).into_owned();
                assert!((y - y_static).amax() < 1e-9 * y_static.amax(), "h = {h}");
            } else {
                assert!(sim.state().iter().all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn undamped_free_vibration_keeps_its_energy() {
        // With every damping zero, ½ẎᵀMẎ + ½YᵀKY is constant: an independent check of Φ.
        let p = Parameters {
            C1: 0.0,
            C2: 0.0,
            C7: 0.0,
            C8: 0.0,
            C9: 0.0,
            C10: 0.0,
            C11: 0.0,
            C12: 0.0,
            Ce: 0.0,
            ..Default::default()
        };
        let m = model(p);
        let v = m.space.vehicle.clone();
        let energy = |x: &State| {
            let y = x.fixed_rows::<DOF_COUNT>(0).into_owned();
            let yd = x.fixed_rows::<DOF_COUNT>(DOF_COUNT).into_owned();
            0.5 * (yd.transpose() * v.mass * yd)[0] + 0.5 * (y.transpose() * v.stiffness * y)[0]
        };
        let mut sim = Simulator::new(m);
        let x0 = State::from_fn(|i, _| {
            if i < DOF_COUNT {
                1e-3 * ((i % 4) as f64 - 1.5)
            } else {
                0.01
            }
        });
        sim.restore(x0, 0.0);
        let e0 = energy(&x0);
        for h in [0.37, 2.0, 10.0] {
            sim.step(h, &Input::zeros(), &Input::zeros()).unwrap();
            let e = energy(sim.state());
            assert!((e - e0).abs() < 1e-10 * e0, "h = {h}: {e} vs {e0}");
        }
    }

    #[test]
    fn tones_reach_the_frequency_response_amplitude() {
        // The steady amplitude of the cab's response to the built-in engine and motor tones
        // equals |H(f)| · force; MODEL.md's contract is 0.1 % at communication steps from
        // 1e-4 s to 1/2560 s. The integration is exact, so the remaining error is the
        // sampling of the peak (at 2560 Hz a 120 Hz sine is sampled 21 times a period:
        // the largest sample is within 1 - cos(π·120/2560) = 1.1 % of the peak), so the
        // amplitude is fitted by least squares on sin and cos instead.
        let cab = output_index("a_cab").unwrap();
        for (engine, motor) in [(1.0, 0.0), (0.0, 1.0)] {
            let p = Parameters {
                engine_excitation: engine,
                motor_excitation: motor,
                ..Default::default()
            };
            let m = model(p);
            let fr = FrequencyResponse::new(
                &m.space,
                if engine == 1.0 {
                    p.engine_frequency()
                } else {
                    p.motor_frequency()
                },
            );
            let (f, expected) = if engine == 1.0 {
                (
                    p.engine_frequency(),
                    fr.force(ENGINE_FORCE)[cab].norm() * p.engine_force,
                )
            } else {
                (
                    p.motor_frequency(),
                    fr.motors([0.0; 6])[cab].norm() * p.motor_force,
                )
            };
            for h in [1e-4, 1.0 / 2560.0] {
                // 60 s: the slowest mode (ζ ≈ 0.1 at 1.5 Hz) has decayed by e^-50.
                let series = run(m.clone(), 61.0, 1.0 / h, &[cab], |_| true)
                    .unwrap()
                    .unwrap();
                let start = (60.0 / h) as usize;
                let (mut ss, mut sc, mut ys, mut yc, mut cs) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for (k, y) in series.values[0].iter().enumerate().skip(start) {
                    let (s, c) = (2.0 * PI * f * k as f64 * h).sin_cos();
                    ss += s * s;
                    sc += c * c;
                    cs += s * c;
                    ys += y * s;
                    yc += y * c;
                }
                let det = ss * sc - cs * cs;
                let a = (ys * sc - yc * cs) / det;
                let b = (yc * ss - ys * cs) / det;
                let amplitude = a.hypot(b);
                // The contract asks for 1e-3; the integration is exact, so what is left is the
                // transient (decayed by e^-50) and rounding: hold it to 1e-9.
                assert!(
                    (amplitude / expected - 1.0).abs() < 1e-9,
                    "f = {f}, h = {h}: {amplitude} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn selected_outputs_are_the_full_outputs_bit_for_bit() {
        let p = Parameters {
            road_grade: 4.0,
            engine_excitation: 1.0,
            motor_excitation: 1.0,
            block_1_height: 0.05,
            ..Default::default()
        };
        let m = model(p);
        let all: Vec<usize> = (0..OUTPUT_COUNT).collect();
        let rows = OutputRows::new(&m.space, &all);
        let picked = [0, 3, 17, OUTPUT_COUNT - 1, 0];
        let some = OutputRows::new(&m.space, &picked);
        let mut sim = Simulator::new(m.clone());
        let u = some_input();
        let (mut full, mut y, mut z) = (vec![0.0; OUTPUT_COUNT], vec![0.0; OUTPUT_COUNT], [0.0; 5]);
        for k in 0..300 {
            sim.step(1.0 / 2560.0, &u, &(u * 0.1)).unwrap();
            if k % 7 == 0 {
                // a rollback: the sources are evaluated afresh
                sim.restore(*sim.state(), sim.time());
            }
            sim.outputs_into(&u, &mut full);
            // against the state space's own product, with the sources as the model gives them
            let inputs = u + m.source_inputs(sim.time());
            let reference = m.space.outputs(sim.state(), &inputs);
            assert_eq!(full, reference, "step {k}");
            sim.selected_outputs_into(&u, &rows, &mut y);
            assert_eq!(y, full);
            let at = sim.output_inputs(&u);
            for (c, &expected) in full.iter().enumerate() {
                assert_eq!(rows.evaluate_row(c, sim.state(), &at), expected, "row {c}");
            }
            sim.selected_outputs_into(&u, &some, &mut z);
            assert_eq!(
                z.to_vec(),
                picked.iter().map(|&c| full[c]).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn run_records_what_steps_and_outputs_give() {
        let p = Parameters {
            road_grade: 4.0,
            engine_excitation: 1.0,
            motor_excitation: 1.0,
            ..Default::default()
        };
        let m = model(p);
        let channels = [0, 2, 20];
        let fs = 512.0;
        let series = run(m.clone(), 3.0, fs, &channels, |_| true)
            .unwrap()
            .unwrap();
        let mut sim = Simulator::new(m);
        let zero = Input::zeros();
        for k in 0..series.values[0].len() {
            if k > 0 {
                sim.step(k as f64 * (1.0 / fs) - sim.time(), &zero, &zero)
                    .unwrap();
            }
            let y = sim.outputs(&zero);
            for (c, history) in channels.iter().zip(&series.values) {
                assert_eq!(history[k], y[*c], "sample {k}");
            }
        }
    }

    #[test]
    fn the_run_sampler_gives_the_simulators_numbers_for_every_source_mix() {
        // The run's linear sampler leaves out the inputs that are always 0 in a run: for
        // every mix of sources (no road, blocks with several sub-steps a sample, one tone,
        // a random road) its samples equal the Simulator's bit for bit, outputs and total
        // tyre loads alike.
        let mixes = [
            Parameters::default(),
            Parameters {
                engine_excitation: 1.0,
                ..Default::default()
            },
            Parameters {
                motor_excitation: 1.0,
                block_1_height: 0.05,
                ..Default::default()
            },
            Parameters {
                road_grade: 5.0,
                motor_excitation: 1.0,
                speed: 4.0,
                ..Default::default()
            },
        ];
        let channels: Vec<usize> = [0, 7, 19, 30, TYRE_TOTAL_OUTPUT, OUTPUT_COUNT - 1].to_vec();
        for (m, p) in mixes.into_iter().enumerate() {
            let model = model(p);
            let fs = 200.0;
            let series = run(model.clone(), 2.0, fs, &channels, |_| true)
                .unwrap()
                .unwrap();
            let mut sim = Simulator::new(model);
            let zero = Input::zeros();
            for k in 0..series.values[0].len() {
                if k > 0 {
                    sim.step(k as f64 * (1.0 / fs) - sim.time(), &zero, &zero)
                        .unwrap();
                }
                let y = sim.outputs(&zero);
                for (c, history) in channels.iter().zip(&series.values) {
                    assert_eq!(history[k], y[*c], "mix {m}, output {c}, sample {k}");
                }
            }
        }
    }

    #[test]
    fn the_lift_off_tally_counts_the_total_tyre_loads_of_the_run() {
        // A grade-E road at 30 km/h lifts the rear wheels (MODEL.md): the tally equals the
        // count over the recorded total loads, and recording them changes nothing else.
        let p = Parameters {
            road_grade: 5.0,
            ..Default::default()
        };
        let m = model(p);
        let totals: Vec<usize> = (0..WHEEL_COUNT).map(|i| TYRE_TOTAL_OUTPUT + i).collect();
        let mut channels = vec![0];
        channels.extend(&totals);
        let (fs, from) = (256.0, 512);
        let (observed, tally) = run_observed(m.clone(), 20.0, fs, &[0], Some(from), |_| true)
            .unwrap()
            .unwrap();
        let tally = tally.unwrap();
        let plain = run(m, 20.0, fs, &channels, |_| true).unwrap().unwrap();
        assert_eq!(observed.values[0], plain.values[0]);
        let mut expected = LiftOffTally::default();
        for k in from..plain.values[0].len() {
            let loads: Vec<f64> = (1..=WHEEL_COUNT).map(|i| plain.values[i][k]).collect();
            expected.push(&loads);
        }
        expected.finish();
        assert_eq!(tally, expected);
        assert_eq!(tally.samples, plain.values[0].len() - from);
        assert!(tally.below[4] > 0, "grade E at 30 km/h lifts wheel 5");
    }

    #[test]
    fn all_finite_finds_every_non_finite_value() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            for at in 0..5 {
                let mut v = [1.0, -0.0, f64::MAX, f64::MIN_POSITIVE / 4.0, -3e300];
                assert!(all_finite(&v));
                v[at] = bad;
                assert!(!all_finite(&v), "{bad} at {at}");
            }
        }
        assert!(all_finite(&[]));
    }

    #[test]
    fn bad_steps_and_inputs_are_refused() {
        let mut sim = Simulator::new(model(Parameters::default()));
        assert_eq!(
            sim.step(0.0, &Input::zeros(), &Input::zeros()),
            Err(StepError::BadStep(0.0))
        );
        assert!(sim
            .step(f64::NAN, &Input::zeros(), &Input::zeros())
            .is_err());
        let mut u = Input::zeros();
        u[3] = f64::INFINITY;
        assert!(matches!(
            sim.step(1e-3, &u, &Input::zeros()),
            Err(StepError::BadInput { index: 3, .. })
        ));
        assert_eq!(sim.time(), 0.0);
    }
}
