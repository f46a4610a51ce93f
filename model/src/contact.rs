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
//! configuration is integrated exactly as the linear model is ([`Discretisation`], built
//! lazily per configuration and sub-step length, at most [`CONFIGURATION_COUNT`]
//! configurations and [`STEP_TABLES_PER_CONFIGURATION`] sub-step lengths each).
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
//! rates at both ends): with `ω_max h ≤ 0.5` the cubic follows the exact signal to about
//! `(ω_max h)^4 / 384 ≈ 2e-4` of its amplitude, so only a grazing contact shallower than that
//! can go unseen. A piece with a switch is bisected on the same dyadic grid, each half
//! propagated exactly from the left end of the bracket, down to pieces of
//! `dt / 2^K ≤` [`SWITCH_TIME_TOLERANCE`]: the switch time is located to within that
//! tolerance (the state there is the exact solution of the old configuration at the bracket's
//! right end, then the new configuration runs from it). The piece grid is fixed by `dt`, not
//! by where switches fall, so a switch costs about `2K` extra exact steps.

use crate::exact::{
    sin_cos, Discretisation, HarmonicSources, Harmonics, HARMONIC_COUNT, STEP_MATCH_RELATIVE,
};
use crate::parameters::Parameters;
use crate::simulation::{
    all_finite, fill_sources, substep_inputs, Model, OutputRows, SourcesAt, StepError, MAX_STEP,
};
use crate::state_space::{
    Input, InputMatrix, State, StateMatrix, StateSpace, INPUT_COUNT, MOTOR_FORCE, OUTPUT_COUNT,
    ROAD_DISPLACEMENT, ROAD_VELOCITY, STATE_COUNT, TYRE_LOAD_OUTPUT, TYRE_TOTAL_OUTPUT,
};
use crate::vehicle::{DOF_COUNT, WHEEL_COUNT};
use nalgebra::DMatrix;
use std::sync::Arc;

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
/// Sub-step lengths whose dyadic tables a configuration keeps (the oldest is dropped).
pub const STEP_TABLES_PER_CONFIGURATION: usize = 4;

/// Which wheels are on the road: bit i for wheel i + 1.
pub type ContactMask = u8;
/// Every wheel on the road.
pub const ALL_ON: ContactMask = (1 << WHEEL_COUNT) - 1;

/// A row's entries that are not zero, `(index, value)` in order: a dot product over them is
/// the dense row's, bit for bit (each term skipped is an exact zero). The wheels' rows touch a
/// few of the state's and the inputs' entries each, and the contact test evaluates them after
/// every piece.
#[derive(Debug, Clone, Default)]
struct SparseRow(Vec<(usize, f64)>);

impl SparseRow {
    fn of(dense: impl IntoIterator<Item = f64>) -> Self {
        SparseRow(
            dense
                .into_iter()
                .enumerate()
                .filter(|&(_, v)| v != 0.0)
                .collect(),
        )
    }

    #[inline]
    fn dot(&self, x: &[f64]) -> f64 {
        self.0.iter().fold(0.0, |s, &(j, v)| s + v * x[j])
    }
}

/// Whether a parameter set asks for unilateral contact.
pub fn is_unilateral(p: &Parameters) -> bool {
    p.tyre_contact != 0.0
}

/// The dyadic pieces `dt / 2^k` of one sub-step length, built when first needed.
#[derive(Debug, Clone)]
struct LevelTable {
    dt: f64,
    levels: Vec<Option<Arc<Discretisation>>>,
}

/// One contact configuration's linear system.
#[derive(Debug, Clone)]
struct Configuration {
    a: StateMatrix,
    b: InputMatrix,
    /// wheel i's centre acceleration `a_i·Ÿ = acc_x[i]·x + acc_u[i]·u`
    acc_x: [SparseRow; WHEEL_COUNT],
    acc_u: [SparseRow; WHEEL_COUNT],
    tables: Vec<LevelTable>,
}

