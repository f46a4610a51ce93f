//! The vehicle: degrees of freedom, points, elements, and the matrices of paper eq. 19,
//! assembled from the geometry of `docs/model.md` rather than typed in.
//!
//! `M Ÿ + C Ẏ + K Y = Kt q + Ct q̇ + Ad Fd + Ae Fe`, Y the 11 DOFs in the spec's order.

use crate::parameters::{ParameterError, Parameters};
use nalgebra::{SMatrix, SVector};

/// Number of degrees of freedom.
pub const DOF_COUNT: usize = 11;
/// Number of wheels (and tyres, road inputs and motors).
pub const WHEEL_COUNT: usize = 6;

/// The degrees of freedom in the spec's order: (name, meaning, unit).
pub const DOFS: [(&str, &str, &str); DOF_COUNT] = [
    ("z_a", "bounce of the sprung mass at G", "m"),
    (
        "alpha",
        "pitch of the sprung mass (> 0 lifts the rear)",
        "rad",
    ),
    (
        "theta_1",
        "roll of the front frame (> 0 lifts the left side)",
        "rad",
    ),
    ("theta_2", "roll of the rear frame", "rad"),
    ("z_w1", "vertical displacement of the front-left wheel", "m"),
    (
        "z_w2",
        "vertical displacement of the front-right wheel",
        "m",
    ),
    (
        "beta_1",
        "angle of the left balance beam (> 0 lifts its rear end)",
        "rad",
    ),
    ("beta_2", "angle of the right balance beam", "rad"),
    ("z_e", "bounce of the engine at its centre of gravity", "m"),
    ("alpha_e", "engine pitch", "rad"),
    ("theta_e", "engine roll", "rad"),
];

/// A row vector that maps Y to one vertical displacement.
pub type Row = SVector<f64, DOF_COUNT>;
pub type Matrix11 = SMatrix<f64, DOF_COUNT, DOF_COUNT>;
/// One column per wheel.
pub type WheelMatrix = SMatrix<f64, DOF_COUNT, WHEEL_COUNT>;

fn unit(i: usize) -> Row {
    let mut r = Row::zeros();
    r[i] = 1.0;
    r
}

const Z_A: usize = 0;
const ALPHA: usize = 1;
const THETA_1: usize = 2;
const THETA_2: usize = 3;
const Z_W1: usize = 4;
const Z_W2: usize = 5;
const BETA_1: usize = 6;
const BETA_2: usize = 7;
const Z_E: usize = 8;
const ALPHA_E: usize = 9;
const THETA_E: usize = 10;

/// The points of the spec's geometry table, each as the row of its vertical displacement.
pub struct Points<'a> {
    p: &'a Parameters,
}

impl<'a> Points<'a> {
    pub fn new(p: &'a Parameters) -> Self {
        Points { p }
    }

    /// A point (x, y) of the front frame: `z_a - x alpha + y theta_1`.
    pub fn front_frame(&self, x: f64, y: f64) -> Row {
        unit(Z_A) - x * unit(ALPHA) + y * unit(THETA_1)
    }

    /// A point (x, y) of the rear frame: `z_a - x alpha + y theta_2`.
    pub fn rear_frame(&self, x: f64, y: f64) -> Row {
        unit(Z_A) - x * unit(ALPHA) + y * unit(THETA_2)
    }

    /// A point (x, y) of the engine: `z_e - (x - x_eng) alpha_e + y theta_e`.
    pub fn engine(&self, x: f64, y: f64) -> Row {
        unit(Z_E) - (x - self.engine_x()) * unit(ALPHA_E) + y * unit(THETA_E)
    }

    /// x of the engine's centre of gravity, `L6 + L8 + L9/2`, m.
    pub fn engine_x(&self) -> f64 {
        self.p.L6 + self.p.L8 + self.p.L9 / 2.0
    }

    /// The bogie pivot of the left (`left = true`) or right balance beam.
    pub fn bogie_pivot(&self, left: bool) -> Row {
        let p = self.p;
        let y = if left { p.L5 / 2.0 } else { -p.L5 / 2.0 };
        self.rear_frame(-(p.L2 + p.L3 / 2.0), y)
    }

