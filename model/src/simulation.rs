//! Time stepping of the model with its built-in sources: the one stepper that the FMU, the
//! server and the CLI share, so that the same parameters and seed give the same numbers
//! everywhere.
//!
//! Within a step the built-in engine and motor forces are integrated exactly (harmonic
//! generator states, see [`crate::exact`]). The built-in road is not a finite sum one can
//! generate that way, so the step is cut into sub-steps no longer than [`ROAD_SUBSTEP_LENGTH`]
//! of road travel (and an eighth of a block edge), over which the road displacement and
//! velocity vary linearly between their exact values (first-order hold, integrated exactly).

use crate::exact::{DiscretisationCache, HarmonicInputs, HarmonicSources};
use crate::parameters::{ParameterError, Parameters};
use crate::road::Road;
use crate::state_space::{
    Input, State, StateSpace, ENGINE_FORCE, MOTOR_FORCE, OUTPUT_COUNT, ROAD_DISPLACEMENT,
    ROAD_VELOCITY,
};
use crate::vehicle::WHEEL_COUNT;
use std::f64::consts::PI;
use std::sync::Arc;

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
        let road = Road::from_parameters(p);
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

/// A running simulation: the model, the state and the time since the start.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: Arc<Model>,
    state: State,
    time: f64,
    cache: DiscretisationCache,
}

impl Simulator {
    /// At rest in static equilibrium at time 0.
    pub fn new(model: Arc<Model>) -> Self {
        Simulator {
            model,
            state: State::zeros(),
            time: 0.0,
            cache: DiscretisationCache::default(),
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

    /// Advances by `h` with external inputs `external + τ slope` over the step (τ from its
    /// start; `slope` zero for a held input), added to the built-in sources.
    pub fn step(&mut self, h: f64, external: &Input, slope: &Input) -> Result<(), StepError> {
        if !(h > 0.0 && h <= MAX_STEP) {
            return Err(StepError::BadStep(h));
        }
        for (index, &value) in external.iter().chain(slope.iter()).enumerate() {
            if !value.is_finite() {
                return Err(StepError::BadInput {
                    index: index % external.len(),
                    value,
                });
            }
        }
        let model = &self.model;
        let ss = &model.space;
        let n = model.substeps(h);
        let dt = h / n as f64;
        let d = self.cache.get(&ss.a, &ss.b, &model.sources, dt);
        let start = self.time;
        let mut x = self.state;
        match &model.road {
            None => {
                let w = model.sources.state_at(start);
                x = d.step(&x, &w, external, slope);
            }
            Some(road) => {
                let mut road_a = road_inputs(road, start);
                for k in 0..n {
                    let ta = start + k as f64 * dt;
                    let tb = start + (k + 1) as f64 * dt;
                    let road_b = road_inputs(road, tb);
                    let u0 = external + slope * (ta - start) + road_a;
                    let du = slope + (road_b - road_a) / dt;
                    x = d.step(&x, &model.sources.state_at(ta), &u0, &du);
                    road_a = road_b;
                }
            }
        }
        self.state = x;
        self.time = start + h;
        Ok(())
    }

    /// All outputs now, with the external inputs `external` (the values held over the step
    /// just finished, or newly set) added to the built-in sources at this time.
    pub fn outputs(&self, external: &Input) -> Vec<f64> {
        let mut y = vec![0.0; OUTPUT_COUNT];
        self.outputs_into(external, &mut y);
        y
    }

    pub fn outputs_into(&self, external: &Input, y: &mut [f64]) {
        let u = external + self.model.source_inputs(self.time);
        self.model.space.outputs_into(&self.state, &u, y);
    }

    /// Discretisations held in the cache (for tests of the cache).
    pub fn cached_step_lengths(&self) -> usize {
        self.cache.len()
    }
}

fn road_inputs(road: &Road, t: f64) -> Input {
    let (q, qd) = road.wheel_inputs(t);
    let mut u = Input::zeros();
    for i in 0..WHEEL_COUNT {
        u[ROAD_DISPLACEMENT + i] = q[i];
        u[ROAD_VELOCITY + i] = qd[i];
    }
    u
}

/// Sampled output histories of a run from rest.
#[derive(Debug, Clone)]
pub struct TimeSeries {
    /// sample rate, Hz
    pub sample_rate_hz: f64,
    /// output indices of [`crate::state_space::output_table`]
    pub channels: Vec<usize>,
    /// one history per channel; sample k is at time k / sample_rate_hz (k = 0 at rest)
    pub values: Vec<Vec<f64>>,
}

/// Runs the built-in sources alone from rest for `duration_s`, sampling `channels` at
/// `sample_rate_hz` (one exact step per sample). `progress` is told the fraction done now and
/// then and stops the run when it returns false.
pub fn run(
    model: Arc<Model>,
    duration_s: f64,
    sample_rate_hz: f64,
    channels: &[usize],
    mut progress: impl FnMut(f64) -> bool,
) -> Result<Option<TimeSeries>, StepError> {
    let samples = (duration_s * sample_rate_hz).round() as usize;
    let h = 1.0 / sample_rate_hz;
    let mut sim = Simulator::new(model);
    let zero = Input::zeros();
    let mut values: Vec<Vec<f64>> = channels
        .iter()
        .map(|_| Vec::with_capacity(samples + 1))
        .collect();
    let mut y = vec![0.0; OUTPUT_COUNT];
    let report_every = (samples / 100).max(1);
    for k in 0..=samples {
        if k > 0 {
            // Time from the sample index, so that long runs do not drift.
            let h_k = k as f64 * h - sim.time();
            sim.step(if h_k > 0.0 { h_k } else { h }, &zero, &zero)?;
        }
        sim.outputs_into(&zero, &mut y);
        for (history, &c) in values.iter_mut().zip(channels) {
            history.push(y[c]);
        }
        if k % report_every == 0 && !progress(k as f64 / samples.max(1) as f64) {
            return Ok(None);
        }
    }
    Ok(Some(TimeSeries {
        sample_rate_hz,
        channels: channels.to_vec(),
        values,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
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
