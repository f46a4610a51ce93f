//! The faster analysis against the implementations it replaced, kept here as references: the
//! Wk weighting padded to the next power of two and planned afresh for every record, and the
//! `psd_peaks` that walked every flat top from each of its bins (quadratic on long runs).
//!
//! The signals are the model's own responses (the paper's presets: grade-D road at 30 km/h
//! with the engine and motors on; the two-block test at 10 km/h), so the comparison is made
//! where the results are used, plus random and adversarial spectra for the peaks.

use agrivib_model::analysis::{
    band_power, comfort, comfort_many, mtvv, psd_peaks, rms, vdv, welch_psd, welch_psd_many,
    wk_padded_length, wk_weighted, wk_weighted_many, wk_weighting, Psd, PsdPeak, WelchSettings,
    PEAK_LOBE_HALF_WIDTH,
};
use agrivib_model::simulation::run;
use agrivib_model::{output_index, Model, Parameters};
use num_complex::Complex64;
use rustfft::FftPlanner;
use std::sync::Arc;

const SAMPLE_RATE_HZ: f64 = 2560.0;
const CHANNELS: [&str; 4] = ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl"];

/// The weighting as it was: padded to the next power of two ≥ 2n, planned afresh, the full
/// complex Wk at every bin and the real part of the inverse transform kept.
fn wk_weighted_reference(x: &[f64], fs: f64) -> Vec<f64> {
    let len = (2 * x.len()).next_power_of_two();
    let mut planner = FftPlanner::new();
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
        *b *= wk_weighting(bin * fs / len as f64);
    }
    inverse.process(&mut buffer);
    buffer[..x.len()]
        .iter()
        .map(|b| b.re / len as f64)
        .collect()
}

/// `psd_peaks` as it was.
fn psd_peaks_reference(psd: &Psd, count: usize) -> Vec<PsdPeak> {
    let d = &psd.density;
    if d.len() < 2 {
        return Vec::new();
    }
    let last = d.len() - 1;
    let df = psd.resolution_hz();
    let mut peaks: Vec<PsdPeak> = (1..=last)
        .filter(|&k| {
            let mut end = k;
            while end < last && d[end + 1] == d[k] {
                end += 1;
            }
            d[k] > d[k - 1] && (end == last || d[end + 1] < d[k])
        })
        .map(|k| {
            let mut lo = k;
            while k - lo < PEAK_LOBE_HALF_WIDTH && lo > 1 && d[lo - 1] <= d[lo] {
                lo -= 1;
            }
            let mut hi = k;
            while hi - k < PEAK_LOBE_HALF_WIDTH && hi < last && d[hi + 1] <= d[hi] {
                hi += 1;
            }
            PsdPeak {
                frequency_hz: psd.frequency_hz[k],
                density: d[k],
                power: d[lo..=hi].iter().sum::<f64>() * df,
            }
        })
        .collect();
    peaks.sort_by(|a, b| b.density.total_cmp(&a.density));
    peaks.truncate(count);
    peaks
}

/// The four measurement points' accelerations after the settle time.
fn responses(p: Parameters, duration_s: f64, settle_s: f64) -> Vec<Vec<f64>> {
    let model = Arc::new(Model::new(&p).unwrap());
    let channels: Vec<usize> = CHANNELS.iter().map(|c| output_index(c).unwrap()).collect();
    let series = run(model, duration_s, SAMPLE_RATE_HZ, &channels, |_| true)
        .unwrap()
        .unwrap();
    let skip = (settle_s * SAMPLE_RATE_HZ).round() as usize;
    series
        .values
        .into_iter()
        .map(|v| v[skip..].to_vec())
        .collect()
}

fn random_road(duration_s: f64) -> Vec<Vec<f64>> {
    let p = Parameters {
        road_grade: 4.0,
        engine_excitation: 1.0,
        motor_excitation: 1.0,
        ..Parameters::default()
    };
    responses(p, duration_s, 10.0)
}