    /// The centre of wheel i = 1..=6.
    pub fn wheel(&self, i: usize) -> Row {
        let half_beam = self.p.L3 / 2.0;
        match i {
            1 => unit(Z_W1),
            2 => unit(Z_W2),
            3 => self.bogie_pivot(true) - half_beam * unit(BETA_1),
            4 => self.bogie_pivot(false) - half_beam * unit(BETA_2),
            5 => self.bogie_pivot(true) + half_beam * unit(BETA_1),
            6 => self.bogie_pivot(false) + half_beam * unit(BETA_2),
            _ => panic!("wheel index {i} out of 1..=6"),
        }
    }

    /// The top of the front suspension, left or right.
    pub fn suspension_top(&self, left: bool) -> Row {
        let y = if left {
            self.p.L4 / 2.0
        } else {
            -self.p.L4 / 2.0
        };
        self.front_frame(self.p.L1, y)
    }

    /// The cab point, (L6, 0) on the front frame: where `F_cab` acts.
    pub fn cab(&self) -> Row {
        self.front_frame(self.p.L6, 0.0)
    }

    /// The hitch, (-(L2 + L3 + L_hitch), 0) on the rear frame: where `F_hitch` acts.
    pub fn hitch(&self) -> Row {
        let p = self.p;
        self.rear_frame(-(p.L2 + p.L3 + p.L_hitch), 0.0)
    }

    /// The engine mounts 5 (front left), 6 (front right), 7 (rear left), 8 (rear right) as
    /// (x, y) on the front frame and the engine.
    pub fn engine_mounts(&self) -> [(f64, f64); 4] {
        let p = self.p;
        let rear = p.L6 + p.L8;
        let front = rear + p.L9;
        [
            (front, p.Lf / 2.0),
            (front, -p.Lf / 2.0),
            (rear, p.Lr / 2.0),
            (rear, -p.Lr / 2.0),
        ]
    }
}

/// A linear spring–damper between two points (or a point and the road): deflection `a·Y`.
pub struct SpringDamper {
    pub name: &'static str,
    pub row: Row,
    /// N/m
    pub stiffness: f64,
    /// N s/m
    pub damping: f64,
}

/// The spring–damper elements of the suspension and engine mounts (the tyres are separate
/// because each also has a road input).
pub fn elements(p: &Parameters) -> Vec<SpringDamper> {
    let pts = Points::new(p);
    let mut out = vec![
        SpringDamper {
            name: "front suspension left",
            row: pts.suspension_top(true) - pts.wheel(1),
            stiffness: p.K1,
            damping: p.C1,
        },
        SpringDamper {
            name: "front suspension right",
            row: pts.suspension_top(false) - pts.wheel(2),
            stiffness: p.K2,
            damping: p.C2,
        },
    ];
    const MOUNT_NAMES: [&str; 4] = [
        "engine mount 5 (front left)",
        "engine mount 6 (front right)",
        "engine mount 7 (rear left)",
        "engine mount 8 (rear right)",
    ];
    for (name, (x, y)) in MOUNT_NAMES.into_iter().zip(pts.engine_mounts()) {
        out.push(SpringDamper {
            name,
            row: pts.engine(x, y) - pts.front_frame(x, y),
            stiffness: p.Ke,
            damping: p.Ce,
        });
    }
    out
}

/// The matrices of eq. 19, and the rows the outputs are read from.
#[derive(Debug, Clone)]
pub struct Vehicle {
    pub parameters: Parameters,
    /// mass matrix, kg and kg m²
    pub mass: Matrix11,
    /// stiffness matrix K
    pub stiffness: Matrix11,
    /// damping matrix C
    pub damping: Matrix11,
    /// Kt: column i is tyre i's stiffness times wheel i's row
    pub road_stiffness: WheelMatrix,
    /// Ct: column i is tyre i's damping times wheel i's row
    pub road_damping: WheelMatrix,
    /// Ad: column i is wheel i's row (motor force at the wheel centre, positive up)
    pub motor_input: WheelMatrix,
    /// Ae: the unit column of `z_e` (engine force at its centre of gravity, positive up)
    pub engine_input: Row,
    /// wheel centres' rows, wheel 1..6 in columns 0..5
    pub wheel_rows: WheelMatrix,
    /// the cab point (coupling port `F_cab`)
    pub cab_row: Row,
    /// the hitch (coupling port `F_hitch`)
    pub hitch_row: Row,
    pub suspension_rows: [Row; 2],
    pub rear_frame_row: Row,
    /// Static tyre loads `F_static_1..6`, N, positive in compression (see
    /// [`Vehicle::static_tyre_loads`]).
    pub static_loads: [f64; WHEEL_COUNT],
}

