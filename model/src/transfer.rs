//! Transfer functions: the complex steady-state response of any output to any input,
//! `H(f) = C (j2πf I − A)⁻¹ B u(f) + D u(f)`, for the inputs a ride engineer drives.
//!
//! The inputs ([`transfer_input_table`]):
//!
//! - the model's own inputs by their FMU names (`z_road_1` … `F_hitch`): one column of `B`
//!   and `D` alone, with unit amplitude, as an importer would drive it (`z_road_i` alone is a
//!   road height without its velocity; `v_road_i` a velocity alone);
//! - `road_wheel_i`: a road height of 1 m under wheel i with its velocity `jω` (what a wheel
//!   on a road feels);
//! - `road_left`, `road_right`: a harmonic road profile of unit height on one track (wheels
//!   1, 3, 5 or 2, 4, 6) as the vehicle drives over it at `speed`: each wheel sees it
//!   `axle_distance(i) / speed` after the front wheel, its velocity `jω` included, and the
//!   contact patch's averaging `sin(πnl)/(πnl)` (`n = f / speed`, `l =
//!   tyre_contact_length`; 1 for the default point contact) as the time simulation applies it
//!   to the built-in road;
//! - `road_both`: the same profile under both tracks, in phase (pure bounce and pitch input).
//!
//! Units: the response is in output unit per input unit (`m/s2` per `m` for a road height,
//! per `N` for a force).

use crate::parameters::Parameters;
use crate::response::FrequencyResponse;
use crate::road::patch_factor;
use crate::state_space::{input_names, StateSpace, INPUT_COUNT, ROAD_DISPLACEMENT, ROAD_VELOCITY};
use crate::vehicle::WHEEL_COUNT;
use num_complex::Complex64;
use std::f64::consts::PI;

/// An input of a transfer function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransferInput {
    /// One column of the model's input vector `u` (0 … 20), unit amplitude.
    Column(usize),
    /// A unit road height under wheel 1 … 6, with its velocity.
    RoadWheel(usize),
    /// A unit harmonic profile on the left track (wheels 1, 3, 5), axle delays included.
    RoadLeft,
    /// The same on the right track (wheels 2, 4, 6).
    RoadRight,
    /// The same profile under both tracks, in phase.
    RoadBoth,
}

/// One entry of [`transfer_input_table`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TransferInputInfo {
    pub name: String,
    pub description: String,
    /// Unit of the input's amplitude (`m`, `m/s`, `N`).
    pub unit: &'static str,
}

/// Every input a transfer function may have, by name: the model's 21 inputs, then the six
/// `road_wheel_i` and the three road profiles.
pub fn transfer_input_table() -> Vec<TransferInputInfo> {
    let mut out: Vec<TransferInputInfo> = input_names()
        .into_iter()
        .map(|(name, description, unit)| TransferInputInfo {
            name,
            description: format!("model input alone (one column of B and D): {description}"),
            unit,
        })
        .collect();
    for i in 1..=WHEEL_COUNT {
        out.push(TransferInputInfo {
            name: format!("road_wheel_{i}"),
            description: format!(
                "road height under wheel {i} with its velocity jω (z_road_{i} and v_road_{i} together)"
            ),
            unit: "m",
        });
    }
    for (name, which) in [
        ("road_left", "the left track (wheels 1, 3, 5)"),
        ("road_right", "the right track (wheels 2, 4, 6)"),
        ("road_both", "both tracks in phase"),
    ] {
        out.push(TransferInputInfo {
            name: name.into(),
            description: format!(
                "harmonic road profile under {which} at the vehicle's speed: each axle \
                 delayed by its distance behind the front axle over the speed, velocities and \
                 the tyre contact patch's averaging included"
            ),
            unit: "m",
        });
    }
    out
}

impl TransferInput {
    /// The input of this name (see [`transfer_input_table`]).
    pub fn parse(name: &str) -> Option<TransferInput> {
        if let Some(column) = input_names().iter().position(|(n, _, _)| n == name) {
            return Some(TransferInput::Column(column));
        }
        match name {
            "road_left" => return Some(TransferInput::RoadLeft),
            "road_right" => return Some(TransferInput::RoadRight),
            "road_both" => return Some(TransferInput::RoadBoth),
            _ => {}
        }
        let wheel: usize = name.strip_prefix("road_wheel_")?.parse().ok()?;
        (1..=WHEEL_COUNT)
            .contains(&wheel)
            .then_some(TransferInput::RoadWheel(wheel))
    }

