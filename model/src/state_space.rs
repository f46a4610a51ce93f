//! State-space form of eq. 19 and the output table every part of the project reports.
//!
//! State `x = [Y; Ẏ]` (22), input `u = [q (6); q̇ (6); Fd (6); Fe (1); F_cab; F_hitch]` (21),
//! `ẋ = A x + B u`, outputs `y = C x + D u` (the accelerations feed the inputs through).
//!
//! The coupling ports (`F_cab`, `F_hitch` and the motion outputs at the cab and the hitch) are
//! appended after the paper's inputs and outputs, so every earlier position is unchanged.

use crate::parameters::{ParameterError, Parameters};
use crate::vehicle::{Matrix11, Row, Vehicle, DOFS, DOF_COUNT, WHEEL_COUNT};
use nalgebra::{SMatrix, SVector};

pub const STATE_COUNT: usize = 2 * DOF_COUNT;
pub const INPUT_COUNT: usize = 3 * WHEEL_COUNT + 1 + 2;

/// Offsets of the input groups in `u`.
pub const ROAD_DISPLACEMENT: usize = 0;
pub const ROAD_VELOCITY: usize = WHEEL_COUNT;
pub const MOTOR_FORCE: usize = 2 * WHEEL_COUNT;
pub const ENGINE_FORCE: usize = 3 * WHEEL_COUNT;
/// Coupling port: vertical force on the front frame at the cab point, N, positive up.
pub const CAB_FORCE: usize = 3 * WHEEL_COUNT + 1;
/// Coupling port: vertical force on the rear frame at the hitch, N, positive up.
pub const HITCH_FORCE: usize = 3 * WHEEL_COUNT + 2;

pub type State = SVector<f64, STATE_COUNT>;
pub type Input = SVector<f64, INPUT_COUNT>;
pub type StateMatrix = SMatrix<f64, STATE_COUNT, STATE_COUNT>;
pub type InputMatrix = SMatrix<f64, STATE_COUNT, INPUT_COUNT>;
pub type OutputStateMatrix = SMatrix<f64, OUTPUT_COUNT, STATE_COUNT>;
pub type OutputInputMatrix = SMatrix<f64, OUTPUT_COUNT, INPUT_COUNT>;

/// The inputs, in the order of `u`: (name, description, unit). The FMU's input names.
pub fn input_names() -> Vec<(String, String, &'static str)> {
    let mut out = Vec::with_capacity(INPUT_COUNT);
    for i in 1..=WHEEL_COUNT {
        out.push((
            format!("z_road_{i}"),
            format!("road displacement under wheel {i}"),
            "m",
        ));
    }
    for i in 1..=WHEEL_COUNT {
        out.push((
            format!("v_road_{i}"),
            format!("road vertical velocity under wheel {i}"),
            "m/s",
        ));
    }
    for i in 1..=WHEEL_COUNT {
        out.push((
            format!("F_motor_{i}"),
            format!("vertical motor force at wheel {i}'s centre, positive up"),
            "N",
        ));
    }
    out.push((
        "F_engine".into(),
        "vertical engine force at its centre of gravity, positive up".into(),
        "N",
    ));
    out.push((
        "F_cab".into(),
        "coupling port: vertical force on the front frame at the cab point (L6, 0), positive up \
         (a seat or cab suspension pushing back)"
            .into(),
        "N",
    ));
    out.push((
        "F_hitch".into(),
        "coupling port: vertical force on the rear frame at the hitch (-(L2 + L3 + L_hitch), 0), \
         positive up (an implement pushing back)"
            .into(),
        "N",
    ));
    out
}

/// What an output is physically, so that importers can declare its dependencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// a displacement: a state
    Displacement,
    /// a velocity: a state
    Velocity,
    /// an acceleration or a tyre load: may depend directly on the inputs (where D is non-zero;
    /// `theta_1_ddot` is reached by no input directly, since M does not couple it)
    Feedthrough,
}

/// One reported output.
#[derive(Debug, Clone, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct OutputInfo {
    pub name: String,
    pub description: String,
    pub unit: &'static str,
    pub kind: OutputKind,
}