/// The rigid unit vertical translation r: `z_a`, `z_w1`, `z_w2` and `z_e` = 1, the rest 0
/// (every point of every body rises by 1; the beams and rotations stay).
pub fn rigid_vertical_translation() -> Row {
    unit(Z_A) + unit(Z_W1) + unit(Z_W2) + unit(Z_E)
}

impl Vehicle {
    /// Assembles the model; refuses an invalid parameter set or a singular M or K.
    pub fn new(p: &Parameters) -> Result<Vehicle, ParameterError> {
        p.validate()?;
        let pts = Points::new(p);
        let wheel_rows = WheelMatrix::from_fn(|r, c| pts.wheel(c + 1)[r]);

        let mut mass = Matrix11::from_diagonal(&Row::from_column_slice(&[
            p.M0, p.I1, p.I2, p.I3, 0.0, 0.0, p.I_beam, p.I_beam, p.Me, p.Ie1, p.Ie2,
        ]));
        for i in 1..=WHEEL_COUNT {
            let a = pts.wheel(i);
            mass += p.wheel_mass(i) * a * a.transpose();
        }

        let mut stiffness = Matrix11::zeros();
        let mut damping = Matrix11::zeros();
        for e in elements(p) {
            stiffness += e.stiffness * e.row * e.row.transpose();
            damping += e.damping * e.row * e.row.transpose();
        }
        let mut road_stiffness = WheelMatrix::zeros();
        let mut road_damping = WheelMatrix::zeros();
        for i in 1..=WHEEL_COUNT {
            let a = pts.wheel(i);
            stiffness += p.tyre_stiffness(i) * a * a.transpose();
            damping += p.tyre_damping(i) * a * a.transpose();
            road_stiffness.set_column(i - 1, &(p.tyre_stiffness(i) * a));
            road_damping.set_column(i - 1, &(p.tyre_damping(i) * a));
        }

        let mut vehicle = Vehicle {
            parameters: *p,
            mass,
            stiffness,
            damping,
            road_stiffness,
            road_damping,
            motor_input: wheel_rows,
            engine_input: unit(Z_E),
            wheel_rows,
            cab_row: pts.cab(),
            hitch_row: pts.hitch(),
            suspension_rows: [pts.suspension_top(true), pts.suspension_top(false)],
            rear_frame_row: pts.bogie_pivot(true),
            static_loads: [0.0; WHEEL_COUNT],
        };
        check_positive_definite(&vehicle.mass, "M", p)?;
        check_positive_definite(&vehicle.stiffness, "K", p)?;
        vehicle.static_loads = vehicle.static_tyre_loads();
        Ok(vehicle)
    }

    /// Total mass, `rᵀ M r`, kg: every body's mass (the rotational inertias do not translate).
    pub fn total_mass(&self) -> f64 {
        let r = rigid_vertical_translation();
        (r.transpose() * self.mass * r)[0]
    }

    /// The static deflection under gravity: `Y_s` solving `K Y_s = -g M r` (from the
    /// unloaded springs to static equilibrium, m and rad), from the same matrices as the
    /// dynamics, so that the static loads need no second description of the geometry.
    pub fn static_deflection(&self) -> Row {
        let g = self.parameters.gravity;
        let weight = -g * (self.mass * rigid_vertical_translation());
        // K is symmetric positive definite (checked in `new`).
        self.stiffness
            .cholesky()
            .expect("K was checked positive definite")
            .solve(&weight)
    }

    /// Static tyre loads `F_static_i = -K(6+i) a_i·Y_s`, N, positive in compression: what each
    /// tyre carries at rest on a level road. The vehicle is statically determinate on its
    /// tyres (two articulated frames, two beams), so these depend on the geometry and the
    /// masses only, not on the spring rates.
    pub fn static_tyre_loads(&self) -> [f64; WHEEL_COUNT] {
        let y_s = self.static_deflection();
        std::array::from_fn(|c| {
            -self.parameters.tyre_stiffness(c + 1) * self.wheel_rows.column(c).dot(&y_s)
        })
    }

