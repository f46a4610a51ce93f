//! Unilateral tyre contact (`tyre_contact = 1`, `docs/model.md`, "Validity"): a tyre carries
//! load only while its deflection and its load are both positive, so it never pulls on the
//! road.
//!
//! # The model
//!
//! Tyre i's deflection is `δ_i = F_static_i / K(6+i) + q_i - a_i·Y` (Y is measured from static
//! equilibrium, so at rest `δ_i` is the static deflection) and its would-be load
//! `F_i = K(6+i) δ_i + C(6+i) δ̇_i` (the linear model's total load `F_tyre_total_i`). The tyre
//! is on the road while `δ_i > 0` and `F_i > 0`; off it, it exerts no force, so its dynamic
//! force is `-F_static_i`: gravity acts on the wheel unopposed by the road.
//!
//! A contact configuration (a mask of the wheels on the road) is a linear system: the linear
//! model without the stiffness and damping of the tyres that are off (in `K`, `C`, `Kt`, `Ct`)
//! and with a constant force `-F_static_i` at each such wheel's centre, which is exactly what
//! the motor-force input `F_motor_i` applies there, so it is added to that input. Each
//! configuration is integrated exactly as the linear model is (its exact steps built lazily
//! per configuration and sub-step length, at most [`CONFIGURATION_COUNT`] configurations and
//! [`STEP_TABLES_PER_CONFIGURATION`] sub-step lengths each: with every tyre on, the whole
//! sub-step is [`crate::exact::Discretisation::new`]'s, as the linear stepper's; the dyadic
//! pieces below, and every piece of the other configurations, come from the finest piece's
//! Taylor series by repeated squaring, `contact_configuration.rs`). A simulator that is
//! dropped leaves its tables to the next one of the same model (one model's kept at a time):
//! a table is taken over only for exactly its sub-step length, so the tables in use are
//! those a fresh simulator would build, and the results do not depend on what ran before.
//! The memory kept is what the dropped simulator's tables held (at most one model's: a
//! simulator of another model replaces them), until the process ends: a 60 s grade-E run's
//! peak RSS is about 31 MiB above the linear run's, its tables included.
//!
//! # Switches
//!
//! The step is cut into the linear stepper's sub-steps (the same road hold, so that where no
//! tyre leaves the road the result is the linear model's, bit for bit when a sub-step is not
//! longer than the detection length below). Each sub-step of length `dt` is walked in aligned
//! dyadic pieces `dt / 2^k`, no longer than the detection length [`DETECTION_PHASE`]` / ω_max`
//! (ω_max the largest of the model's eigenvalue magnitudes and the tones' frequencies, rad/s).
//! After a piece, each wheel's contact is tested at its end, and a brief excursion inside it
//! is looked for on the cubic Hermite interpolants of `δ_i` and `F_i` (their values and exact
//! rates at both ends; the rates include the tones' forces, which act on the wheels too,
//! `contact_wheels.rs`): with `ω_max h ≤ 0.5` the cubic follows the exact signal to about
//! `(ω_max h)^4 / 384 ≈ 2e-4` of its amplitude, so only a grazing contact shallower than that
//! can go unseen. A piece with a switch is searched on the same dyadic grid
//! (`contact_search.rs`): the Hermite cubics of the bracket estimate the switch, exact pieces
//! walk to a sub-bracket around the estimate, each tested, and the first that holds the
//! switch is the next bracket, down to one piece of `dt / 2^K ≤` [`SWITCH_TIME_TOLERANCE`]:
//! the switch time is located to within that tolerance (the state there is the exact
//! solution of the old configuration at the bracket's right end, then the new configuration
//! runs from it). The piece grid is fixed by `dt`, not by where switches fall; a switch
//! costs about 12 exact pieces (a bisection took `K` minus the detection level, 19 at
//! 2560 Hz). In a run (the
//! external inputs 0) a sub-step that is one piece is one pass over the columns of its
//! `[Φ G Γ0 Γ1]` that can be non-zero, as the linear sampler's, then the test at its end.
//!
//! # Sub-steps without a test
//!
//! With every tyre on, a run's sub-step skips the test when a rigorous bound shows that no
//! deflection and no load can reach 0 in it (`contact_margin.rs`: the values at the last test
//! against their rates' bounds from the state's energy norm, summed since). The state is the
//! same (the same exact step); only the test is left out, never a switch (tested bit for
//! bit against the run that tests every sub-step, `model/tests/contact_margin.rs`). A run's
//! outputs are formed a block of samples at a time (`contact_outputs.rs`), the same values
//! as [`ContactSimulator::selected_outputs_into`].
//!
//! # Vector width
//!
//! The sub-steps of a step (the margin bound, the wheel test and the run's exact step
//! inlined), the walk of the dyadic pieces and the block outputs' rows are compiled at each
//! vector width and run at [`crate::simd::level`], as the linear stepper and the blocked
//! linear run are: the same bits at every width (`model/tests/contact_widths.rs`), so the
//! results stay bit for bit those of [`crate::Simulator::step`] where no tyre leaves the
//! road. Measured with the step tables kept between simulators (above; `cargo bench -p
//! agrivib-tests --bench engine -- contact`, three runs at load 3.5, `docs/performance.md`):
//! the unilateral job 1.3–1.9× the linear one on the two-block test at 10 km/h, 1.1–1.8× at
//! 20 km/h, 1.7–1.9× on grade D, 2.6–3.1× on grade E (2.9–3.3×, 2.2–2.8×, 2.4–3.1×,
//! 3.7–4.2× before). What is left is the per-sub-step structure: one serial sum over the ~50
//! columns a sub-step reads (the linear run forms its input products away from its
//! recurrence), and on grade E (a wheel off in 60 % of the samples) the tested sub-steps
//! and the switch search, then 19 exact pieces a switch from tables that are cold by then (a
//! quarter of grade E's stepping), now about 12 (`contact_search.rs`; at load 7 the bench
//! could not tell the two apart, `docs/performance.md`).

