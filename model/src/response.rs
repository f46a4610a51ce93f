//! Modes, frequency response, and the spectral-method response PSD on a random road.

use crate::state_space::{
    StateSpace, INPUT_COUNT, MOTOR_FORCE, OUTPUT_COUNT, ROAD_DISPLACEMENT, ROAD_VELOCITY,
    STATE_COUNT,
};
use crate::vehicle::{Vehicle, DOF_COUNT, WHEEL_COUNT};
use nalgebra::{Complex, DMatrix, SMatrix};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Undamped natural frequencies, ascending, Hz: `K v = ω² M v`.
pub fn natural_frequencies(v: &Vehicle) -> [f64; DOF_COUNT] {
    // With M = L Lᵀ, the eigenvalues of L⁻¹ K L⁻ᵀ are ω²; it is symmetric, so they are real.
    let l = v.mass.cholesky().expect("M positive definite").l();
    let l_inv = l.try_inverse().expect("L invertible");
    let reduced = l_inv * v.stiffness * l_inv.transpose();
    let reduced = (reduced + reduced.transpose()) * 0.5;
    let mut f: Vec<f64> = reduced
        .symmetric_eigenvalues()
        .iter()
        .map(|w2| w2.max(0.0).sqrt() / (2.0 * PI))
        .collect();
    f.sort_by(f64::total_cmp);
    let mut out = [0.0; DOF_COUNT];
    out.copy_from_slice(&f);
    out
}

/// A mode of the damped system: a pair of complex eigenvalues of A (or a real one).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Mode {
    /// |λ| / 2π, Hz
    pub natural_frequency_hz: f64,
    /// |Im λ| / 2π, Hz (0 for an overdamped mode)
    pub damped_frequency_hz: f64,
    /// -Re λ / |λ|
    pub damping_ratio: f64,
}

/// The damped modes, by ascending natural frequency; an overdamped pair gives two real modes.
pub fn damped_modes(ss: &StateSpace) -> Vec<Mode> {
    let mut modes: Vec<Mode> =
        ss.a.complex_eigenvalues()
            .iter()
            .filter(|l| l.im >= 0.0)
            .map(|l| {
                let magnitude = l.norm();
                Mode {
                    natural_frequency_hz: magnitude / (2.0 * PI),
                    damped_frequency_hz: l.im / (2.0 * PI),
                    damping_ratio: -l.re / magnitude,
                }
            })
            .collect();
    modes.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
    modes
}

type ComplexState = SMatrix<Complex64, STATE_COUNT, STATE_COUNT>;

/// Frequency responses at one frequency, for any number of input directions.
pub struct FrequencyResponse<'a> {
    ss: &'a StateSpace,
    lu: nalgebra::LU<Complex64, nalgebra::Const<STATE_COUNT>, nalgebra::Const<STATE_COUNT>>,
    omega: f64,
}

impl<'a> FrequencyResponse<'a> {
    /// Factorises `jω I - A` at `f_hz`.
    pub fn new(ss: &'a StateSpace, f_hz: f64) -> Self {
        let omega = 2.0 * PI * f_hz;
        let m: ComplexState = ComplexState::from_fn(|r, c| {
            let diag = if r == c {
                Complex::new(0.0, omega)
            } else {
                Complex::new(0.0, 0.0)
            };
            diag - Complex::new(ss.a[(r, c)], 0.0)
        });
        FrequencyResponse {
            ss,
            lu: m.lu(),
            omega,
        }
    }

    /// All outputs' complex amplitudes for a complex input amplitude vector `u` (length 19).
    pub fn outputs(&self, u: &[Complex64; INPUT_COUNT]) -> Vec<Complex64> {
        let bu = SMatrix::<Complex64, STATE_COUNT, 1>::from_fn(|r, _| {
            (0..INPUT_COUNT).map(|j| u[j] * self.ss.b[(r, j)]).sum()
        });
        let x = self
            .lu
            .solve(&bu)
            .expect("jωI - A is regular for a damped system");
        (0..OUTPUT_COUNT)
            .map(|r| {
                let cx: Complex64 = (0..STATE_COUNT).map(|j| x[j] * self.ss.c[(r, j)]).sum();
                let du: Complex64 = (0..INPUT_COUNT).map(|j| u[j] * self.ss.d[(r, j)]).sum();
                cx + du
            })
            .collect()
    }

