//! Runs from rest sampled at a fixed rate ([`run`], [`run_observed`]): the loop the scenario
//! engine and the CLI share. With linear tyres the samples come from [`LinearSampler`], the
//! arithmetic of [`Simulator::step`](super::Simulator::step) and [`Simulator::selected_outputs_into`](super::Simulator::selected_outputs_into) (the same
//! products in the same order, so the same numbers) without what a step of arbitrary inputs
//! needs: the external inputs are 0 in a run, so their checks, their slopes and the test of
//! each input for 0 go, and the columns that can be non-zero are known before the first step.

use super::{fill_sources, tones_on, Model, OutputRows, SourcesAt, StepError};
use crate::contact::is_unilateral;
use crate::exact::{DiscretisationCache, CACHE_CAPACITY, HARMONIC_COUNT};
use crate::lift_off::LiftOffTally;
use crate::state_space::{
    Input, State, INPUT_COUNT, ROAD_DISPLACEMENT, ROAD_VELOCITY, STATE_COUNT, TYRE_TOTAL_OUTPUT,
};
use crate::stepper::Stepper;
use crate::vehicle::WHEEL_COUNT;
use std::sync::Arc;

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

/// Exact sub-steps between two calls of `run`'s `progress` at most (about 5 ms of stepping;
/// with one sub-step a sample, a call every 8192 samples).
pub const PROGRESS_EVERY_SUBSTEPS: usize = 8192;

/// Runs the built-in sources alone from rest for `duration_s`, sampling `channels` at
/// `sample_rate_hz` (one exact step per sample). `progress` is told the fraction done at
/// least every 100th of the run and every [`PROGRESS_EVERY_SUBSTEPS`] sub-steps, and stops
/// the run when it returns false.
///
/// Only the outputs in `channels` are computed ([`OutputRows`]), and the sources are
/// evaluated once a sample (see [`Simulator`](super::Simulator)): the cost is one step and `channels.len()`
/// output rows a sample, linear in the duration and the rate; the memory is the histories,
/// `8 × channels.len()` bytes a sample, allocated once.
pub fn run(
    model: Arc<Model>,
    duration_s: f64,
    sample_rate_hz: f64,
    channels: &[usize],
    progress: impl FnMut(f64) -> bool,
) -> Result<Option<TimeSeries>, StepError> {
    let run = run_observed(model, duration_s, sample_rate_hz, channels, None, progress)?;
    Ok(run.map(|(series, _)| series))
}

/// [`run`], with the lift-off of the wheels tallied from sample `lift_off_from` on (the
/// analysed record) when it is `Some`: the six total tyre loads are computed with the
/// recorded outputs from the same inputs (six more output rows a sample), not stored.
pub fn run_observed(
    model: Arc<Model>,
    duration_s: f64,
    sample_rate_hz: f64,
    channels: &[usize],
    lift_off_from: Option<usize>,
    progress: impl FnMut(f64) -> bool,
) -> Result<Option<(TimeSeries, Option<LiftOffTally>)>, StepError> {
    let samples = (duration_s * sample_rate_hz).round() as usize;
    let h = 1.0 / sample_rate_hz;
    let mut rows_of = channels.to_vec();
    if lift_off_from.is_some() {
        rows_of.extend((0..WHEEL_COUNT).map(|i| TYRE_TOTAL_OUTPUT + i));
    }
    let rows = OutputRows::new(&model.space, &rows_of);
    let recorded = channels.len();
    let run = if is_unilateral(model.parameters()) {
        let mut stepper = Stepper::new(model);
        sample(
            &mut stepper,
            samples,
            h,
            &rows,
            recorded,
            lift_off_from,
            progress,
        )?
    } else {
        let mut sampler = LinearSampler::new(model);
        sample(
            &mut sampler,
            samples,
            h,
            &rows,
            recorded,
            lift_off_from,
            progress,
        )?
    };
    Ok(run.map(|(values, tally)| {
        (
            TimeSeries {
                sample_rate_hz,
                channels: channels.to_vec(),
                values,
            },
            tally,
        )
    }))
}

