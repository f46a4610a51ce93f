//! Unit tests of the analysis functions (the reference behaviour each submodule keeps).

use super::weighting::wk_weighted_padded;
use super::welch::hann_periodic;
use super::*;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Portable test noise: splitmix64 (Steele, Lea, Flood 2014) and Box–Muller.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // 53 random bits in (0, 1]: never 0, so the logarithm below is finite.
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

fn sine(amplitude: f64, f_hz: f64, sample_rate_hz: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| amplitude * (2.0 * PI * f_hz * i as f64 / sample_rate_hz).sin())
        .collect()
}

fn assert_close(actual: f64, expected: f64, rel: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= rel * expected.abs(),
        "{what}: {actual} vs {expected} (relative error {:e}, allowed {rel:e})",
        (actual - expected).abs() / expected.abs()
    );
}

#[test]
fn analysis_statistics_of_a_sine() {
    // 50 whole periods of 8 samples: the mean square of sin² over them is exactly 1/2.
    let x = sine(3.0, 1.0, 8.0, 400);
    assert_close(rms(&x), 3.0 / 2f64.sqrt(), 1e-14, "rms");
    assert_close(max_abs(&x), 3.0, 1e-14, "max_abs");
    assert_close(crest_factor(&x), 2f64.sqrt(), 1e-14, "crest factor");
    assert_eq!(rms(&[]), 0.0);
    assert_eq!(max_abs(&[]), 0.0);
    assert_eq!(crest_factor(&[0.0, 0.0]), 0.0);
}

#[test]
fn analysis_default_settings() {
    let s = WelchSettings::for_signal(100.0, 1_000_000);
    assert_eq!(s.segment_length, 1024, "2000 samples in 20 s -> 1024");
    assert_eq!(s.overlap, 512);
    assert_eq!(WelchSettings::for_signal(1000.0, 5000).segment_length, 4096);
    assert_eq!(WelchSettings::for_signal(1000.0, 4096).segment_length, 4096);
    assert_eq!(WelchSettings::for_signal(1000.0, 0).segment_length, 0);
    assert!(welch_psd(&[], WelchSettings::for_signal(1000.0, 0)).is_err());
}

#[test]
fn analysis_welch_refuses_bad_settings_naming_field_and_value() {
    let x = vec![0.0; 100];
    let settings = |fs, seg, ov| WelchSettings {
        sample_rate_hz: fs,
        segment_length: seg,
        overlap: ov,
    };
    let message = |r: Result<Psd, AnalysisError>| r.unwrap_err().to_string();
    assert_eq!(
        message(welch_psd(&x, settings(f64::NAN, 10, 5))),
        "`sample_rate_hz` = NaN: must be a finite number > 0"
    );
    assert_eq!(
        message(welch_psd(&x, settings(-1.0, 10, 5))),
        "`sample_rate_hz` = -1: must be a finite number > 0"
    );
    assert_eq!(
        message(welch_psd(&x, settings(1.0, 1, 0))),
        "`segment_length` = 1: must be at least 2"
    );
    assert_eq!(
        message(welch_psd(&x, settings(1.0, 10, 10))),
        "`overlap` = 10: must be less than `segment_length`"
    );
    assert_eq!(
        message(welch_psd(&x, settings(1.0, 128, 0))),
        "signal of 100 samples is shorter than `segment_length` = 128"
    );
    let mut y = x.clone();
    y[7] = f64::INFINITY;
    assert_eq!(
        message(welch_psd(&y, settings(1.0, 10, 0))),
        "sample `x[7]` = inf: not a finite number"
    );
}

/// Welch's estimate obeys Parseval segment by segment: Σ S df equals the mean over the
/// segments of Σ (w (x - mean))² / Σ w², computed here directly in the time domain.
#[test]
fn analysis_welch_parseval() {
    let mut noise = Noise(7);
    let x: Vec<f64> = (0..5003).map(|_| 2.0 + noise.gaussian()).collect();
    for (segment_length, overlap) in [(256, 128), (255, 0), (1000, 999), (5003, 0)] {
        let settings = WelchSettings {
            sample_rate_hz: 40.0,
            segment_length,
            overlap,
        };
        let psd = welch_psd(&x, settings).unwrap();
        assert_eq!(psd.frequency_hz.len(), segment_length / 2 + 1);
        let w = hann_periodic(segment_length);
        let w2: f64 = w.iter().map(|v| v * v).sum();
        let step = segment_length - overlap;
        let segments = (x.len() - overlap) / step;
        let expected = (0..segments)
            .map(|s| {
                let seg = &x[s * step..s * step + segment_length];
                let mean = seg.iter().sum::<f64>() / segment_length as f64;
                seg.iter()
                    .zip(&w)
                    .map(|(v, w)| ((v - mean) * w).powi(2))
                    .sum::<f64>()
                    / w2
            })
            .sum::<f64>()
            / segments as f64;
        let total = band_power(&psd, 0.0, 20.0);
        assert_close(total, expected, 1e-12, "Parseval");
    }
}

