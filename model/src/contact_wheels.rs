//! The contact test of [`crate::contact`]: each tyre's deflection, would-be load and their
//! rates from the state and the inputs, and whether a piece may hold a switch (at its end,
//! or inside it by the cubic Hermite interpolants of those values and rates).

use super::configuration::Configuration;
use super::{ContactMask, ALL_ON};
use crate::exact::Harmonics;
use crate::state_space::{State, StateSpace, MOTOR_FORCE, ROAD_DISPLACEMENT, ROAD_VELOCITY};
use crate::vehicle::{DOF_COUNT, WHEEL_COUNT};

/// The columns of a few rows side by side (one row a wheel) that are not all zero, with
/// their indices: the rows' products with a vector advance together, a column at a time.
#[derive(Debug, Clone, Default)]
pub(super) struct Columns(Vec<(usize, [f64; WHEEL_COUNT])>);

impl Columns {
    pub(super) fn of(dense: impl IntoIterator<Item = [f64; WHEEL_COUNT]>) -> Self {
        Columns(
            dense
                .into_iter()
                .enumerate()
                .filter(|(_, c)| c.iter().any(|&v| v != 0.0))
                .collect(),
        )
    }

    /// Adds the rows' products with `x` to `sum`.
    #[inline(always)]
    pub(super) fn add_product(&self, x: &[f64], sum: &mut [f64; WHEEL_COUNT]) {
        for (j, column) in &self.0 {
            let v = x[*j];
            for i in 0..WHEEL_COUNT {
                sum[i] += column[i] * v;
            }
        }
    }
}

/// The wheel centres' accelerations of one configuration, by the state, the inputs and the
/// tones' generator states.
#[derive(Debug, Clone)]
pub(super) struct WheelColumns {
    pub(super) state: Columns,
    pub(super) inputs: Columns,
    pub(super) harmonics: Columns,
}

/// Each wheel's deflection, would-be load and their rates at one time.
#[derive(Debug, Clone, Copy)]
pub(super) struct Wheels {
    /// m
    pub(super) delta: [f64; WHEEL_COUNT],
    /// m/s
    pub(super) delta_rate: [f64; WHEEL_COUNT],
    /// N
    pub(super) load: [f64; WHEEL_COUNT],
    /// N/s
    pub(super) load_rate: [f64; WHEEL_COUNT],
    /// the wheel centre's acceleration `a_i·Ÿ`, m/s²
    pub(super) acceleration: [f64; WHEEL_COUNT],
}

impl Wheels {
    /// The wheels whose tyre is on the road: `δ_i > 0` and `F_i > 0`.
    pub(super) fn contact(&self) -> ContactMask {
        (0..WHEEL_COUNT).fold(0, |m, i| {
            if self.delta[i] > 0.0 && self.load[i] > 0.0 {
                m | (1 << i)
            } else {
                m
            }
        })
    }
}

/// The cubic Hermite interpolant of values `p0`, `p1` and scaled rates `d0 = h m0`,
/// `d1 = h m1` at the fraction `s` of its piece.
#[inline(always)]
fn hermite_at(p0: f64, d0: f64, p1: f64, d1: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * p0
        + (s3 - 2.0 * s2 + s) * d0
        + (-2.0 * s3 + 3.0 * s2) * p1
        + (s3 - s2) * d1
}

/// The first fraction `s` of a piece of length `h` at which the cubic Hermite interpolant of
/// values `p0`, `p1` and rates `m0`, `m1` falls to 0 or below (`falling`) or rises above 0
/// (not `falling`); None: nowhere in the piece. The cubic is monotone between the roots of
/// its derivative: the first stretch whose end is past 0 holds the crossing, bisected on the
/// cubic (arithmetic only: this is an estimate, which [`super::ContactSimulator`]'s search
/// checks by exact pieces).
fn first_crossing(p0: f64, m0: f64, p1: f64, m1: f64, h: f64, falling: bool) -> Option<f64> {
    let past = |v: f64| if falling { v <= 0.0 } else { v > 0.0 };
    if past(p0) {
        return Some(0.0);
    }
    let (d0, d1) = (h * m0, h * m1);
    // H'(s) = a s² + b s + c, as in `hermite_range`
    let a = 6.0 * p0 + 3.0 * d0 - 6.0 * p1 + 3.0 * d1;
    let b = -6.0 * p0 - 4.0 * d0 + 6.0 * p1 - 2.0 * d1;
    let c = d0;
    let mut ends = [2.0f64; 3];
    if a.abs() <= 1e-300 {
        if b != 0.0 {
            ends[0] = -c / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let r = disc.sqrt();
            ends[0] = (-b + r) / (2.0 * a);
            ends[1] = (-b - r) / (2.0 * a);
        }
    }
    ends[2] = 1.0;
    for e in ends.iter_mut() {
        if !(*e > 0.0 && *e < 1.0) {
            *e = 1.0;
        }
    }
    ends.sort_by(f64::total_cmp);
    let mut left = 0.0;
    for right in ends {
        if past(hermite_at(p0, d0, p1, d1, right)) {
            let (mut l, mut r) = (left, right);
            for _ in 0..48 {
                let m = 0.5 * (l + r);
                if past(hermite_at(p0, d0, p1, d1, m)) {
                    r = m;
                } else {
                    l = m;
                }
            }
            return Some(r);
        }
        left = right;
    }
    None
}

