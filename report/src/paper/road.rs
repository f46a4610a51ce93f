//! Fig. 2 (the grade-D road) and Fig. 3 (the grade-B road with two blocks).

use super::format::*;
use super::runs::*;
use super::{stated, Output};
use super::{AGREE_WITHIN, HISTORY_SHOWN_S, PRESET_BLOCKS, PRESET_ROAD};
use crate::chart::{Axis, Chart, Dash, Mark, Series};
use crate::ReportError;
use agrivib_model::analysis::{rms, welch_psd, Psd, WelchSettings};
use agrivib_model::road::{grade_gq_n0, road_psd, Harmonics, Road, ROAD_GRID_STEP, ROAD_N0};
use agrivib_model::Parameters;
use agrivib_scenarios::Scenario;

/// Welch segment of the road profile's spatial PSD, samples of the road grid (512 m: a
/// resolution of 1/512 1/m resolves the grade's lowest octave with 8 bins).
const ROAD_PSD_SEGMENT: usize = 16_384;
/// Octaves of the spatial PSD compared with Sq(n): [2^k, 2^(k+1)] 1/m for these k, the
/// octaves wholly inside the paper's band 0.011–2.83 1/m.
const ROAD_OCTAVES: std::ops::RangeInclusive<i32> = -6..=0;

// ---------------------------------------------------------------------------------------------
// Fig. 2: the grade-D road
// ---------------------------------------------------------------------------------------------
/// The grade-D road of the road preset: the front wheels' history and the spatial PSD.
struct Fig2 {
    s: Scenario,
    p: Parameters,
    /// Road height under the front wheels from rest, m, at the sample rate.
    q1: Vec<f64>,
    q2: Vec<f64>,
    gq: f64,
    /// RMS height that Sq(n) over the band implies, m.
    sigma: f64,
    harmonics: Harmonics,
    /// RMS height over the profile's period, m.
    sigma_period: f64,
    driven_m: f64,
    left: Psd,
    right: Psd,
    /// (octave start, power estimate / theory).
    octave_ratios: Vec<(f64, f64)>,
    worst: f64,
}

impl Fig2 {
    fn new() -> Result<Fig2, ReportError> {
        let s = preset_as_is(PRESET_ROAD)?;
        let p = s.model_parameters();
        let road = Road::from_parameters(&p)
            .ok_or_else(|| ReportError::missing("the preset has no road"))?;
        let random = road
            .random
            .as_ref()
            .ok_or_else(|| ReportError::missing("the preset has no random road"))?;
        let fs = s.sample_rate_hz;
        let (mut q1, mut q2) = (Vec::new(), Vec::new());
        for k in 0..=s.steps() {
            let (q, _) = road.wheel_inputs(k as f64 / fs);
            q1.push(q[0]);
            q2.push(q[1]);
        }
        let gq = grade_gq_n0(p.road_grade);
        let sigma = (gq * ROAD_N0 * ROAD_N0 * (1.0 / p.road_n_min - 1.0 / p.road_n_max)).sqrt();
        let harmonics = Harmonics::new(p.road_grade, s.seed, p.road_n_min, p.road_n_max);
        let sigma_period = harmonics.variance().sqrt();
        let driven_m = p.speed * s.duration_s;

        // The spatial PSD of both tracks over the profile's whole period, against Sq(n).
        let settings = WelchSettings {
            sample_rate_hz: 1.0 / ROAD_GRID_STEP,
            segment_length: ROAD_PSD_SEGMENT,
            overlap: ROAD_PSD_SEGMENT / 2,
        };
        let left = welch_psd(&random.left.grid_heights(), settings)?;
        let right = welch_psd(&random.right.grid_heights(), settings)?;
        let dn = left.resolution_hz();
        let mut octave_ratios = Vec::new();
        for k in ROAD_OCTAVES {
            let (a, b) = (2f64.powi(k), 2f64.powi(k + 1));
            // Bins on the octave's edges (exact powers of two) count half to each octave.
            let power = |d: &[f64]| -> f64 {
                left.frequency_hz
                    .iter()
                    .zip(d)
                    .filter(|(&n, _)| n >= a && n <= b)
                    .map(|(&n, &s)| if n == a || n == b { 0.5 * s } else { s })
                    .sum::<f64>()
                    * dn
            };
            let estimate = 0.5 * (power(&left.density) + power(&right.density));
            let theory = gq * ROAD_N0 * ROAD_N0 * (1.0 / a - 1.0 / b);
            octave_ratios.push((a, estimate / theory));
        }
        let worst = octave_ratios
            .iter()
            .map(|(_, r)| (r - 1.0).abs())
            .fold(0.0, f64::max);
        Ok(Fig2 {
            s,
            p,
            q1,
            q2,
            gq,
            sigma,
            harmonics,
            sigma_period,
            driven_m,
            left,
            right,
            octave_ratios,
            worst,
        })
    }
}