impl Configuration {
    fn new(space: &StateSpace, mask: ContactMask) -> Self {
        let (mut a, mut b) = (space.a, space.b);
        if mask != ALL_ON {
            let v = &space.vehicle;
            let p = &v.parameters;
            let (mut k, mut c) = (v.stiffness, v.damping);
            for i in (0..WHEEL_COUNT).filter(|i| mask & (1 << i) == 0) {
                let row = v.wheel_rows.column(i);
                let aa = row * row.transpose();
                k -= aa * p.tyre_stiffness(i + 1);
                c -= aa * p.tyre_damping(i + 1);
                for r in 0..STATE_COUNT {
                    b[(r, ROAD_DISPLACEMENT + i)] = 0.0;
                    b[(r, ROAD_VELOCITY + i)] = 0.0;
                }
            }
            let n = DOF_COUNT;
            a.fixed_view_mut::<DOF_COUNT, DOF_COUNT>(n, 0)
                .copy_from(&(-space.mass_inverse * k));
            a.fixed_view_mut::<DOF_COUNT, DOF_COUNT>(n, n)
                .copy_from(&(-space.mass_inverse * c));
        }
        let rows = &space.vehicle.wheel_rows;
        let acc_x =
            std::array::from_fn(|i| {
                SparseRow::of((0..STATE_COUNT).map(|j| {
                    (0..DOF_COUNT).fold(0.0, |s, r| s + rows[(r, i)] * a[(DOF_COUNT + r, j)])
                }))
            });
        let acc_u =
            std::array::from_fn(|i| {
                SparseRow::of((0..INPUT_COUNT).map(|j| {
                    (0..DOF_COUNT).fold(0.0, |s, r| s + rows[(r, i)] * b[(DOF_COUNT + r, j)])
                }))
            });
        Configuration {
            a,
            b,
            acc_x,
            acc_u,
            tables: Vec::new(),
        }
    }

    /// The exact step of length `dt / 2^level` (tables per `dt` kept in use order).
    fn level(&mut self, sources: &HarmonicSources, dt: f64, level: usize) -> &Discretisation {
        let pos = self
            .tables
            .iter()
            .position(|t| (t.dt - dt).abs() <= STEP_MATCH_RELATIVE * dt);
        let pos = match pos {
            Some(p) => p,
            None => {
                if self.tables.len() == STEP_TABLES_PER_CONFIGURATION {
                    self.tables.remove(0);
                }
                self.tables.push(LevelTable {
                    dt,
                    levels: vec![None; finest_level(dt) + 1],
                });
                self.tables.len() - 1
            }
        };
        let (a, b) = (&self.a, &self.b);
        let table = &mut self.tables[pos];
        let dt = table.dt;
        if table.levels[level].is_none() {
            if level == 0 {
                // The whole sub-step as the linear stepper builds it (bit for bit the same).
                table.levels[0] = Some(Arc::new(Discretisation::new(a, b, sources, dt)));
            } else {
                // Every finer level at once: the finest by its Taylor series, each coarser
                // one as the square of the next (exp(2hX) = exp(hX)², one product each
                // instead of an exponential), all as increments over the identity.
                let finest = table.levels.len() - 1;
                let piece = |k: usize| dt / (1u64 << k) as f64;
                let x = Discretisation::augmented(a, b, sources);
                let mut increment_k = increment(&x, piece(finest));
                let identity = DMatrix::<f64>::identity(x.nrows(), x.ncols());
                for k in (1..=finest).rev() {
                    if k < finest {
                        increment_k = square_increment(&increment_k, piece(k + 1));
                    }
                    let e = &increment_k + &identity;
                    table.levels[k] =
                        Some(Arc::new(Discretisation::from_exponential(piece(k), &e)));
                }
            }
        }
        table.levels[level].as_ref().expect("built above")
    }
}

/// `exp(hX) - I` of the augmented matrix `x` by its Taylor series, for a step so short that
/// `‖hX‖ ≲ 1e-5`: four terms leave `‖hX‖⁵/120 ≈ 1e-27`, and the increment keeps its full
/// relative precision (`exp(hX)` itself would round it against the identity).
fn increment(x: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    let hx = x * h;
    let mut term = hx.clone();
    let mut sum = hx.clone();
    for j in 2..=4 {
        term = &term * &hx / j as f64;
        sum += &term;
    }
    sum
}