#[path = "contact_configuration.rs"]
mod configuration;
#[path = "contact_margin.rs"]
mod margin;
#[path = "contact_outputs.rs"]
mod outputs;
#[path = "contact_search.rs"]
mod search;
#[path = "contact_wheels.rs"]
mod wheels;

pub use configuration::STEP_TABLES_PER_CONFIGURATION;
pub use outputs::{BlockOutputs, BLOCK_SAMPLES};

use crate::exact::{sin_cos, Harmonics, HARMONIC_COUNT};
use crate::simulation::{fill_sources, substep_inputs, Model, OutputRows, SourcesAt, StepError};
use crate::state_space::{
    Input, State, INPUT_COUNT, MOTOR_FORCE, OUTPUT_COUNT, ROAD_DISPLACEMENT, TYRE_LOAD_OUTPUT,
    TYRE_TOTAL_OUTPUT,
};
use crate::vehicle::WHEEL_COUNT;
use configuration::{configuration, finest_level, Configuration};
use margin::{MarginBound, Window};
use std::sync::Arc;
use wheels::{switch_inside, Tyres, Wheels};

/// A switch time is located to within this, s (the finest dyadic piece of a sub-step is not
/// longer).
pub const SWITCH_TIME_TOLERANCE: f64 = 1e-9;
/// Detection pieces are at most `DETECTION_PHASE / ω_max` long (see the module's text).
pub const DETECTION_PHASE: f64 = 0.5;
/// Switches located per sub-step at most; past it (a contact chattering faster than the
/// tolerance resolves) the configuration follows the contact at the pieces' ends.
pub const MAX_SWITCHES_PER_SUBSTEP: usize = 64;
/// Contact configurations: every mask of six wheels.
pub const CONFIGURATION_COUNT: usize = 1 << WHEEL_COUNT;

