//! One-third-octave band spectra (IEC 61260-1:2014, base 10) of a signal, unweighted and
//! ISO 2631-1 Wk-weighted.
//!
//! Bands: mid-band frequencies `f_m = 1000 · 10^(x/10)` Hz for whole x, edges `f_m ·
//! 10^(∓1/20)`, from the 0.5 Hz band (x = -33, 0.501 Hz exact) to the 80 Hz band (x = -11,
//! 79.4 Hz), the range of ISO 2631-1 for health and comfort, keeping only the bands whose upper
//! edge is at or below the Nyquist frequency.
//!
//! Band powers of a record are found from its periodogram: the mean is removed (the
//! band-limited r.m.s. of a fluctuation), the record zero-padded to the fast transform length
//! `L = fast_fft_length(n)` ≥ n and transformed; the one-sided bin power is `c |X_k|² / (n L)`
//! (c = 2, but 1 at DC and at the Nyquist bin of even L), so that by Parseval the bins sum to
//! the record's mean square about its mean. A band's power is the sum of the bins at
//! `k fs / L` in `[lower, upper)`; the bands together hold the power of the record between the
//! first band's lower and the last band's upper edge (a brick-wall band-limited r.m.s.²), up to
//! the spectral leakage of the padding across the two outer edges. The weighted powers
//! multiply each bin by `|Wk(k fs / L)|²`.
//!
//! A transform longer than [`LONG_TRANSFORM_POINTS`] of even `L` is computed as the real
//! transform of the record in one buffer of `L/2` complex points
//! ([`super::long_transform`]): the same bins to rounding, summed in the buffer's order.

use super::buffers;
use super::fft::{self, fast_fft_length};
use super::long_transform::{LongTransform, LONG_TRANSFORM_POINTS};
use super::wk_weighting;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// Band number x of the lowest band (0.5 Hz nominal).
pub const LOWEST_BAND: i32 = -33;
/// Band number x of the highest band (80 Hz nominal).
pub const HIGHEST_BAND: i32 = -11;

/// The IEC 61260-1 nominal mid-band frequencies of the bands -33 … -11, Hz.
const NOMINAL_HZ: [f64; 23] = [
    0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0,
    25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
];

/// A one-third-octave spectrum: per band its frequencies and power.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ThirdOctaveSpectrum {
    /// IEC 61260-1 nominal mid-band frequency of each band, Hz (0.5, 0.63, 0.8 … 80).
    pub nominal_hz: Vec<f64>,
    /// Exact mid-band frequency `1000 · 10^(x/10)`, Hz.
    pub mid_hz: Vec<f64>,
    /// Lower band edge `mid · 10^(-1/20)`, Hz.
    pub lower_hz: Vec<f64>,
    /// Upper band edge `mid · 10^(1/20)`, Hz.
    pub upper_hz: Vec<f64>,
    /// Power in each band (mean square, unit²).
    pub power: Vec<f64>,
    /// Power of the Wk-weighted signal in each band, unit² (acceleration channels).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weighted_power: Option<Vec<f64>>,
    /// Σ power: the band-limited mean square from the first band's lower to the last band's
    /// upper edge, unit².
    pub total_power: f64,
    /// Σ weighted_power, unit² (acceleration channels).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weighted_total_power: Option<f64>,
}

/// The bands (x, mid, lower, upper) up to the Nyquist frequency `sample_rate_hz / 2`.
pub fn third_octave_bands(sample_rate_hz: f64) -> Vec<(i32, f64, f64, f64)> {
    let half = 10f64.powf(1.0 / 20.0);
    (LOWEST_BAND..=HIGHEST_BAND)
        .map(|x| {
            let mid = 1000.0 * 10f64.powf(x as f64 / 10.0);
            (x, mid, mid / half, mid * half)
        })
        .filter(|&(_, _, _, upper)| upper <= sample_rate_hz / 2.0)
        .collect()
}