/// The histories of a run's recorded rows and its lift-off tally (when asked for).
type Sampling = (Vec<Vec<f64>>, Option<LiftOffTally>);

/// The sampling loop of [`run_observed`]: `samples + 1` samples `h` apart of the first
/// `recorded` rows of `rows` (the rest are the total tyre loads when `lift_off_from` is set).
fn sample(
    sim: &mut impl Sampled,
    samples: usize,
    h: f64,
    rows: &OutputRows,
    recorded: usize,
    lift_off_from: Option<usize>,
    mut progress: impl FnMut(f64) -> bool,
) -> Result<Option<Sampling>, StepError> {
    let mut tally = lift_off_from.map(|_| LiftOffTally::default());
    let tally_from = lift_off_from.unwrap_or(usize::MAX);
    let mut values: Vec<Vec<f64>> = (0..recorded)
        .map(|_| Vec::with_capacity(samples + 1))
        .collect();
    let mut y = vec![0.0; rows.len()];
    // At least every 100th of the run and every PROGRESS_EVERY_SUBSTEPS exact sub-steps
    // (a few ms), so that a cancellation lands soon even when a sample takes many sub-steps.
    let substeps = sim.model().substeps(h).max(1);
    let report_every = (samples / 100)
        .min(PROGRESS_EVERY_SUBSTEPS / substeps)
        .max(1);
    for k in 0..=samples {
        if k > 0 {
            // Time from the sample index, so that long runs do not drift.
            let h_k = k as f64 * h - sim.time();
            sim.step(if h_k > 0.0 { h_k } else { h })?;
        }
        if !rows.is_empty() {
            sim.outputs_into(rows, &mut y);
        }
        for (history, &v) in values.iter_mut().zip(&y[..recorded]) {
            history.push(v);
        }
        if let Some(tally) = tally.as_mut().filter(|_| k >= tally_from) {
            sim.tally(tally, &y[recorded..]);
        }
        if k % report_every == 0 && !progress(k as f64 / samples.max(1) as f64) {
            return Ok(None);
        }
    }
    if let Some(tally) = tally.as_mut() {
        tally.finish();
    }
    Ok(Some((values, tally)))
}

/// What the sampling loop of [`run_observed`] needs of a stepper.
trait Sampled {
    fn model(&self) -> &Arc<Model>;
    fn time(&self) -> f64;
    /// A step of `h` with the external inputs 0.
    fn step(&mut self, h: f64) -> Result<(), StepError>;
    /// The outputs of `rows` now, the external inputs 0.
    fn outputs_into(&self, rows: &OutputRows, y: &mut [f64]);
    /// Counts the total tyre loads `loads` of this sample.
    fn tally(&self, tally: &mut LiftOffTally, loads: &[f64]);
}

impl Sampled for Stepper {
    fn model(&self) -> &Arc<Model> {
        Stepper::model(self)
    }
    fn time(&self) -> f64 {
        Stepper::time(self)
    }
    fn step(&mut self, h: f64) -> Result<(), StepError> {
        let zero = Input::zeros();
        Stepper::step(self, h, &zero, &zero)
    }
    fn outputs_into(&self, rows: &OutputRows, y: &mut [f64]) {
        self.selected_outputs_into(&Input::zeros(), rows, y)
    }
    fn tally(&self, tally: &mut LiftOffTally, loads: &[f64]) {
        match self {
            Stepper::Linear(_) => tally.push(loads),
            // A wheel in flight has a total load of 0, not below: counted by its contact.
            Stepper::Unilateral(s) => {
                let off: [bool; WHEEL_COUNT] = std::array::from_fn(|i| s.contact() & (1 << i) == 0);
                tally.push_flagged(loads, &off);
            }
        }
    }
}