/// The earliest fraction of a piece of length `h` (from `wa` to `wb`, under `mask`) at which
/// the Hermite interpolants show the contact changing: a wheel on the road whose deflection
/// or load falls to 0, a wheel off it whose deflection and load are both above 0 (the later
/// of their first rises). None: nowhere (then the search halves the bracket).
pub(super) fn switch_estimate(mask: ContactMask, wa: &Wheels, wb: &Wheels, h: f64) -> Option<f64> {
    let mut first: Option<f64> = None;
    for i in 0..WHEEL_COUNT {
        let on = mask & (1 << i) != 0;
        let delta = first_crossing(
            wa.delta[i],
            wa.delta_rate[i],
            wb.delta[i],
            wb.delta_rate[i],
            h,
            on,
        );
        let load = first_crossing(
            wa.load[i],
            wa.load_rate[i],
            wb.load[i],
            wb.load_rate[i],
            h,
            on,
        );
        let s = if on {
            match (delta, load) {
                (Some(d), Some(l)) => Some(d.min(l)),
                (d, l) => d.or(l),
            }
        } else {
            delta.zip(load).map(|(d, l)| d.max(l))
        };
        if let Some(s) = s {
            first = Some(first.map_or(s, |f| f.min(s)));
        }
    }
    first
}