fn block_test() -> Vec<Vec<f64>> {
    let p = Parameters {
        road_grade: 2.0,
        speed: 10.0 / 3.6,
        block_1_height: 0.06,
        block_2_height: 0.09,
        engine_excitation: 1.0,
        motor_excitation: 1.0,
        ..Parameters::default()
    };
    responses(p, 20.0, 2.0)
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Weighted RMS, VDV and MTVV of the new weighting (alone and two records a transform) equal
/// those of the power-of-two reference to 1e-12 relative.
fn assert_comfort_unchanged(records: &[Vec<f64>], what: &str) {
    let slices: Vec<&[f64]> = records.iter().map(|r| r.as_slice()).collect();
    let many = comfort_many(&slices, SAMPLE_RATE_HZ);
    let weighted_many = wk_weighted_many(&slices, SAMPLE_RATE_HZ);
    for (c, x) in records.iter().enumerate() {
        let reference = wk_weighted_reference(x, SAMPLE_RATE_HZ);
        let expected = [
            rms(&reference),
            vdv(&reference, SAMPLE_RATE_HZ),
            mtvv(&reference, SAMPLE_RATE_HZ),
        ];
        let alone = comfort(x, SAMPLE_RATE_HZ);
        for (name, measures) in [("comfort", &alone), ("comfort_many", &many[c])] {
            let got = [measures.weighted_rms, measures.vdv, measures.mtvv];
            for (m, (g, e)) in ["weighted RMS", "VDV", "MTVV"]
                .iter()
                .zip(got.iter().zip(expected))
            {
                assert!(
                    relative(*g, e) <= 1e-12,
                    "{what} {} {name} {m}: {g} vs {e} ({:e})",
                    CHANNELS[c],
                    relative(*g, e)
                );
            }
        }
        // The weighted records themselves agree to far below their amplitude.
        let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (name, y) in [
            ("alone", wk_weighted(x, SAMPLE_RATE_HZ)),
            ("many", weighted_many[c].clone()),
        ] {
            let worst = y
                .iter()
                .zip(&reference)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(
                worst <= 1e-10 * peak,
                "{what} {name}: {worst:e} of {peak:e}"
            );
        }
    }
}

#[test]
fn comfort_of_the_random_road_presets_is_unchanged() {
    // 10 s and 60 s of analysed record, the lengths of the shortest and the default jobs.
    for duration_s in [20.0, 70.0] {
        assert_comfort_unchanged(&random_road(duration_s), &format!("{duration_s} s"));
    }
}

#[test]
fn comfort_of_the_block_test_is_unchanged() {
    assert_comfort_unchanged(&block_test(), "block test");
}

#[test]
fn the_padding_is_a_fast_length_leaving_room_for_the_response() {
    for n in [1usize, 7, 1000, 25_600, 153_600, 281_600, 1_536_000] {
        let len = wk_padded_length(n, SAMPLE_RATE_HZ);
        let mut m = len;
        for p in [2, 3, 5] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        assert_eq!(m, 1, "{n} -> {len}");
        let least = n + n.max(20 * 2560);
        assert!(
            len >= least && len as f64 <= 1.2 * least as f64,
            "{n} -> {len}"
        );
    }
    assert_eq!(wk_padded_length(0, SAMPLE_RATE_HZ), 0);
    assert_eq!(wk_padded_length(153_600, SAMPLE_RATE_HZ), 307_200);
}

#[test]
fn welch_of_several_records_equals_welch_of_each() {
    let records = random_road(30.0);
    // A tyre load beside the accelerations: four orders of magnitude larger.
    let mut mixed: Vec<Vec<f64>> = records.clone();
    mixed.insert(1, records[0].iter().map(|v| 1e4 * v + 3.0).collect());
    mixed.push(records[2][..records[2].len() - 777].to_vec());
    let slices: Vec<&[f64]> = mixed.iter().map(|r| r.as_slice()).collect();
    let settings = WelchSettings::for_signal(SAMPLE_RATE_HZ, slices[0].len());
    let many = welch_psd_many(&slices, settings).unwrap();
    for (x, psd) in slices.iter().zip(&many) {
        let alone = welch_psd(x, settings).unwrap();
        assert_eq!(psd.frequency_hz, alone.frequency_hz);
        let top = alone.density.iter().fold(0.0f64, |m, v| m.max(*v));
        for (a, b) in psd.density.iter().zip(&alone.density) {
            assert!((a - b).abs() <= 1e-13 * top, "{a} vs {b}");
        }
        let total = band_power(&alone, 0.0, SAMPLE_RATE_HZ / 2.0);
        assert!(relative(band_power(psd, 0.0, SAMPLE_RATE_HZ / 2.0), total) < 1e-13);
        // The peaks a report shows are the same.
        let (p, q) = (psd_peaks(psd, 5), psd_peaks(&alone, 5));
        let freqs = |v: &[PsdPeak]| v.iter().map(|p| p.frequency_hz).collect::<Vec<_>>();
        assert_eq!(freqs(&p), freqs(&q));
    }
    assert!(welch_psd_many(&[&[0.0; 10]], settings).is_err());
}

/// splitmix64, for the random spectra.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn psd_of(density: Vec<f64>) -> Psd {
    let n = 2 * (density.len() - 1);
    Psd {
        frequency_hz: (0..density.len()).map(|k| k as f64 * 0.25).collect(),
        density,
        settings: WelchSettings {
            sample_rate_hz: 0.25 * n as f64,
            segment_length: n,
            overlap: 0,
        },
    }
}