/// The outputs in their reported order: the four measurement points, tyre loads, suspension
/// deflections, then each DOF with `_dot` and `_ddot`.
pub fn output_table() -> Vec<OutputInfo> {
    let mut out = Vec::new();
    let mut push = |name: String, description: String, unit: &'static str, kind| {
        out.push(OutputInfo {
            name,
            description,
            unit,
            kind,
        })
    };
    use OutputKind::*;
    push(
        "a_cab".into(),
        "vertical acceleration of the cab".into(),
        "m/s2",
        Feedthrough,
    );
    push("a_susp_fl".into(), "vertical acceleration of the front-left suspension top (upper fulcrum of the left suspension)".into(), "m/s2", Feedthrough);
    push(
        "a_rear_frame".into(),
        "vertical acceleration of the rear frame at the left bogie pivot".into(),
        "m/s2",
        Feedthrough,
    );
    push(
        "a_motor_fl".into(),
        "vertical acceleration of wheel 1 (upper fulcrum of the left motor)".into(),
        "m/s2",
        Feedthrough,
    );
    for i in 1..=WHEEL_COUNT {
        push(
            format!("F_tyre_{i}"),
            format!("dynamic load of tyre {i}, positive in compression"),
            "N",
            Feedthrough,
        );
    }
    for i in 1..=2 {
        push(
            format!("d_susp_{i}"),
            format!(
                "front suspension {} deflection, top minus wheel, positive in extension",
                ["left", "right"][i - 1]
            ),
            "m",
            Displacement,
        );
    }
    for (name, meaning, unit) in DOFS {
        push(name.into(), meaning.into(), unit, Displacement);
    }
    for (name, meaning, unit) in DOFS {
        let u = if unit == "m" { "m/s" } else { "rad/s" };
        push(
            format!("{name}_dot"),
            format!("velocity: {meaning}"),
            u,
            Velocity,
        );
    }
    for (name, meaning, unit) in DOFS {
        let u = if unit == "m" { "m/s2" } else { "rad/s2" };
        push(
            format!("{name}_ddot"),
            format!("acceleration: {meaning}"),
            u,
            Feedthrough,
        );
    }
    // Coupling ports, appended (every earlier output keeps its position).
    push(
        "z_cab".into(),
        "coupling port: vertical displacement of the cab point from static equilibrium".into(),
        "m",
        Displacement,
    );
    push(
        "v_cab".into(),
        "coupling port: vertical velocity of the cab point".into(),
        "m/s",
        Velocity,
    );
    push(
        "z_hitch".into(),
        "coupling port: vertical displacement of the hitch from static equilibrium".into(),
        "m",
        Displacement,
    );
    push(
        "v_hitch".into(),
        "coupling port: vertical velocity of the hitch".into(),
        "m/s",
        Velocity,
    );
    push(
        "a_hitch".into(),
        "coupling port: vertical acceleration of the hitch".into(),
        "m/s2",
        Feedthrough,
    );
    // Validity outputs, appended after the coupling ports.
    for i in 1..=WHEEL_COUNT {
        push(
            format!("F_tyre_total_{i}"),
            format!(
                "total load of tyre {i}, F_static_{i} + F_tyre_{i}, positive in compression \
                 (below zero the linear model has the tyre pull on the road: lift-off)"
            ),
            "N",
            Feedthrough,
        );
    }
    out
}

/// Number of outputs of the coupling ports (`z_cab`, `v_cab`, `z_hitch`, `v_hitch`,
/// `a_hitch`), the last in [`output_table`].
pub const COUPLING_OUTPUT_COUNT: usize = 5;

/// Number of outputs in [`output_table`].
pub const OUTPUT_COUNT: usize =
    4 + WHEEL_COUNT + 2 + 3 * DOF_COUNT + COUPLING_OUTPUT_COUNT + WHEEL_COUNT;

/// Index of `F_tyre_1` in [`output_table`] (the dynamic tyre loads are six in a row).
pub const TYRE_LOAD_OUTPUT: usize = 4;
/// Index of `F_tyre_total_1` in [`output_table`] (the total tyre loads, the last six).
pub const TYRE_TOTAL_OUTPUT: usize = OUTPUT_COUNT - WHEEL_COUNT;

/// The index of an output by name.
pub fn output_index(name: &str) -> Option<usize> {
    output_table().iter().position(|o| o.name == name)
}