/// Which wheels are on the road: bit i for wheel i + 1.
pub type ContactMask = u8;
/// Every wheel on the road.
pub const ALL_ON: ContactMask = (1 << WHEEL_COUNT) - 1;

/// Whether a parameter set asks for unilateral contact.
pub fn is_unilateral(p: &crate::Parameters) -> bool {
    p.tyre_contact != 0.0
}

/// The inputs of one sub-step: `u0 + τ du`, the generator states of the tones at its ends,
/// and whether the external inputs are 0 (a run's steps: then a whole sub-step is one pass
/// over the columns it reads, [`configuration::RunColumns`]).
struct Substep {
    ta: f64,
    dt: f64,
    harmonics_a: Harmonics,
    harmonics_b: Harmonics,
    u0: [f64; INPUT_COUNT],
    du: [f64; INPUT_COUNT],
    external_zero: bool,
}

/// A running simulation with unilateral tyres: the API of [`crate::Simulator`].
#[derive(Debug, Clone)]
pub struct ContactSimulator {
    model: Arc<Model>,
    state: State,
    time: f64,
    mask: ContactMask,
    configurations: Vec<Option<Box<Configuration>>>,
    tyres: Tyres,
    tones_on: [bool; 2],
    sources: [SourcesAt; 2],
    current: usize,
    substeps: (f64, usize),
    /// longest detection piece, s
    detection_length: f64,
    /// the last sub-step length, s, with its finest level K and its coarsest detection level
    /// (a logarithm and a loop each, kept)
    dyadic: (f64, usize, usize),
    /// switches located so far
    switches: u64,
    /// time of the last switch located, s
    last_switch: Option<f64>,
    /// bisections run (a switch, or a suspected excursion that was none)
    searches: u64,
    /// the wheels at the end of the last sub-step, with the configuration and inputs they
    /// were evaluated at (the next sub-step starts there: they are reused when the
    /// inputs there are the same)
    end_wheels: Option<(ContactMask, Wheels)>,
    /// the external inputs and slopes of the last step, and whether all are 0
    last_external: Option<(Input, Input, bool)>,
    /// the bound that lets a run's sub-steps skip the contact test with every tyre on
    /// (None: every sub-step is tested)
    margin: Option<Arc<MarginBound>>,
    /// the sums of the bound since the last test (None: the next sub-step is tested)
    window: Option<Window>,
    /// sub-steps admitted by the bound, untested
    untested: u64,
    /// whether the configurations came from a simulator of the same model dropped before
    tables_kept: bool,
}

impl Drop for ContactSimulator {
    /// Hands the configurations' tables on to the next simulator of the same model
    /// (`contact_configuration.rs`, [`configuration::keep`]).
    fn drop(&mut self) {
        configuration::keep(&self.model, std::mem::take(&mut self.configurations));
    }
}