pub(super) fn fig2_road(out: &mut Output) -> Result<(), ReportError> {
    let d = Fig2::new()?;
    fig2_table(out, &d);
    fig2_figures(out, &d);
    Ok(())
}

/// Fig. 2: the road against the paper's.
fn fig2_table(out: &mut Output, d: &Fig2) {
    let &Fig2 {
        ref s,
        ref p,
        ref q1,
        gq,
        sigma,
        ref harmonics,
        sigma_period,
        driven_m,
        ref octave_ratios,
        worst,
        ..
    } = d;
    out.heading("Fig. 2: the grade-D road at the front-left wheel");
    out.text(&format!(
        "Preset `{PRESET_ROAD}`: ISO 8608 / GB 7031 grade {} (Gq(n0) = {} m³ at n0 = 0.1 1/m), \
         {} km/h, harmonic superposition (paper eq. 20) over {}–{} 1/m, seed {}; {} harmonics \
         per track spaced 1/16384 1/m. The history is q1(t) = q(u t) of the left track \
         (q2 on the right track is independent); the PSD is Welch's over the profile's whole \
         period (16384 m) in 512 m segments.",
        s.grade.name(),
        val(gq),
        val(s.speed_kmh),
        val(p.road_n_min),
        val(p.road_n_max),
        s.seed,
        harmonics.n.len(),
    ));
    let ratios: Vec<String> = octave_ratios
        .iter()
        .map(|(a, r)| format!("{}: {}", num_digits(*a, 3), num_digits(*r, 3)))
        .collect();
    out.comparison(&[
        row(
            "road",
            "grade D, 30 km/h, 0.011–2.83 1/m, eq. 20 (a plot; no numbers)",
            &format!("the same, Sq(n) = {} (n/n0)^-2 m³", val(gq)),
            "by construction",
            "the preset follows eq. 20 and GB 7031's grade D",
        ),
        row(
            "RMS height",
            &format!("{} m (what Sq(n) over the band implies)", num(sigma)),
            &format!(
                "{} m over the profile's period; {} m over the {} m the {} s run drives",
                num(sigma_period),
                num(rms(q1)),
                val(driven_m),
                val(s.duration_s)
            ),
            &verdict(sigma_period, sigma),
            "the period holds the harmonics exactly; 1000 m hold only ~11 of the longest (91 m) waves, so one run's RMS scatters",
        ),
        row(
            "PSD against Sq(n), octave power ratio (octave from n 1/m: ratio)",
            "Sq(n) of grade D",
            &ratios.join(", "),
            &if worst <= AGREE_WITHIN { "yes".to_string() } else { format!("no (worst {})", num_digits(worst, 2)) },
            &format!("harmonic superposition fixes each harmonic's amplitude at √(2 Sq(n) Δn) and draws only the phases, so over the whole period the PSD is Sq(n) but for the Welch window's leakage (worst octave {} %)", num_digits(100.0 * worst, 2)),
        ),
    ]);
}

