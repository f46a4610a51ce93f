//! Table 1 and Fig. 10–12: the two-block test.

use super::format::*;
use super::runs::*;
use super::PRESET_BLOCKS;
use super::{stated, Output};
use crate::chart::{Axis, Chart, Dash, Mark, Series};
use crate::ReportError;
use agrivib_model::Parameters;
use agrivib_scenarios::{RunResult, Scenario};

/// A fluctuation's window opens this long before its block reaches the front axle, s (the
/// block's rising edge takes 0.02 s at 10 km/h).
const FLUCTUATION_LEAD_S: f64 = 0.1;
/// Block edge of the sensitivity row of Table 1, m: about a tyre's contact length, which
/// envelopes a block's edge that the single-point contact follows exactly.
const WIDE_BLOCK_EDGE_M: f64 = 0.3;
/// Tyre contact lengths of the envelopment columns of Table 1, m: the range of agricultural
/// tyres (`tyre_contact_length`; nothing tuned).
const CONTACT_LENGTHS_M: [f64; 2] = [0.3, 0.5];
/// Reference accelerations for reading the paper's dB values, m/s²: 1 (no reference),
/// ISO 1683's 1e-6 and the older 1e-5.
const DB_REFERENCES: [(f64, &str); 3] = [
    (1.0, "1 m/s² (PSD re 1 (m/s²)²/Hz)"),
    (1e-5, "1e-5 m/s² (older practice)"),
    (1e-6, "1e-6 m/s² (ISO 1683)"),
];

/// The block preset's runs: as it is, with the engine and motors off, and that with wide
/// block edges; each with its history kept.
struct BlockRuns {
    s: Scenario,
    p: Parameters,
    full: RunResult,
    road: RunResult,
    wide: RunResult,
    /// The preset as it is, with each of [`CONTACT_LENGTHS_M`] for the tyres.
    patched: Vec<RunResult>,
    /// The total tyre loads of the runs drawn in Fig. 10 (full, road, patched), every sample.
    drawn_loads: [RunResult; 4],
}

impl BlockRuns {
    fn new() -> Result<BlockRuns, ReportError> {
        let kept = |s: &mut Scenario| s.time_series = full_series();
        let off = |s: &mut Scenario| {
            kept(s);
            s.engine.on = Some(false);
            s.motors.on = Some(false);
        };
        let contact = |ell: f64| {
            move |s: &mut Scenario| {
                kept(s);
                s.parameters.insert("tyre_contact_length".into(), ell);
            }
        };
        // Each run drawn in Fig. 10 once more with the total tyre loads for its outputs (every
        // sample kept): its lift-off bands.
        let loads_of = |change: &dyn Fn(&mut Scenario)| {
            let s = preset(PRESET_BLOCKS, |s| {
                change(s);
                s.outputs = TYRE_TOTAL_OUTPUTS.map(String::from).to_vec();
            })?;
            run_one(PRESET_BLOCKS, &s)
        };
        let s = preset(PRESET_BLOCKS, kept)?;
        let full = run_one(PRESET_BLOCKS, &s)?;
        let road = run_one(PRESET_BLOCKS, &preset(PRESET_BLOCKS, off)?)?;
        let wide = preset(PRESET_BLOCKS, |s| {
            off(s);
            s.block_edge = Some(WIDE_BLOCK_EDGE_M);
        })?;
        let wide = run_one(PRESET_BLOCKS, &wide)?;
        let patched = CONTACT_LENGTHS_M
            .iter()
            .map(|&ell| run_one(PRESET_BLOCKS, &preset(PRESET_BLOCKS, contact(ell))?))
            .collect::<Result<_, _>>()?;
        let drawn_loads = [
            loads_of(&kept)?,
            loads_of(&off)?,
            loads_of(&contact(CONTACT_LENGTHS_M[0]))?,
            loads_of(&contact(CONTACT_LENGTHS_M[1]))?,
        ];
        let p = s.model_parameters();
        Ok(BlockRuns {
            s,
            p,
            full,
            road,
            wide,
            patched,
            drawn_loads,
        })
    }
}

/// The cab in the block test and its two fluctuations.
struct Fluctuations {
    cab: Channel,
    cab_road: Channel,
    /// When each block reaches the front axle, s.
    arrivals: Vec<f64>,
    /// (peak |a_cab|, time) of each fluctuation, with and without the engine and motors.
    pk: Vec<(f64, f64)>,
    pk_road: Vec<(f64, f64)>,
    /// The cab and its fluctuations' peaks with each of [`CONTACT_LENGTHS_M`].
    cab_patched: Vec<Channel>,
    pk_patched: Vec<Vec<(f64, f64)>>,
}