/// Min and max over `[0, h]` of the cubic Hermite interpolant of values `p0`, `p1` and rates
/// `m0`, `m1` at its ends.
#[inline(always)]
fn hermite_range(p0: f64, m0: f64, p1: f64, m1: f64, h: f64) -> (f64, f64) {
    let (d0, d1) = (h * m0, h * m1);
    let (mut lo, mut hi) = (p0.min(p1), p0.max(p1));
    // H'(s) = a s² + b s + c
    let a = 6.0 * p0 + 3.0 * d0 - 6.0 * p1 + 3.0 * d1;
    let b = -6.0 * p0 - 4.0 * d0 + 6.0 * p1 - 2.0 * d1;
    let c = d0;
    let mut consider = |s: f64| {
        if s > 0.0 && s < 1.0 {
            let v = hermite_at(p0, d0, p1, d1, s);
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
#[inline(always)]
pub(super) fn switch_inside(mask: ContactMask, wa: &Wheels, wb: &Wheels, h: f64) -> bool {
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
pub(super) struct Tyres {
    /// wheel centres' rows `a_i` side by side (over the displacements; the same over the
    /// velocities)
    rows: Columns,
    /// static deflection `F_static_i / K(6+i)`, m
    static_deflection: [f64; WHEEL_COUNT],
    stiffness: [f64; WHEEL_COUNT],
    damping: [f64; WHEEL_COUNT],
    /// `F_static_i`, N
    pub(super) static_load: [f64; WHEEL_COUNT],
}

impl Tyres {
    pub(super) fn new(space: &StateSpace) -> Self {
        let v = &space.vehicle;
        let p = &v.parameters;
        let stiffness = std::array::from_fn(|i| p.tyre_stiffness(i + 1));
        Tyres {
            rows: Columns::of(
                (0..DOF_COUNT).map(|r| std::array::from_fn(|i| v.wheel_rows[(r, i)])),
            ),
            static_deflection: std::array::from_fn(|i| v.static_loads[i] / stiffness[i]),
            stiffness,
            damping: std::array::from_fn(|i| p.tyre_damping(i + 1)),
            static_load: v.static_loads,
        }
    }

    /// The wheels at state `x` with inputs `u` (flight forces included) changing at `du` and
    /// the generator state `w` of the built-in tones, under `configuration` (which sets the
    /// accelerations: the tones' forces act on the wheels too, the motors' at their centres).
    #[inline(always)]
    pub(super) fn wheels(
        &self,
        configuration: &Configuration,
        x: &State,
        u: &[f64],
        du: &[f64],
        w: &Harmonics,
    ) -> Wheels {
        let mut wheels = Wheels {
            delta: [0.0; WHEEL_COUNT],
            delta_rate: [0.0; WHEEL_COUNT],
            load: [0.0; WHEEL_COUNT],
            load_rate: [0.0; WHEEL_COUNT],
            acceleration: [0.0; WHEEL_COUNT],
        };
        let (y, yd) = self.positions(x);
        let mut acc = [0.0; WHEEL_COUNT];
        let columns = &configuration.acceleration;
        columns.state.add_product(x.as_slice(), &mut acc);
        columns.inputs.add_product(u, &mut acc);
        columns.harmonics.add_product(w.as_slice(), &mut acc);
        for i in 0..WHEEL_COUNT {
            let (y, yd, acc) = (y[i], yd[i], acc[i]);
            let delta = self.static_deflection[i] + u[ROAD_DISPLACEMENT + i] - y;
            let rate = u[ROAD_VELOCITY + i] - yd;
            let second = du[ROAD_VELOCITY + i] - acc;
            wheels.delta[i] = delta;
            wheels.delta_rate[i] = rate;
            wheels.load[i] = self.stiffness[i] * delta + self.damping[i] * rate;
            wheels.load_rate[i] = self.stiffness[i] * rate + self.damping[i] * second;
            wheels.acceleration[i] = acc;
        }
        wheels
    }

    /// The wheel centres' displacements `a_i·Y`, m, and velocities `a_i·Ẏ`, m/s.
    #[inline(always)]
    fn positions(&self, x: &State) -> ([f64; WHEEL_COUNT], [f64; WHEEL_COUNT]) {
        let (mut y, mut yd) = ([0.0; WHEEL_COUNT], [0.0; WHEEL_COUNT]);
        self.rows.add_product(&x.as_slice()[..DOF_COUNT], &mut y);
        self.rows.add_product(&x.as_slice()[DOF_COUNT..], &mut yd);
        (y, yd)
    }

    /// `w` with the road's acceleration `du` of another sub-step (the state and the inputs
    /// the same): only the load rates change.
    #[inline(always)]
    pub(super) fn with_road_acceleration(&self, w: &Wheels, du: &[f64]) -> Wheels {
        let mut w = *w;
        self.set_road_acceleration(&mut w, du);
        w
    }

    /// [`Tyres::with_road_acceleration`] in place.
    #[inline(always)]
    pub(super) fn set_road_acceleration(&self, w: &mut Wheels, du: &[f64]) {
        for i in 0..WHEEL_COUNT {
            let second = du[ROAD_VELOCITY + i] - w.acceleration[i];
            w.load_rate[i] = self.stiffness[i] * w.delta_rate[i] + self.damping[i] * second;
        }
    }

    /// Each tyre's deflection `δ_i`, m, and would-be load `F_i`, N, at state `x` with inputs `u`.
    pub(super) fn loads(&self, x: &State, u: &[f64]) -> ([f64; WHEEL_COUNT], [f64; WHEEL_COUNT]) {
        let mut delta = [0.0; WHEEL_COUNT];
        let mut load = [0.0; WHEEL_COUNT];
        let (y, yd) = self.positions(x);
        for i in 0..WHEEL_COUNT {
            delta[i] = self.static_deflection[i] + u[ROAD_DISPLACEMENT + i] - y[i];
            let rate = u[ROAD_VELOCITY + i] - yd[i];
            load[i] = self.stiffness[i] * delta[i] + self.damping[i] * rate;
        }
        (delta, load)
    }

    /// The wheels on the road at state `x` with inputs `u`.
    pub(super) fn contact(&self, x: &State, u: &[f64]) -> ContactMask {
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
    pub(super) fn add_flight_forces(&self, mask: ContactMask, u: &mut [f64]) {
        if mask == ALL_ON {
            return;
        }
        for i in (0..WHEEL_COUNT).filter(|i| mask & (1 << i) == 0) {
            u[MOTOR_FORCE + i] -= self.static_load[i];
        }
    }
}