    /// The complex input vector `u` of this input at `f_hz` for the parameters `p`.
    pub fn input_vector(&self, p: &Parameters, f_hz: f64) -> [Complex64; INPUT_COUNT] {
        let omega = 2.0 * PI * f_hz;
        let jw = Complex64::new(0.0, omega);
        let mut u = [Complex64::new(0.0, 0.0); INPUT_COUNT];
        let wheel = |u: &mut [Complex64; INPUT_COUNT], i: usize, height: Complex64| {
            u[ROAD_DISPLACEMENT + i - 1] = height;
            u[ROAD_VELOCITY + i - 1] = jw * height;
        };
        let track = |u: &mut [Complex64; INPUT_COUNT], wheels: &[usize]| {
            // The tyres see the profile averaged over their patch (a real factor of n = f/u).
            let seen = patch_factor(f_hz / p.speed, p.tyre_contact_length);
            for &i in wheels {
                let delay = p.axle_distance(i) / p.speed;
                wheel(u, i, Complex64::from_polar(seen, -omega * delay));
            }
        };
        match *self {
            TransferInput::Column(c) => u[c] = Complex64::new(1.0, 0.0),
            TransferInput::RoadWheel(i) => wheel(&mut u, i, Complex64::new(1.0, 0.0)),
            TransferInput::RoadLeft => track(&mut u, &[1, 3, 5]),
            TransferInput::RoadRight => track(&mut u, &[2, 4, 6]),
            TransferInput::RoadBoth => track(&mut u, &[1, 2, 3, 4, 5, 6]),
        }
        u
    }
}

/// The transfer functions of the outputs `rows` to each of `inputs` at `frequencies_hz`
/// (each > 0): `[input][output][frequency]`, output unit per input unit. One factorisation
/// of `jωI − A` per frequency serves every input.
pub fn transfer_functions(
    ss: &StateSpace,
    inputs: &[TransferInput],
    rows: &[usize],
    frequencies_hz: &[f64],
) -> Vec<Vec<Vec<Complex64>>> {
    let p = &ss.vehicle.parameters;
    let mut out = vec![vec![Vec::with_capacity(frequencies_hz.len()); rows.len()]; inputs.len()];
    for &f in frequencies_hz {
        let response = FrequencyResponse::new(ss, f);
        for (input, per_output) in inputs.iter().zip(out.iter_mut()) {
            let y = response.outputs(&input.input_vector(p, f));
            for (&r, h) in rows.iter().zip(per_output.iter_mut()) {
                h.push(y[r]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output_index;
    use crate::state_space::{CAB_FORCE, ENGINE_FORCE};

    #[test]
    fn every_input_of_the_table_parses_and_nothing_else() {
        let table = transfer_input_table();
        assert_eq!(table.len(), INPUT_COUNT + WHEEL_COUNT + 3);
        for info in &table {
            assert!(TransferInput::parse(&info.name).is_some(), "{}", info.name);
        }
        assert_eq!(
            TransferInput::parse("F_engine"),
            Some(TransferInput::Column(ENGINE_FORCE))
        );
        assert_eq!(
            TransferInput::parse("F_cab"),
            Some(TransferInput::Column(CAB_FORCE))
        );
        for bad in [
            "road_wheel_0",
            "road_wheel_7",
            "road_wheel_",
            "road",
            "a_cab",
            "",
        ] {
            assert_eq!(TransferInput::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn a_track_is_its_wheels_delayed_and_both_tracks_are_the_sum() {
        // Linearity: the left track's response is Σ H_i e^{-jω d_i / u} over wheels 1, 3, 5;
        // both tracks are left + right.
        let p = Parameters {
            speed: 20.0 / 3.6,
            ..Parameters::default()
        };
        let ss = StateSpace::new(&p).unwrap();
        let rows: Vec<usize> = ["a_cab", "F_tyre_3", "z_a"]
            .iter()
            .map(|n| output_index(n).unwrap())
            .collect();
        let f = [0.7, 1.9, 6.5, 11.0];
        let inputs = [
            TransferInput::RoadLeft,
            TransferInput::RoadRight,
            TransferInput::RoadBoth,
            TransferInput::RoadWheel(1),
            TransferInput::RoadWheel(3),
            TransferInput::RoadWheel(5),
        ];
        let h = transfer_functions(&ss, &inputs, &rows, &f);
        #[allow(clippy::needless_range_loop)] // r indexes six inputs' rows at once
        for r in 0..rows.len() {
            for (k, &fk) in f.iter().enumerate() {
                let delayed: Complex64 = [(3, 1), (4, 3), (5, 5)]
                    .iter()
                    .map(|&(input, wheel)| {
                        h[input][r][k]
                            * Complex64::from_polar(
                                1.0,
                                -2.0 * PI * fk * p.axle_distance(wheel) / p.speed,
                            )
                    })
                    .sum();
                let scale = h[0][r][k].norm();
                assert!(scale > 0.0);
                assert!((h[0][r][k] - delayed).norm() <= 1e-12 * scale);
                let both = h[0][r][k] + h[1][r][k];
                assert!((h[2][r][k] - both).norm() <= 1e-12 * both.norm().max(scale));
            }
        }
    }
}