#[test]
fn analysis_welch_of_a_sine_holds_its_power() {
    let (a, f, fs) = (1.7, 3.3, 100.0);
    let x = sine(a, f, fs, 60_000);
    let psd = welch_psd(&x, WelchSettings::for_signal(fs, x.len())).unwrap();
    // Each 20 s segment holds 66 periods: Σ(w x)²/Σw² differs from A²/2 by the window's
    // weighting of sin², well below 1e-3.
    assert_close(band_power(&psd, 0.0, fs / 2.0), a * a / 2.0, 1e-3, "total");
    assert_close(
        band_power(&psd, f - 0.5, f + 0.5),
        a * a / 2.0,
        1e-3,
        "band",
    );
    assert!(band_power(&psd, 10.0, 20.0) < 1e-6 * a * a);
}

/// A tone's peak power is A²/2 whatever the resolution and wherever the tone falls between
/// bins; its frequency is that of the nearest bin.
#[test]
fn analysis_peak_power_of_a_tone_is_resolution_independent() {
    let (fs, n) = (100.0, 100_000);
    let mut noise = Noise(11);
    let x: Vec<f64> = sine(1.2, 3.3, fs, n)
        .iter()
        .zip(sine(0.5, 17.041015625, fs, n))
        .map(|(a, b)| a + b + 0.01 * noise.gaussian())
        .collect();
    // 3.3 Hz falls 0.79 and 0.17 bins past a bin; 17.041015625 Hz at exactly half a bin
    // (174.5) for 1024, the worst case for the lobe, and on a bin (698) for 4096. The lobe
    // rule promises 0.1 %; the 0.01 noise adds about 1e-6.
    for segment_length in [1024, 4096] {
        let settings = WelchSettings {
            sample_rate_hz: fs,
            segment_length,
            overlap: segment_length / 2,
        };
        let psd = welch_psd(&x, settings).unwrap();
        let peaks = psd_peaks(&psd, 2);
        assert_eq!(peaks.len(), 2);
        let df = psd.resolution_hz();
        assert!((peaks[0].frequency_hz - 3.3).abs() <= df / 2.0);
        assert!((peaks[1].frequency_hz - 17.041015625).abs() <= df / 2.0 + 1e-12);
        assert_close(peaks[0].power, 1.2 * 1.2 / 2.0, 1e-3, "3.3 Hz tone");
        assert_close(peaks[1].power, 0.5 * 0.5 / 2.0, 1e-3, "17.04 Hz tone");
        assert!(peaks[0].density > peaks[1].density);
    }
}

#[test]
fn analysis_peaks_are_ordered_and_skip_dc() {
    let psd = Psd {
        frequency_hz: (0..8).map(|k| k as f64).collect(),
        density: vec![9.0, 1.0, 3.0, 1.0, 0.5, 2.0, 2.0, 4.0],
        settings: WelchSettings {
            sample_rate_hz: 14.0,
            segment_length: 14,
            overlap: 0,
        },
    };
    let peaks = psd_peaks(&psd, 10);
    let found: Vec<(f64, f64)> = peaks.iter().map(|p| (p.frequency_hz, p.power)).collect();
    // Bin 7 (the last) is a peak; its lobe walks down the non-rising 2, 2 to bin 5 (two
    // bins). Bin 2's lobe is 1..=4 (DC left out). The flat 2, 2 at bins 5 and 6 rises into
    // bin 7: a shoulder, not a peak.
    assert_eq!(found, vec![(7.0, 8.0), (2.0, 5.5)]);
    assert_eq!(psd_peaks(&psd, 1).len(), 1);
    // A flat top above both sides is one peak at its first bin, its lobe over both bins.
    let flat = Psd {
        density: vec![0.0, 1.0, 3.0, 3.0, 1.0, 0.5, 0.25, 0.0],
        ..psd
    };
    let found: Vec<(f64, f64)> = psd_peaks(&flat, 10)
        .iter()
        .map(|p| (p.frequency_hz, p.power))
        .collect();
    assert_eq!(found, vec![(2.0, 8.0)]);
}