impl Fluctuations {
    fn new(r: &BlockRuns) -> Result<Fluctuations, ReportError> {
        let BlockRuns {
            s,
            p,
            full,
            road,
            patched,
            ..
        } = r;
        let cab = Channel::of(full, "a_cab")?;
        let cab_road = Channel::of(road, "a_cab")?;
        let fs = cab.rate_hz;
        let arrivals: Vec<f64> = s.blocks.iter().map(|b| position(b) / p.speed).collect();
        // Each fluctuation: from just before its block reaches the front axle to just before the
        // next one does (the block-2 window runs to the end).
        let window = |k: usize| {
            let from = arrivals[k] - FLUCTUATION_LEAD_S;
            let to = arrivals
                .get(k + 1)
                .map_or(s.duration_s, |t| t - FLUCTUATION_LEAD_S);
            (from, to)
        };
        let peaks = |c: &Channel| -> Vec<(f64, f64)> {
            (0..arrivals.len())
                .map(|k| {
                    let (a, b) = window(k);
                    max_abs_in(&c.history, fs, a, b)
                })
                .collect()
        };
        let (pk, pk_road) = (peaks(&cab), peaks(&cab_road));
        let cab_patched = patched
            .iter()
            .map(|r| Channel::of(r, "a_cab"))
            .collect::<Result<Vec<_>, _>>()?;
        let pk_patched = cab_patched.iter().map(peaks).collect();
        Ok(Fluctuations {
            cab,
            cab_road,
            arrivals,
            pk,
            pk_road,
            cab_patched,
            pk_patched,
        })
    }
}

pub(super) fn block_sections(out: &mut Output) -> Result<(), ReportError> {
    let r = BlockRuns::new()?;
    table1(out, &r)?;
    let f = Fluctuations::new(&r)?;
    fig10_11(out, &r, &f);
    fig10_envelopment(out, &f);
    fig10_figure(out, &r, &f)?;
    fig12(out, &f);
    fig12_figure(out, &f);
    Ok(())
}

