//! The ISO 2631-1 frequency weighting Wk and the comfort measures built on it.

use std::f64::consts::PI;

use std::sync::Arc;

use super::buffers;
use super::check_sample_rate;
use super::fft::{self, fast_fft_length};
use super::long_transform::{LongTransform, LONG_TRANSFORM_POINTS};
use super::stats::RunningMeanSquare;
use num_complex::Complex64;
use rustfft::Fft;

// ISO 2631-1:1997 Table 3 / ISO 8041-1:2017 Table 3 parameters of Wk, Hz and dimensionless.
/// High-pass corner of the band limiting, Hz.
pub const WK_F1_HZ: f64 = 0.4;
/// Low-pass corner of the band limiting, Hz.
pub const WK_F2_HZ: f64 = 100.0;
/// a-v transition: zero (f3) and pole (f4) frequencies, Hz, and the pole's quality factor Q4.
pub const WK_F3_HZ: f64 = 12.5;
pub const WK_F4_HZ: f64 = 12.5;
pub const WK_Q4: f64 = 0.63;
/// Upward step: zero (f5, Q5) and pole (f6, Q6), Hz and dimensionless.
pub const WK_F5_HZ: f64 = 2.37;
pub const WK_Q5: f64 = 0.91;
pub const WK_F6_HZ: f64 = 3.35;
pub const WK_Q6: f64 = 0.91;

/// The ISO 2631-1:1997 (and ISO 8041-1:2017) frequency weighting Wk, vertical whole-body
/// vibration, seated, as its analogue transfer function evaluated at `s = j 2π f_hz`
/// (dimensionless, complex; `f_hz` may be negative, giving the complex conjugate):
///
/// ```text
/// Wk = Hh Hl Ht Hs
/// Hh = s² / (s² + ω1 s / Q1 + ω1²)                               band limiting, high pass
/// Hl = ω2² / (s² + ω2 s / Q2 + ω2²)                              band limiting, low pass
/// Ht = (1 + s/ω3) / (1 + s / (Q4 ω4) + s²/ω4²)                   a-v transition
/// Hs = (ω5/ω6)² (1 + s / (Q5 ω5) + s²/ω5²) / (1 + s / (Q6 ω6) + s²/ω6²)   upward step
/// ```
///
/// with `ωi = 2π fi`, f1 = 0.4 Hz, f2 = 100 Hz, Q1 = Q2 = 1/√2 (Butterworth), f3 = f4 = 12.5 Hz,
/// Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91, gain 1.
pub fn wk_weighting(f_hz: f64) -> Complex64 {
    let s = Complex64::new(0.0, 2.0 * PI * f_hz);
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (
        w(WK_F1_HZ),
        w(WK_F2_HZ),
        w(WK_F3_HZ),
        w(WK_F4_HZ),
        w(WK_F5_HZ),
        w(WK_F6_HZ),
    );
    let q_butterworth = std::f64::consts::FRAC_1_SQRT_2;
    let high_pass = s * s / (s * s + s * (w1 / q_butterworth) + w1 * w1);
    let low_pass = w2 * w2 / (s * s + s * (w2 / q_butterworth) + w2 * w2);
    let transition = (1.0 + s / w3) / (1.0 + s / (WK_Q4 * w4) + s * s / (w4 * w4));
    let step = (1.0 + s / (WK_Q5 * w5) + s * s / (w5 * w5))
        / (1.0 + s / (WK_Q6 * w6) + s * s / (w6 * w6))
        * ((w5 / w6) * (w5 / w6));
    high_pass * low_pass * transition * step
}

/// Lag after which Wk's impulse response has died out, s: its slowest poles (the 0.4 Hz
/// Butterworth high pass) decay as e^(-2π 0.4 t / √2) = e^(-1.78 t/s), below 4e-16 of their
/// start after 20 s. The padding leaves at least this much room before what wraps round.
pub const WK_RESPONSE_DURATION_S: f64 = 20.0;