impl ContactSimulator {
    /// At rest in static equilibrium at time 0, every tyre with a positive static load on the
    /// road.
    pub fn new(model: Arc<Model>) -> Self {
        let tones_on = crate::simulation::tones_on(&model);
        let mut omega_max = model
            .space
            .a
            .complex_eigenvalues()
            .iter()
            .fold(0.0f64, |m, l| m.max(l.norm()));
        if tones_on[0] {
            omega_max = omega_max.max(model.sources.engine_omega.abs());
        }
        if tones_on[1] {
            omega_max = omega_max.max(model.sources.motor_omega.abs());
        }
        let tyres = Tyres::new(&model.space);
        let margin = MarginBound::new(&model.space, &model.sources).map(Arc::new);
        let kept = configuration::kept_for(&model);
        let tables_kept = kept.is_some();
        let configurations = kept.unwrap_or_else(|| vec![None; CONFIGURATION_COUNT]);
        let mut sim = ContactSimulator {
            margin,
            window: None,
            untested: 0,
            tones_on,
            tyres,
            model,
            state: State::zeros(),
            time: 0.0,
            mask: ALL_ON,
            configurations,
            tables_kept,
            sources: [SourcesAt::NONE; 2],
            current: 0,
            substeps: (f64::NAN, 1),
            detection_length: DETECTION_PHASE / omega_max.max(1e-300),
            dyadic: (f64::NAN, 0, 0),
            switches: 0,
            last_switch: None,
            searches: 0,
            end_wheels: None,
            last_external: None,
        };
        sim.mask = sim.contact_now(&Input::zeros());
        sim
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

    /// The wheels on the road (bit i: wheel i + 1).
    pub fn contact(&self) -> ContactMask {
        self.mask
    }

    /// Switches located since the start.
    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// Bisections run so far: the switches and the suspected excursions that were none.
    pub fn searches(&self) -> u64 {
        self.searches
    }

    /// Time of the last switch located, s (the right end of its final bracket).
    pub fn last_switch_time(&self) -> Option<f64> {
        self.last_switch
    }

    /// Longest detection piece, s.
    pub fn detection_length(&self) -> f64 {
        self.detection_length
    }

    /// Sub-steps so far that the margin bound admitted without a contact test (every tyre on
    /// and provably staying on, `contact_margin.rs`).
    pub fn untested_substeps(&self) -> u64 {
        self.untested
    }

    /// Whether this simulator started from the configurations' tables of a simulator of the
    /// same model dropped before (the tables in use are the same bits as fresh ones).
    pub fn tables_kept(&self) -> bool {
        self.tables_kept
    }

    /// Whether sub-steps may skip the contact test under the margin bound (on by default;
    /// off, every sub-step is tested: the same states, for the bound's tests).
    pub fn set_margin_bound(&mut self, on: bool) {
        self.window = None;
        self.margin = if on {
            MarginBound::new(&self.model.space, &self.model.sources).map(Arc::new)
        } else {
            None
        };
    }

    /// Restores a state, time and contact configuration (rollback).
    pub fn restore(&mut self, state: State, time: f64, contact: ContactMask) {
        self.end_wheels = None;
        self.window = None;
        self.state = state;
        self.time = time;
        self.mask = contact & ALL_ON;
    }

    fn sources_now(&self) -> SourcesAt {
        let mut at = self.sources[self.current];
        if at.time != self.time {
            fill_sources(&self.model, self.tones_on, self.time, &mut at);
        }
        at
    }

    fn inputs_now(&self, external: &Input) -> Input {
        let at = self.sources_now();
        external + (self.model.sources.to_inputs * at.harmonics + at.road_inputs())
    }

    /// The contact that the state now and the inputs `external` (plus the sources) give.
    pub fn contact_now(&self, external: &Input) -> ContactMask {
        let u = self.inputs_now(external);
        self.tyres.contact(&self.state, u.as_slice())
    }

    /// Sets the contact configuration (bit i: wheel i + 1 on the road).
    pub fn set_contact(&mut self, contact: ContactMask) {
        self.end_wheels = None;
        self.window = None;
        self.mask = contact & ALL_ON;
    }

    /// Advances by `h` with external inputs `external + τ slope` (as [`crate::Simulator::step`]).
    pub fn step(&mut self, h: f64, external: &Input, slope: &Input) -> Result<(), StepError> {
        crate::simulation::check_step(h, external, slope)?;
        let n = crate::simulation::substep_count_kept(&self.model, &mut self.substeps, h);
        let dt = h / n as f64;
        let start = self.time;
        // Compared as slices (one loop over the 42 values, not nalgebra's generic walk: it was
        // 6 % of a rough road's stepping); the same test, values equal as f64.
        let same = self.last_external.as_ref().is_some_and(|e| {
            e.0.as_slice() == external.as_slice() && e.1.as_slice() == slope.as_slice()
        });
        if !same {
            self.end_wheels = None;
            self.window = None;
            let zero = external.iter().chain(slope.iter()).all(|&v| v == 0.0);
            self.last_external = Some((*external, *slope, zero));
        }
        let external_zero = self.last_external.as_ref().is_some_and(|e| e.2);
        if self.sources[self.current].time != start {
            fill_sources(
                &self.model,
                self.tones_on,
                start,
                &mut self.sources[self.current],
            );
        }
        substeps_at_width(self, start, n, dt, external_zero, external, slope);
        self.time = start + h;
        Ok(())
    }

    /// The `n` sub-steps of `dt` of [`Self::step`] from `start`, inlined into
    /// [`substeps_at_width`]'s copy at each vector width.
    #[inline(always)]
    fn substeps_inline(
        &mut self,
        start: f64,
        n: usize,
        dt: f64,
        external_zero: bool,
        external: &Input,
        slope: &Input,
    ) {
        let per_dt = 1.0 / dt;
        for k in 0..n {
            let ta = start + k as f64 * dt;
            let tb = start + (k + 1) as f64 * dt;
            let (a, b) = (self.current, 1 - self.current);
            fill_sources(&self.model, self.tones_on, tb, &mut self.sources[b]);
            let (at, next) = (&self.sources[a], &self.sources[b]);
            // The inputs as the linear stepper holds them.
            let (u0, du) = substep_inputs(
                external,
                slope,
                ta - start,
                self.model.road.is_some().then_some((at, next, per_dt)),
            );
            let substep = Substep {
                ta,
                dt,
                harmonics_a: at.harmonics,
                harmonics_b: next.harmonics,
                u0,
                du,
                external_zero,
            };
            self.advance_substep(&substep);
            self.current = b;
        }
    }

    /// The generator states at time `t` of the tones that are on.
    #[inline(always)]
    fn harmonics_at(&self, t: f64) -> Harmonics {
        let mut w = Harmonics::zeros();
        let s = &self.model.sources;
        if self.tones_on[0] {
            (w[0], w[1]) = sin_cos(s.engine_omega * t);
        }
        if self.tones_on[1] {
            (w[2], w[3]) = sin_cos(s.motor_omega * t);
        }
        w
    }

    /// The inputs at `tau` into the sub-step under configuration `mask`.
    #[inline(always)]
    fn inputs_at(&self, mask: ContactMask, s: &Substep, tau: f64) -> [f64; INPUT_COUNT] {
        let mut u = s.u0;
        if tau != 0.0 {
            for (u, d) in u.iter_mut().zip(&s.du) {
                *u += d * tau;
            }
        }
        self.tyres.add_flight_forces(mask, &mut u);
        u
    }

    /// The tones' generator states at `tau` into the sub-step.
    #[inline(always)]
    fn harmonics_in(&self, s: &Substep, tau: f64) -> Harmonics {
        if tau == 0.0 {
            s.harmonics_a
        } else if tau == s.dt {
            s.harmonics_b
        } else {
            self.harmonics_at(s.ta + tau)
        }
    }

    /// The exact state at the end of the piece of `level` that starts `from` finest units
    /// (of `dt / 2^K`) into the sub-step `s`, from `x` there, under configuration `mask`,
    /// and the wheels there (one look-up of the configuration for both).
    #[inline(always)]
    fn piece(
        &mut self,
        mask: ContactMask,
        x: &State,
        s: &Substep,
        from: u64,
        level: usize,
    ) -> (State, Wheels) {
        let unit = s.dt / (1u64 << self.dyadic.1) as f64;
        let tau = from as f64 * unit;
        let len: u64 = 1 << (self.dyadic.1 - level);
        let tau_end = (from + len) as f64 * unit;
        let mut next = *x;
        if level == 0 && s.external_zero {
            self.run_step(mask, s, &mut next);
        } else {
            let u = self.inputs_at(mask, s, tau);
            let w = self.harmonics_in(s, tau);
            configuration(
                &mut self.configurations,
                &self.model.space,
                &self.model.sources,
                mask,
            )
            .level(&self.model.sources, s.dt, level)
            .step_fused_in_place(&mut next, &w, &u, &s.du);
        }
        let wheels = self.wheels_at(mask, &next, s, tau_end);
        (next, wheels)
    }

    /// A whole sub-step `s` of a run (the external inputs 0) from `x`, in place, under
    /// configuration `mask`: one pass over the columns it reads.
    #[inline(always)]
    fn run_step(&mut self, mask: ContactMask, s: &Substep, x: &mut State) {
        let mut values = [0.0; 2 * INPUT_COUNT + HARMONIC_COUNT];
        let mut used = 0;
        for k in (0..HARMONIC_COUNT).filter(|k| self.tones_on[k / 2]) {
            values[used] = s.harmonics_a[k];
            used += 1;
        }
        let road = ROAD_DISPLACEMENT..ROAD_DISPLACEMENT + 2 * WHEEL_COUNT;
        values[used..used + 2 * WHEEL_COUNT].copy_from_slice(&s.u0[road.clone()]);
        used += 2 * WHEEL_COUNT;
        for i in (0..WHEEL_COUNT).filter(|i| mask & (1 << i) == 0) {
            values[used] = -self.tyres.static_load[i];
            used += 1;
        }
        values[used..used + 2 * WHEEL_COUNT].copy_from_slice(&s.du[road]);
        used += 2 * WHEEL_COUNT;
        configuration(
            &mut self.configurations,
            &self.model.space,
            &self.model.sources,
            mask,
        )
        .run_columns(&self.model.sources, s.dt, self.tones_on)
        .step(x.as_mut_slice(), &values[..used]);
    }

    /// A run's sub-step `s` (the external inputs 0, the sub-step one detection piece) when
    /// the test finds no switch in it: true when done, false (nothing changed but the wheels
    /// kept for its start) when the walk of [`Self::advance_substep`] must look. With every
    /// tyre on, a sub-step that the margin bound admits is not tested (no switch can be in it).
    #[inline(always)]
    fn whole_substep(&mut self, s: &Substep) -> bool {
        let mask = self.mask;
        if mask == ALL_ON && self.margin_admits(s) {
            let mut x = self.state;
            self.run_step(mask, s, &mut x);
            self.state = x;
            self.untested += 1;
            return true;
        }
        self.window = None;
        match &mut self.end_wheels {
            Some((m, w)) if *m == mask => self.tyres.set_road_acceleration(w, &s.du),
            _ => {
                let w = self.wheels_at(mask, &self.state.clone(), s, 0.0);
                self.end_wheels = Some((mask, w));
            }
        }
        let mut x = self.state;
        self.run_step(mask, s, &mut x);
        let wb = self.wheels_at(mask, &x, s, s.dt);
        let wa = &self.end_wheels.as_ref().expect("set above").1;
        if switch_inside(mask, wa, &wb, s.dt) {
            return false;
        }
        self.state = x;
        self.end_wheels = Some((mask, wb));
        true
    }

    /// Whether the margin bound admits the run's sub-step `s` (every tyre on): in the window
    /// open since the last test, or in a new one from the sub-step's start (its wheels then
    /// kept for the test when it is not admitted).
    #[inline(always)]
    fn margin_admits(&mut self, s: &Substep) -> bool {
        let Some(bound) = self.margin.clone() else {
            return false;
        };
        if let Some(window) = self.window.as_mut() {
            if bound.admits(window, &s.u0, &s.du, s.dt) {
                return true;
            }
            self.window = None;
            self.end_wheels = None;
        }
        let wheels = match self.end_wheels {
            Some((m, w)) if m == ALL_ON => w,
            _ => self.wheels_at(ALL_ON, &self.state.clone(), s, 0.0),
        };
        if wheels.contact() != ALL_ON {
            return false;
        }
        let mut window = bound.window(&wheels, &self.state);
        if bound.admits(&mut window, &s.u0, &s.du, s.dt) {
            self.window = Some(window);
            self.end_wheels = None;
            return true;
        }
        self.end_wheels = Some((ALL_ON, wheels));
        false
    }

    #[inline(always)]
    fn wheels_at(&mut self, mask: ContactMask, x: &State, s: &Substep, tau: f64) -> Wheels {
        let u = self.inputs_at(mask, s, tau);
        let w = self.harmonics_in(s, tau);
        let configuration = configuration(
            &mut self.configurations,
            &self.model.space,
            &self.model.sources,
            mask,
        );
        self.tyres.wheels(configuration, x, &u, &s.du, &w)
    }

    /// One sub-step `s` with inputs `u0 + τ du`, switches located inside it.
    #[inline(always)]
    fn advance_substep(&mut self, s: &Substep) {
        let dt = s.dt;
        if self.dyadic.0 != dt {
            let finest = finest_level(dt);
            let mut coarsest = 0;
            while coarsest < finest && dt / (1u64 << coarsest) as f64 > self.detection_length {
                coarsest += 1;
            }
            self.dyadic = (dt, finest, coarsest);
        }
        let (_, _, coarsest) = self.dyadic;
        if coarsest == 0 && s.external_zero && self.whole_substep(s) {
            return;
        }
        walk_at_width(self, s);
    }

    /// The walk of [`Self::advance_substep`] over the sub-step's dyadic pieces, switches
    /// located (inlined into [`walk_at_width`]'s copy at each vector width).
    #[inline(always)]
    fn walk_substep(&mut self, s: &Substep) {
        let dt = s.dt;
        let (_, finest, coarsest) = self.dyadic;
        self.window = None;
        let total: u64 = 1 << finest;
        let unit = dt / total as f64;
        let mut mask = self.mask;
        let mut x = self.state;
        // The last sub-step's end is this one's start: its wheels serve (the test sees them,
        // never the dynamics) while the state has not been restored, the configuration is
        // the same and the external inputs are those of the last step (the sources' values
        // there agree with the hold's end value to rounding).
        let mut wa = match &self.end_wheels {
            Some((m, w)) if *m == mask => self.tyres.with_road_acceleration(w, &s.du),
            _ => self.wheels_at(mask, &x, s, 0.0),
        };
        let mut located = 0;
        let mut pos: u64 = 0;
        while pos < total {
            // The largest aligned piece at `pos` no longer than the detection length.
            let aligned = if pos == 0 {
                0
            } else {
                finest - (pos.trailing_zeros() as usize).min(finest)
            };
            let level = aligned.max(coarsest);
            let len: u64 = 1 << (finest - level);
            let (xb, wb) = self.piece(mask, &x, s, pos, level);
            if located >= MAX_SWITCHES_PER_SUBSTEP
                || !switch_inside(mask, &wa, &wb, len as f64 * unit)
            {
                if wb.contact() != mask {
                    // Past the switch budget: follow the contact at the pieces' ends.
                    mask = wb.contact();
                    wa = self.wheels_at(mask, &xb, s, (pos + len) as f64 * unit);
                } else {
                    wa = wb;
                }
                x = xb;
                pos += len;
                continue;
            }
            self.searches += 1;
            let (end, x_end, w_end) = self.locate(mask, s, (pos, len), (x, wa), (xb, wb));
            pos = end;
            x = x_end;
            let contact = w_end.contact();
            if contact != mask {
                located += 1;
                self.switches += 1;
                self.last_switch = Some(s.ta + pos as f64 * unit);
                mask = contact;
                wa = self.wheels_at(mask, &x, s, pos as f64 * unit);
            } else {
                wa = w_end;
            }
        }
        self.state = x;
        self.mask = mask;
        self.end_wheels = Some((mask, wa));
    }

    /// The inputs the outputs see: the inputs now with, at each wheel off the road, the force
    /// that cancels its tyre's linear load (so that its total load is 0).
    fn effective_inputs(&self, external: &Input) -> Input {
        let mut u = self.inputs_now(external);
        if self.mask != ALL_ON {
            let (_, load) = self.tyres.loads(&self.state, u.as_slice());
            for i in (0..WHEEL_COUNT).filter(|i| self.mask & (1 << i) == 0) {
                u[MOTOR_FORCE + i] -= load[i];
            }
        }
        u
    }

    /// All outputs now (as [`crate::Simulator::outputs_into`]), with the tyres off the road
    /// carrying nothing: `F_tyre_i = -F_static_i`, `F_tyre_total_i = 0`.
    pub fn outputs_into(&self, external: &Input, y: &mut [f64]) {
        let u = self.effective_inputs(external);
        self.model.space.outputs_into(&self.state, &u, y);
        for i in (0..WHEEL_COUNT).filter(|i| self.mask & (1 << i) == 0) {
            y[TYRE_LOAD_OUTPUT + i] = -self.tyres.static_load[i];
            y[TYRE_TOTAL_OUTPUT + i] = 0.0;
        }
    }

    /// All outputs now.
    pub fn outputs(&self, external: &Input) -> Vec<f64> {
        let mut y = vec![0.0; OUTPUT_COUNT];
        self.outputs_into(external, &mut y);
        y
    }

    /// The outputs of `rows` now (as [`crate::Simulator::selected_outputs_into`]).
    pub fn selected_outputs_into(&self, external: &Input, rows: &OutputRows, y: &mut [f64]) {
        let u = self.effective_inputs(external);
        rows.evaluate_into(&self.state, &u, y);
        if self.mask != ALL_ON {
            for (y, &c) in y.iter_mut().zip(rows.channels()) {
                if let Some(off) = self.off_road_output(c) {
                    *y = off;
                }
            }
        }
    }

    /// The inputs the outputs are computed from now (the built-in sources added, and the
    /// loads of the tyres off the road taken out), for [`OutputRows::evaluate_row`].
    pub fn output_inputs(&self, external: &Input) -> Input {
        self.effective_inputs(external)
    }

    /// Output `channel`'s value when it is the tyre load of a wheel off the road
    /// (`F_tyre_i = -F_static_i`, `F_tyre_total_i = 0`), None otherwise.
    pub fn off_road_output(&self, channel: usize) -> Option<f64> {
        let (i, total) = match channel {
            c if (TYRE_LOAD_OUTPUT..TYRE_LOAD_OUTPUT + WHEEL_COUNT).contains(&c) => {
                (c - TYRE_LOAD_OUTPUT, false)
            }
            c if c >= TYRE_TOTAL_OUTPUT => (c - TYRE_TOTAL_OUTPUT, true),
            _ => return None,
        };
        (self.mask & (1 << i) == 0).then(|| {
            if total {
                0.0
            } else {
                -self.tyres.static_load[i]
            }
        })
    }
}

crate::vector_dispatch! {
    /// [`ContactSimulator::step`]'s sub-steps at the vector width of [`crate::simd::level`]
    /// (the same bits at every width, as [`crate::Simulator::step`]'s).
    fn substeps_at_width(
        sim: &mut ContactSimulator,
        start: f64,
        n: usize,
        dt: f64,
        external_zero: bool,
        external: &Input,
        slope: &Input,
    ) {
        sim.substeps_inline(start, n, dt, external_zero, external, slope);
    }
}

crate::vector_dispatch! {
    /// [`ContactSimulator::walk_substep`] at the vector width of [`crate::simd::level`].
    fn walk_at_width(sim: &mut ContactSimulator, s: &Substep) {
        sim.walk_substep(s);
    }
}