/// The spectrum of a line spectrum: `power[k]` (unit²) at `frequency_hz[k]`, summed into the
/// bands of `sample_rate_hz`; weighted too when `weighted`.
pub fn third_octave_of_lines(
    frequency_hz: &[f64],
    power: &[f64],
    sample_rate_hz: f64,
    weighted: bool,
) -> ThirdOctaveSpectrum {
    let lines = frequency_hz.iter().copied().zip(power.iter().copied());
    third_octave_of(lines, sample_rate_hz, weighted)
}

/// [`third_octave_of_lines`] of lines `(frequency Hz, power unit²)` as they come, in their
/// order (so that a spectrum need not be held to be summed).
fn third_octave_of(
    lines: impl Iterator<Item = (f64, f64)>,
    sample_rate_hz: f64,
    weighted: bool,
) -> ThirdOctaveSpectrum {
    let mut sums = BandSums::new(sample_rate_hz, weighted);
    for (f, p) in lines {
        sums.add(f, p);
    }
    sums.spectrum()
}

/// The band powers of lines added one at a time.
struct BandSums {
    bands: Vec<(i32, f64, f64, f64)>,
    plain: Vec<f64>,
    weighted_power: Vec<f64>,
    weighted: bool,
    /// the band [`Self::first_above`] found for the last line
    last: usize,
}

impl BandSums {
    fn new(sample_rate_hz: f64, weighted: bool) -> Self {
        let bands = third_octave_bands(sample_rate_hz);
        BandSums {
            plain: vec![0.0; bands.len()],
            weighted_power: vec![0.0; bands.len()],
            bands,
            weighted,
            last: 0,
        }
    }

    /// The first band whose upper edge lies above `f` (`bands.len()` if none), as
    /// `partition_point` finds it, but starting from the last line's band: a periodogram's
    /// lines ascend, so the answer is that band or one a few steps on (a compare or two a
    /// line instead of a binary search); lines in any other order take the binary search.
    fn first_above(&mut self, f: f64) -> usize {
        let bands = &self.bands;
        let above = |b: usize| b == bands.len() || bands[b].3 > f;
        let mut b = self.last;
        if b == 0 || bands[b - 1].3 <= f {
            while !above(b) {
                b += 1;
            }
        } else {
            b = bands.partition_point(|&(_, _, _, hi)| hi <= f);
        }
        self.last = b;
        b
    }

    /// Adds the power `p` (unit²) of the line at `f` Hz to its band, if it has one.
    fn add(&mut self, f: f64, p: f64) {
        // the band holding f, lower ≤ f < upper: the bands ascend, so the first band whose
        // upper edge lies above f is the only candidate
        let b = self.first_above(f);
        if self
            .bands
            .get(b)
            .is_some_and(|&(_, _, lo, hi)| f >= lo && f < hi)
        {
            self.plain[b] += p;
            if self.weighted {
                self.weighted_power[b] += wk_weighting(f).norm_sqr() * p;
            }
        }
    }

    fn spectrum(self) -> ThirdOctaveSpectrum {
        let bands = &self.bands;
        ThirdOctaveSpectrum {
            nominal_hz: bands
                .iter()
                .map(|&(x, ..)| NOMINAL_HZ[(x - LOWEST_BAND) as usize])
                .collect(),
            mid_hz: bands.iter().map(|b| b.1).collect(),
            lower_hz: bands.iter().map(|b| b.2).collect(),
            upper_hz: bands.iter().map(|b| b.3).collect(),
            total_power: self.plain.iter().sum(),
            power: self.plain,
            weighted_total_power: self.weighted.then(|| self.weighted_power.iter().sum()),
            weighted_power: self.weighted.then_some(self.weighted_power),
        }
    }
}

/// The one-sided weight `c` of bin `k` of a periodogram of length `len` (1 at DC and at the
/// Nyquist bin of an even length, else 2).
fn one_sided(k: usize, len: usize) -> f64 {
    if k == 0 || (len.is_multiple_of(2) && k == len / 2) {
        1.0
    } else {
        2.0
    }
}

/// The one-sided periodogram bin powers of `x` about its mean (unit², summing to the mean
/// square about the mean) and their frequencies, Hz, on the padded length of the module doc.
pub fn periodogram_powers(x: &[f64], sample_rate_hz: f64) -> (Vec<f64>, Vec<f64>) {
    periodogram_lines(x, sample_rate_hz).map_or((Vec::new(), Vec::new()), |lines| lines.unzip())
}