/// Table 1: the RMS at the four points.
fn table1(out: &mut Output, r: &BlockRuns) -> Result<(), ReportError> {
    let BlockRuns {
        s,
        p,
        full,
        road,
        wide,
        patched,
        ..
    } = r;
    out.heading("Table 1: RMS acceleration under the two-block test");
    out.text(&format!(
        "Preset `{PRESET_BLOCKS}` as it is (grade {}, {} km/h, engine and motors on at the paper's \
         only stated speeds), RMS of {}–{} s (the first {} s, the start-up from rest, left out; \
         the paper gives no window). Two rows more take the preset apart: the engine and motors \
         off (so the road and the blocks alone), and that with {} m block edges in place of {} m \
         (the parameter `block_edge`, because a tyre's contact patch envelopes a block's edge \
         that a point contact follows exactly, and the paper gives no block shape). The paper \
         prints the unit as m/s; m/s² is meant.",
        s.grade.name(),
        val(s.speed_kmh),
        val(s.settle_s()),
        val(s.duration_s),
        val(s.settle_s()),
        val(WIDE_BLOCK_EDGE_M),
        val(s.block_edge.unwrap_or(0.0)),
    ));
    let rms_of = |r: &RunResult, c: &str| channel(r, c).map(|c| c.rms);
    let mut rows = Vec::new();
    for (point, channel, test, simulated) in stated::TABLE_1 {
        rows.push([
            format!("{point} (`{channel}`)"),
            val(test),
            val(simulated),
            num(rms_of(full, channel)?),
            num(rms_of(road, channel)?),
            num(rms_of(wide, channel)?),
            num(rms_of(&patched[0], channel)?),
            num(rms_of(&patched[1], channel)?),
            verdict(rms_of(full, channel)?, simulated),
        ]);
    }
    out.table(
        &[
            "point",
            "paper test",
            "paper simulation",
            "ours",
            "ours, engine and motors off",
            &format!("ours, off, {} m edges", val(WIDE_BLOCK_EDGE_M)),
            &format!("ours, tyre contact {} m", val(CONTACT_LENGTHS_M[0])),
            &format!("ours, tyre contact {} m", val(CONTACT_LENGTHS_M[1])),
            "agree? (ours / paper simulation)",
        ],
        &rows,
    );
    let motor_tone_rms = rms_of(full, "a_motor_fl")?;
    let wheel_mass = p.M1;
    out.text(&format!(
        "Why not: (1) the motor point: a 15.6 kN force at 120 Hz on a {} kg wheel, far above \
         its hop mode, moves it with F/m = {} m/s² amplitude in any model ({} m/s² RMS); the \
         paper's simulated 0.7506 m/s² would need a force near {} N, or a wheel of {} t, so its \
         15.6 kN and its Table 1 cannot both hold (its test signal there was high-pass filtered to \
         remove the road, the paper says, so it is mostly that tone). (2) The other points: the \
         road and the blocks alone give {}× (cab) to {}× (rear frame) the paper's RMS. A {} m \
         block taken at {} m/s through a point contact, a {} N s/m front damper and a rear \
         bogie with no suspension is a hard jolt; {} m edges halve the rear frame's and the \
         wheel's RMS but lower the cab's by {} % only. Calibrated to the same random-road PSD \
         as the paper's simulation, ours cannot also give its block-test RMS, so the paper's \
         vehicle, block or RMS window (an RMS of a transient falls as 1/√T with the window T, \
         and the paper gives none) differs from what it states. Between the points, ours has \
         rear frame / cab {} (paper {}).",
        val(wheel_mass),
        val(p.motor_force / wheel_mass),
        num(motor_tone_rms),
        val(stated::TABLE_1[3].3 * std::f64::consts::SQRT_2 * wheel_mass),
        num_digits(
            p.motor_force / (stated::TABLE_1[3].3 * std::f64::consts::SQRT_2) / 1000.0,
            3
        ),
        num_digits(rms_of(road, "a_cab")? / stated::TABLE_1[0].3, 2),
        num_digits(rms_of(road, "a_rear_frame")? / stated::TABLE_1[2].3, 2),
        val(s.blocks[1].height),
        num_digits(p.speed, 3),
        val(p.C1),
        val(WIDE_BLOCK_EDGE_M),
        num_digits(
            100.0 * (1.0 - rms_of(wide, "a_cab")? / rms_of(road, "a_cab")?),
            2
        ),
        num_digits(rms_of(road, "a_rear_frame")? / rms_of(road, "a_cab")?, 3),
        num_digits(stated::TABLE_1[2].3 / stated::TABLE_1[0].3, 3),
    ));
    out.text(&format!(
        "The two columns before the last are the preset as it is with tyres that envelop the \
         road over a contact patch of {} m and {} m (`tyre_contact_length`: the road and the \
         blocks averaged over the patch, exactly; the range of agricultural tyres, not fitted \
         to the paper) in place of the point contact.",
        val(CONTACT_LENGTHS_M[0]),
        val(CONTACT_LENGTHS_M[1])
    ));
    out.text("Where the linear model stops being true in these runs (the paper does not say):");
    out.comparison(&[lift_off_row(&[
        ("as it is", full),
        ("engine and motors off", road),
        (&format!("off, {} m edges", val(WIDE_BLOCK_EDGE_M)), wide),
        (
            &format!("tyre contact {} m", val(CONTACT_LENGTHS_M[0])),
            &patched[0],
        ),
        (
            &format!("tyre contact {} m", val(CONTACT_LENGTHS_M[1])),
            &patched[1],
        ),
    ])?]);
    out.summary(
        "Table 1: RMS at four points, two blocks",
        "no",
        &format!(
            "cab {} against 0.2967 m/s² (blocks alone {}); left motor {} against 0.7506: the paper's 15.6 kN at 120 Hz cannot give 0.75 m/s² on a wheel",
            num(rms_of(full, "a_cab")?),
            num(rms_of(road, "a_cab")?),
            num(rms_of(full, "a_motor_fl")?)
        ),
    );
    Ok(())
}