    /// Dynamic tyre load of wheel i (1..=6) row: `F = K(6+i)(q_i - a_i·Y) + C(6+i)(q̇_i - a_i·Ẏ)`.
    pub fn wheel_row(&self, i: usize) -> Row {
        self.wheel_rows.column(i - 1).into_owned()
    }
}

/// Refuses a matrix whose smallest eigenvalue is not clearly positive relative to its largest
/// (a geometry that leaves a mechanism or a massless DOF).
fn check_positive_definite(
    m: &Matrix11,
    which: &str,
    p: &Parameters,
) -> Result<(), ParameterError> {
    // Relative to the largest eigenvalue; 1e-12 leaves room for the 1e-16 rounding of assembly.
    const MIN_RELATIVE_EIGENVALUE: f64 = 1e-12;
    let eig = m.symmetric_eigenvalues();
    let max = eig.max();
    let min = eig.min();
    if min.is_nan() || min <= MIN_RELATIVE_EIGENVALUE * max {
        return Err(ParameterError::new(
            "geometry",
            min / max,
            format!(
                "the parameter set makes {which} singular (smallest/largest eigenvalue shown); \
                 check the lengths L1..L9, Lf, Lr (L1 = {}, L3 = {}, L4 = {}, L5 = {})",
                p.L1, p.L3, p.L4, p.L5
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vehicle() -> Vehicle {
        Vehicle::new(&Parameters::default()).unwrap()
    }

    fn assert_symmetric(m: &Matrix11, name: &str) {
        let scale = m.amax();
        assert!(
            (m - m.transpose()).amax() <= 1e-14 * scale,
            "{name} not symmetric"
        );
    }

    #[test]
    fn mass_and_stiffness_are_symmetric_positive_definite() {
        let v = vehicle();
        assert_symmetric(&v.mass, "M");
        assert_symmetric(&v.stiffness, "K");
        assert_symmetric(&v.damping, "C");
        assert!(v.mass.symmetric_eigenvalues().min() > 0.0);
        assert!(v.stiffness.symmetric_eigenvalues().min() > 0.0);
        // C is positive semi-definite: its smallest eigenvalue is 0 up to rounding.
        let c = v.damping.symmetric_eigenvalues();
        assert!(c.min() >= -1e-10 * c.max(), "C min eigenvalue {}", c.min());
    }

    #[test]
    fn rear_wheel_masses_move_with_the_beams() {
        let v = vehicle();
        let p = Parameters::default();
        // Total translating mass seen by a bounce of the whole vehicle.
        let bounce = unit(Z_A) + unit(Z_W1) + unit(Z_W2);
        let total = (bounce.transpose() * v.mass * bounce)[0];
        let expected = p.M0 + (1..=6).map(|i| p.wheel_mass(i)).sum::<f64>();
        assert!((total - expected).abs() < 1e-9 * expected);
        assert!(v.mass[(BETA_1, BETA_1)] > p.I_beam);
    }

    /// A wheel raised statically: `K Y = Kt q`. The articulated frames and the two balance
    /// beams leave six suspension motions that strain no spring, one per tyre, so the vehicle
    /// is statically determinate on its tyres: it follows a raised wheel rigidly, every tyre
    /// load and spring deflection stays zero, and the raised wheel rises by q.
    #[test]
    fn static_raised_wheel_loads_nothing() {
        let v = vehicle();
        let p = Parameters::default();
        let q_raise = 0.01;
        for raised in 1..=6 {
            let mut q = SVector::<f64, 6>::zeros();
            q[raised - 1] = q_raise;
            let y = v.stiffness.lu().solve(&(v.road_stiffness * q)).unwrap();
            // Scale: the load one tyre would carry if compressed by q alone.
            let scale = p.tyre_stiffness(raised) * q_raise;
            for i in 1..=6 {
                let load = p.tyre_stiffness(i) * (q[i - 1] - v.wheel_row(i).dot(&y));
                assert!(
                    load.abs() < 1e-9 * scale,
                    "wheel {raised}: tyre {i} load {load}"
                );
            }
            for e in elements(&p) {
                let force = e.stiffness * e.row.dot(&y);
                assert!(
                    force.abs() < 1e-9 * scale,
                    "wheel {raised}: {} force {force}",
                    e.name
                );
            }
            assert!((v.wheel_row(raised).dot(&y) - q_raise).abs() < 1e-12);
        }
    }

    /// A static vertical force F at a point: the tyre loads balance it in force, pitch moment
    /// and roll moment, and each balance beam carries equal loads on its two wheels.
    #[test]
    fn static_force_is_balanced_by_the_tyres() {
        let v = vehicle();
        let p = Parameters::default();
        let x = [p.L1, p.L1, -p.L2, -p.L2, -(p.L2 + p.L3), -(p.L2 + p.L3)];
        let y_pos = [
            p.L4 / 2.0,
            -p.L4 / 2.0,
            p.L5 / 2.0,
            -p.L5 / 2.0,
            p.L5 / 2.0,
            -p.L5 / 2.0,
        ];
        let pts = Points::new(&p);
        let force = 1e4;
        // (row the force acts on, its point's x and y)
        let cases = [
            (v.engine_input, pts.engine_x(), 0.0),
            (pts.front_frame(0.3, 0.4), 0.3, 0.4),
            (pts.rear_frame(-2.0, -0.5), -2.0, -0.5),
        ];
        for (row, fx, fy) in cases {
            let y = v.stiffness.lu().solve(&(row * force)).unwrap();
            // Tyre load positive in compression: -K a·Y with the road at rest.
            let loads: Vec<f64> = (1..=6)
                .map(|i| -p.tyre_stiffness(i) * v.wheel_row(i).dot(&y))
                .collect();
            let total: f64 = loads.iter().sum();
            let pitch: f64 = loads.iter().zip(x).map(|(f, x)| f * x).sum();
            let roll: f64 = loads.iter().zip(y_pos).map(|(f, y)| f * y).sum();
            // The tyres push down as much as the force pushes up, about every axis.
            assert!((total + force).abs() < 1e-9 * force, "force {total}");
            assert!((pitch + force * fx).abs() < 1e-9 * force, "pitch {pitch}");
            assert!((roll + force * fy).abs() < 1e-9 * force, "roll {roll}");
            assert!((loads[2] - loads[4]).abs() < 1e-9 * force);
            assert!((loads[3] - loads[5]).abs() < 1e-9 * force);
        }
    }

    /// Hand statics of the geometry, with no matrix: the frames (M0 at G, the engine at its
    /// x on the centre line) rest on the front suspensions at `L1` and the bogie pivots at
    /// `-(L2 + L3/2)`, each pair sharing its load equally (every sprung mass is on the
    /// centre line); a front wheel adds its own weight; a beam, pivoted at its middle, gives
    /// each of its wheels half the pivot load plus that wheel's weight.
    fn hand_statics(p: &Parameters) -> [f64; WHEEL_COUNT] {
        let g = p.gravity;
        let x_engine = p.L6 + p.L8 + p.L9 / 2.0;
        let (x_front, x_pivot) = (p.L1, -(p.L2 + p.L3 / 2.0));
        let body = g * (p.M0 + p.Me);
        let body_moment = g * p.Me * x_engine; // about G, of the weights
                                               // F_f + F_r = body, F_f x_front + F_r x_pivot = body_moment
        let front = (body_moment - body * x_pivot) / (x_front - x_pivot);
        let rear = body - front;
        let m = |i| p.wheel_mass(i);
        [
            front / 2.0 + g * m(1),
            front / 2.0 + g * m(2),
            rear / 4.0 + g * m(3),
            rear / 4.0 + g * m(4),
            rear / 4.0 + g * m(5),
            rear / 4.0 + g * m(6),
        ]
    }

    fn unequal_parameters() -> Parameters {
        Parameters {
            M0: 9000.0,
            Me: 1200.0,
            M1: 500.0,
            M2: 620.0,
            M3: 480.0,
            M4: 700.0,
            M5: 530.0,
            M6: 410.0,
            L1: 2.4,
            L2: 1.1,
            L3: 1.7,
            L4: 1.8,
            L5: 2.2,
            L6: 0.9,
            L8: 0.5,
            L9: 1.3,
            K1: 300e3,
            K7: 0.8e6,
            K10: 1.4e6,
            gravity: 9.80665,
            ..Parameters::default()
        }
    }

    #[test]
    fn static_loads_are_the_hand_statics_and_the_defaults() {
        for p in [Parameters::default(), unequal_parameters()] {
            let v = Vehicle::new(&p).unwrap();
            let expected = hand_statics(&p);
            for (i, (load, hand)) in v.static_loads.iter().zip(expected).enumerate() {
                assert!(
                    (load - hand).abs() < 1e-9 * hand,
                    "wheel {}: {load} vs hand statics {hand}",
                    i + 1
                );
            }
        }
        // The spec's defaults, to its four digits: 37.98 kN and 18.04 kN.
        let loads = vehicle().static_loads;
        for (i, load) in loads.iter().enumerate() {
            let kn = if i < 2 { 37.98 } else { 18.04 };
            assert!((load / 1e3 - kn).abs() < 0.005, "wheel {}: {load}", i + 1);
        }
        assert!((loads.iter().sum::<f64>() / 1e3 - 148.13).abs() < 0.005);
    }

    #[test]
    fn static_loads_carry_the_weight_and_balance_the_moments_about_g() {
        for p in [Parameters::default(), unequal_parameters()] {
            let v = Vehicle::new(&p).unwrap();
            let g = p.gravity;
            let total_mass = p.M0 + p.Me + (1..=6).map(|i| p.wheel_mass(i)).sum::<f64>();
            assert!((v.total_mass() - total_mass).abs() < 1e-9 * total_mass);
            let loads = v.static_loads;
            let weight = g * total_mass;
            assert!((loads.iter().sum::<f64>() - weight).abs() < 1e-9 * weight);
            // Wheel positions (x forward, y left) and the weights' moments about G.
            let x = [p.L1, p.L1, -p.L2, -p.L2, -(p.L2 + p.L3), -(p.L2 + p.L3)];
            let y = [p.L4, -p.L4, p.L5, -p.L5, p.L5, -p.L5].map(|w| w / 2.0);
            let x_engine = p.L6 + p.L8 + p.L9 / 2.0;
            let pitch_weights =
                g * (p.Me * x_engine + (1..=6).map(|i| p.wheel_mass(i) * x[i - 1]).sum::<f64>());
            let roll_weights = g * (1..=6).map(|i| p.wheel_mass(i) * y[i - 1]).sum::<f64>();
            let pitch: f64 = loads.iter().zip(x).map(|(f, x)| f * x).sum();
            let roll: f64 = loads.iter().zip(y).map(|(f, y)| f * y).sum();
            assert!(
                (pitch - pitch_weights).abs() < 1e-9 * weight,
                "pitch {pitch}"
            );
            assert!((roll - roll_weights).abs() < 1e-9 * weight, "roll {roll}");
        }
        // No gravity, no load.
        let v = Vehicle::new(&Parameters {
            gravity: 0.0,
            ..Parameters::default()
        })
        .unwrap();
        assert_eq!(v.static_loads, [0.0; WHEEL_COUNT]);
    }

    #[test]
    fn rigid_lift_needs_no_spring_force() {
        // Lifting every wheel by the same amount lifts the vehicle rigidly: Y = lift on the
        // translations, zero on the rotations, and K Y = Kt q exactly.
        let v = vehicle();
        let mut y = Row::zeros();
        y[Z_A] = 0.01;
        y[Z_W1] = 0.01;
        y[Z_W2] = 0.01;
        y[Z_E] = 0.01;
        let q = SVector::<f64, 6>::from_element(0.01);
        let residual = v.stiffness * y - v.road_stiffness * q;
        assert!(residual.amax() < 1e-9 * (v.road_stiffness * q).amax());
    }

    #[test]
    fn degenerate_geometry_is_refused() {
        // A track width of 1e-200 m leaves the front roll without a spring: its range refuses
        // it by name first (lengths are >= 0.01 m).
        let p = Parameters {
            L4: 1e-200,
            ..Parameters::default()
        };
        let e = Vehicle::new(&p).unwrap_err();
        assert_eq!(e.name, "L4");
        // The singular-matrix check stays behind the ranges: K with the front roll's row and
        // column scaled to nothing is refused.
        let mut k = vehicle().stiffness;
        for j in 0..DOF_COUNT {
            k[(THETA_1, j)] *= 1e-200;
            k[(j, THETA_1)] *= 1e-200;
        }
        let e = check_positive_definite(&k, "K", &Parameters::default()).unwrap_err();
        assert_eq!(e.name, "geometry");
        assert!(e.to_string().contains("singular"), "{e}");
    }
}