    /// Response of every output to a unit road displacement under wheel `i` (1..=6), its
    /// velocity `jω` included.
    pub fn road(&self, i: usize) -> Vec<Complex64> {
        let mut u = [Complex64::new(0.0, 0.0); INPUT_COUNT];
        u[ROAD_DISPLACEMENT + i - 1] = Complex64::new(1.0, 0.0);
        u[ROAD_VELOCITY + i - 1] = Complex64::new(0.0, self.omega);
        self.outputs(&u)
    }

    /// Response to a unit force on input `column` (a motor or the engine).
    pub fn force(&self, column: usize) -> Vec<Complex64> {
        let mut u = [Complex64::new(0.0, 0.0); INPUT_COUNT];
        u[column] = Complex64::new(1.0, 0.0);
        self.outputs(&u)
    }

    /// Response to all six motors with unit amplitude and the given phases, rad.
    pub fn motors(&self, phases: [f64; WHEEL_COUNT]) -> Vec<Complex64> {
        let mut u = [Complex64::new(0.0, 0.0); INPUT_COUNT];
        for (i, phase) in phases.iter().enumerate() {
            u[MOTOR_FORCE + i] = Complex64::from_polar(1.0, *phase);
        }
        self.outputs(&u)
    }
}

/// The road's temporal PSD `Gq(f) = Sq(f/u)/u`, m²/Hz, for `Sq` given as a function of n.
pub fn temporal_road_psd(spatial: impl Fn(f64) -> f64, speed: f64, f_hz: f64) -> f64 {
    spatial(f_hz / speed) / speed
}

/// Spectral-method response PSD of every output on a random road:
/// `S_y(f) = Σ_tracks |Σ_{i in track} H_i(f) e^{-j2πf d_i}|² Gq(f)`, tracks (1, 3, 5) and
/// (2, 4, 6) independent, `d_i` wheel i's delay behind its track's front wheel.
/// Returns one row per output, one column per frequency; units (output unit)²/Hz.
pub fn road_response_psd(
    ss: &StateSpace,
    spatial_psd: impl Fn(f64) -> f64,
    frequencies_hz: &[f64],
) -> DMatrix<f64> {
    let rows: Vec<usize> = (0..OUTPUT_COUNT).collect();
    let densities = road_response_psd_of(ss, spatial_psd, frequencies_hz, &rows);
    DMatrix::from_fn(OUTPUT_COUNT, frequencies_hz.len(), |r, c| densities[r][c])
}

/// [`road_response_psd`] of the outputs `rows` only: one density per row and frequency,
/// (output unit)²/Hz.
///
/// Each frequency is solved in the second-order form `(K − ω²M + jωC) q = F u`, an 11 × 11
/// system (the state is `x = [q; jω q]`), with each track's three wheels summed into one
/// forcing before the solve: the same transfer function as `C (jωI − A)⁻¹ B + D`, at about a
/// tenth of the work of the 22-state solve of [`FrequencyResponse`] for all outputs, which the
/// tests use to check it.
pub fn road_response_psd_of(
    ss: &StateSpace,
    spatial_psd: impl Fn(f64) -> f64,
    frequencies_hz: &[f64],
    rows: &[usize],
) -> Vec<Vec<f64>> {
    let p = &ss.vehicle.parameters;
    let mut out = vec![vec![0.0; frequencies_hz.len()]; rows.len()];
    for (col, &f) in frequencies_hz.iter().enumerate() {
        let gq = temporal_road_psd(&spatial_psd, p.speed, f);
        if gq == 0.0 || f <= 0.0 {
            continue;
        }
        let stiffness = DynamicStiffness::new(ss, f);
        for track in [[1, 3, 5], [2, 4, 6]] {
            // The track's road as one input vector: wheel i's height delayed by d_i.
            let mut u = [Complex64::new(0.0, 0.0); INPUT_COUNT];
            for i in track {
                let delay = p.axle_distance(i) / p.speed;
                let shift = Complex64::from_polar(1.0, -2.0 * PI * f * delay);
                u[ROAD_DISPLACEMENT + i - 1] = shift;
                u[ROAD_VELOCITY + i - 1] = Complex64::new(0.0, stiffness.omega) * shift;
            }
            let x = stiffness.state(&u);
            for (density, &r) in out.iter_mut().zip(rows) {
                density[col] += stiffness.output(r, &x, &u).norm_sqr() * gq;
            }
        }
    }
    out
}