/// The transform length the Wk weighting pads a record of `n` samples at `sample_rate_hz` to:
/// the smallest `2^a 3^b 5^c` ([`fast_fft_length`]) ≥ `n + max(n, m)`, m the samples in
/// [`WK_RESPONSE_DURATION_S`]; 0 for an empty record.
pub fn wk_padded_length(n: usize, sample_rate_hz: f64) -> usize {
    if n == 0 {
        return 0;
    }
    // `as usize` saturates; the rate is checked finite and > 0 by the callers.
    let response = (WK_RESPONSE_DURATION_S * sample_rate_hz).ceil() as usize;
    fast_fft_length(n.saturating_add(n.max(response)))
}

/// The Wk-weighted signal (same unit as `x`), by applying `wk_weighting` in the frequency
/// domain: `x` is zero-padded to `L = wk_padded_length(len(x), fs)`, the smallest length
/// whose only prime factors are 2, 3 and 5 and that is at least 2 len(x) and len(x) + 20 s
/// of samples (until 2026-12: the next power of two ≥ 2 len(x); the weighted RMS, VDV and
/// MTVV of the presets' records are the same to 1e-12), transformed, each bin k multiplied by
/// Wk at its frequency (`k fs / L`, negative above `L/2`), transformed back, and the first
/// len(x) samples kept. The padding keeps the response to the end of the record from wrapping
/// round onto its start (the circular convolution then only wraps lags longer than the record
/// and than [`WK_RESPONSE_DURATION_S`], where Wk's response, slowest pole e^(-1.78 t/s), has
/// died out), so the result is that of
/// the analogue weighting started at rest at the first sample, as far as sampled data can
/// hold it: Wk is cut off at Nyquist, so the response to a pulse rings a little ahead of it
/// too (a few 1e-6 of its peak at 200 Hz, less at higher rates, since |Wk(fs/2)| falls). Wk's
/// zero at DC removes the mean. At the Nyquist bin (even L) a real signal can carry only the
/// real part of Wk, which is what is applied there. This is what numpy's
/// `irfft(rfft(x, L) * Wk(rfftfreq(L, 1/fs)), L)[:len(x)]` gives.
///
/// The FFT plans and the weights are shared with every other call (see
/// [`super::fft`]); [`wk_weighted_many`] weighs several records two to a transform. A
/// transform longer than [`LONG_TRANSFORM_POINTS`] of even `L` (records of more than about
/// 200 s at 2560 Hz) is computed as that real transform itself, one record at a time in one
/// buffer of `L/2` complex points ([`super::long_transform`]), so that its memory is 8 bytes
/// a transform point: the same padding and the same weights, the same result to rounding.
///
/// # Panics
/// If `sample_rate_hz` is not a finite number > 0 (check with `check_sample_rate`).
pub fn wk_weighted(x: &[f64], sample_rate_hz: f64) -> Vec<f64> {
    if let Err(e) = check_sample_rate(sample_rate_hz) {
        panic!("wk_weighted: {e}");
    }
    if x.is_empty() {
        return Vec::new();
    }
    let mut out = vec![Vec::new()];
    Weigher::new(x.len(), sample_rate_hz).pair(x, None, &mut out);
    out.pop().unwrap_or_default()
}