/// Fig. 10 and 11: the two fluctuations' times and peaks.
fn fig10_11(out: &mut Output, r: &BlockRuns, f: &Fluctuations) {
    let BlockRuns { s, p, .. } = r;
    let Fluctuations {
        arrivals,
        pk,
        pk_road,
        ..
    } = f;
    out.heading("Fig. 10–12: the two-block test, cab acceleration and PSD");
    let sim = stated::FLUCTUATION_PEAKS_SIMULATED;
    let test = stated::FLUCTUATION_PEAKS_TEST;
    out.comparison(&[
        row(
            "first fluctuation: time, peak |a_cab|",
            &format!(
                "near {} s ({} s in the Chinese text); {} m/s² simulated, {} m/s² test",
                val(stated::FLUCTUATION_S.0),
                val(stated::FLUCTUATION_S_CHINESE.0),
                val(sim.0),
                val(test.0)
            ),
            &format!(
                "block 1 at the front axle at {} s; peak {} m/s² at {} s ({} m/s² without engine and motors)",
                num_digits(arrivals[0], 3),
                num(pk[0].0),
                num_digits(pk[0].1, 3),
                num(pk_road[0].0)
            ),
            &verdict(pk[0].0, sim.0),
            "the time is the preset's choice; the peak is the blocks' jolt (Table 1, why not (2))",
        ),
        row(
            "second fluctuation: time, peak |a_cab|",
            &format!(
                "near {} s ({} s); {} m/s² simulated, {} m/s² test",
                val(stated::FLUCTUATION_S.1),
                val(stated::FLUCTUATION_S_CHINESE.1),
                val(sim.1),
                val(test.1)
            ),
            &format!(
                "block 2 at the front axle at {} s; peak {} m/s² at {} s ({} m/s² without)",
                num_digits(arrivals[1], 3),
                num(pk[1].0),
                num_digits(pk[1].1, 3),
                num(pk_road[1].0)
            ),
            &verdict(pk[1].0, sim.1),
            &format!(
                "10 m at {} km/h is {} s after the first, not the paper's {} s (docs/model.md, departure 13): its times need {} m, or {} km/h",
                val(s.speed_kmh),
                num_digits(arrivals[1] - arrivals[0], 3),
                num_digits(stated::FLUCTUATION_S.1 - stated::FLUCTUATION_S.0, 3),
                num_digits(p.speed * (stated::FLUCTUATION_S.1 - stated::FLUCTUATION_S.0), 3),
                num_digits(3.6 * 10.0 / (stated::FLUCTUATION_S.1 - stated::FLUCTUATION_S.0), 3)
            ),
        ),
        row(
            "second / first peak",
            &format!(
                "{} simulated, {} test",
                num_digits(sim.1 / sim.0, 3),
                num_digits(test.1 / test.0, 3)
            ),
            &format!(
                "{} ({} without engine and motors)",
                num_digits(pk[1].0 / pk[0].0, 3),
                num_digits(pk_road[1].0 / pk_road[0].0, 3)
            ),
            &verdict(pk_road[1].0 / pk_road[0].0, sim.1 / sim.0),
            &format!(
                "a linear model scales with the block height: {} / {} = {}",
                val(s.blocks[1].height),
                val(s.blocks[0].height),
                num_digits(s.blocks[1].height / s.blocks[0].height, 3)
            ),
        ),
    ]);
    out.summary(
        "Fig. 10–11: block-test history",
        "partly",
        &format!(
            "two fluctuations whose peaks scale 1 : {} as the block heights (paper 1 : {}), but {}× the paper's peaks and 3.6 s apart, not the paper's 7.5 s (10 m at 10 km/h)",
            num_digits(pk_road[1].0 / pk_road[0].0, 3),
            num_digits(sim.1 / sim.0, 3),
            num_digits(pk[0].0 / sim.0, 2)
        ),
    );
}

