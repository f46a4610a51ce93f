//! The Welch power spectral density and band powers.

use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

use num_complex::Complex64;

use super::{buffers, check_finite, check_sample_rate, fft, AnalysisError};

/// Settings of a Welch PSD estimate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WelchSettings {
    /// Sample rate of the signal, Hz.
    pub sample_rate_hz: f64,
    /// Samples per segment (scipy's `nperseg`; the FFT length `nfft` equals it).
    pub segment_length: usize,
    /// Samples shared by consecutive segments (scipy's `noverlap`).
    pub overlap: usize,
}

/// Longest segment `WelchSettings::for_signal` chooses, s. Rounded down to a power of two of
/// samples, segments last 10–20 s, a resolution of 0.05–0.1 Hz: fine enough to separate the
/// vehicle's body modes (1.5–2 Hz, about 0.5 Hz apart) while a 400 s run still averages 40 to
/// 80 half-overlapping segments.
pub const DEFAULT_SEGMENT_DURATION_S: f64 = 20.0;

impl WelchSettings {
    /// Default settings for a signal of `n` samples: `segment_length` is the largest power of
    /// two not above `min(n, round(sample_rate_hz * 20 s))` (a power of two for FFT speed, at
    /// most 20 s, see `DEFAULT_SEGMENT_DURATION_S`, and at most the signal so that a short
    /// signal still gives one segment), and `overlap = segment_length / 2` (Hann segments
    /// overlapping by half weigh every sample almost equally). When `n` is 0 or the rate is
    /// not positive the segment length is 0, which `welch_psd` refuses.
    pub fn for_signal(sample_rate_hz: f64, n: usize) -> Self {
        // `as usize` saturates: NaN and negative rates give 0, an infinite rate no limit.
        let samples_in_duration = (sample_rate_hz * DEFAULT_SEGMENT_DURATION_S).round() as usize;
        let segment_length = largest_power_of_two_at_most(n.min(samples_in_duration));
        WelchSettings {
            sample_rate_hz,
            segment_length,
            overlap: segment_length / 2,
        }
    }

    /// Frequency resolution `sample_rate_hz / segment_length`, Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.sample_rate_hz / self.segment_length as f64
    }

    fn check(&self) -> Result<(), AnalysisError> {
        check_sample_rate(self.sample_rate_hz)?;
        if self.segment_length < 2 {
            return Err(AnalysisError::InvalidSetting {
                field: "segment_length",
                value: self.segment_length as f64,
                reason: "must be at least 2",
            });
        }
        if self.overlap >= self.segment_length {
            return Err(AnalysisError::InvalidSetting {
                field: "overlap",
                value: self.overlap as f64,
                reason: "must be less than `segment_length`",
            });
        }
        Ok(())
    }
}

fn largest_power_of_two_at_most(m: usize) -> usize {
    if m == 0 {
        0
    } else {
        1 << (usize::BITS - 1 - m.leading_zeros())
    }
}

/// A one-sided power spectral density.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Psd {
    /// Bin frequencies `k * sample_rate_hz / segment_length`, k = 0 ..= segment_length / 2, Hz.
    pub frequency_hz: Vec<f64>,
    /// One-sided density at each bin, units²/Hz.
    pub density: Vec<f64>,
    /// The settings the estimate was made with.
    pub settings: WelchSettings,
}

impl Psd {
    /// Bin spacing, Hz.
    pub fn resolution_hz(&self) -> f64 {
        self.settings.resolution_hz()
    }
}

/// Periodic Hann window of length `n` (scipy `get_window('hann', n)`, i.e. `sym=False`): the
/// first `n` points of an `n + 1` point symmetric Hann window, as spectral analysis wants.
pub(super) fn hann_periodic(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
        .collect()
}

/// Longest window [`shared_hann`] keeps (8 bytes a point: 512 KiB), the segments of up to
/// 25 s at 2560 Hz; longer ones are evaluated per call.
const SHARED_HANN_POINTS: usize = 1 << 16;

/// [`hann_periodic`] of `n` points, the last length asked for kept for the next estimate
/// (the same values: a cosine a point is about 0.5 ms of a 32 768-point window, a sixth of
/// the estimate of a 60 s job's four records).
fn shared_hann(n: usize) -> Arc<[f64]> {
    static LAST: Mutex<Option<Arc<[f64]>>> = Mutex::new(None);
    if n > SHARED_HANN_POINTS {
        return hann_periodic(n).into();
    }
    let mut last = LAST.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(w) = last.as_ref().filter(|w| w.len() == n) {
        return w.clone();
    }
    let w: Arc<[f64]> = hann_periodic(n).into();
    *last = Some(w.clone());
    w
}