/// The dynamic stiffness `K − ω²M + jωC` factorised at one frequency, with the state
/// response `x = [q; jω q]` to a complex input vector.
struct DynamicStiffness<'a> {
    ss: &'a StateSpace,
    lu: nalgebra::LU<Complex64, nalgebra::Const<DOF_COUNT>, nalgebra::Const<DOF_COUNT>>,
    omega: f64,
}

impl<'a> DynamicStiffness<'a> {
    fn new(ss: &'a StateSpace, f_hz: f64) -> Self {
        let omega = 2.0 * PI * f_hz;
        let v = &ss.vehicle;
        let m = SMatrix::<Complex64, DOF_COUNT, DOF_COUNT>::from_fn(|r, c| {
            Complex::new(
                v.stiffness[(r, c)] - omega * omega * v.mass[(r, c)],
                omega * v.damping[(r, c)],
            )
        });
        DynamicStiffness {
            ss,
            lu: m.lu(),
            omega,
        }
    }

    /// The steady-state complex state for input amplitudes `u` (the DOFs' force is
    /// `forcing · u`, skipping the inputs that are 0).
    fn state(&self, u: &[Complex64; INPUT_COUNT]) -> SMatrix<Complex64, STATE_COUNT, 1> {
        let mut force = SMatrix::<Complex64, DOF_COUNT, 1>::zeros();
        for (j, &uj) in u.iter().enumerate() {
            if uj == Complex64::new(0.0, 0.0) {
                continue;
            }
            for r in 0..DOF_COUNT {
                force[r] += self.ss.forcing[(r, j)] * uj;
            }
        }
        let q = self
            .lu
            .solve(&force)
            .expect("K − ω²M + jωC is regular for a damped system");
        let jw = Complex64::new(0.0, self.omega);
        SMatrix::<Complex64, STATE_COUNT, 1>::from_fn(|r, _| {
            if r < DOF_COUNT {
                q[r]
            } else {
                jw * q[r - DOF_COUNT]
            }
        })
    }