/// The increment `N = E - I` of the augmented exponential of a step `2h` from that of `h`,
/// `(I + N)² - I = 2N + N²`, by its blocks: with N's first block row `[D G Γ0 Γ1]` (`D = Φ - I`)
/// and the rest `[[0 V 0 0] [0 0 0 hI] [0 0 0 0]]` (`V = W - I`), the new first row is
/// `2[D G Γ0 Γ1] + D[D G Γ0 Γ1] + [0 GV 0 hΓ0]`, `V' = 2V + V²`, and the ramp block `2hI`:
/// a tenth of the dense product's work, and the increments never rounded against I.
fn square_increment(e: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    let (n, k, m) = (STATE_COUNT, HARMONIC_COUNT, INPUT_COUNT);
    let size = n + k + 2 * m;
    let mut out = e.clone();
    let top = e.view((0, 0), (n, size));
    let new_top = top * 2.0 + e.view((0, 0), (n, n)) * top;
    out.view_mut((0, 0), (n, size)).copy_from(&new_top);
    let g_v = e.view((0, n), (n, k)) * e.view((n, n), (k, k));
    let mut g = out.view_mut((0, n), (n, k));
    g += g_v;
    let gamma0 = e.view((0, n + k), (n, m)) * h;
    let mut g1 = out.view_mut((0, n + k + m), (n, m));
    g1 += gamma0;
    let v = e.view((n, n), (k, k)).into_owned();
    out.view_mut((n, n), (k, k))
        .copy_from(&(&v * 2.0 + &v * &v));
    for j in 0..m {
        out[(n + k + j, n + k + m + j)] = 2.0 * h;
    }
    out
}

/// The level K of the finest piece `dt / 2^K ≤` [`SWITCH_TIME_TOLERANCE`].
fn finest_level(dt: f64) -> usize {
    ((dt / SWITCH_TIME_TOLERANCE).log2().ceil().max(0.0) as usize).min(62)
}

/// Each wheel's deflection, would-be load and their rates at one time.
#[derive(Debug, Clone, Copy)]
struct Wheels {
    /// m
    delta: [f64; WHEEL_COUNT],
    /// m/s
    delta_rate: [f64; WHEEL_COUNT],
    /// N
    load: [f64; WHEEL_COUNT],
    /// N/s
    load_rate: [f64; WHEEL_COUNT],
    /// the wheel centre's acceleration `a_i·Ÿ`, m/s²
    acceleration: [f64; WHEEL_COUNT],
}

impl Wheels {
    /// The wheels whose tyre is on the road: `δ_i > 0` and `F_i > 0`.
    fn contact(&self) -> ContactMask {
        (0..WHEEL_COUNT).fold(0, |m, i| {
            if self.delta[i] > 0.0 && self.load[i] > 0.0 {
                m | (1 << i)
            } else {
                m
            }
        })
    }
}

