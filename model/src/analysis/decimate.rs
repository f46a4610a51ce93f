//! Decimation through an anti-aliasing low-pass: a linear-phase FIR filter designed by the
//! Kaiser window method, applied zero-phase (centred) and evaluated only at the kept samples.
//!
//! For a decimation by `k` from `fs` to `fs / k` (new Nyquist `f_N = fs / (2k)`):
//!
//! - passband edge `0.8 f_N`, stopband edge `f_N`, cutoff (the −6 dB point) midway at
//!   `0.9 f_N`;
//! - stopband attenuation [`STOPBAND_ATTENUATION_DB`] = 80 dB: Kaiser's `β = 0.1102 (A −
//!   8.7)` and `N = ⌈(A − 7.95) / (2.285 · 2π Δf / fs)⌉ + 1` taps (made odd), Δf = 0.2 f_N
//!   the transition width; the taps `h[n] = 2 f_c/fs · sinc(2 f_c/fs · (n − (N−1)/2)) ·
//!   w_kaiser[n]`, scaled to a DC gain of exactly 1 (scipy's `kaiserord` and `firwin` give the
//!   same design);
//! - hence at and above the new Nyquist frequency every component is attenuated by at least
//!   80 dB (the Kaiser design's stopband ripple), so nothing aliases above −80 dB; below
//!   `0.8 f_N` the gain is 1 within the same ripple (1e-4). In the transition band the gain
//!   falls from 1 to 1e-4: [`Decimator::gain`] gives it at any frequency (a 120 Hz tone
//!   decimated from 2560 Hz to 256 Hz, f_N = 128 Hz, lies at 0.94 f_N and is attenuated
//!   by the gain there, −16.7 dB, a factor 0.146; at 128 Hz −81.7 dB).
//!
//! The output sample `m` is `Σ_n h[n] x[m k + n − (N−1)/2]`, centred on input sample `m k`
//! (zero phase: no delay), the record held at its first and last value beyond its ends (the
//! run starts at rest; a transient at the very end is seen against a constant).

use std::f64::consts::PI;

/// Stopband attenuation of the design, dB.
pub const STOPBAND_ATTENUATION_DB: f64 = 80.0;
/// Passband edge as a fraction of the new Nyquist frequency.
pub const PASSBAND_FRACTION: f64 = 0.8;

/// A decimation by `factor` through the Kaiser FIR low-pass of the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct Decimator {
    pub factor: usize,
    /// The taps, odd in number, symmetric, summing to 1.
    pub taps: Vec<f64>,
    /// Kaiser β.
    pub beta: f64,
    /// Cutoff (−6 dB) as a fraction of the input rate.
    pub cutoff_fraction: f64,
}

/// Modified Bessel function of the first kind, order 0 (its power series; converges for the
/// arguments of a Kaiser window, β ≤ 20, to rounding).
fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term, q) = (1.0, 1.0, x * x / 4.0);
    for k in 1..200 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