#[test]
fn peaks_equal_the_reference_on_random_and_adversarial_spectra() {
    let mut noise = Noise(99);
    let mut cases: Vec<Vec<f64>> = Vec::new();
    // Few distinct levels: many ties, flat tops and plateaus; zeros, -0.0 among them.
    for levels in [2u64, 3, 5, 50] {
        for len in [2usize, 3, 8, 97, 1000] {
            cases.push(
                (0..len)
                    .map(|_| match noise.below(levels) {
                        0 => 0.0,
                        1 if levels > 2 => -0.0,
                        l => l as f64,
                    })
                    .collect(),
            );
        }
    }
    // Continuous random densities and a smooth spectrum with zero runs, as the spectral
    // method gives above the road band.
    cases.push(
        (0..5000)
            .map(|_| noise.next() as f64 / u64::MAX as f64)
            .collect(),
    );
    cases.push(
        (0..6000)
            .map(|k| {
                if (1500..4000).contains(&k) || k > 5500 {
                    0.0
                } else {
                    (1.0 + (k as f64 * 0.05).sin()) / (1.0 + k as f64)
                }
            })
            .collect(),
    );
    // Flat tops at the very end, at DC, ones that end in a rise, equal peaks.
    cases.push(vec![1.0, 1.0, 1.0, 1.0]);
    cases.push(vec![0.0, 2.0, 2.0, 2.0]);
    cases.push(vec![3.0, 2.0, 2.0, 5.0, 5.0, 1.0, 5.0, 5.0, 4.0, 5.0]);
    cases.push(vec![0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0]);
    for density in cases {
        let psd = psd_of(density);
        for count in [0, 1, 2, 5, 10, 100_000] {
            assert_eq!(
                psd_peaks(&psd, count),
                psd_peaks_reference(&psd, count),
                "{:?} count {count}",
                &psd.density[..psd.density.len().min(20)]
            );
        }
    }
}

/// Two million bins, a million of them one run of zeros and long flat tops elsewhere: walking
/// each flat top from every bin (the old way) is ~10^11 comparisons; the single pass is a few
/// milliseconds. The peaks are known by construction.
#[test]
fn peaks_of_long_zero_runs_and_flat_tops_are_found_in_one_pass() {
    let n = 2_000_001;
    let mut d = vec![0.0; n];
    // A flat top of 400 000 bins at 1.0, a ramp up to a 2.0 top of 300 000 bins, a single
    // bin at 3.0 near the end, zeros elsewhere (a million of them in one run).
    d[100_000..500_000].fill(1.0);
    for (i, v) in d[600_000..600_010].iter_mut().enumerate() {
        *v = 0.1 * (i + 1) as f64;
    }
    d[600_010..900_010].fill(2.0);
    d[1_999_990] = 3.0;
    let psd = psd_of(d);
    let peaks = psd_peaks(&psd, 10);
    let found: Vec<(f64, f64)> = peaks.iter().map(|p| (p.frequency_hz, p.density)).collect();
    assert_eq!(
        found,
        vec![
            (1_999_990.0 * 0.25, 3.0),
            (600_010.0 * 0.25, 2.0),
            (100_000.0 * 0.25, 1.0)
        ]
    );
    // The lobe of the 2.0 top spans two bins of it and the ramp's two last bins.
    let df = psd.resolution_hz();
    assert!((peaks[1].power - (2.0 + 2.0 + 2.0 + 1.0 + 0.9) * df).abs() < 1e-12);
}