/// The model in state-space form, with the output matrices.
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub vehicle: Vehicle,
    pub a: StateMatrix,
    pub b: InputMatrix,
    /// `M⁻¹`
    pub mass_inverse: Matrix11,
    /// The inputs' forces on the DOFs, `[Kt Ct Ad Ae Ac Ah]`, N per unit input: `B`'s lower
    /// half is `M⁻¹` times it.
    pub forcing: SMatrix<f64, DOF_COUNT, INPUT_COUNT>,
    /// outputs `y = C x + D u + y_static`
    pub c: OutputStateMatrix,
    pub d: OutputInputMatrix,
    /// The outputs' constant part: the static tyre loads in the `F_tyre_total_i` rows, 0 in
    /// every other (those are measured from static equilibrium).
    pub static_outputs: [f64; WHEEL_COUNT],
}

impl StateSpace {
    pub fn new(p: &Parameters) -> Result<StateSpace, ParameterError> {
        let v = Vehicle::new(p)?;
        let n = DOF_COUNT;
        let mass_inverse = v
            .mass
            .cholesky()
            .expect("M was checked positive definite")
            .inverse();
        let mut a = StateMatrix::zeros();
        a.fixed_view_mut::<DOF_COUNT, DOF_COUNT>(0, n)
            .fill_with_identity();
        a.fixed_view_mut::<DOF_COUNT, DOF_COUNT>(n, 0)
            .copy_from(&(-mass_inverse * v.stiffness));
        a.fixed_view_mut::<DOF_COUNT, DOF_COUNT>(n, n)
            .copy_from(&(-mass_inverse * v.damping));
        // Force columns [Kt Ct Ad Ae], then B's lower half is M⁻¹ times them.
        let mut forcing = SMatrix::<f64, DOF_COUNT, INPUT_COUNT>::zeros();
        forcing
            .fixed_view_mut::<DOF_COUNT, WHEEL_COUNT>(0, ROAD_DISPLACEMENT)
            .copy_from(&v.road_stiffness);
        forcing
            .fixed_view_mut::<DOF_COUNT, WHEEL_COUNT>(0, ROAD_VELOCITY)
            .copy_from(&v.road_damping);
        forcing
            .fixed_view_mut::<DOF_COUNT, WHEEL_COUNT>(0, MOTOR_FORCE)
            .copy_from(&v.motor_input);
        forcing.set_column(ENGINE_FORCE, &v.engine_input);
        forcing.set_column(CAB_FORCE, &v.cab_row);
        forcing.set_column(HITCH_FORCE, &v.hitch_row);
        let mut b = InputMatrix::zeros();
        b.fixed_view_mut::<DOF_COUNT, INPUT_COUNT>(n, 0)
            .copy_from(&(mass_inverse * forcing));

        // Output rows. Accelerations: Ÿ = (lower half of A) x + (lower half of B) u.
        let acc_x = a.fixed_view::<DOF_COUNT, STATE_COUNT>(n, 0).into_owned();
        let acc_u = b.fixed_view::<DOF_COUNT, INPUT_COUNT>(n, 0).into_owned();
        let mut c = OutputStateMatrix::zeros();
        let mut d = OutputInputMatrix::zeros();
        let mut row = 0;
        let acceleration_of =
            |point: &Row, c: &mut OutputStateMatrix, d: &mut OutputInputMatrix, row: usize| {
                c.row_mut(row).copy_from(&(point.transpose() * acc_x));
                d.row_mut(row).copy_from(&(point.transpose() * acc_u));
            };
        for point in [
            &v.cab_row,
            &v.suspension_rows[0],
            &v.rear_frame_row,
            &v.wheel_row(1),
        ] {
            acceleration_of(point, &mut c, &mut d, row);
            row += 1;
        }
        for i in 1..=WHEEL_COUNT {
            let a_i = v.wheel_row(i);
            let (kt, ct) = (p.tyre_stiffness(i), p.tyre_damping(i));
            for j in 0..n {
                c[(row, j)] = -kt * a_i[j];
                c[(row, n + j)] = -ct * a_i[j];
            }
            d[(row, ROAD_DISPLACEMENT + i - 1)] = kt;
            d[(row, ROAD_VELOCITY + i - 1)] = ct;
            row += 1;
        }
        for (k, top) in v.suspension_rows.iter().enumerate() {
            let deflection = top - v.wheel_row(k + 1);
            for j in 0..n {
                c[(row, j)] = deflection[j];
            }
            row += 1;
        }
        for j in 0..STATE_COUNT {
            c[(row + j, j)] = 1.0;
        }
        row += STATE_COUNT;
        for j in 0..n {
            let mut unit = Row::zeros();
            unit[j] = 1.0;
            acceleration_of(&unit, &mut c, &mut d, row + j);
        }
        row += n;
        // Coupling ports: displacement and velocity of the cab, then of the hitch and its
        // acceleration.
        for (point, with_acceleration) in [(&v.cab_row, false), (&v.hitch_row, true)] {
            for j in 0..n {
                c[(row, j)] = point[j];
                c[(row + 1, n + j)] = point[j];
            }
            row += 2;
            if with_acceleration {
                acceleration_of(point, &mut c, &mut d, row);
                row += 1;
            }
        }
        // Total tyre loads: the dynamic rows, plus the static loads (the constant part).
        debug_assert_eq!(row, TYRE_TOTAL_OUTPUT);
        for i in 0..WHEEL_COUNT {
            let dynamic = c.row(TYRE_LOAD_OUTPUT + i).into_owned();
            c.row_mut(row).copy_from(&dynamic);
            let dynamic = d.row(TYRE_LOAD_OUTPUT + i).into_owned();
            d.row_mut(row).copy_from(&dynamic);
            row += 1;
        }
        debug_assert_eq!(row, OUTPUT_COUNT);
        let static_outputs = v.static_loads;
        Ok(StateSpace {
            vehicle: v,
            a,
            b,
            mass_inverse,
            forcing,
            c,
            d,
            static_outputs,
        })
    }