/// `wk_weighted` of each record, two records of the same length to one complex transform
/// (the first as its real part, the second as its imaginary part: Wk is the transform of a
/// real response, so the weighted pair comes back as real and imaginary part). Each record
/// is scaled by a power of two (exactly) to an amplitude near 1 before it is packed, so that
/// a large record does not bury a small one in its rounding: the results equal
/// `wk_weighted` of each record to rounding (~1e-15 of each record's own amplitude).
///
/// # Panics
/// If `sample_rate_hz` is not a finite number > 0 (check with `check_sample_rate`).
pub fn wk_weighted_many(records: &[&[f64]], sample_rate_hz: f64) -> Vec<Vec<f64>> {
    if let Err(e) = check_sample_rate(sample_rate_hz) {
        panic!("wk_weighted_many: {e}");
    }
    let mut out: Vec<Vec<f64>> = vec![Vec::new(); records.len()];
    let mut weighers = Vec::new();
    for (a, b) in pairs_of_equal_length(records) {
        if records[a].is_empty() {
            continue;
        }
        let mut pair = vec![Vec::new(), Vec::new()];
        Weigher::for_length(&mut weighers, records[a].len(), sample_rate_hz).pair(
            records[a],
            b.map(|b| records[b]),
            &mut pair,
        );
        if let Some(b) = b {
            out[b] = pair.pop().unwrap_or_default();
        }
        out[a] = pair.swap_remove(0);
    }
    out
}

/// The records paired in order, each with the next unpaired record of its length (the last
/// of an odd count of a length alone).
fn pairs_of_equal_length(records: &[&[f64]]) -> Vec<(usize, Option<usize>)> {
    let mut used = vec![false; records.len()];
    let mut pairs = Vec::new();
    for a in 0..records.len() {
        if used[a] {
            continue;
        }
        used[a] = true;
        let b = (a + 1..records.len()).find(|&b| !used[b] && records[b].len() == records[a].len());
        if let Some(b) = b {
            used[b] = true;
        }
        pairs.push((a, b));
    }
    pairs
}

/// The power of two nearest above the largest magnitude of `x` (1 for a record of zeros or
/// of non-finite values): dividing by it is exact and brings the record to within [0.5, 1].
fn power_of_two_scale(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return 1.0;
    }
    let e = m.log2().ceil().clamp(-1000.0, 1000.0) as i32;
    2f64.powi(e)
}

/// Weighs the spectrum `low` (bins `0 ..= len/2`) and `high` (bins `len/2 + 1 .. len`) by
/// `weights` (those of the bins of `low`, in order) and conjugates it for the inverse by a
/// forward transform: bin k times `w_k`, its mirror `len - k` times `conj(w_k)`.
fn weigh(low: &mut [Complex64], high: &mut [Complex64], weights: impl Iterator<Item = Complex64>) {
    let mut mirror = high.iter_mut().rev();
    for (k, (z, w)) in low.iter_mut().zip(weights).enumerate() {
        *z = (*z * w).conj();
        // Bin len - k (k = 1 .. ceil(len/2) - 1) carries the conjugate weight of bin k.
        if k >= 1 {
            if let Some(m) = mirror.next() {
                *m = (*m * w.conj()).conj();
            }
        }
    }
}

/// The transform, weights and buffers of the weighting of records of one length, reused for
/// every pair of that length in a call. One forward plan serves both ways: the inverse
/// transform of `Y` is the conjugate of the forward transform of `conj(Y)`. A transform
/// longer than [`LONG_TRANSFORM_POINTS`] (of even length) weighs one record at a time in one
/// buffer instead ([`LongTransform`]: 8 bytes a point, against 48 for the pair's buffer,
/// rustfft's scratch and a plan of its own).
struct Weigher {
    /// record length, samples
    n: usize,
    len: usize,
    transform: Transform,
    /// The weights of the bins `0 ..= len/2` ([`fft::wk_half_spectrum`]), or `None` when the
    /// table would be too large for the shared cache: then each weight is evaluated where it
    /// is applied (the same values; a table of its own would add 8 bytes a transform point to
    /// the peak memory of the longest records and be thrown away after the call).
    weights: Option<Arc<[Complex64]>>,
    sample_rate_hz: f64,
    buffer: Vec<Complex64>,
}

/// How a [`Weigher`] transforms its records.
enum Transform {
    /// One complex transform of a pair of records, with rustfft's scratch.
    Pair {
        fft: Arc<dyn Fft<f64>>,
        scratch: Vec<Complex64>,
    },
    /// The half-length transform of one record at a time ([`LongTransform`]).
    Long(LongTransform),
}

