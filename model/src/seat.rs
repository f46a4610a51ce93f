//! A linear seat with its operator on the cab floor: one mass `m` on a spring `k` and a damper
//! `c` whose base moves with the cab floor's vertical acceleration `a_floor(t)`.
//!
//! With the relative displacement `r = z_seat − z_floor`:
//! `m r̈ + c ṙ + k r = −m a_floor`, and the seat-top (operator) acceleration is
//! `a_seat = a_floor + r̈ = −(k r + c ṙ) / m`; its transmissibility is
//! `a_seat / a_floor = (k + jωc) / (k − ω²m + jωc)`.
//!
//! One-way: the seat's reaction on the vehicle is neglected (a seat and operator of ~100 kg
//! on a 15 t vehicle; the model's `F_cab` port would carry it for a coupled simulation).
//! The seated person is lumped into one rigid mass: the body's own apparent-mass resonance
//! (4–6 Hz) is not modelled.
//!
//! The response to a sampled floor acceleration is the exact solution for a floor
//! acceleration linear between the samples (first-order hold), by the matrix exponential of
//! the augmented system, as [`crate::exact`] discretises the vehicle; at the vehicle's 2560 Hz
//! the hold's own error (the floor's curvature between samples) is of order `(ωh)²/12`, about
//! 1e-5 at 20 Hz.

use nalgebra::{Matrix2, Matrix4, Vector2};
use num_complex::Complex64;
use std::f64::consts::PI;

/// A seat and operator: mass, kg; stiffness, N/m; damping, N·s/m (each > 0, finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seat {
    pub mass_kg: f64,
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
}

/// A documented seat: its name, mass (kg), undamped natural frequency (Hz) and damping ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeatPreset {
    pub name: &'static str,
    pub mass_kg: f64,
    pub natural_frequency_hz: f64,
    pub damping_ratio: f64,
    pub description: &'static str,
}

/// Representative agricultural-tractor seats, not measurements of a particular seat. The
/// mass is a 75 kg operator's share carried by the seat (about 80 % of body mass, the rest on
/// the floor through the feet) plus the suspended seat frame, about 80 kg in all. The
/// suspension figures are typical of seats qualified to EN ISO 7096 (input spectrum classes
/// EM1/EM3 for agricultural tractors) and ISO 5007: suspension seats are tuned to about
/// 1.5–2 Hz (below the tractor's 2–4 Hz body modes, above the 1.2 Hz that end-stop travel
/// allows) with damping ratios of about 0.3–0.4; air suspensions reach lower, about 1.2–1.5
/// Hz; an unsuspended seat on its foam cushion resonates with the operator near 4–5 Hz.
pub const SEAT_PRESETS: [SeatPreset; 3] = [
    SeatPreset {
        name: "mechanical_suspension",
        mass_kg: 80.0,
        natural_frequency_hz: 1.8,
        damping_ratio: 0.35,
        description: "representative mechanical (coil spring and damper) suspension seat: \
                      1.8 Hz, damping ratio 0.35, 80 kg",
    },
    SeatPreset {
        name: "air_suspension",
        mass_kg: 80.0,
        natural_frequency_hz: 1.4,
        damping_ratio: 0.3,
        description: "representative air suspension seat: 1.4 Hz, damping ratio 0.3, 80 kg",
    },
    SeatPreset {
        name: "cushion_only",
        mass_kg: 80.0,
        natural_frequency_hz: 4.5,
        damping_ratio: 0.25,
        description: "representative unsuspended seat, foam cushion only: 4.5 Hz, damping \
                      ratio 0.25, 80 kg",
    },
];

impl SeatPreset {
    /// The preset of this name.
    pub fn named(name: &str) -> Option<&'static SeatPreset> {
        SEAT_PRESETS.iter().find(|p| p.name == name)
    }

    /// The seat: `k = m ω_n²`, `c = 2 ζ √(k m)`.
    pub fn seat(&self) -> Seat {
        Seat::from_frequency(self.mass_kg, self.natural_frequency_hz, self.damping_ratio)
    }
}

impl Seat {
    /// The seat of mass `m` (kg), natural frequency `f_n` (Hz) and damping ratio `ζ`.
    pub fn from_frequency(mass_kg: f64, natural_frequency_hz: f64, damping_ratio: f64) -> Seat {
        let k = mass_kg * (2.0 * PI * natural_frequency_hz).powi(2);
        Seat {
            mass_kg,
            stiffness_n_per_m: k,
            damping_n_s_per_m: 2.0 * damping_ratio * (k * mass_kg).sqrt(),
        }
    }

    /// `√(k/m) / 2π`, Hz.
    pub fn natural_frequency_hz(&self) -> f64 {
        (self.stiffness_n_per_m / self.mass_kg).sqrt() / (2.0 * PI)
    }