    /// Output `r` of the state `x` and the inputs `u`: `C_r x + D_r u`.
    fn output(
        &self,
        r: usize,
        x: &SMatrix<Complex64, STATE_COUNT, 1>,
        u: &[Complex64; INPUT_COUNT],
    ) -> Complex64 {
        let cx: Complex64 = (0..STATE_COUNT).map(|j| x[j] * self.ss.c[(r, j)]).sum();
        let du: Complex64 = (0..INPUT_COUNT).map(|j| u[j] * self.ss.d[(r, j)]).sum();
        cx + du
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parameters::Parameters;
    use crate::state_space::{output_index, ENGINE_FORCE};

    #[test]
    fn default_natural_frequencies_match_the_spec() {
        // MODEL.md lists them to 4 significant digits, so compare to half a unit in the last.
        let spec = [
            1.519, 1.992, 3.515, 3.856, 6.528, 6.528, 8.022, 8.136, 8.665, 10.29, 12.05,
        ];
        let f = natural_frequencies(&Vehicle::new(&Parameters::default()).unwrap());
        for (got, want) in f.iter().zip(spec) {
            let last_digit = if want < 10.0 { 0.0005 } else { 0.005 };
            assert!((got - want).abs() <= last_digit + 1e-12, "got {f:?}");
        }
    }

    #[test]
    fn damped_modes_come_in_pairs_with_positive_damping() {
        let ss = StateSpace::new(&Parameters::default()).unwrap();
        let modes = damped_modes(&ss);
        assert!(modes.len() >= DOF_COUNT);
        for m in &modes {
            assert!(
                m.damping_ratio > 0.0 && m.damping_ratio <= 1.0 + 1e-9,
                "{m:?}"
            );
        }
    }

    #[test]
    fn static_gain_is_the_static_solution() {
        // At f → 0 the engine force's displacement response is K⁻¹ Ae.
        let ss = StateSpace::new(&Parameters::default()).unwrap();
        let fr = FrequencyResponse::new(&ss, 1e-9);
        let h = fr.force(ENGINE_FORCE);
        let y = ss
            .vehicle
            .stiffness
            .lu()
            .solve(&ss.vehicle.engine_input)
            .unwrap();
        let z_e = output_index("z_e").unwrap();
        assert!((h[z_e].re - y[8]).abs() < 1e-9 * y[8].abs());
    }

    /// The road-response PSD through the 22-state `FrequencyResponse` (all outputs, each
    /// wheel solved apart), the formula of `road_response_psd` written out directly.
    fn road_psd_by_the_state_space(
        ss: &StateSpace,
        spatial_psd: impl Fn(f64) -> f64,
        f: f64,
    ) -> Vec<f64> {
        let p = &ss.vehicle.parameters;
        let gq = temporal_road_psd(&spatial_psd, p.speed, f);
        let fr = FrequencyResponse::new(ss, f);
        let mut out = vec![0.0; OUTPUT_COUNT];
        for track in [[1, 3, 5], [2, 4, 6]] {
            let mut sum = vec![Complex64::new(0.0, 0.0); OUTPUT_COUNT];
            for i in track {
                let shift =
                    Complex64::from_polar(1.0, -2.0 * PI * f * p.axle_distance(i) / p.speed);
                for (s, h) in sum.iter_mut().zip(fr.road(i)) {
                    *s += h * shift;
                }
            }
            for (o, s) in out.iter_mut().zip(&sum) {
                *o += s.norm_sqr() * gq;
            }
        }
        out
    }

    #[test]
    fn the_second_order_solve_is_the_state_space_response() {
        // Two factorisations of the same transfer function differ by rounding times the
        // condition of `jωI − A` (≲ 1/(2ζ) ~ 10² at a lightly damped mode): 1e-10 of each
        // output's largest density over the grid is far above that and far below any error of
        // substance (a wrong force column or delay moves densities by O(1)).
        let p = Parameters {
            speed: 30.0 / 3.6,
            ..Parameters::default()
        };
        let ss = StateSpace::new(&p).unwrap();
        let spatial = |n: f64| 1e-4 * (n / 0.1f64).powi(-2);
        let mut frequencies: Vec<f64> = (1..400).map(|k| k as f64 * 0.1).collect();
        frequencies.extend(natural_frequencies(&ss.vehicle));
        let fast = road_response_psd(&ss, spatial, &frequencies);
        let reference: Vec<Vec<f64>> = frequencies
            .iter()
            .map(|&f| road_psd_by_the_state_space(&ss, spatial, f))
            .collect();
        for r in 0..OUTPUT_COUNT {
            let largest = reference.iter().map(|d| d[r]).fold(0.0, f64::max);
            assert!(largest > 0.0, "output {r} responds to the road");
            for (c, d) in reference.iter().enumerate() {
                let error = (fast[(r, c)] - d[r]).abs();
                assert!(
                    error <= 1e-10 * largest,
                    "output {r} at {} Hz: {} vs {}",
                    frequencies[c],
                    fast[(r, c)],
                    d[r]
                );
            }
        }
        let rows = [3, 0, 17];
        let some = road_response_psd_of(&ss, spatial, &frequencies, &rows);
        for (k, &r) in rows.iter().enumerate() {
            for c in 0..frequencies.len() {
                assert_eq!(some[k][c], fast[(r, c)], "a row alone is the same row");
            }
        }
    }

    #[test]
    fn road_psd_of_a_wheel_input_is_positive_in_band() {
        let ss = StateSpace::new(&Parameters::default()).unwrap();
        let s = road_response_psd(
            &ss,
            |n| {
                if (0.011..=2.83).contains(&n) {
                    1e-3 * (n / 0.1f64).powi(-2)
                } else {
                    0.0
                }
            },
            &[0.5, 2.0, 10.0],
        );
        for c in 0..3 {
            assert!(s[(0, c)] > 0.0);
        }
    }
}