impl Transform {
    /// The complex transform of a pair, for transforms of `len` points.
    fn pair(len: usize) -> Transform {
        let fft = fft::forward(len);
        let scratch = buffers::zeros(fft.get_inplace_scratch_len());
        Transform::Pair { fft, scratch }
    }
}

impl Weigher {
    fn new(n: usize, sample_rate_hz: f64) -> Self {
        let len = wk_padded_length(n, sample_rate_hz);
        let transform = match (len > LONG_TRANSFORM_POINTS)
            .then(|| LongTransform::new(len))
            .flatten()
        {
            Some(long) => Transform::Long(long),
            None => Transform::pair(len),
        };
        let long = matches!(transform, Transform::Long(_));
        Weigher {
            n,
            len,
            transform,
            weights: (len / 2 < fft::WEIGHT_CACHE_BINS)
                .then(|| fft::wk_half_spectrum(len, sample_rate_hz)),
            sample_rate_hz,
            // the long transform sizes its own buffer (and is not pooled on the way in)
            buffer: if long { Vec::new() } else { buffers::take(len) },
        }
    }

    /// The weigher for records of `n` samples among `weighers`, made when missing.
    fn for_length(weighers: &mut Vec<Weigher>, n: usize, sample_rate_hz: f64) -> &mut Weigher {
        let pos = match weighers.iter().position(|w| w.n == n) {
            Some(pos) => pos,
            None => {
                weighers.push(Weigher::new(n, sample_rate_hz));
                weighers.len() - 1
            }
        };
        &mut weighers[pos]
    }

    /// Transforms `a` (and `b`, of the same length, packed as the imaginary part), weighs
    /// and transforms back in the buffer; returns the two records' scales. Their weighted
    /// samples are then `buffer[i].re / len * scale_a` and `-buffer[i].im / len * scale_b`.
    fn transform(&mut self, a: &[f64], b: Option<&[f64]>) -> (f64, f64) {
        self.transform_until(a, b, &mut || true)
            .expect("a progress that never stops")
    }

    /// `transform`, asking `go_on()` between the forward and the inverse transform (`None`
    /// when it says no).
    fn transform_until(
        &mut self,
        a: &[f64],
        b: Option<&[f64]>,
        go_on: &mut dyn FnMut() -> bool,
    ) -> Option<(f64, f64)> {
        let (n, len) = (self.n, self.len);
        debug_assert!(a.len() == n && b.is_none_or(|b| b.len() == n));
        // Powers of two: exact, so a record alone weighs the same as unscaled.
        let (scale_a, scale_b) = (power_of_two_scale(a), b.map_or(1.0, power_of_two_scale));
        let (inv_a, inv_b) = (1.0 / scale_a, 1.0 / scale_b);
        let buffer = &mut self.buffer;
        buffer.clear();
        buffer.reserve_exact(len);
        match b {
            Some(b) => buffer.extend(
                a.iter()
                    .zip(b)
                    .map(|(&p, &q)| Complex64::new(p * inv_a, q * inv_b)),
            ),
            None => buffer.extend(a.iter().map(|&p| Complex64::new(p * inv_a, 0.0))),
        }
        buffer.resize(len, Complex64::new(0.0, 0.0));
        let Transform::Pair { fft, scratch } = &mut self.transform else {
            unreachable!("a pair's transform");
        };
        fft.process_with_scratch(buffer, scratch);
        if !go_on() {
            return None;
        }
        let (low, high) = buffer.split_at_mut(len / 2 + 1);
        match &self.weights {
            Some(weights) => weigh(low, high, weights.iter().copied()),
            None => {
                let fs = self.sample_rate_hz;
                weigh(low, high, (0..=len / 2).map(|k| fft::wk_bin(k, len, fs)));
            }
        }
        fft.process_with_scratch(buffer, scratch);
        Some((scale_a, scale_b))
    }