/// Fig. 2's figures: the history under the front wheels, and the spatial PSD against Sq(n).
fn fig2_figures(out: &mut Output, d: &Fig2) {
    let &Fig2 {
        ref s,
        ref p,
        ref q1,
        ref q2,
        gq,
        sigma,
        sigma_period,
        ref left,
        ref right,
        worst,
        ..
    } = d;
    let fs = s.sample_rate_hz;
    let shown = (HISTORY_SHOWN_S * fs).round() as usize;
    let mm = |q: &[f64]| -> Vec<(f64, f64)> {
        q.iter()
            .take(shown + 1)
            .enumerate()
            .map(|(k, v)| (k as f64 / fs, 1000.0 * v))
            .collect()
    };
    out.figure(
        "fig02-road.svg",
        "Fig. 2, ours: road under the front wheels",
        Chart::new(
            format!(
                "Fig. 2, ours: grade-{} road at {} km/h under the front wheels (seed {})",
                s.grade.name(),
                val(s.speed_kmh),
                s.seed
            ),
            Axis::linear("time [s]"),
            Axis::linear("road height q [mm]"),
        )
        .series(Series::new("q1, front left", mm(q1)))
        .series(Series::new("q2, front right", mm(q2)).dash(Dash::Dashed)),
    );
    let theory: Vec<(f64, f64)> = left
        .frequency_hz
        .iter()
        .map(|&n| (n, road_psd(gq, n, p.road_n_min, p.road_n_max)))
        .filter(|&(_, v)| v > 0.0)
        .collect();
    let estimate = |psd: &agrivib_model::analysis::Psd| -> Vec<(f64, f64)> {
        psd.frequency_hz
            .iter()
            .zip(&psd.density)
            .map(|(&n, &d)| (n, d))
            .filter(|&(n, _)| n > 0.0)
            .collect()
    };
    out.figure(
        "fig02-road-psd.svg",
        "Fig. 2, ours: spatial PSD of the road against Sq(n)",
        Chart::new(
            format!(
                "Road PSD (Welch, whole period) against grade {}'s Sq(n)",
                s.grade.name()
            ),
            Axis::log("spatial frequency n [1/m]").range(0.005, 5.0),
            Axis::log("Sq(n) [m³]").range(1e-8, 1.0),
        )
        .series(Series::new("left track", estimate(left)))
        .series(Series::new("right track", estimate(right)))
        .series(
            Series::new("Sq(n), grade D", theory)
                .dash(Dash::Dashed)
                .colour("#000000"),
        ),
    );
    out.text(&format!(
        "The profile is the paper's construction and its PSD is Sq(n) of the grade within \
         {} % in every octave; the paper shows the same kind of signal and states no number \
         to compare.",
        num_digits(100.0 * worst, 2)
    ));
    out.summary(
        "Fig. 2: grade-D road",
        "yes, by construction",
        &format!(
            "RMS {} m (Sq(n) implies {} m), PSD = Sq(n) within {} % per octave",
            num(sigma_period),
            num(sigma),
            num_digits(100.0 * worst, 2)
        ),
    );
}

// ---------------------------------------------------------------------------------------------
// Fig. 3: the grade-B road with two blocks
// ---------------------------------------------------------------------------------------------