/// White noise of variance σ² has the flat one-sided density 2σ²/fs.
#[test]
fn analysis_white_noise_density() {
    let (fs, sigma) = (50.0, 0.8);
    let mut noise = Noise(3);
    let x: Vec<f64> = (0..1 << 17).map(|_| sigma * noise.gaussian()).collect();
    let settings = WelchSettings {
        sample_rate_hz: fs,
        segment_length: 256,
        overlap: 128,
    };
    let psd = welch_psd(&x, settings).unwrap();
    let expected = 2.0 * sigma * sigma / fs;
    let inner = &psd.density[1..psd.density.len() - 1];
    let mean = inner.iter().sum::<f64>() / inner.len() as f64;
    // 1023 segments × 127 bins: the mean's relative standard deviation is about 0.4 %
    // (half-overlapping Hann segments are nearly independent); 2 % is 5 of them.
    assert_close(mean, expected, 0.02, "mean density");
    // Each bin averages ~1000 segments, standard deviation ~3.5 %: 25 % is 7 of them.
    for (k, s) in inner.iter().enumerate() {
        assert_close(*s, expected, 0.25, &format!("bin {}", k + 1));
    }
    // DC and Nyquist are not doubled, but the detrend empties DC: only Nyquist is
    // comparable, at half the density.
    assert_close(*psd.density.last().unwrap(), expected / 2.0, 0.3, "Nyquist");
}

/// ISO 8041-1:2017 Annex B, Table B.8: design-goal Wk weighting factor and phase at the
/// exact one-third-octave centre frequencies 10^(n/10) Hz, n = -10 ..= 26 (0.1 Hz to
/// 398 Hz, the 0.5–80 Hz range of ISO 2631-1 Table 3 included), printed to 4 significant
/// figures. Values as transcribed, and checked against the printed dB column, by the
/// phonometry project (github.com/jmrplens/phonometry, tests/reference_data/vibration.py,
/// ISO8041_1_ANNEX_B_FACTORS["Wk"] and ISO8041_1_ANNEX_B_PHASES_DEG["Wk"]).
/// Rows: (n, factor, phase in degrees).
const ISO_8041_WK_TABLE_B8: [(i32, f64, f64); 37] = [
    (-10, 0.03121, 159.8),
    (-9, 0.04931, 154.3),
    (-8, 0.07756, 147.1),
    (-7, 0.1207, 137.7),
    (-6, 0.1832, 125.4),
    (-5, 0.2644, 109.9),
    (-4, 0.3504, 92.20),
    (-3, 0.4188, 74.54),
    (-2, 0.4588, 59.44),
    (-1, 0.4767, 47.96),
    (0, 0.4825, 40.06),
    (1, 0.4846, 35.55),
    (2, 0.4935, 34.48),
    (3, 0.5308, 36.45),
    (4, 0.6335, 37.98),
    (5, 0.8071, 32.73),
    (6, 0.9648, 20.35),
    (7, 1.039, 6.309),
    (8, 1.054, -6.841),
    (9, 1.037, -19.73),
    (10, 0.9884, -33.30),
    (11, 0.8989, -47.62),
    (12, 0.7743, -61.84),
    (13, 0.6373, -75.03),
    (14, 0.5103, -87.02),
    (15, 0.4031, -98.35),
    (16, 0.3160, -109.9),
    (17, 0.2451, -122.7),
    (18, 0.1857, -137.6),
    (19, 0.1339, -155.2),
    (20, 0.08873, -174.8),
    (21, 0.05311, -194.1),
    (22, 0.02922, -210.7),
    (23, 0.01528, -224.0),
    (24, 0.007795, -234.2),
    (25, 0.003935, -241.9),
    (26, 0.001978, -247.9),
];

/// Half a unit in the 4th significant figure of `v`: the rounding of a 4-figure table.
fn half_unit_of_4th_figure(v: f64) -> f64 {
    0.5 * 10f64.powi(v.abs().log10().floor() as i32 - 3)
}