/// Road inputs of a sub-step: 6 displacements and 6 velocities (the road's places in the
/// input vector, in their order).
const ROAD_INPUTS: usize = 2 * WHEEL_COUNT;

/// The linear stepper of a run (external inputs 0): the state and the sources as a
/// [`Simulator`](super::Simulator) holds them, and the columns of `[Φ G Γ0 Γ1]` that can be non-zero.
///
/// Same numbers as [`Simulator::step`](super::Simulator::step): that step adds `Φ x`, then `G w`, `Γ0 u0` and `Γ1 du`
/// column by column in the inputs' order, skipping an input that is exactly 0; here the
/// inputs that are always 0 in a run (every external one; the tones that are off) are left
/// out before the first step, and the others are added in the same order whether 0 or not (a
/// term `column · 0` is ±0 and changes no sum but the sign of a zero).
#[derive(Debug, Clone)]
pub(crate) struct LinearSampler {
    model: Arc<Model>,
    state: State,
    time: f64,
    cache: DiscretisationCache,
    tones_on: [bool; 2],
    sources: [SourcesAt; 2],
    current: usize,
    /// the last step length, s, and its sub-step count
    substeps: (f64, usize),
    /// the columns of each discretisation used, by its sub-step length (a run's step
    /// lengths `k h − t` differ from `h` by an ulp of t, so two or three alternate)
    columns: Vec<Columns>,
    /// the entry of `columns` of the last sub-step
    in_use: usize,
    /// which harmonic of `w` each of the first columns of `inputs` multiplies
    harmonics: Vec<usize>,
}

/// The columns of one discretisation that a run's sub-step reads.
#[derive(Debug, Clone)]
struct Columns {
    /// the sub-step length, s (its bits)
    step: u64,
    /// Φ's columns
    phi: Vec<[f64; STATE_COUNT]>,
    /// the columns of G (tones on), then Γ0 and Γ1 at the road's inputs
    inputs: Vec<[f64; STATE_COUNT]>,
}

impl LinearSampler {
    pub(crate) fn new(model: Arc<Model>) -> Self {
        let tones_on = tones_on(&model);
        let harmonics = (0..HARMONIC_COUNT).filter(|&j| tones_on[j / 2]).collect();
        LinearSampler {
            model,
            state: State::zeros(),
            time: 0.0,
            cache: DiscretisationCache::default(),
            tones_on,
            sources: [SourcesAt::NONE; 2],
            current: 0,
            substeps: (f64::NAN, 1),
            columns: Vec::new(),
            in_use: 0,
            harmonics,
        }
    }

    /// The road's input indices in the order [`Simulator::step`](super::Simulator::step) adds them.
    fn road_indices() -> impl Iterator<Item = usize> {
        let road = ROAD_DISPLACEMENT..ROAD_DISPLACEMENT + WHEEL_COUNT;
        let road = road.chain(ROAD_VELOCITY..ROAD_VELOCITY + WHEEL_COUNT);
        const { assert!(ROAD_DISPLACEMENT + WHEEL_COUNT == ROAD_VELOCITY) };
        const { assert!(ROAD_VELOCITY + WHEEL_COUNT <= INPUT_COUNT) };
        road
    }

    /// Makes `in_use` the columns of the discretisation of sub-step `dt` (the cache's).
    fn columns_for(&mut self, dt: f64) {
        let model = &self.model;
        let d = self
            .cache
            .get_ref(&model.space.a, &model.space.b, &model.sources, dt);
        let of = d.step.to_bits();
        if self.columns.get(self.in_use).is_some_and(|c| c.step == of) {
            return;
        }
        if let Some(pos) = self.columns.iter().position(|c| c.step == of) {
            self.in_use = pos;
            return;
        }
        let column = |m: &dyn Fn(usize) -> f64| -> [f64; STATE_COUNT] { std::array::from_fn(m) };
        let mut inputs = Vec::new();
        for &j in &self.harmonics {
            inputs.push(column(&|i| d.harmonic[(i, j)]));
        }
        if model.road.is_some() {
            for j in Self::road_indices() {
                inputs.push(column(&|i| d.gamma0[(i, j)]));
            }
            for j in Self::road_indices() {
                inputs.push(column(&|i| d.gamma1[(i, j)]));
            }
        }
        let columns = Columns {
            step: of,
            phi: (0..STATE_COUNT)
                .map(|j| column(&|i| d.phi[(i, j)]))
                .collect(),
            inputs,
        };
        // As many as the cache holds; the oldest dropped first.
        if self.columns.len() == CACHE_CAPACITY {
            self.columns.remove(0);
        }
        self.columns.push(columns);
        self.in_use = self.columns.len() - 1;
    }