    /// The long transform's weighting of the record `x` into the buffer, asking `go_on()`
    /// between the forward and the inverse transform (`false` when it says no). Its weighted
    /// samples are then [`Self::long_weighted`].
    fn long_transform_until(&mut self, x: &[f64], go_on: &mut dyn FnMut() -> bool) -> bool {
        let Transform::Long(long) = &mut self.transform else {
            unreachable!("a long transform");
        };
        let (len, fs) = (self.len, self.sample_rate_hz);
        long.pack(x, 0.0, &mut self.buffer);
        long.forward(&mut self.buffer);
        if !go_on() {
            return false;
        }
        long.weigh_and_invert(&mut self.buffer, |k| fft::wk_bin(k, len, fs));
        true
    }

    fn is_long(&self) -> bool {
        matches!(self.transform, Transform::Long(_))
    }

    /// The weighted samples of the record last weighed by the long transform.
    fn long_weighted(&self) -> impl Iterator<Item = f64> + '_ {
        let half = (self.len / 2) as f64;
        (0..self.n).map(move |j| LongTransform::sample(&self.buffer, j, half))
    }

    /// The weighted samples of the first (`second` false) or second record of the pair last
    /// transformed.
    fn weighted(&self, second: bool, scale: f64) -> impl Iterator<Item = f64> + '_ {
        let norm = self.len as f64;
        self.buffer[..self.n].iter().map(move |z| {
            if second {
                -z.im / norm * scale
            } else {
                z.re / norm * scale
            }
        })
    }

    /// Weighs `a` (and `b`) into `out[0]` (and `out[1]`).
    fn pair(&mut self, a: &[f64], b: Option<&[f64]>, out: &mut [Vec<f64>]) {
        if self.is_long() {
            for (x, out) in std::iter::once(a).chain(b).zip(out) {
                self.long_transform_until(x, &mut || true);
                out.clear();
                out.extend(self.long_weighted());
            }
            return;
        }
        let (scale_a, scale_b) = self.transform(a, b);
        out[0].clear();
        out[0].extend(self.weighted(false, scale_a));
        if b.is_some() {
            out[1].clear();
            out[1].extend(self.weighted(true, scale_b));
        }
    }

    /// The comfort measures of `a` (and `b`), from the buffer: no weighted record is kept.
    fn pair_measures(
        &mut self,
        a: &[f64],
        b: Option<&[f64]>,
        sample_rate_hz: f64,
    ) -> (Comfort, Option<Comfort>) {
        self.pair_measures_until(a, b, sample_rate_hz, &mut || true)
            .expect("a progress that never stops")
    }

    /// `pair_measures`, asking `go_on()` between the two transforms (`None` when it says no).
    fn pair_measures_until(
        &mut self,
        a: &[f64],
        b: Option<&[f64]>,
        sample_rate_hz: f64,
        go_on: &mut dyn FnMut() -> bool,
    ) -> Option<(Comfort, Option<Comfort>)> {
        if self.is_long() {
            let mut of = |x: &[f64]| {
                self.long_transform_until(x, go_on)
                    .then(|| measures_of(|| self.long_weighted(), sample_rate_hz))
            };
            let first = of(a)?;
            let second = match b {
                Some(b) => Some(of(b)?),
                None => None,
            };
            return Some((first, second));
        }
        let (scale_a, scale_b) = self.transform_until(a, b, go_on)?;
        let of =
            |second: bool, scale: f64| measures_of(|| self.weighted(second, scale), sample_rate_hz);
        Some((of(false, scale_a), b.map(|_| of(true, scale_b))))
    }
}

impl Drop for Weigher {
    /// The pair transform's buffers go back to the thread's pool for the next job's
    /// transforms. The long transform's buffer is freed: it is the largest block of the
    /// longest jobs, and kept it would stand beside the third-octave transform that follows
    /// (the peak memory of the 600 s job).
    fn drop(&mut self) {
        if let Transform::Pair { scratch, .. } = &mut self.transform {
            buffers::give(std::mem::take(scratch));
            buffers::give(std::mem::take(&mut self.buffer));
        }
    }
}