/// Fig. 10 with tyres that envelop the road: the fluctuations' peaks beside the point
/// contact's, each run the preset as it is (nothing tuned).
fn fig10_envelopment(out: &mut Output, f: &Fluctuations) {
    let Fluctuations { pk, pk_patched, .. } = f;
    let sim = stated::FLUCTUATION_PEAKS_SIMULATED;
    out.text(&format!(
        "The same peaks with tyres that envelop the road over a contact patch of {} m and {} m \
         (`tyre_contact_length`, as in Table 1; the preset as it is otherwise, nothing fitted):",
        val(CONTACT_LENGTHS_M[0]),
        val(CONTACT_LENGTHS_M[1])
    ));
    let peak = |p: &(f64, f64)| format!("{} m/s² at {} s", num(p.0), num_digits(p.1, 3));
    let (a, b) = (&pk_patched[0], &pk_patched[1]);
    let mut rows = Vec::new();
    for (k, (name, paper)) in [("first fluctuation", sim.0), ("second fluctuation", sim.1)]
        .into_iter()
        .enumerate()
    {
        rows.push([
            format!("{name}: peak |a_cab|"),
            format!("{} m/s²", val(paper)),
            peak(&pk[k]),
            peak(&a[k]),
            peak(&b[k]),
            format!(
                "×{} and ×{}",
                num_digits(a[k].0 / paper, 3),
                num_digits(b[k].0 / paper, 3)
            ),
        ]);
    }
    rows.push([
        "second / first peak".to_string(),
        num_digits(sim.1 / sim.0, 3),
        num_digits(pk[1].0 / pk[0].0, 3),
        num_digits(a[1].0 / a[0].0, 3),
        num_digits(b[1].0 / b[0].0, 3),
        format!(
            "×{} and ×{}",
            num_digits(a[1].0 / a[0].0 / (sim.1 / sim.0), 3),
            num_digits(b[1].0 / b[0].0 / (sim.1 / sim.0), 3)
        ),
    ]);
    out.table(
        &[
            "quantity",
            "paper simulation",
            "ours, point contact",
            &format!("ours, tyre contact {} m", val(CONTACT_LENGTHS_M[0])),
            &format!("ours, tyre contact {} m", val(CONTACT_LENGTHS_M[1])),
            "ours enveloping / paper simulation",
        ],
        &rows,
    );
}

/// Fig. 10, ours: the cab history over the blocks, point contact and enveloping tyres, with
/// the paper's peaks and the lift-off bands of the runs drawn.
fn fig10_figure(out: &mut Output, r: &BlockRuns, f: &Fluctuations) -> Result<(), ReportError> {
    let s = &r.s;
    let Fluctuations {
        cab,
        cab_road,
        cab_patched,
        ..
    } = f;
    let sim = stated::FLUCTUATION_PEAKS_SIMULATED;
    let test = stated::FLUCTUATION_PEAKS_TEST;
    let drawn: Vec<&RunResult> = r.drawn_loads.iter().collect();
    let shades = lift_off_shades(&drawn, s.duration_s)?;
    let x_title = if shades.is_empty() {
        "time [s]"
    } else {
        "time [s] (red: a wheel off the ground in a run drawn)"
    };
    let mut chart = Chart::new(
        "Fig. 10, ours: cab acceleration over the two blocks",
        Axis::linear(x_title).range(0.0, s.duration_s),
        Axis::linear("a_cab [m/s²]"),
    )
    .series(Series::new(
        "engine and motors on",
        cab.history_points(s.duration_s),
    ))
    .series(Series::new(
        "road and blocks only",
        cab_road.history_points(s.duration_s),
    ));
    for (c, ell, dash) in [
        (&cab_patched[0], CONTACT_LENGTHS_M[0], Dash::Dashed),
        (&cab_patched[1], CONTACT_LENGTHS_M[1], Dash::Dotted),
    ] {
        chart = chart.series(
            Series::new(
                format!("tyre contact {} m (engine and motors on)", val(ell)),
                c.history_points(s.duration_s),
            )
            .dash(dash),
        );
    }
    for shade in shades {
        chart = chart.shade(shade);
    }
    for (x, y, label) in [
        (
            stated::FLUCTUATION_S.0,
            sim.0,
            "paper: 1.29 sim., 0.93 test",
        ),
        (
            stated::FLUCTUATION_S.1,
            sim.1,
            "paper: 2.06 sim., 1.41 test",
        ),
        (stated::FLUCTUATION_S.0, test.0, ""),
        (stated::FLUCTUATION_S.1, test.1, ""),
    ] {
        chart = chart.mark(Mark::Point {
            x,
            y,
            label: label.to_string(),
        });
    }
    out.figure(
        "fig10-block-cab.svg",
        "Fig. 10, ours: cab acceleration over the blocks",
        chart,
    );
    Ok(())
}