/// The lines of [`periodogram_powers`], `(frequency Hz, power unit²)` in ascending frequency,
/// computed from the transform as they are read; `None` for an empty record.
fn periodogram_lines(x: &[f64], sample_rate_hz: f64) -> Option<impl Iterator<Item = (f64, f64)>> {
    let n = x.len();
    if n == 0 {
        return None;
    }
    let len = fast_fft_length(n);
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buffer: Vec<Complex64> = x
        .iter()
        .map(|&v| Complex64::new(v - mean, 0.0))
        .chain(std::iter::repeat(Complex64::new(0.0, 0.0)))
        .take(len)
        .collect();
    fft::forward(len).process(&mut buffer);
    let scale = 1.0 / (n as f64 * len as f64);
    let bins = len / 2 + 1;
    Some((0..bins).map(move |k| {
        (
            k as f64 * sample_rate_hz / len as f64,
            one_sided(k, len) * buffer[k].norm_sqr() * scale,
        )
    }))
}

/// The one-third-octave spectrum of the record `x` sampled at `sample_rate_hz` (see the module
/// doc); weighted too when `weighted` (an acceleration, m/s²).
pub fn third_octave_spectrum(
    x: &[f64],
    sample_rate_hz: f64,
    weighted: bool,
) -> ThirdOctaveSpectrum {
    // The lines summed as they are computed: no frequency and power arrays of half the
    // transform's length.
    let len = fast_fft_length(x.len());
    if let Some(mut long) = (len > LONG_TRANSFORM_POINTS)
        .then(|| LongTransform::new(len))
        .flatten()
    {
        // A long record in one buffer of 8 bytes a point; its lines come in the buffer's
        // order, which the band sums depend on only for their rounding.
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let mut buffer = Vec::new();
        long.pack(x, mean, &mut buffer);
        long.forward(&mut buffer);
        let scale = 1.0 / (n as f64 * len as f64);
        let mut sums = BandSums::new(sample_rate_hz, weighted);
        long.for_each_bin(&buffer, |k, xk| {
            sums.add(
                k as f64 * sample_rate_hz / len as f64,
                one_sided(k, len) * xk.norm_sqr() * scale,
            );
        });
        return sums.spectrum();
    }
    match periodogram_lines(x, sample_rate_hz) {
        Some(lines) => third_octave_of(lines, sample_rate_hz, weighted),
        None => third_octave_of(std::iter::empty(), sample_rate_hz, weighted),
    }
}

/// [`third_octave_spectrum`] of each record, weighted where `weighted[i]`, two records of
/// the same length to one complex transform: the first record about its mean as the real
/// part, the second as the imaginary part, each scaled by a power of two (exactly) to an
/// amplitude near 1 so that a large record does not bury a small one in its rounding. Bin k
/// of each record is split from the pair's bins k and L − k (`A_k = (Z_k + conj Z_(L−k)) / 2`,
/// `B_k = (Z_k − conj Z_(L−k)) / 2i`), the same lines to rounding (~1e-16 of the record's
/// largest bin) at half the transforms. A lone record of its length, an empty one and one
/// of the long transform's lengths go alone through [`third_octave_spectrum`].
pub fn third_octave_spectra(
    records: &[&[f64]],
    sample_rate_hz: f64,
    weighted: &[bool],
) -> Vec<ThirdOctaveSpectrum> {
    assert_eq!(records.len(), weighted.len(), "a weighting flag a record");
    let mut out: Vec<Option<ThirdOctaveSpectrum>> = vec![None; records.len()];
    let mut buffer = buffers::take(0);
    for a in 0..records.len() {
        if out[a].is_some() {
            continue;
        }
        let n = records[a].len();
        let pairs_well = n > 0 && fast_fft_length(n) <= LONG_TRANSFORM_POINTS;
        let b = (a + 1..records.len())
            .find(|&b| pairs_well && out[b].is_none() && records[b].len() == n);
        match b {
            Some(b) => {
                let (sa, sb) = pair_spectra(
                    [records[a], records[b]],
                    sample_rate_hz,
                    [weighted[a], weighted[b]],
                    &mut buffer,
                );
                out[a] = Some(sa);
                out[b] = Some(sb);
            }
            None => {
                out[a] = Some(third_octave_spectrum(
                    records[a],
                    sample_rate_hz,
                    weighted[a],
                ))
            }
        }
    }
    buffers::give(buffer);
    out.into_iter().flatten().collect()
}

