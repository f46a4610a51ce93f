//! The inverse DFT of [`ROAD_GRID_POINTS`] points of a spectrum held in a narrow band of bins
//! `-k_max ..= k_max` (module doc of [`crate::road`], "Evaluation"): `P` transforms of
//! `M = N / P` points instead of one of `N`, with `M` the smallest power of two that holds the
//! band.
//!
//! For the output index `j = b + P m` (`b < P`, `m < M`),
//! `y_j = Σ_k Z_k e^{2πi k j / N} = Σ_k (Z_k e^{2πi k b / N}) e^{2πi k m / M}`, and the last
//! factor depends on `k` only modulo `M`. So the bins of the band, each times its twiddle
//! `e^{2πi k b / N}`, placed at `k mod M` (distinct as long as the band's `2 k_max + 1` bins
//! fit in `M`), transform by the inverse DFT of `M` points into the outputs `b, b + P, b + 2P,
//! …`. The same sums as the full transform, in another order: equal to rounding.

use std::f64::consts::TAU;
use std::sync::Arc;

use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use super::ROAD_GRID_POINTS;

/// The smallest transform `M` used (a band narrower than this is padded to it): a smaller
/// one would only make more, shorter transforms.
const MIN_POINTS: usize = 4096;

/// Bits of the twiddle index held by the fine table.
const FINE_BITS: u32 = 10;

/// The pruned inverse DFT of [`ROAD_GRID_POINTS`] points for spectra in `-k_max ..= k_max`,
/// with its plan, twiddle tables and buffers.
pub(super) struct PrunedInverse {
    /// `M`, points of each transform (`N / M` of them).
    points: usize,
    plan: Arc<dyn Fft<f64>>,
    /// `e^{2πi m / N}` for `m = q 2^FINE_BITS + r`: `coarse[q] · fine[r]`.
    coarse: Vec<Complex64>,
    fine: Vec<Complex64>,
    /// One transform's M points (reused by every transform of a profile).
    buffer: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl PrunedInverse {
    /// The transform for spectra whose bins lie in `-k_max ..= k_max` (`k_max < N / 2`).
    pub(super) fn new(k_max: usize) -> Self {
        let n = ROAD_GRID_POINTS;
        let mut points = n;
        while points / 2 >= (2 * k_max + 1).max(MIN_POINTS) {
            points /= 2;
        }
        // A plan of its own, dropped with the profile's build (2 MiB of twiddles for the
        // default band's 131 072 points): the full transform's 8 MiB plan stayed in the shared
        // cache for the rest of the process, and a profile is built once per key anyway (the
        // scenario engine caches profiles, not plans).
        let plan = FftPlanner::new().plan_fft_inverse(points);
        let root = |m: usize| {
            let (sin, cos) = (TAU * m as f64 / n as f64).sin_cos();
            Complex64::new(cos, sin)
        };
        let fine_len = 1usize << FINE_BITS;
        Self {
            points,
            coarse: (0..n >> FINE_BITS).map(|q| root(q << FINE_BITS)).collect(),
            fine: (0..fine_len).map(root).collect(),
            buffer: vec![Complex64::new(0.0, 0.0); points],
            scratch: vec![Complex64::new(0.0, 0.0); plan.get_inplace_scratch_len()],
            plan,
        }
    }

    /// The N outputs `y_j = Σ_k Z_k e^{2πi k j / N}` of the spectrum whose bins `k_min + i`
    /// and `-(k_min + i)` are `bins[i]` (every other bin zero; `k_min >= 1`, the last bin
    /// within the `k_max` of [`Self::new`]).
    pub(super) fn transform(
        &mut self,
        k_min: usize,
        bins: &[(Complex64, Complex64)],
    ) -> Vec<Complex64> {
        let n = ROAD_GRID_POINTS;
        let m_points = self.points;
        let folds = n / m_points;
        if bins.is_empty() {
            return vec![Complex64::new(0.0, 0.0); n];
        }
        assert!(k_min >= 1 && 2 * (k_min + bins.len() - 1) < m_points);
        // Written P apart, each transform's outputs: faster here than the transforms side by
        // side in an N-point buffer interleaved afterwards (that buffer's 8 MiB of fresh pages
        // cost more than the strided writes).
        let mut grid = vec![Complex64::new(0.0, 0.0); n];
        for b in 0..folds {
            self.buffer.fill(Complex64::new(0.0, 0.0));
            for (i, &(positive, negative)) in bins.iter().enumerate() {
                let k = k_min + i;
                // b = 0 needs no twiddle: the bins go in as they are.
                let (up, down) = if b == 0 {
                    (positive, negative)
                } else {
                    let w = twiddle(&self.coarse, &self.fine, k * b % n);
                    (positive * w, negative * w.conj())
                };
                self.buffer[k] = up;
                self.buffer[m_points - k] = down;
            }
            self.plan
                .process_with_scratch(&mut self.buffer, &mut self.scratch);
            for (m, &v) in self.buffer.iter().enumerate() {
                grid[b + folds * m] = v;
            }
        }
        grid
    }
}

/// `e^{2πi m / N}` (m < N) from the two tables of [`PrunedInverse`].
fn twiddle(coarse: &[Complex64], fine: &[Complex64], m: usize) -> Complex64 {
    coarse[m >> FINE_BITS] * fine[m & ((1 << FINE_BITS) - 1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every output of a small band against the full inverse DFT of N points (rustfft).
    #[test]
    fn the_pruned_transform_is_the_full_one_to_rounding() {
        for (k_min, k_max) in [
            (1, 3),
            (181, 46_366),
            (5, 70_000),
            (100, ROAD_GRID_POINTS / 2 - 1),
        ] {
            let bins: Vec<(Complex64, Complex64)> = (k_min..=k_max)
                .map(|k| {
                    let x = k as f64;
                    (
                        Complex64::new((x * 0.37).sin(), (x * 0.11).cos()) / x.sqrt(),
                        Complex64::new((x * 0.23).cos(), -(x * 0.71).sin()) / x.sqrt(),
                    )
                })
                .collect();
            let mut full = vec![Complex64::new(0.0, 0.0); ROAD_GRID_POINTS];
            for (i, &(up, down)) in bins.iter().enumerate() {
                full[k_min + i] = up;
                full[ROAD_GRID_POINTS - k_min - i] = down;
            }
            rustfft::FftPlanner::new()
                .plan_fft_inverse(ROAD_GRID_POINTS)
                .process(&mut full);
            let mut pruned = PrunedInverse::new(k_max);
            let folds = ROAD_GRID_POINTS / pruned.points;
            let got = pruned.transform(k_min, &bins);
            let largest = full.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let worst = got
                .iter()
                .zip(&full)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).norm()));
            assert!(
                worst <= 1e-13 * largest,
                "band {k_min} ..= {k_max} ({folds} transforms): {worst} of {largest}"
            );
        }
    }
}