/// The exact formula must round to every printed value, so the tolerance is half a unit in
/// the printed 4th significant figure (plus 1e-9 of it for floating-point rounding, since
/// some rows lie within 1 % of a rounding boundary). Phases are compared modulo 360°, as
/// the table continues one branch past -180°.
#[test]
fn analysis_wk_matches_iso_8041_annex_b() {
    for (n, factor, phase_deg) in ISO_8041_WK_TABLE_B8 {
        let f = 10f64.powf(n as f64 / 10.0);
        let h = wk_weighting(f);
        let tol = half_unit_of_4th_figure(factor) * (1.0 + 1e-9);
        assert!(
            (h.norm() - factor).abs() <= tol,
            "|Wk({f} Hz)| = {} vs table {factor}",
            h.norm()
        );
        let diff = (h.arg().to_degrees() - phase_deg + 180.0).rem_euclid(360.0) - 180.0;
        let tol = half_unit_of_4th_figure(phase_deg) * (1.0 + 1e-9);
        assert!(
            diff.abs() <= tol,
            "arg Wk({f} Hz) = {}° vs table {phase_deg}°",
            h.arg().to_degrees()
        );
    }
    assert_eq!(wk_weighting(0.0), Complex64::new(0.0, 0.0));
    assert_eq!(wk_weighting(-4.0), wk_weighting(4.0).conj());
}

/// Once the start-up transient has died out, a weighted sine is the sine scaled by |Wk|:
/// its RMS over whole periods is A |Wk(f)| / √2.
#[test]
fn analysis_wk_weighted_sine() {
    let (a, f, fs) = (1.3, 4.0, 1000.0);
    let x = sine(a, f, fs, 30_000);
    let y = wk_weighted(&x, fs);
    assert_eq!(y.len(), x.len());
    // 10 s in, the slowest transient (0.4 Hz high pass, e^(-1.78 t/s)) is down by 2e-8;
    // 8 s is 32 whole periods.
    let steady = &y[10_000..18_000];
    let expected = a * wk_weighting(f).norm() / 2f64.sqrt();
    assert_close(rms(steady), expected, 1e-8, "steady weighted RMS");
    // And the weighting removes a constant offset, but for the ringing of the offset's
    // steps at the record's ends: Wk is cut off at Nyquist with |Wk(fs/2)| = 1.3e-3, which
    // rings at Nyquist with an amplitude falling as offset |Wk(fs/2)| / (π lag), lags here
    // ≥ 10 s from the start and ≥ 12 s from the end.
    let offset: Vec<f64> = x.iter().map(|v| v + 5.0).collect();
    let y_offset = wk_weighted(&offset, fs);
    let shift = y_offset[10_000..18_000]
        .iter()
        .zip(steady)
        .fold(0.0, |m: f64, (p, q)| m.max((p - q).abs()));
    let ringing = 5.0 * wk_weighting(fs / 2.0).norm() / PI * (1.0 / 10_000.0 + 1.0 / 12_000.0);
    assert!(shift < ringing, "offset leaks {shift}, ringing {ringing}");
}

/// The zero padding: the response to a pulse at the very end of the record must not wrap
/// round onto its start. The reference pads 64 times more. Without padding the wrapped
/// response is 7 % of the peak; with it, what is left (observed 2e-6 of the peak) is the
/// wrapped part of the ringing that Wk's cut at Nyquist gives sampled data, a tail that
/// falls only as 1/lag.
#[test]
fn analysis_wk_weighted_does_not_wrap_around() {
    let fs = 200.0;
    let n = 4000;
    let mut x = vec![0.0; n];
    x[n - 20] = 1.0;
    let y = wk_weighted(&x, fs);
    let reference = wk_weighted_padded(&x, fs, 64 * 8192);
    let unpadded = wk_weighted_padded(&x, fs, n);
    let peak = max_abs(&reference);
    let deviation = |z: &[f64]| {
        z.iter()
            .zip(&reference)
            .fold(0.0, |m: f64, (p, q)| m.max((p - q).abs()))
    };
    assert!(deviation(&y) < 1e-5 * peak, "padded: {}", deviation(&y));
    assert!(
        deviation(&unpadded) > 1e-2 * peak,
        "unpadded: {}",
        deviation(&unpadded)
    );
}

#[test]
fn analysis_vdv_and_mtvv_of_a_sine() {
    // 4 Hz sampled at 1000 Hz for 20 s: whole periods, so Σ sin⁴ dt = 3T/8 exactly.
    let (a, f, fs, t): (f64, f64, f64, f64) = (2.5, 4.0, 1000.0, 20.0);
    let x = sine(a, f, fs, 20_000);
    assert_close(vdv(&x, fs), a * (3.0 * t / 8.0).powf(0.25), 1e-12, "VDV");
    // Every whole 1 s window holds 4 periods: running RMS A/√2.
    assert_close(mtvv(&x, fs), a / 2f64.sqrt(), 1e-12, "MTVV");
    // One louder second in the middle sets the MTVV.
    let mut burst = x.clone();
    for v in &mut burst[8000..9000] {
        *v *= 3.0;
    }
    assert_close(mtvv(&burst, fs), 3.0 * a / 2f64.sqrt(), 1e-12, "MTVV burst");
    assert_eq!(mtvv(&[], fs), 0.0);
    assert_eq!(vdv(&[], fs), 0.0);
}