/// Fig. 12: the cab PSD's peaks and the paper's dB levels.
fn fig12(out: &mut Output, f: &Fluctuations) {
    let cab = &f.cab;
    let top = cab.local_peaks(stated::FIG12_BAND_HZ.0, stated::FIG12_BAND_HZ.1, 3);
    let listed: Vec<String> = top
        .iter()
        .map(|(f, d)| format!("{} at {} Hz", num(*d), hz(*f)))
        .collect();
    let df = cab.resolution_hz;
    let gap_db = stated::FIG12_SIMULATED.1 - stated::FIG12_TEST.1;
    let table_db = 20.0 * (stated::TABLE_1[0].3 / stated::TABLE_1[0].2).log10();
    out.comparison(&[
        row(
            "cab PSD peak frequency",
            &format!(
                "{} Hz test, {} Hz simulated",
                hz(stated::FIG12_TEST.0),
                hz(stated::FIG12_SIMULATED.0)
            ),
            &format!(
                "highest in {}–{} Hz: {} (Welch, {} Hz bins)",
                val(stated::FIG12_BAND_HZ.0),
                val(stated::FIG12_BAND_HZ.1),
                listed.join("; "),
                num(df)
            ),
            &verdict(cab.ride_max.0, stated::FIG12_SIMULATED.0),
            "a block excites every mode; ours puts the most cab power in mode 4 (3.86 Hz, pitch with bounce: the rear rides on the bogie's tyres with no suspension), the next in mode 1 (1.52 Hz, bounce with pitch), which the random road excites most",
        ),
        row(
            "peak level",
            &format!(
                "{} dB test, {} dB simulated",
                val(stated::FIG12_TEST.1),
                val(stated::FIG12_SIMULATED.1)
            ),
            &format!(
                "{} (m/s²)²/Hz = {} dB re 1 (m/s²)²/Hz = {} dB re (1e-6 m/s²)²/Hz",
                num(cab.ride_max.1),
                num(10.0 * cab.ride_max.1.log10()),
                num(10.0 * (cab.ride_max.1 / 1e-12).log10())
            ),
            "no reference fits",
            &format!(
                "the paper's two levels differ by {} dB (×{} in PSD) while its Table 1 cab RMS differ by {} dB; and no standard reference makes 40–46 dB a PSD of a 0.3 m/s² RMS signal (below)",
                num_digits(gap_db, 3),
                num_digits(10f64.powf(gap_db / 10.0), 3),
                num_digits(table_db, 2)
            ),
        ),
    ]);
    let mut db_rows = Vec::new();
    let band_width = stated::FIG12_BAND_HZ.1 - stated::FIG12_BAND_HZ.0;
    for (a0, name) in DB_REFERENCES {
        let level = |db: f64| a0 * a0 * 10f64.powf(db / 10.0);
        db_rows.push([
            name.to_string(),
            num(level(stated::FIG12_TEST.1)),
            num(level(stated::FIG12_SIMULATED.1)),
            num((level(stated::FIG12_TEST.1) * band_width).sqrt()),
        ]);
    }
    out.text(&format!(
        "The paper's Fig. 12 levels read as PSDs under each reference, and the RMS a flat \
         PSD at the test level over its whole 1–5 Hz band would have (Table 1: {} m/s²):",
        val(stated::TABLE_1[0].2)
    ));
    out.table(
        &[
            "reference",
            "40.26 dB test, (m/s²)²/Hz",
            "46.1 dB simulated, (m/s²)²/Hz",
            "RMS of 1–5 Hz at the test level, m/s²",
        ],
        &db_rows,
    );
    out.summary(
        "Fig. 12: block-test cab PSD",
        "partly",
        &format!(
            "a body peak at {} Hz (paper 1.75 measured, 1.98 simulated) but the highest at {} Hz; the paper's dB levels fit no reference",
            top.iter()
                .find(|(f, _)| *f < 3.0)
                .map_or("n/a".to_string(), |(f, _)| hz(*f)),
            hz(cab.ride_max.0)
        ),
    );
}

/// Fig. 12, ours: the cab PSD of the block test.
fn fig12_figure(out: &mut Output, f: &Fluctuations) {
    let Fluctuations { cab, cab_road, .. } = f;
    let mut chart = Chart::new(
        "Fig. 12, ours: cab PSD of the two-block test (Welch)",
        Axis::linear("frequency [Hz]").range(0.0, 10.0),
        Axis::linear("PSD of a_cab [(m/s²)²/Hz]"),
    )
    .series(Series::new(
        "engine and motors on",
        cab.psd_points(0.0, 10.0),
    ))
    .series(Series::new("road and blocks only", cab_road.psd_points(0.0, 10.0)).dash(Dash::Dashed));
    for (f, label) in [
        (stated::FIG12_TEST.0, "paper test 1.75 Hz"),
        (stated::FIG12_SIMULATED.0, "paper sim. 1.98 Hz"),
    ] {
        chart = chart.mark(Mark::Vertical {
            x: f,
            label: label.to_string(),
        });
    }
    out.figure(
        "fig12-block-cab-psd.svg",
        "Fig. 12, ours: cab PSD of the block test",
        chart,
    );
}