#[cfg(test)]
mod weigher_tests {
    use super::*;

    #[test]
    fn weights_evaluated_in_place_equal_the_table_bit_for_bit() {
        // A record long enough that the table is past the shared cache (bins > 2^20) is
        // weighed with weights evaluated where they are applied; here both ways on one
        // record of each parity of the transform length.
        for (n, fs, odd) in [(3000usize, 512.0, false), (112, 1.0, true)] {
            let a: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 0.113).sin() + 0.01 * i as f64)
                .collect();
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.071).cos()).collect();
            let mut table = Weigher::new(n, fs);
            assert!(table.weights.is_some());
            assert_eq!(table.len % 2 == 1, odd, "transform {}", table.len);
            let mut evaluated = Weigher::new(n, fs);
            evaluated.weights = None;
            let mut out_table = vec![Vec::new(), Vec::new()];
            let mut out_evaluated = vec![Vec::new(), Vec::new()];
            table.pair(&a, Some(&b), &mut out_table);
            evaluated.pair(&a, Some(&b), &mut out_evaluated);
            assert_eq!(out_table, out_evaluated, "n {n}, transform {}", table.len);
            let table_weights: Vec<Complex64> = table.weights.as_ref().unwrap().to_vec();
            let bins: Vec<Complex64> = (0..=table.len / 2)
                .map(|k| fft::wk_bin(k, table.len, fs))
                .collect();
            assert_eq!(table_weights, bins);
        }
        // the table is left out exactly when the cache could not keep it
        let long = Weigher::new(1 << 20, 2560.0);
        assert!(long.len / 2 >= fft::WEIGHT_CACHE_BINS && long.weights.is_none());
    }

    #[test]
    fn the_long_transform_weighs_as_the_pair_transform() {
        // 240 s at 2560 Hz: a transform of 1 228 800 points, past LONG_TRANSFORM_POINTS; the
        // same record weighed by the shared complex transform as one of a pair.
        let (n, fs) = (614_400usize, 2560.0);
        let a: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                (2.0 * PI * 1.7 * t).sin() + 0.3 * (2.0 * PI * 37.5 * t).cos() + 1e-3 * t
            })
            .collect();
        let b: Vec<f64> = a.iter().rev().map(|v| 2e4 * v).collect();
        let mut long = Weigher::new(n, fs);
        assert!(long.is_long() && long.len > LONG_TRANSFORM_POINTS);
        let mut pair = Weigher::new(n, fs);
        pair.transform = Transform::pair(pair.len);
        let (mut by_long, mut by_pair) =
            (vec![Vec::new(), Vec::new()], vec![Vec::new(), Vec::new()]);
        long.pair(&a, Some(&b), &mut by_long);
        pair.pair(&a, Some(&b), &mut by_pair);
        for (x, y) in by_long.iter().zip(&by_pair) {
            let largest = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = x
                .iter()
                .zip(y)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(worst <= 1e-13 * largest, "{worst:e} of {largest:e}");
        }
        let (la, lb) = long.pair_measures(&a, Some(&b), fs);
        let (pa, pb) = pair.pair_measures(&a, Some(&b), fs);
        for (l, p) in [(la, pa), (lb.unwrap(), pb.unwrap())] {
            for (x, y) in [
                (l.weighted_rms, p.weighted_rms),
                (l.vdv, p.vdv),
                (l.mtvv, p.mtvv),
            ] {
                assert!((x - y).abs() <= 1e-13 * y.abs(), "{x} against {y}");
            }
        }
    }
}