/// Welch PSD with the conventions of `scipy.signal.welch(x, fs, window='hann', nperseg,
/// noverlap, nfft=None, detrend='constant', return_onesided=True, scaling='density',
/// average='mean')`: segments start every `segment_length - overlap` samples and the samples
/// after the last whole segment are left out; each segment has its mean removed, is multiplied
/// by the periodic Hann window `w` and transformed with an FFT of length `segment_length`;
/// `|X_k|² / (sample_rate_hz * Σw²)` is doubled at every bin but DC and (even lengths) Nyquist,
/// so that the density integrates to the variance, and averaged over the segments.
/// Density in units²/Hz.
///
/// Refused, with the field and value named: a sample rate that is not finite and > 0, a
/// segment shorter than 2 samples, an overlap not below the segment length, a signal shorter
/// than a segment (scipy would shorten the segment instead) and non-finite samples.
pub fn welch_psd(x: &[f64], settings: WelchSettings) -> Result<Psd, AnalysisError> {
    settings.check()?;
    let n = settings.segment_length;
    if x.len() < n {
        return Err(AnalysisError::SignalTooShort {
            length: x.len(),
            segment_length: n,
        });
    }
    check_finite(x)?;

    let step = n - settings.overlap;
    let segments = (x.len() - settings.overlap) / step;
    let window = hann_periodic(n);
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let fft = fft::forward(n);
    let bins = n / 2 + 1;

    let mut sum = vec![0.0; bins];
    let mut buffer = vec![Complex64::new(0.0, 0.0); n];
    for s in 0..segments {
        let segment = &x[s * step..s * step + n];
        let mean = segment.iter().sum::<f64>() / n as f64;
        for ((b, &v), &w) in buffer.iter_mut().zip(segment).zip(&window) {
            *b = Complex64::new((v - mean) * w, 0.0);
        }
        fft.process(&mut buffer);
        for (acc, b) in sum.iter_mut().zip(&buffer) {
            *acc += b.norm_sqr();
        }
    }

    let scale = 1.0 / (settings.sample_rate_hz * window_power * segments as f64);
    let density = sum
        .iter()
        .enumerate()
        .map(|(k, &p)| {
            // Bin n - k mirrors bin k at the negative frequency and folds onto it, except at
            // DC and, for an even length, Nyquist (2k = n), which are their own mirrors.
            let one_sided = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            p * scale * one_sided
        })
        .collect();
    let frequency_hz = (0..bins)
        .map(|k| k as f64 * settings.sample_rate_hz / n as f64)
        .collect();
    Ok(Psd {
        frequency_hz,
        density,
        settings,
    })
}

/// `welch_psd` of each record, two records to one complex transform per segment (the first
/// as its real part, the second as its imaginary part; their spectra are separated by the
/// conjugate symmetry of a real record's transform). Each record is scaled by a power of two
/// (exactly) to an amplitude near 1 before it is packed, so that a large record does not
/// bury a small one in its rounding: the densities equal `welch_psd` of each record to
/// rounding (~1e-15 of the largest density of that record). The records may differ in length.
///
/// Refused as `welch_psd` refuses, for the first record that fails.
pub fn welch_psd_many(
    records: &[&[f64]],
    settings: WelchSettings,
) -> Result<Vec<Psd>, AnalysisError> {
    let estimates = welch_psd_many_until(records, settings, &mut |_| true)?;
    Ok(estimates.expect("a progress that never stops"))
}

/// Points of transform between two calls of an analysis's `progress` (about 1 ms of FFT on
/// the machines this was measured on): often enough for a cancellation to land within a few
/// ms, seldom enough that the call costs nothing beside the transforms.
pub const PROGRESS_EVERY_POINTS: usize = 1 << 16;