impl Decimator {
    /// The design for a decimation by `factor` (≥ 2).
    pub fn new(factor: usize) -> Decimator {
        let factor = factor.max(2);
        let a = STOPBAND_ATTENUATION_DB;
        let beta = 0.1102 * (a - 8.7);
        // Frequencies as fractions of the input rate: new Nyquist 1 / (2k).
        let nyquist = 0.5 / factor as f64;
        let width = (1.0 - PASSBAND_FRACTION) * nyquist;
        let mut n = ((a - 7.95) / (2.285 * 2.0 * PI * width)).ceil() as usize + 1;
        if n.is_multiple_of(2) {
            n += 1;
        }
        let cutoff = (1.0 + PASSBAND_FRACTION) / 2.0 * nyquist;
        let centre = (n - 1) as f64 / 2.0;
        let i0_beta = bessel_i0(beta);
        let mut taps: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 - centre;
                let sinc = if t == 0.0 {
                    1.0
                } else {
                    (2.0 * PI * cutoff * t).sin() / (2.0 * PI * cutoff * t)
                };
                let r = t / centre;
                let window = bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0_beta;
                2.0 * cutoff * sinc * window
            })
            .collect();
        let sum: f64 = taps.iter().sum();
        taps.iter_mut().for_each(|h| *h /= sum);
        Decimator {
            factor,
            taps,
            beta,
            cutoff_fraction: cutoff,
        }
    }

    /// The filter's gain (zero phase, real) at `f / fs` = `fraction` of the input rate.
    pub fn gain(&self, fraction: f64) -> f64 {
        let centre = (self.taps.len() - 1) as f64 / 2.0;
        self.taps
            .iter()
            .enumerate()
            .map(|(i, h)| h * (2.0 * PI * fraction * (i as f64 - centre)).cos())
            .sum()
    }

    /// Every `factor`-th sample of `x` from the first, filtered.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        if x.is_empty() {
            return Vec::new();
        }
        let half = (self.taps.len() / 2) as isize;
        let last = x.len() as isize - 1;
        (0..x.len())
            .step_by(self.factor)
            .map(|m| {
                self.taps
                    .iter()
                    .enumerate()
                    .map(|(n, h)| {
                        let j = (m as isize + n as isize - half).clamp(0, last);
                        h * x[j as usize]
                    })
                    .sum()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_120_hz_tone_decimated_to_256_hz_is_attenuated_as_stated() {
        // −16.75 dB: scipy's kaiserord(80, 25.6 / 1280) and firwin(503, 115.2, kaiser β 7.857,
        // fs 2560) evaluated by freqz at 120 Hz (and −81.69 dB at 128 Hz)
        let (fs, k) = (2560.0, 10);
        let d = Decimator::new(k);
        assert_eq!(d.taps.len(), 503);
        assert!((d.beta - 7.85726).abs() < 1e-9);
        let x: Vec<f64> = (0..25600)
            .map(|i| (2.0 * PI * 120.0 * i as f64 / fs).sin())
            .collect();
        let y = d.apply(&x);
        let inner = &y[100..2400];
        let rms = (inner.iter().map(|v| v * v).sum::<f64>() / inner.len() as f64).sqrt();
        let db = 20.0 * (rms * 2f64.sqrt()).log10();
        assert!((db + 16.75).abs() < 0.05, "{db} dB");
        let at_nyquist = 20.0 * d.gain(128.0 / fs).abs().log10();
        assert!((at_nyquist + 81.69).abs() < 0.05, "{at_nyquist} dB");
    }

    #[test]
    fn the_design_meets_its_stated_attenuation() {
        for k in [2, 5, 10] {
            let d = Decimator::new(k);
            assert_eq!(d.taps.len() % 2, 1);
            let nyquist = 0.5 / k as f64;
            // passband within the ripple, stopband below −80 dB (a fine grid of frequencies)
            for i in 0..=400 {
                let f = 0.5 * i as f64 / 400.0;
                let g = d.gain(f).abs();
                if f <= PASSBAND_FRACTION * nyquist {
                    assert!((g - 1.0).abs() < 2e-4, "k {k}, f {f}: {g}");
                } else if f >= nyquist {
                    assert!(g < 1.2e-4, "k {k}, f {f}: {g}");
                }
            }
        }
    }

    #[test]
    fn a_tone_is_scaled_by_the_gain_and_nothing_is_delayed() {
        let (fs, k) = (2560.0, 10);
        let d = Decimator::new(k);
        let x: Vec<f64> = (0..25600)
            .map(|i| (2.0 * PI * 40.0 * i as f64 / fs).sin())
            .collect();
        let y = d.apply(&x);
        assert_eq!(y.len(), 2560);
        // away from the ends, the 40 Hz tone passes unchanged and in phase
        for (m, v) in y.iter().enumerate().skip(100).take(2000) {
            let want = x[m * k] * d.gain(40.0 / fs);
            assert!((v - want).abs() < 1e-9, "{m}: {v} {want}");
        }
    }
}