/// The mean of `x` and the power of two at or above its largest distance from it (1 for a
/// constant record): dividing by it is exact.
fn mean_and_scale(x: &[f64]) -> (f64, f64) {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let m = x.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
    if m == 0.0 || !m.is_finite() {
        return (mean, 1.0);
    }
    (
        mean,
        2f64.powi(m.log2().ceil().clamp(-1000.0, 1000.0) as i32),
    )
}

/// The spectra of two records of one length `n` (≥ 1, transform length at most
/// [`LONG_TRANSFORM_POINTS`]) from one complex transform in `buffer`.
fn pair_spectra(
    records: [&[f64]; 2],
    sample_rate_hz: f64,
    weighted: [bool; 2],
    buffer: &mut Vec<Complex64>,
) -> (ThirdOctaveSpectrum, ThirdOctaveSpectrum) {
    let [a, b] = records;
    let n = a.len();
    let len = fast_fft_length(n);
    let ((mean_a, scale_a), (mean_b, scale_b)) = (mean_and_scale(a), mean_and_scale(b));
    let (inv_a, inv_b) = (1.0 / scale_a, 1.0 / scale_b);
    buffer.clear();
    buffer.reserve_exact(len);
    buffer.extend(
        a.iter()
            .zip(b)
            .map(|(&p, &q)| Complex64::new((p - mean_a) * inv_a, (q - mean_b) * inv_b)),
    );
    buffer.resize(len, Complex64::new(0.0, 0.0));
    let forward = fft::forward(len);
    let mut scratch = buffers::zeros(forward.get_inplace_scratch_len());
    forward.process_with_scratch(buffer, &mut scratch);
    buffers::give(scratch);
    // |X_k|² = |A_k|² scale², and the periodogram's 1 / (n L); the quarter of the split
    let (norm_a, norm_b) = (
        scale_a * scale_a * 0.25 / (n as f64 * len as f64),
        scale_b * scale_b * 0.25 / (n as f64 * len as f64),
    );
    let mut sums_a = BandSums::new(sample_rate_hz, weighted[0]);
    let mut sums_b = BandSums::new(sample_rate_hz, weighted[1]);
    for k in 0..=len / 2 {
        let (z, m) = (buffer[k], buffer[(len - k) % len]);
        let f = k as f64 * sample_rate_hz / len as f64;
        let c = one_sided(k, len);
        let a2 = (z.re + m.re) * (z.re + m.re) + (z.im - m.im) * (z.im - m.im);
        let b2 = (z.re - m.re) * (z.re - m.re) + (z.im + m.im) * (z.im + m.im);
        sums_a.add(f, c * a2 * norm_a);
        sums_b.add(f, c * b2 * norm_b);
    }
    (sums_a.spectrum(), sums_b.spectrum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `a` and `b` agree band by band to `tolerance` of the largest band (plain and weighted).
    fn assert_bands_agree(a: &ThirdOctaveSpectrum, b: &ThirdOctaveSpectrum, tolerance: f64) {
        assert_eq!(a.mid_hz, b.mid_hz);
        let pairs = [
            (a.power.clone(), b.power.clone()),
            (
                a.weighted_power.clone().unwrap_or_default(),
                b.weighted_power.clone().unwrap_or_default(),
            ),
        ];
        for (pa, pb) in pairs {
            assert_eq!(pa.len(), pb.len());
            let largest = pa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (band, (x, y)) in pa.iter().zip(&pb).enumerate() {
                assert!(
                    (x - y).abs() <= tolerance * largest,
                    "band {band}: {x} against {y} (largest {largest})"
                );
            }
        }
        assert!((a.total_power - b.total_power).abs() <= tolerance * a.total_power);
    }

    #[test]
    fn two_records_to_a_transform_give_each_record_s_own_bands() {
        // records of very different size and offset (an acceleration, a tyre load about its
        // static value, a displacement), two of a length of their own, one alone at the end;
        // 40 s at 256 Hz is a fast length, 10 241 and 10 239 samples pad
        let fs = 256.0;
        let wave = |n: usize, f1: f64, f2: f64, amplitude: f64, offset: f64| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let t = i as f64 / fs;
                    offset
                        + amplitude
                            * ((2.0 * PI * f1 * t).sin()
                                + 0.01 * (2.0 * PI * f2 * t + 0.3).cos()
                                + 1e-4 * ((i * 7919 % 101) as f64 - 50.0))
                })
                .collect()
        };
        let records = [
            wave(10_240, 1.7, 37.0, 1.5, 0.0),
            wave(10_241, 2.3, 11.0, 1.0, 0.2),
            wave(10_240, 8.0, 0.6, 2e3, 4e4),
            wave(10_240, 0.9, 60.0, 1e-3, -0.05),
            wave(10_241, 3.1, 70.0, 0.4, 0.0),
            wave(10_239, 5.0, 20.0, 1.0, 0.0),
        ];
        let refs: Vec<&[f64]> = records.iter().map(Vec::as_slice).collect();
        let weighted = [true, true, false, false, true, true];
        let spectra = third_octave_spectra(&refs, fs, &weighted);
        assert_eq!(spectra.len(), records.len());
        for ((x, &w), paired) in refs.iter().zip(&weighted).zip(&spectra) {
            let alone = third_octave_spectrum(x, fs, w);
            assert_eq!(paired.weighted_power.is_some(), w);
            assert_bands_agree(&alone, paired, 1e-12);
        }
        // the last one of its length went alone: the same bits
        assert_eq!(spectra[5], third_octave_spectrum(refs[5], fs, true));
    }

    #[test]
    fn the_band_from_the_last_line_is_the_binary_search_band() {
        // ascending lines (a periodogram's), then descending, jumping and repeated ones,
        // edges exactly, and lines below the first and above the last band
        let mut sums = BandSums::new(2560.0, true);
        let edges: Vec<f64> = sums.bands.iter().flat_map(|b| [b.2, b.3]).collect();
        let mut lines: Vec<f64> = (0..20_000).map(|k| k as f64 * 0.0061).collect();
        lines.extend((0..500).rev().map(|k| k as f64 * 0.37));
        lines.extend((0..997).map(|k| ((k * 7919) % 997) as f64 * 0.1));
        lines.extend(&edges);
        lines.extend(edges.iter().rev());
        lines.extend([0.0, 0.0, 1e6, 0.3, 1e6, 89.0, 89.0, -1.0]);
        for f in lines {
            let expected = sums.bands.partition_point(|&(_, _, _, hi)| hi <= f);
            assert_eq!(sums.first_above(f), expected, "at {f} Hz");
        }
    }

    #[test]
    fn the_bands_are_iec_61260_base_ten_from_0_5_to_80_hz() {
        let b = third_octave_bands(2560.0);
        assert_eq!(b.len(), 23);
        assert!((b[0].1 - 0.501187).abs() < 1e-6 && (b[22].1 - 79.4328).abs() < 1e-4);
        // contiguous: each upper edge is the next lower edge
        for w in b.windows(2) {
            assert!((w[0].3 - w[1].2).abs() < 1e-12 * w[1].2);
        }
        // only bands below the Nyquist frequency: at 100 Hz, up to the 40 Hz band (44.7 Hz)
        let b = third_octave_bands(100.0);
        assert_eq!(b.last().unwrap().1.round(), 40.0);
    }

    #[test]
    fn a_tone_falls_into_its_band_and_the_bins_sum_to_the_variance() {
        let fs = 256.0;
        // 5120 samples: 200 whole periods, a fast length itself (no padding, no leakage)
        let x: Vec<f64> = (0..5120)
            .map(|i| 3.0 + 2.0 * (2.0 * std::f64::consts::PI * 10.0 * i as f64 / fs).sin())
            .collect();
        let (_, p) = periodogram_powers(&x, fs);
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let variance = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
        assert!((p.iter().sum::<f64>() - variance).abs() < 1e-12 * variance);
        let s = third_octave_spectrum(&x, fs, true);
        let band = s.nominal_hz.iter().position(|&f| f == 10.0).unwrap();
        // A²/2 = 2 in the 10 Hz band, all of it
        assert!((s.power[band] - 2.0).abs() < 1e-9, "{}", s.power[band]);
        assert!((s.total_power - 2.0).abs() < 1e-9);
        let w = s.weighted_power.as_ref().unwrap()[band];
        let wk2 = wk_weighting(10.0).norm_sqr();
        assert!((w / s.power[band] - wk2).abs() < 1e-9 * wk2);
    }

    #[test]
    fn each_line_goes_to_the_band_a_scan_of_the_bands_finds() {
        // The binary search against the first band with lower ≤ f < upper, on every band
        // edge (and the next numbers either side), between edges, outside and at NaN.
        let fs = 2560.0;
        let bands = third_octave_bands(fs);
        let mut f: Vec<f64> = vec![0.0, 0.1, 1e4, f64::NAN, f64::INFINITY, -1.0];
        for &(_, mid, lo, hi) in &bands {
            for e in [lo, hi] {
                f.extend([e, e.next_down(), e.next_up()]);
            }
            f.push(mid);
        }
        let power: Vec<f64> = (0..f.len()).map(|i| 1.0 + i as f64).collect();
        let s = third_octave_of_lines(&f, &power, fs, true);
        let mut plain = vec![0.0; bands.len()];
        let mut weighted = vec![0.0; bands.len()];
        for (&f, &p) in f.iter().zip(&power) {
            if let Some(b) = bands.iter().position(|&(_, _, lo, hi)| f >= lo && f < hi) {
                plain[b] += p;
                weighted[b] += wk_weighting(f).norm_sqr() * p;
            }
        }
        assert_eq!(s.power, plain);
        assert_eq!(s.weighted_power.unwrap(), weighted);
        assert!(s.total_power > 0.0);
    }

    #[test]
    fn the_spectrum_of_a_record_sums_its_periodogram_lines() {
        // The streamed sum (no line arrays) is the sum of the lines, bit for bit.
        let fs = 512.0;
        let x: Vec<f64> = (0..3001)
            .map(|i| ((i * 7919) % 1013) as f64 / 1013.0 - 0.4 + (i as f64 * 0.37).sin())
            .collect();
        let (f, p) = periodogram_powers(&x, fs);
        assert_eq!(
            third_octave_spectrum(&x, fs, true),
            third_octave_of_lines(&f, &p, fs, true)
        );
        let empty = third_octave_spectrum(&[], fs, false);
        assert_eq!(empty.total_power, 0.0);
        assert_eq!(empty.power.len(), third_octave_bands(fs).len());
    }

    #[test]
    fn a_long_record_has_the_bands_of_its_periodogram_lines() {
        // 1 100 000 samples: a transform of 1 125 000 points, past LONG_TRANSFORM_POINTS, in
        // one buffer; against the lines of the complex transform, to rounding.
        let fs = 2560.0;
        let x: Vec<f64> = (0..1_100_000usize)
            .map(|i| {
                let t = i as f64 / fs;
                0.2 + (2.0 * std::f64::consts::PI * 1.3 * t).sin()
                    + 0.1 * (2.0 * std::f64::consts::PI * 31.0 * t).cos()
                    + ((i * 7919) % 1013) as f64 / 1013.0
            })
            .collect();
        assert!(fast_fft_length(x.len()) > LONG_TRANSFORM_POINTS);
        let (f, p) = periodogram_powers(&x, fs);
        let long = third_octave_spectrum(&x, fs, true);
        let lines = third_octave_of_lines(&f, &p, fs, true);
        let pairs = long.power.iter().zip(&lines.power).chain(
            long.weighted_power
                .as_ref()
                .unwrap()
                .iter()
                .zip(lines.weighted_power.as_ref().unwrap()),
        );
        for (a, b) in pairs {
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} against {b}");
        }
    }
}