/// `wk_weighted` with a transform length `len` ≥ len(x) of the caller's choice, planned and
/// weighted afresh: the implementation before the shared plans, kept as the tests' reference.
#[cfg(test)]
pub(crate) fn wk_weighted_padded(x: &[f64], sample_rate_hz: f64, len: usize) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let mut planner = rustfft::FftPlanner::new();
    let forward = planner.plan_fft_forward(len);
    let inverse = planner.plan_fft_inverse(len);

    let mut buffer: Vec<Complex64> = x
        .iter()
        .map(|&v| Complex64::new(v, 0.0))
        .chain(std::iter::repeat(Complex64::new(0.0, 0.0)))
        .take(len)
        .collect();
    forward.process(&mut buffer);
    for (k, b) in buffer.iter_mut().enumerate() {
        let bin = if k <= len / 2 {
            k as f64
        } else {
            k as f64 - len as f64
        };
        *b *= wk_weighting(bin * sample_rate_hz / len as f64);
    }
    inverse.process(&mut buffer);
    buffer[..x.len()]
        .iter()
        .map(|b| b.re / len as f64)
        .collect()
}

/// ISO 2631-1 comfort measures of a vertical seat acceleration.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comfort {
    /// RMS of the Wk-weighted acceleration, m/s².
    pub weighted_rms: f64,
    /// Vibration dose value of the Wk-weighted acceleration, m/s^1.75.
    pub vdv: f64,
    /// Maximum transient vibration value: largest 1 s running RMS (linear integration) of the
    /// Wk-weighted acceleration, m/s².
    pub mtvv: f64,
    /// Largest |Wk-weighted acceleration|, m/s² (the numerator of ISO 2631-1's crest factor,
    /// 6.2.1).
    pub peak: f64,
    /// ISO 2631-1 Annex C comfort reaction for `weighted_rms` (see `comfort_reaction`).
    pub reaction: &'static str,
}

/// The ISO 2631-1 comfort measures of the vertical acceleration `x` (m/s²) sampled at
/// `sample_rate_hz`: it is weighted with `wk_weighted` (so the weighting starts at rest at the
/// first sample: leave a start-up transient out of `x` before calling), then `rms`, `vdv` and
/// `mtvv` of the weighted signal and the reaction of its RMS.
///
/// # Panics
/// If `sample_rate_hz` is not a finite number > 0 (check with `check_sample_rate`).
pub fn comfort(x: &[f64], sample_rate_hz: f64) -> Comfort {
    if let Err(e) = check_sample_rate(sample_rate_hz) {
        panic!("comfort: {e}");
    }
    if x.is_empty() {
        return measures_of(std::iter::empty, sample_rate_hz);
    }
    Weigher::new(x.len(), sample_rate_hz)
        .pair_measures(x, None, sample_rate_hz)
        .0
}

/// `comfort` of each record, with the records weighted two to a transform
/// ([`wk_weighted_many`]): the results equal `comfort` of each record to rounding (weighted
/// RMS, VDV and MTVV to ~1e-15 relative). No weighted record is kept: the measures are taken
/// from the transform buffer, which is the only memory of the length of the padded record.
///
/// # Panics
/// If `sample_rate_hz` is not a finite number > 0 (check with `check_sample_rate`).
pub fn comfort_many(records: &[&[f64]], sample_rate_hz: f64) -> Vec<Comfort> {
    if let Err(e) = check_sample_rate(sample_rate_hz) {
        panic!("comfort_many: {e}");
    }
    comfort_many_until(records, sample_rate_hz, &mut |_| true).expect("a progress that never stops")
}