    /// `c / (2 √(k m))`.
    pub fn damping_ratio(&self) -> f64 {
        self.damping_n_s_per_m / (2.0 * (self.stiffness_n_per_m * self.mass_kg).sqrt())
    }

    /// `a_seat / a_floor` at `f_hz`: `(k + jωc) / (k − ω²m + jωc)`.
    pub fn transmissibility(&self, f_hz: f64) -> Complex64 {
        let w = 2.0 * PI * f_hz;
        let (m, k, c) = (self.mass_kg, self.stiffness_n_per_m, self.damping_n_s_per_m);
        Complex64::new(k, w * c) / Complex64::new(k - w * w * m, w * c)
    }

    /// `ṡ = A s + b a_floor` for `s = [r, ṙ]`.
    fn system(&self) -> (Matrix2<f64>, Vector2<f64>) {
        let (m, k, c) = (self.mass_kg, self.stiffness_n_per_m, self.damping_n_s_per_m);
        (
            Matrix2::new(0.0, 1.0, -k / m, -c / m),
            Vector2::new(0.0, -1.0),
        )
    }

    /// The seat-top acceleration, m/s², at the samples of the floor acceleration `floor`
    /// (m/s², sampled at `sample_rate_hz` > 0), the seat at rest relative to the floor at the
    /// first sample, the floor linear between samples.
    pub fn seat_acceleration(&self, floor: &[f64], sample_rate_hz: f64) -> Vec<f64> {
        let h = 1.0 / sample_rate_hz;
        let (a, b) = self.system();
        // exp(h [[A, b, 0], [0, 0, 1], [0, 0, 0]]) = [[Φ, γ0, γ1], …]: over a step with
        // a_floor(t0 + τ) = a0 + τ (a1 − a0)/h, s(t0 + h) = Φ s + γ0 a0 + γ1 (a1 − a0)/h.
        let mut big = Matrix4::<f64>::zeros();
        big.fixed_view_mut::<2, 2>(0, 0).copy_from(&a);
        big.fixed_view_mut::<2, 1>(0, 2).copy_from(&b);
        big[(2, 3)] = 1.0;
        let e = (big * h).exp();
        let phi = e.fixed_view::<2, 2>(0, 0).into_owned();
        let gamma0 = e.fixed_view::<2, 1>(0, 2).into_owned();
        let gamma1 = e.fixed_view::<2, 1>(0, 3).into_owned();
        let (m, k, c) = (self.mass_kg, self.stiffness_n_per_m, self.damping_n_s_per_m);
        let mut s = Vector2::<f64>::zeros();
        let mut out = Vec::with_capacity(floor.len());
        for (i, &a0) in floor.iter().enumerate() {
            out.push(-(k * s[0] + c * s[1]) / m);
            if let Some(&a1) = floor.get(i + 1) {
                s = phi * s + gamma0 * a0 + gamma1 * ((a1 - a0) / h);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_have_their_stated_frequency_and_damping() {
        for p in &SEAT_PRESETS {
            let s = p.seat();
            assert!((s.natural_frequency_hz() - p.natural_frequency_hz).abs() < 1e-12);
            assert!((s.damping_ratio() - p.damping_ratio).abs() < 1e-12);
            assert_eq!(SeatPreset::named(p.name), Some(p));
        }
        assert_eq!(SeatPreset::named("sofa"), None);
    }

    #[test]
    fn a_sine_on_the_floor_comes_out_scaled_by_the_transmissibility() {
        // After the start-up transient (ζ = 0.35 at 1.8 Hz decays by e^-40 in 10 s) the seat
        // follows a floor sine by |T| and arg T; the hold's error at 3 Hz and 2560 Hz is
        // (ωh)²/12 ≈ 5e-6, so 1e-4 of the amplitude separates it from any error of substance.
        let seat = SEAT_PRESETS[0].seat();
        let fs = 2560.0;
        for f in [0.9, 1.8, 3.0, 7.0] {
            let w = 2.0 * PI * f;
            let n = (20.0 * fs) as usize;
            let floor: Vec<f64> = (0..n).map(|i| (w * i as f64 / fs).sin()).collect();
            let out = seat.seat_acceleration(&floor, fs);
            let t = seat.transmissibility(f);
            let worst = (n / 2..n)
                .map(|i| {
                    let tt = i as f64 / fs;
                    let want = t.norm() * (w * tt + t.arg()).sin();
                    (out[i] - want).abs()
                })
                .fold(0.0, f64::max);
            assert!(worst < 1e-4 * t.norm(), "{f} Hz: {worst}");
        }
        // Resonance amplifies, isolation above √2 f_n attenuates.
        assert!(seat.transmissibility(1.8).norm() > 1.2);
        assert!(seat.transmissibility(6.0).norm() < 0.5);
    }
}