#[test]
fn analysis_comfort_of_a_sine() {
    let (a, f, fs) = (1.0, 4.0, 500.0);
    let x = sine(a, f, fs, 60 * 500);
    let c = comfort(&x, fs);
    let weighted = wk_weighted(&x, fs);
    assert_eq!(c.weighted_rms, rms(&weighted));
    assert_eq!(c.vdv, vdv(&weighted, fs));
    assert_eq!(c.mtvv, mtvv(&weighted, fs));
    // Against the steady sine A |Wk| sin: the weighting starts at rest, and its start-up
    // transient (observed: +0.07 % on the 60 s mean square, falling as 1/T) is why these
    // allow 0.2 %; the transient overshoots in the first second (observed +0.34 %), which
    // the MTVV, a maximum, keeps, so it allows 1 % and must not be below the steady value.
    let aw = a * wk_weighting(f).norm();
    assert_close(c.weighted_rms, aw / 2f64.sqrt(), 2e-3, "weighted RMS");
    assert_close(c.vdv, aw * (3.0 * 60.0 / 8.0f64).powf(0.25), 2e-3, "VDV");
    assert_close(c.mtvv, aw / 2f64.sqrt(), 1e-2, "MTVV");
    assert!(c.mtvv >= aw / 2f64.sqrt() * (1.0 - 1e-9));
    assert_eq!(c.reaction, comfort_reaction(c.weighted_rms));
    assert_eq!(c.reaction, "fairly uncomfortable");
}

#[test]
fn analysis_comfort_reaction_bands() {
    let cases = [
        (0.0, "not uncomfortable"),
        (0.3149, "not uncomfortable"),
        (0.315, "a little uncomfortable"),
        (0.4999, "a little uncomfortable"),
        (0.5, "fairly uncomfortable"),
        (0.63, "fairly uncomfortable"),
        (0.8, "uncomfortable"),
        (1.0, "uncomfortable"),
        (1.25, "very uncomfortable"),
        (1.6, "very uncomfortable"),
        (2.0, "very uncomfortable"),
        (2.0001, "extremely uncomfortable"),
        (10.0, "extremely uncomfortable"),
        (f64::NAN, "undefined"),
    ];
    for (a, label) in cases {
        assert_eq!(comfort_reaction(a), label, "{a} m/s²");
    }
}

#[test]
fn stoppable_analyses_give_the_same_numbers_and_stop_when_told() {
    let fs = 512.0;
    let records: Vec<Vec<f64>> = (0..3)
        .map(|c| {
            (0..40_000)
                .map(|k| ((k * (c + 3)) as f64 * 0.013).sin() + 0.1 * (k as f64 * 0.7).cos())
                .collect()
        })
        .collect();
    let refs: Vec<&[f64]> = records.iter().map(|r| r.as_slice()).collect();
    let settings = WelchSettings::for_signal(fs, 8192);
    let mut calls = 0;
    let psds = welch_psd_many_until(&refs, settings, &mut |_| {
        calls += 1;
        true
    })
    .unwrap()
    .unwrap();
    assert_eq!(psds, welch_psd_many(&refs, settings).unwrap());
    // 2 pairs × 8 segments of 8192 points: a call every 8 transforms, and one at the end
    assert_eq!(calls, 3);
    assert_eq!(
        welch_psd_many_until(&refs, settings, &mut |_| false).unwrap(),
        None
    );

    let mut fractions = Vec::new();
    let measures = comfort_many_until(&refs, fs, &mut |f| {
        fractions.push(f);
        true
    })
    .unwrap();
    assert_eq!(measures, comfort_many(&refs, fs));
    // two transforms a pair, a call after each
    assert_eq!(fractions, vec![0.25, 0.5, 0.75, 1.0]);
    let mut calls = 0;
    let stopped = comfort_many_until(&refs, fs, &mut |_| {
        calls += 1;
        false
    });
    assert_eq!((stopped, calls), (None, 1));
}