/// [`comfort_many`] that can be stopped: `progress(fraction done)` is called after every
/// transform (two a pair of records: forward, then back) and a `false` stops the work
/// (`None`). What cannot be cut is one transform of the padded length
/// ([`wk_padded_length`]). The measures are those of `comfort_many`, bit for bit.
///
/// # Panics
/// If `sample_rate_hz` is not a finite number > 0 (check with `check_sample_rate`).
pub fn comfort_many_until(
    records: &[&[f64]],
    sample_rate_hz: f64,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Option<Vec<Comfort>> {
    if let Err(e) = check_sample_rate(sample_rate_hz) {
        panic!("comfort_many_until: {e}");
    }
    let mut out: Vec<Option<Comfort>> = vec![None; records.len()];
    let mut weighers = Vec::new();
    let pairs = pairs_of_equal_length(records);
    let transforms = 2 * pairs.len();
    for (done_pairs, (a, b)) in pairs.into_iter().enumerate() {
        if records[a].is_empty() {
            out[a] = Some(measures_of(std::iter::empty, sample_rate_hz));
            if let Some(b) = b {
                out[b] = out[a].clone();
            }
            continue;
        }
        let done = 2 * done_pairs;
        let mut go_on = || progress((done + 1) as f64 / transforms as f64);
        let (first, second) = Weigher::for_length(&mut weighers, records[a].len(), sample_rate_hz)
            .pair_measures_until(
                records[a],
                b.map(|b| records[b]),
                sample_rate_hz,
                &mut go_on,
            )?;
        out[a] = Some(first);
        if let (Some(b), Some(second)) = (b, second) {
            out[b] = Some(second);
        }
        if !progress((done + 2) as f64 / transforms as f64) {
            return None;
        }
    }
    Some(out.into_iter().flatten().collect())
}

/// The comfort measures of the weighted samples `weighted()` yields (each call a fresh pass
/// over the same samples): the arithmetic of `rms`, `vdv` and `mtvv` on them.
fn measures_of<I: Iterator<Item = f64>>(weighted: impl Fn() -> I, sample_rate_hz: f64) -> Comfort {
    // One pass over the weighted samples (each is computed from the buffer as it is read);
    // every sum in the samples' order, as `rms`, `vdv`, `mtvv` and `max_abs` add them.
    let (mut n, mut squares, mut fourths, mut peak) = (0usize, 0.0, 0.0, 0.0f64);
    let mut running = RunningMeanSquare::new(sample_rate_hz);
    for v in weighted() {
        n += 1;
        squares += v * v;
        fourths += (v * v) * (v * v);
        running.push(v);
        peak = peak.max(v.abs());
    }
    let weighted_rms = if n == 0 {
        0.0
    } else {
        (squares / n as f64).sqrt()
    };
    Comfort {
        weighted_rms,
        vdv: (fourths / sample_rate_hz).powf(0.25),
        mtvv: running.mtvv(),
        peak,
        reaction: comfort_reaction(weighted_rms),
    }
}

/// ISO 2631-1:1997 Annex C likely reaction to a weighted RMS acceleration (m/s²) in
/// public transport. The standard's bands overlap (less than 0.315 m/s² not uncomfortable,
/// 0.315 to 0.63 a little, 0.5 to 1 fairly, 0.8 to 1.6 uncomfortable, 1.25 to 2.5 very, more
/// than 2 extremely uncomfortable); this returns the label of the band with the highest lower
/// bound that the value reaches, i.e. the most severe reaction the standard gives for it:
///
/// | weighted RMS, m/s² | label |
/// |---|---|
/// | < 0.315 | "not uncomfortable" |
/// | 0.315 ≤ a < 0.5 | "a little uncomfortable" |
/// | 0.5 ≤ a < 0.8 | "fairly uncomfortable" |
/// | 0.8 ≤ a < 1.25 | "uncomfortable" |
/// | 1.25 ≤ a ≤ 2 | "very uncomfortable" |
/// | > 2 | "extremely uncomfortable" |
///
/// A NaN (no valid measurement) gives "undefined".
pub fn comfort_reaction(weighted_rms: f64) -> &'static str {
    let a = weighted_rms;
    if a.is_nan() {
        "undefined"
    } else if a < 0.315 {
        "not uncomfortable"
    } else if a < 0.5 {
        "a little uncomfortable"
    } else if a < 0.8 {
        "fairly uncomfortable"
    } else if a < 1.25 {
        "uncomfortable"
    } else if a <= 2.0 {
        "very uncomfortable"
    } else {
        "extremely uncomfortable"
    }
}