/// [`welch_psd_many`] that can be stopped: `progress(fraction done)` is called after every
/// [`PROGRESS_EVERY_POINTS`] points of transform (and after the last segment), and a `false`
/// stops the estimate (`Ok(None)`). The densities are those of `welch_psd_many`, bit for
/// bit: the calls change no arithmetic.
pub fn welch_psd_many_until(
    records: &[&[f64]],
    settings: WelchSettings,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Option<Vec<Psd>>, AnalysisError> {
    settings.check()?;
    let n = settings.segment_length;
    for x in records {
        if x.len() < n {
            return Err(AnalysisError::SignalTooShort {
                length: x.len(),
                segment_length: n,
            });
        }
        check_finite(x)?;
    }
    let step = n - settings.overlap;
    let window = shared_hann(n);
    let window = &window[..];
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let fft = fft::forward(n);
    let mut scratch = buffers::zeros(fft.get_inplace_scratch_len());
    let bins = n / 2 + 1;
    let frequency_hz: Vec<f64> = (0..bins)
        .map(|k| k as f64 * settings.sample_rate_hz / n as f64)
        .collect();
    let mut buffer = buffers::zeros(n);
    let mut out = Vec::with_capacity(records.len());
    let transforms: usize = records
        .chunks(2)
        .map(|pair| {
            pair.iter()
                .map(|x| (x.len() - settings.overlap) / step)
                .max()
        })
        .map(|s| s.unwrap_or(0))
        .sum();
    let (mut done, mut points_since_call) = (0usize, 0usize);
    for pair in records.chunks(2) {
        let segments: Vec<usize> = pair
            .iter()
            .map(|x| (x.len() - settings.overlap) / step)
            .collect();
        // Powers of two: exact, so the scale changes no rounding of a record alone.
        let scales: Vec<f64> = pair.iter().map(|x| power_of_two_scale(x)).collect();
        let mut sums = [vec![0.0; bins], vec![0.0; bins]];
        for s in 0..segments.iter().copied().max().unwrap_or(0) {
            let part = |c: usize| -> Option<(&[f64], f64)> {
                let x = pair.get(c)?;
                (s < segments[c]).then(|| {
                    let segment = &x[s * step..s * step + n];
                    let mean = segment.iter().sum::<f64>() / n as f64;
                    (segment, mean)
                })
            };
            let (a, b) = (part(0), part(1));
            // 1 / scale is a power of two too: the product is the quotient, bit for bit.
            let (inv_a, inv_b) = (1.0 / scales[0], scales.get(1).map_or(1.0, |s| 1.0 / s));
            match (a, b) {
                (Some((xa, ma)), Some((xb, mb))) => {
                    for (((z, &va), &vb), &w) in buffer.iter_mut().zip(xa).zip(xb).zip(window) {
                        *z = Complex64::new((va - ma) * w * inv_a, (vb - mb) * w * inv_b);
                    }
                }
                (Some((x, m)), None) => {
                    for ((z, &v), &w) in buffer.iter_mut().zip(x).zip(window) {
                        *z = Complex64::new((v - m) * w * inv_a, 0.0);
                    }
                }
                (None, Some((x, m))) => {
                    for ((z, &v), &w) in buffer.iter_mut().zip(x).zip(window) {
                        *z = Complex64::new(0.0, (v - m) * w * inv_b);
                    }
                }
                (None, None) => unreachable!("a segment of neither record"),
            }
            fft.process_with_scratch(&mut buffer, &mut scratch);
            // Bin k and the mirror of bin n - k (bin 0 is its own mirror).
            let (head, tail) = buffer.split_at(1);
            let mirrors = std::iter::once(&head[0]).chain(tail.iter().rev());
            let pairs = buffer[..bins].iter().zip(mirrors);
            let [sum_a, sum_b] = &mut sums;
            match (a.is_some(), b.is_some()) {
                (true, true) => {
                    for (((z, m), sa), sb) in pairs.zip(sum_a.iter_mut()).zip(sum_b.iter_mut()) {
                        let mirror = m.conj();
                        *sa += (z + mirror).norm_sqr() * 0.25;
                        *sb += (z - mirror).norm_sqr() * 0.25;
                    }
                }
                (true, false) => {
                    for ((z, m), sa) in pairs.zip(sum_a.iter_mut()) {
                        *sa += (z + m.conj()).norm_sqr() * 0.25;
                    }
                }
                _ => {
                    for ((z, m), sb) in pairs.zip(sum_b.iter_mut()) {
                        *sb += (z - m.conj()).norm_sqr() * 0.25;
                    }
                }
            }
            done += 1;
            points_since_call += n;
            if points_since_call >= PROGRESS_EVERY_POINTS {
                points_since_call = 0;
                if !progress(done as f64 / transforms as f64) {
                    return Ok(None);
                }
            }
        }
        for (c, sum) in sums.into_iter().take(pair.len()).enumerate() {
            let scale = scales[c] * scales[c]
                / (settings.sample_rate_hz * window_power * segments[c] as f64);
            let density = sum
                .iter()
                .enumerate()
                .map(|(k, &p)| {
                    let one_sided = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
                    p * scale * one_sided
                })
                .collect();
            out.push(Psd {
                frequency_hz: frequency_hz.clone(),
                density,
                settings,
            });
        }
    }
    // for the next estimate (a cancelled one just frees them)
    buffers::give(buffer);
    buffers::give(scratch);
    if !progress(1.0) {
        return Ok(None);
    }
    Ok(Some(out))
}

/// The power of two nearest above the largest magnitude of `x` (1 for a record of zeros).
fn power_of_two_scale(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return 1.0;
    }
    2f64.powi(m.log2().ceil().clamp(-1000.0, 1000.0) as i32)
}

/// Band power `∫ S df` from `f_lo` to `f_hi` (Hz), in units², by the rectangle rule on the bins:
/// the sum of `density * df` over the bins whose frequency lies in `[f_lo, f_hi]` (both ends
/// included). Each bin stands for a width `df` around it, so the band from 0 to Nyquist gives
/// the signal's variance exactly as Welch's estimate holds it (Parseval), and a band holding a
/// tone's lobe gives the tone's power. 0 when no bin lies in the band.
pub fn band_power(psd: &Psd, f_lo: f64, f_hi: f64) -> f64 {
    psd.frequency_hz
        .iter()
        .zip(&psd.density)
        .filter(|(&f, _)| f >= f_lo && f <= f_hi)
        .map(|(_, &s)| s)
        .sum::<f64>()
        * psd.resolution_hz()
}