pub(super) fn fig3_block_road(out: &mut Output) -> Result<(), ReportError> {
    let s = preset_as_is(PRESET_BLOCKS)?;
    let p = s.model_parameters();
    let road =
        Road::from_parameters(&p).ok_or_else(|| ReportError::missing("the preset has no road"))?;
    let fs = s.sample_rate_hz;
    let mut q = [Vec::new(), Vec::new(), Vec::new()];
    for k in 0..=s.steps() {
        let (z, _) = road.wheel_inputs(k as f64 / fs);
        for (track, wheel) in q.iter_mut().zip([0, 2, 4]) {
            track.push(z[wheel]);
        }
    }
    let random_rms = road.random.as_ref().map_or(0.0, |r| {
        let h: Vec<f64> = (0..=s.steps())
            .map(|k| r.left.height(p.speed * k as f64 / fs))
            .collect();
        rms(&h)
    });
    let axles = [
        ("front", 0.0),
        ("middle", p.axle_distance(3)),
        ("rear", p.axle_distance(5)),
    ];
    let arrival = |position: f64, d: f64| (position + d) / p.speed;
    out.heading("Fig. 3: the grade-B road with two blocks at 10 km/h");
    out.text(&format!(
        "Preset `{PRESET_BLOCKS}`: grade {} at {} km/h, seed {}, blocks across both tracks with \
         raised-cosine edges of {} m. The paper gives the heights and the spacing only; the \
         positions, flat tops and edges are ours (docs/model.md).",
        s.grade.name(),
        val(s.speed_kmh),
        s.seed,
        val(s.block_edge.unwrap_or(0.0))
    ));
    let mut rows = vec![row(
        "blocks",
        "0.06 m and 0.09 m high, 10 m apart, 10 km/h, grade B",
        &format!(
            "{} m and {} m high, starts {} m apart, flat tops {} m",
            val(s.blocks[0].height),
            val(s.blocks[1].height),
            val(position(&s.blocks[1]) - position(&s.blocks[0])),
            val(top_length(&s.blocks[0]))
        ),
        "by construction",
        "the preset's blocks",
    )];
    rows.push(row(
        "grade-B roughness, RMS over the run",
        "a plot; no numbers",
        &format!(
            "{} m over {} m",
            num(random_rms),
            val(p.speed * s.duration_s)
        ),
        "—",
        "grade B is 1/16 of grade D's Sq(n): the blocks dominate the input",
    ));
    for (k, b) in s.blocks.iter().enumerate() {
        let times: Vec<String> = axles
            .iter()
            .map(|(name, d)| format!("{name} {} s", num_digits(arrival(position(b), *d), 3)))
            .collect();
        let paper_t = [stated::FLUCTUATION_S.0, stated::FLUCTUATION_S.1][k];
        rows.push(row(
            &format!("block {} reaches the axles", k + 1),
            &format!("fluctuation at {} s (Fig. 10, 11)", num_digits(paper_t, 3)),
            &times.join(", "),
            if k == 0 { "by construction" } else { "no" },
            if k == 0 {
                "block 1 starts 12.5 m ahead so that it reaches the front axle at the paper's 4.5 s"
            } else {
                "10 m at 10 km/h is 3.6 s, not the paper's 7.5 s (docs/model.md, departure 13)"
            },
        ));
    }
    out.comparison(&rows);
    let points = |track: &[f64]| -> Vec<(f64, f64)> {
        track
            .iter()
            .enumerate()
            .map(|(k, v)| (k as f64 / fs, 1000.0 * v))
            .collect()
    };
    let mut chart = Chart::new(
        format!(
            "Fig. 3, ours: grade-{} road with two blocks at {} km/h, left track",
            s.grade.name(),
            val(s.speed_kmh)
        ),
        Axis::linear("time [s]"),
        Axis::linear("road height q [mm]"),
    )
    .series(Series::new("q1, front left", points(&q[0])))
    .series(Series::new("q3, middle left", points(&q[1])).dash(Dash::Dashed))
    .series(Series::new("q5, rear left", points(&q[2])).dash(Dash::Dotted));
    for (k, b) in s.blocks.iter().enumerate() {
        chart = chart.mark(Mark::Vertical {
            x: arrival(position(b), 0.0),
            label: format!("block {}, front axle", k + 1),
        });
    }
    out.figure(
        "fig03-block-road.svg",
        "Fig. 3, ours: road with two blocks",
        chart,
    );
    out.summary(
        "Fig. 3: grade-B road, two blocks",
        "yes, by construction",
        &format!(
            "the paper's heights, spacing and speed; it gives no block shape (ours: {} m tops, {} m raised-cosine edges)",
            val(top_length(&s.blocks[0])),
            val(s.block_edge.unwrap_or(0.0))
        ),
    );
    Ok(())
}