    /// The constant part of output `index`: `F_static_i` for `F_tyre_total_i`, else 0.
    pub fn static_output(&self, index: usize) -> f64 {
        index
            .checked_sub(TYRE_TOTAL_OUTPUT)
            .map_or(0.0, |i| self.static_outputs[i])
    }

    /// All outputs for state `x` and inputs `u`.
    pub fn outputs(&self, x: &State, u: &Input) -> Vec<f64> {
        let mut y = vec![0.0; OUTPUT_COUNT];
        self.outputs_into(x, u, &mut y);
        y
    }

    /// All outputs for state `x` and inputs `u`, written into `y` (length [`OUTPUT_COUNT`]).
    /// The static loads are added to the total tyre loads only, so every other output is
    /// `C x + D u` bit for bit.
    pub fn outputs_into(&self, x: &State, u: &Input, y: &mut [f64]) {
        y.copy_from_slice((self.c * x + self.d * u).as_slice());
        for (y, s) in y[TYRE_TOTAL_OUTPUT..].iter_mut().zip(&self.static_outputs) {
            *y += s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_table_has_the_declared_size_and_unique_names() {
        let t = output_table();
        assert_eq!(t.len(), OUTPUT_COUNT);
        let mut names: Vec<_> = t.iter().map(|o| o.name.clone()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), OUTPUT_COUNT);
        assert_eq!(input_names().len(), INPUT_COUNT);
    }

    #[test]
    fn accelerations_follow_newton() {
        // M Ÿ = Kt q + Ct q̇ + Ad Fd + Ae Fe - C Ẏ - K Y for an arbitrary state and input.
        let ss = StateSpace::new(&Parameters::default()).unwrap();
        let v = &ss.vehicle;
        let x = State::from_fn(|i, _| ((i * 7 + 3) % 11) as f64 * 1e-3 - 4e-3);
        let u = Input::from_fn(|i, _| {
            ((i * 5 + 1) % 13) as f64 * 1e-3 + if i >= 12 { 100.0 } else { 0.0 }
        });
        let y = ss.outputs(&x, &u);
        let first = output_index("z_a_ddot").unwrap();
        let acc = SVector::<f64, DOF_COUNT>::from_fn(|i, _| y[first + i]);
        let pos = x.fixed_rows::<DOF_COUNT>(0).into_owned();
        let vel = x.fixed_rows::<DOF_COUNT>(DOF_COUNT).into_owned();
        let q = u.fixed_rows::<WHEEL_COUNT>(ROAD_DISPLACEMENT).into_owned();
        let qd = u.fixed_rows::<WHEEL_COUNT>(ROAD_VELOCITY).into_owned();
        let fd = u.fixed_rows::<WHEEL_COUNT>(MOTOR_FORCE).into_owned();
        let rhs = v.road_stiffness * q
            + v.road_damping * qd
            + v.motor_input * fd
            + v.engine_input * u[ENGINE_FORCE]
            + v.cab_row * u[CAB_FORCE]
            + v.hitch_row * u[HITCH_FORCE]
            - v.damping * vel
            - v.stiffness * pos;
        let lhs = v.mass * acc;
        assert!((lhs - rhs).amax() < 1e-9 * rhs.amax());
        // The cab's acceleration is its row times Ÿ; the ports' motions are their rows.
        assert!((y[0] - v.cab_row.dot(&acc)).abs() < 1e-12 * acc.amax());
        let port = |name: &str| y[output_index(name).unwrap()];
        assert!((port("a_hitch") - v.hitch_row.dot(&acc)).abs() < 1e-12 * acc.amax());
        assert_eq!(port("z_cab"), v.cab_row.dot(&pos));
        assert_eq!(port("v_hitch"), v.hitch_row.dot(&vel));
    }

    #[test]
    fn total_tyre_loads_are_the_static_plus_the_dynamic_loads() {
        let ss = StateSpace::new(&Parameters::default()).unwrap();
        let x = State::from_fn(|i, _| ((i * 7 + 3) % 11) as f64 * 1e-3 - 4e-3);
        let u = Input::from_fn(|i, _| ((i * 5 + 1) % 13) as f64 * 1e-3);
        let y = ss.outputs(&x, &u);
        let table = output_table();
        for i in 0..WHEEL_COUNT {
            assert_eq!(
                table[TYRE_LOAD_OUTPUT + i].name,
                format!("F_tyre_{}", i + 1)
            );
            assert_eq!(
                table[TYRE_TOTAL_OUTPUT + i].name,
                format!("F_tyre_total_{}", i + 1)
            );
            let (dynamic, total) = (y[TYRE_LOAD_OUTPUT + i], y[TYRE_TOTAL_OUTPUT + i]);
            assert_eq!(total, dynamic + ss.vehicle.static_loads[i]);
            assert_eq!(
                ss.static_output(TYRE_TOTAL_OUTPUT + i),
                ss.vehicle.static_loads[i]
            );
        }
        // At rest on a level road each tyre carries its static load; nothing else moves.
        let y = ss.outputs(&State::zeros(), &Input::zeros());
        for (k, value) in y.iter().enumerate() {
            let expected = ss.static_output(k);
            assert_eq!(*value, expected, "{}", table[k].name);
        }
    }

    #[test]
    fn the_coupling_ports_are_appended_and_act_at_their_points() {
        // Every earlier input and output keeps its position (value references follow them).
        let names: Vec<String> = input_names().into_iter().map(|n| n.0).collect();
        assert_eq!(names[ENGINE_FORCE], "F_engine");
        assert_eq!(names[CAB_FORCE], "F_cab");
        assert_eq!(names[HITCH_FORCE], "F_hitch");
        let outputs = output_table();
        assert_eq!(outputs[0].name, "a_cab");
        assert_eq!(
            outputs[TYRE_TOTAL_OUTPUT - COUPLING_OUTPUT_COUNT - 1].name,
            "theta_e_ddot"
        );
        assert_eq!(outputs[TYRE_TOTAL_OUTPUT - 1].name, "a_hitch");
        // F_cab is the force on the front frame at (L6, 0): its generalized force is the cab
        // row (virtual work), so its static response equals that of a unit force there.
        let p = Parameters::default();
        let ss = StateSpace::new(&p).unwrap();
        let v = &ss.vehicle;
        let m_inv_cab = ss.mass_inverse * v.cab_row;
        for j in 0..DOF_COUNT {
            assert_eq!(ss.b[(DOF_COUNT + j, CAB_FORCE)], m_inv_cab[j]);
        }
        // The hitch is on the rear frame behind the rear axle, on the centre line.
        let x_hitch = -(p.L2 + p.L3 + p.L_hitch);
        assert_eq!(v.hitch_row[0], 1.0);
        assert_eq!(v.hitch_row[1], -x_hitch);
        assert_eq!(v.hitch_row[3], 0.0);
        // a_cab and a_hitch feed both forces through; a force lifts its own point
        let (cab, hitch) = (
            output_index("a_cab").unwrap(),
            output_index("a_hitch").unwrap(),
        );
        assert!(ss.d[(cab, CAB_FORCE)] > 0.0 && ss.d[(hitch, HITCH_FORCE)] > 0.0);
        assert!(ss.d[(cab, HITCH_FORCE)] != 0.0 && ss.d[(hitch, CAB_FORCE)] != 0.0);
    }
}