/// Min and max over `[0, h]` of the cubic Hermite interpolant of values `p0`, `p1` and rates
/// `m0`, `m1` at its ends.
fn hermite_range(p0: f64, m0: f64, p1: f64, m1: f64, h: f64) -> (f64, f64) {
    let (d0, d1) = (h * m0, h * m1);
    let (mut lo, mut hi) = (p0.min(p1), p0.max(p1));
    // H'(s) = a s² + b s + c
    let a = 6.0 * p0 + 3.0 * d0 - 6.0 * p1 + 3.0 * d1;
    let b = -6.0 * p0 - 4.0 * d0 + 6.0 * p1 - 2.0 * d1;
    let c = d0;
    let mut consider = |s: f64| {
        if s > 0.0 && s < 1.0 {
            let (s2, s3) = (s * s, s * s * s);
            let v = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
                + (s3 - 2.0 * s2 + s) * d0
                + (-2.0 * s3 + 3.0 * s2) * p1
                + (s3 - s2) * d1;
            lo = lo.min(v);
            hi = hi.max(v);
        }
    };
    if a.abs() <= 1e-300 {
        if b != 0.0 {
            consider(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let r = disc.sqrt();
            consider((-b + r) / (2.0 * a));
            consider((-b - r) / (2.0 * a));
        }
    }
    (lo, hi)
}

/// Whether the contact may have changed in a piece of length `h` (from `wa` to `wb`, under
/// the configuration `mask`): at its end, or inside it by the Hermite interpolants.
fn switch_inside(mask: ContactMask, wa: &Wheels, wb: &Wheels, h: f64) -> bool {
    if wb.contact() != mask {
        return true;
    }
    // The cubic is within (4/27) h (|m0| + |m1|) of the values' range (the Hermite basis of
    // the rates peaks at 4/27): most pieces are decided by that bound alone.
    let reach = |p0: f64, m0: f64, p1: f64, m1: f64| {
        let slack = 4.0 / 27.0 * h * (m0.abs() + m1.abs());
        (p0.min(p1) - slack, p0.max(p1) + slack)
    };
    (0..WHEEL_COUNT).any(|i| {
        let (da, db) = (wa.delta[i], wb.delta[i]);
        let (dra, drb) = (wa.delta_rate[i], wb.delta_rate[i]);
        let (fa, fb) = (wa.load[i], wb.load[i]);
        let (fra, frb) = (wa.load_rate[i], wb.load_rate[i]);
        if mask & (1 << i) != 0 {
            (reach(da, dra, db, drb).0 <= 0.0 && hermite_range(da, dra, db, drb, h).0 <= 0.0)
                || (reach(fa, fra, fb, frb).0 <= 0.0 && hermite_range(fa, fra, fb, frb, h).0 <= 0.0)
        } else {
            (reach(da, dra, db, drb).1 > 0.0 && hermite_range(da, dra, db, drb, h).1 > 0.0)
                && (reach(fa, fra, fb, frb).1 > 0.0 && hermite_range(fa, fra, fb, frb, h).1 > 0.0)
        }
    })
}

/// The constants of the contact test.
#[derive(Debug, Clone)]
struct Tyres {
    /// wheel centres' rows `a_i` (over the displacements; the same over the velocities)
    rows: [SparseRow; WHEEL_COUNT],
    /// static deflection `F_static_i / K(6+i)`, m
    static_deflection: [f64; WHEEL_COUNT],
    stiffness: [f64; WHEEL_COUNT],
    damping: [f64; WHEEL_COUNT],
    /// `F_static_i`, N
    static_load: [f64; WHEEL_COUNT],
}

impl Tyres {
    fn new(space: &StateSpace) -> Self {
        let v = &space.vehicle;
        let p = &v.parameters;
        let stiffness = std::array::from_fn(|i| p.tyre_stiffness(i + 1));
        Tyres {
            rows: std::array::from_fn(|i| SparseRow::of(v.wheel_rows.column(i).iter().copied())),
            static_deflection: std::array::from_fn(|i| v.static_loads[i] / stiffness[i]),
            stiffness,
            damping: std::array::from_fn(|i| p.tyre_damping(i + 1)),
            static_load: v.static_loads,
        }
    }

    /// The wheels at state `x` with inputs `u` (flight forces included) changing at `du`,
    /// under `configuration` (which sets the accelerations).
    fn wheels(&self, configuration: &Configuration, x: &State, u: &[f64], du: &[f64]) -> Wheels {
        let mut w = Wheels {
            delta: [0.0; WHEEL_COUNT],
            delta_rate: [0.0; WHEEL_COUNT],
            load: [0.0; WHEEL_COUNT],
            load_rate: [0.0; WHEEL_COUNT],
            acceleration: [0.0; WHEEL_COUNT],
        };
        for i in 0..WHEEL_COUNT {
            let (mut y, mut yd) = (0.0, 0.0);
            for &(r, a) in &self.rows[i].0 {
                y += a * x[r];
                yd += a * x[DOF_COUNT + r];
            }
            let acc = configuration.acc_x[i].dot(x.as_slice()) + configuration.acc_u[i].dot(u);
            let delta = self.static_deflection[i] + u[ROAD_DISPLACEMENT + i] - y;
            let rate = u[ROAD_VELOCITY + i] - yd;
            let second = du[ROAD_VELOCITY + i] - acc;
            w.delta[i] = delta;
            w.delta_rate[i] = rate;
            w.load[i] = self.stiffness[i] * delta + self.damping[i] * rate;
            w.load_rate[i] = self.stiffness[i] * rate + self.damping[i] * second;
            w.acceleration[i] = acc;
        }
        w
    }

    /// `w` with the road's acceleration `du` of another sub-step (the state and the inputs
    /// the same): only the load rates change.
    fn with_road_acceleration(&self, w: &Wheels, du: &[f64]) -> Wheels {
        let mut w = *w;
        for i in 0..WHEEL_COUNT {
            let second = du[ROAD_VELOCITY + i] - w.acceleration[i];
            w.load_rate[i] = self.stiffness[i] * w.delta_rate[i] + self.damping[i] * second;
        }
        w
    }

    /// Each tyre's deflection `δ_i`, m, and would-be load `F_i`, N, at state `x` with inputs `u`.
    fn loads(&self, x: &State, u: &[f64]) -> ([f64; WHEEL_COUNT], [f64; WHEEL_COUNT]) {
        let mut delta = [0.0; WHEEL_COUNT];
        let mut load = [0.0; WHEEL_COUNT];
        for i in 0..WHEEL_COUNT {
            let (mut y, mut yd) = (0.0, 0.0);
            for &(r, a) in &self.rows[i].0 {
                y += a * x[r];
                yd += a * x[DOF_COUNT + r];
            }
            delta[i] = self.static_deflection[i] + u[ROAD_DISPLACEMENT + i] - y;
            let rate = u[ROAD_VELOCITY + i] - yd;
            load[i] = self.stiffness[i] * delta[i] + self.damping[i] * rate;
        }
        (delta, load)
    }

    /// The wheels on the road at state `x` with inputs `u`.
    fn contact(&self, x: &State, u: &[f64]) -> ContactMask {
        let (delta, load) = self.loads(x, u);
        (0..WHEEL_COUNT).fold(0, |m, i| {
            if delta[i] > 0.0 && load[i] > 0.0 {
                m | (1 << i)
            } else {
                m
            }
        })
    }

    /// Adds the flight forces `-F_static_i` of the wheels off the road to the motor inputs.
    fn add_flight_forces(&self, mask: ContactMask, u: &mut [f64]) {
        for i in (0..WHEEL_COUNT).filter(|i| mask & (1 << i) == 0) {
            u[MOTOR_FORCE + i] -= self.static_load[i];
        }
    }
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
    /// the external inputs and slopes of the last step
    last_external: Option<(Input, Input)>,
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
        let mut sim = ContactSimulator {
            tones_on,
            tyres,
            model,
            state: State::zeros(),
            time: 0.0,
            mask: ALL_ON,
            configurations: vec![None; CONFIGURATION_COUNT],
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

    /// Restores a state, time and contact configuration (rollback).
    pub fn restore(&mut self, state: State, time: f64, contact: ContactMask) {
        self.end_wheels = None;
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
        self.mask = contact & ALL_ON;
    }

    /// Advances by `h` with external inputs `external + τ slope` (as [`crate::Simulator::step`]).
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
        let n = crate::simulation::substep_count_kept(&self.model, &mut self.substeps, h);
        let dt = h / n as f64;
        let per_dt = 1.0 / dt;
        let start = self.time;
        if self.last_external != Some((*external, *slope)) {
            self.end_wheels = None;
            self.last_external = Some((*external, *slope));
        }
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
            // The inputs as the linear stepper holds them.
            let (u0, du) = substep_inputs(
                external,
                slope,
                ta - start,
                self.model.road.is_some().then_some((at, next, per_dt)),
            );
            let harmonics = at.harmonics;
            self.advance_substep(ta, dt, &harmonics, &u0, &du);
            self.current = b;
        }
        self.time = start + h;
        Ok(())
    }

    /// The generator states at time `t` of the tones that are on.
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
    fn inputs_at(
        &self,
        mask: ContactMask,
        u0: &[f64; INPUT_COUNT],
        du: &[f64; INPUT_COUNT],
        tau: f64,
    ) -> [f64; INPUT_COUNT] {
        let mut u = *u0;
        if tau != 0.0 {
            for (u, d) in u.iter_mut().zip(du) {
                *u += d * tau;
            }
        }
        self.tyres.add_flight_forces(mask, &mut u);
        u
    }

    /// The exact state at the end of the piece of `level` that starts `from` finest units
    /// (of `dt / 2^K`) into the sub-step starting at `ta`, from `x` there, under configuration
    /// `mask`, and the wheels there (one look-up of the configuration for both).
    #[allow(clippy::too_many_arguments)]
    fn piece(
        &mut self,
        mask: ContactMask,
        x: &State,
        ta: f64,
        dt: f64,
        unit: f64,
        from: u64,
        level: usize,
        harmonics_a: &Harmonics,
        u0: &[f64; INPUT_COUNT],
        du: &[f64; INPUT_COUNT],
    ) -> (State, Wheels) {
        let tau = from as f64 * unit;
        let len: u64 = 1 << (self.dyadic.1 - level);
        let u = self.inputs_at(mask, u0, du, tau);
        let u_end = self.inputs_at(mask, u0, du, (from + len) as f64 * unit);
        let w = if from == 0 {
            *harmonics_a
        } else {
            self.harmonics_at(ta + tau)
        };
        let configuration = configuration(&mut self.configurations, &self.model.space, mask);
        let mut next = *x;
        configuration
            .level(&self.model.sources, dt, level)
            .step_fused_in_place(&mut next, &w, &u, du);
        let wheels = self.tyres.wheels(configuration, &next, &u_end, du);
        (next, wheels)
    }

    fn wheels_at(
        &mut self,
        mask: ContactMask,
        x: &State,
        u0: &[f64; INPUT_COUNT],
        du: &[f64; INPUT_COUNT],
        tau: f64,
    ) -> Wheels {
        let u = self.inputs_at(mask, u0, du, tau);
        let configuration = configuration(&mut self.configurations, &self.model.space, mask);
        self.tyres.wheels(configuration, x, &u, du)
    }

    /// One sub-step `[ta, ta + dt]` with inputs `u0 + τ du`, switches located inside it.
    fn advance_substep(
        &mut self,
        ta: f64,
        dt: f64,
        harmonics_a: &Harmonics,
        u0: &[f64; INPUT_COUNT],
        du: &[f64; INPUT_COUNT],
    ) {
        if self.dyadic.0 != dt {
            let finest = finest_level(dt);
            let mut coarsest = 0;
            while coarsest < finest && dt / (1u64 << coarsest) as f64 > self.detection_length {
                coarsest += 1;
            }
            self.dyadic = (dt, finest, coarsest);
        }
        let (_, finest, coarsest) = self.dyadic;
        let total: u64 = 1 << finest;
        let unit = dt / total as f64;
        let mut mask = self.mask;
        let mut x = self.state;
        // The last sub-step's end is this one's start: its wheels serve (the test sees them,
        // never the dynamics) while the state has not been restored, the configuration is
        // the same and the external inputs are those of the last step (the sources' values
        // there agree with the hold's end value to rounding).
        let mut wa = match &self.end_wheels {
            Some((m, w)) if *m == mask => self.tyres.with_road_acceleration(w, du),
            _ => self.wheels_at(mask, &x, u0, du, 0.0),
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
            let (xb, wb) = self.piece(mask, &x, ta, dt, unit, pos, level, harmonics_a, u0, du);
            if located >= MAX_SWITCHES_PER_SUBSTEP
                || !switch_inside(mask, &wa, &wb, len as f64 * unit)
            {
                if wb.contact() != mask {
                    // Past the switch budget: follow the contact at the pieces' ends.
                    mask = wb.contact();
                    wa = self.wheels_at(mask, &xb, u0, du, (pos + len) as f64 * unit);
                } else {
                    wa = wb;
                }
                x = xb;
                pos += len;
                continue;
            }
            // Bisect: the bracket [lo, lo + 2^(finest - l)], its right end's state kept.
            self.searches += 1;
            let (mut lo, mut x_lo, mut w_lo) = (pos, x, wa);
            let (mut x_hi, mut w_hi) = (xb, wb);
            for l in level + 1..=finest {
                let half: u64 = 1 << (finest - l);
                let (x_mid, w_mid) =
                    self.piece(mask, &x_lo, ta, dt, unit, lo, l, harmonics_a, u0, du);
                if switch_inside(mask, &w_lo, &w_mid, half as f64 * unit) {
                    (x_hi, w_hi) = (x_mid, w_mid);
                } else {
                    (lo, x_lo, w_lo) = (lo + half, x_mid, w_mid);
                }
            }
            pos = lo + 1;
            x = x_hi;
            let contact = w_hi.contact();
            if contact != mask {
                located += 1;
                self.switches += 1;
                self.last_switch = Some(ta + pos as f64 * unit);
                mask = contact;
                wa = self.wheels_at(mask, &x, u0, du, pos as f64 * unit);
            } else {
                wa = w_hi;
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

fn configuration<'a>(
    configurations: &'a mut [Option<Box<Configuration>>],
    space: &StateSpace,
    mask: ContactMask,
) -> &'a mut Configuration {
    configurations[mask as usize].get_or_insert_with(|| Box::new(Configuration::new(space, mask)))
}