    /// One exact sub-step: `x ← Φ x + Σ inputs_j values_j`, in that order.
    #[inline]
    fn substep(&mut self, values: &[f64]) {
        let Columns { phi, inputs, .. } = &self.columns[self.in_use];
        let mut sum = [0.0; STATE_COUNT];
        for (column, &v) in phi.iter().zip(self.state.iter()) {
            for i in 0..STATE_COUNT {
                sum[i] += column[i] * v;
            }
        }
        for (column, &v) in inputs.iter().zip(values) {
            for i in 0..STATE_COUNT {
                sum[i] += column[i] * v;
            }
        }
        self.state.copy_from_slice(&sum);
    }
}

impl Sampled for LinearSampler {
    fn model(&self) -> &Arc<Model> {
        &self.model
    }

    fn time(&self) -> f64 {
        self.time
    }

    /// [`Simulator::step`](super::Simulator::step) of `h` with the external inputs 0: the same sub-steps, times and
    /// sources.
    fn step(&mut self, h: f64) -> Result<(), StepError> {
        if !(h > 0.0 && h <= super::MAX_STEP) {
            return Err(StepError::BadStep(h));
        }
        let n = super::substep_count_kept(&self.model, &mut self.substeps, h);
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
        self.columns_for(dt);
        let road = self.model.road.is_some();
        let mut values = [0.0; HARMONIC_COUNT + 2 * ROAD_INPUTS];
        for k in 0..n {
            let tb = start + (k + 1) as f64 * dt;
            let (a, b) = (self.current, 1 - self.current);
            fill_sources(&self.model, self.tones_on, tb, &mut self.sources[b]);
            let (at, next) = (&self.sources[a], &self.sources[b]);
            let mut used = 0;
            for &j in &self.harmonics {
                values[used] = at.harmonics[j];
                used += 1;
            }
            if road {
                // u0 = road(ta), du = (road(tb) − road(ta)) / dt, as `substep_inputs`.
                let (u0, du) = values[used..used + 2 * ROAD_INPUTS].split_at_mut(ROAD_INPUTS);
                for i in 0..WHEEL_COUNT {
                    u0[i] = at.road[i];
                    u0[WHEEL_COUNT + i] = at.road_velocity[i];
                    du[i] = (next.road[i] - at.road[i]) * per_dt;
                    du[WHEEL_COUNT + i] = (next.road_velocity[i] - at.road_velocity[i]) * per_dt;
                }
                used += 2 * ROAD_INPUTS;
            }
            self.substep(&values[..used]);
            self.current = b;
        }
        self.time = start + h;
        Ok(())
    }

    /// [`Simulator::selected_outputs_into`](super::Simulator::selected_outputs_into) with the external inputs 0.
    fn outputs_into(&self, rows: &OutputRows, y: &mut [f64]) {
        let mut at = self.sources[self.current];
        if at.time != self.time {
            fill_sources(&self.model, self.tones_on, self.time, &mut at);
        }
        let u = Input::zeros() + (self.model.sources.to_inputs * at.harmonics + at.road_inputs());
        rows.evaluate_into(&self.state, &u, y);
    }

    fn tally(&self, tally: &mut LiftOffTally, loads: &[f64]) {
        tally.push(loads);
    }
}
