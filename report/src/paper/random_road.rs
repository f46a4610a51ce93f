//! Fig. 4, 5 and 7–9: the grade-D road at 30 km/h, with and without the engine and motors.

use super::format::*;
use super::runs::*;
use super::{stated, Output};
use super::{HISTORY_SHOWN_S, PRESET_COMPARE, PRESET_ROAD};
use crate::chart::{Axis, Chart, Dash, Mark, Series, Shade};
use crate::ReportError;
use agrivib_scenarios::{Method, PsdSettings, Scenario};

/// The runs of Fig. 4–9 and what the sections read of them.
struct Runs {
    /// The compare preset, cut to `a_cab` with its history kept.
    s: Scenario,
    coupled: Channel,
    road_only: Channel,
    /// The exact PSD: the road preset by the spectral method.
    exact: Channel,
    /// (frequency, amplitude, power) of the engine's and the motors' tones at the cab, exact.
    engine: (f64, f64, f64),
    motor: (f64, f64, f64),
    exact_ride_rms: f64,
    /// Resolution and segment count of the Welch estimates.
    df: f64,
    segments: f64,
    /// The lift-off row of both sides.
    lift_off: [String; 5],
    /// Where a wheel is off the ground in the first [`HISTORY_SHOWN_S`] of each side.
    coupled_shades: Vec<Shade>,
    road_only_shades: Vec<Shade>,
}

impl Runs {
    fn new() -> Result<Runs, ReportError> {
        let compare_s = preset(PRESET_COMPARE, |s| {
            s.outputs = vec!["a_cab".into()];
            s.time_series = full_series();
        })?;
        let compare = run_compare(PRESET_COMPARE, &compare_s)?;
        // Fig. 4's lift-off bands: the first HISTORY_SHOWN_S of the same two runs (the road
        // does not depend on the duration), every sample of the total tyre loads, the start-up
        // included.
        let start_s = preset(PRESET_COMPARE, |s| {
            s.outputs = TYRE_TOTAL_OUTPUTS.map(String::from).to_vec();
            s.time_series = full_series();
            s.duration_s = HISTORY_SHOWN_S;
            s.settle_s = Some(0.0);
        })?;
        let start = run_compare(PRESET_COMPARE, &start_s)?;
        let coupled = Channel::of(&compare.coupled, "a_cab")?;
        let road_only = Channel::of(&compare.road_only, "a_cab")?;
        let spectral_s = preset(PRESET_ROAD, |s| {
            s.method = Method::Spectral;
            s.time_series = None;
            s.outputs = vec!["a_cab".into()];
        })?;
        let spectral = run_one(PRESET_ROAD, &spectral_s)?;
        let exact = Channel::of(&spectral, "a_cab")?;
        let (f_engine, engine_amplitude, engine_power) = tone(&spectral, "a_cab", "engine")?;
        let (f_motor, motor_amplitude, motor_power) = tone(&spectral, "a_cab", "motors")?;
        let exact_ride_rms = channel(&spectral, "a_cab")?
            .ride_band
            .rms
            .ok_or_else(|| ReportError::missing("the exact PSD has no ride-band RMS"))?;
        let df = coupled.resolution_hz;
        let segments = match channel(&compare.coupled, "a_cab")?.psd.settings {
            PsdSettings::Welch { segments, .. } => segments as f64,
            PsdSettings::Spectral { .. } => {
                return Err(ReportError::missing(
                    "the compare's PSD is no Welch estimate",
                ))
            }
        };
        let lift_off = lift_off_row(&[
            ("with engine and motors", &compare.coupled),
            ("road only", &compare.road_only),
        ])?;
        Ok(Runs {
            lift_off,
            coupled_shades: lift_off_shades(&[&start.coupled], HISTORY_SHOWN_S)?,
            road_only_shades: lift_off_shades(&[&start.road_only], HISTORY_SHOWN_S)?,
            s: compare_s,
            coupled,
            road_only,
            exact,
            engine: (f_engine, engine_amplitude, engine_power),
            motor: (f_motor, motor_amplitude, motor_power),
            exact_ride_rms,
            df,
            segments,
        })
    }
}

pub(super) fn random_road_sections(out: &mut Output) -> Result<(), ReportError> {
    let r = Runs::new()?;
    fig4(out, &r);
    fig4_figures(out, &r);
    fig5(out, &r);
    fig5_figures(out, &r);
    fig7_8(out, &r);
    fig9(out, &r);
    Ok(())
}

/// Fig. 4: the start-up and steady maxima of the cab acceleration, with and without.
fn fig4(out: &mut Output, r: &Runs) {
    let compare_s = &r.s;
    let coupled = &r.coupled;
    let road_only = &r.road_only;
    let exact = &r.exact;
    let (f_engine, ..) = r.engine;
    let (f_motor, motor_amplitude, _) = r.motor;
    let exact_ride_rms = r.exact_ride_rms;
    let df = r.df;
    let segments = r.segments;
    let fs = coupled.rate_hz;
    let startup = |c: &Channel| max_abs_in(&c.history, fs, 0.0, stated::STARTUP_END_S);
    let early_steady =
        |c: &Channel| max_abs_in(&c.history, fs, stated::STARTUP_END_S, HISTORY_SHOWN_S);
    let (startup_c, startup_r) = (startup(coupled), startup(road_only));
    let (early_c, early_r) = (early_steady(coupled), early_steady(road_only));
    let crest_r = road_only.max_abs / road_only.rms;
    // What the paper's own PSD implies: our exact ride-band RMS scaled to its 0.6 maximum.
    let paper_psd_rms = exact_ride_rms * (stated::PSD_MAX_ROAD_ONLY / exact.ride_max.1).sqrt();

    out.heading("Fig. 4 and 5: cab acceleration from rest, with and without the engine and motors");
    out.text(&format!(
        "Preset `{PRESET_COMPARE}` (outputs cut to `a_cab`, history kept at {} Hz): grade {}, \
         {} km/h, seed {}, {} s from rest at {} Hz, statistics after {} s; the same road with the \
         engine ({} rpm, {} N, {} Hz) and the six motors ({} rpm, {} N each, in phase, {} Hz) and \
         without. The Welch PSD averages {} segments of {} s ({} Hz resolution). The exact PSD \
         is preset `{PRESET_ROAD}` with `method: spectral`.",
        val(fs),
        compare_s.grade.name(),
        val(compare_s.speed_kmh),
        compare_s.seed,
        val(compare_s.duration_s),
        val(compare_s.sample_rate_hz),
        val(compare_s.settle_s()),
        val(compare_s.engine.speed_rpm),
        val(compare_s.engine.force),
        val(f_engine),
        val(compare_s.motors.speed_rpm),
        val(compare_s.motors.force),
        val(f_motor),
        segments,
        val(1.0 / df),
        num(df),
    ));
    out.comparison(&[
        row(
            "start-up maximum |a_cab|, first 1 s",
            &format!("{} m/s² with engine and motors", val(stated::STARTUP_MAX)),
            &format!(
                "{} m/s² at {} s with; {} m/s² at {} s without",
                num(startup_c.0),
                num_digits(startup_c.1, 3),
                num(startup_r.0),
                num_digits(startup_r.1, 3)
            ),
            &verdict(startup_c.0, stated::STARTUP_MAX),
            "from rest the tyres meet the road's height at t = 0 at once (the spec's Y = 0 whatever the road): a step of the road under all six wheels, plus the forces switched on at full amplitude",
        ),
        row(
            "steady maximum |a_cab|, with engine and motors",
            &format!("{} m/s²", val(stated::STEADY_MAX_COUPLED)),
            &format!(
                "{} m/s² in 1–10 s; {} m/s² in {}–{} s (RMS {})",
                num(early_c.0),
                num(coupled.max_abs),
                val(compare_s.settle_s()),
                val(compare_s.duration_s),
                num(coupled.rms)
            ),
            &verdict(early_c.0, stated::STEADY_MAX_COUPLED),
            &format!(
                "the 120 Hz motor tone alone has {} m/s² amplitude at the cab (exact), more than the paper's whole maximum",
                num(motor_amplitude)
            ),
        ),
        row(
            "steady maximum |a_cab|, road only",
            &format!("{} m/s²", val(stated::STEADY_MAX_ROAD_ONLY)),
            &format!(
                "{} m/s² in 1–10 s; {} m/s² in {}–{} s (RMS {}, crest factor {})",
                num(early_r.0),
                num(road_only.max_abs),
                val(compare_s.settle_s()),
                val(compare_s.duration_s),
                num(road_only.rms),
                num_digits(crest_r, 3)
            ),
            &verdict(early_r.0, stated::STEADY_MAX_ROAD_ONLY),
            &format!(
                "the paper is inconsistent here: its own PSD maximum of 0.6 with our PSD's shape means a ride-band RMS of {} m/s², and with our crest factor a maximum of {} m/s², not 0.4",
                num_digits(paper_psd_rms, 3),
                num_digits(paper_psd_rms * crest_r, 3)
            ),
        ),
        r.lift_off.clone(),
    ]);
    out.summary(
        "Fig. 4: cab acceleration from rest",
        "no",
        &format!(
            "ours: start-up {} m/s², steady maxima {} (with) and {} m/s² (without) in 1–10 s, against 2.5, 0.5, 0.4: the paper's maxima are inconsistent with its PSD, and our in-phase 120 Hz motors add {} m/s² amplitude",
            num_digits(startup_c.0, 3),
            num_digits(early_c.0, 3),
            num_digits(early_r.0, 3),
            num_digits(motor_amplitude, 3)
        ),
    );
}

/// Fig. 4(a), (b): the cab histories from rest.
fn fig4_figures(out: &mut Output, r: &Runs) {
    let coupled = &r.coupled;
    let road_only = &r.road_only;
    let history_chart = |title: &str, c: &Channel, marks: Vec<Mark>, shades: &[Shade]| {
        let x_title = if shades.is_empty() {
            "time [s]"
        } else {
            "time [s] (red: a wheel off the ground)"
        };
        let mut chart = Chart::new(title, Axis::linear(x_title), Axis::linear("a_cab [m/s²]"))
            .series(Series::new("", c.history_points(HISTORY_SHOWN_S)));
        for m in marks {
            chart = chart.mark(m);
        }
        for shade in shades {
            chart = chart.shade(shade.clone());
        }
        chart
    };
    let level = |y: f64, label: &str| Mark::Horizontal {
        y,
        label: label.to_string(),
    };
    out.figure(
        "fig04a-cab-coupled.svg",
        "Fig. 4(a), ours: cab acceleration with the engine and motors",
        history_chart(
            "Fig. 4(a), ours: cab acceleration from rest, engine and motors on",
            coupled,
            vec![
                level(stated::STARTUP_MAX, "paper: start-up maximum 2.5"),
                level(stated::STEADY_MAX_COUPLED, "paper: steady maximum 0.5"),
                level(-stated::STEADY_MAX_COUPLED, ""),
            ],
            &r.coupled_shades,
        ),
    );
    out.figure(
        "fig04b-cab-road-only.svg",
        "Fig. 4(b), ours: cab acceleration without the engine and motors",
        history_chart(
            "Fig. 4(b), ours: cab acceleration from rest, road only",
            road_only,
            vec![
                level(stated::STEADY_MAX_ROAD_ONLY, "paper: steady maximum 0.4"),
                level(-stated::STEADY_MAX_ROAD_ONLY, ""),
            ],
            &r.road_only_shades,
        ),
    );
    out.text(&if r.coupled_shades.is_empty() && r.road_only_shades.is_empty() {
        format!(
            "No wheel leaves the ground in the {} s shown (the start-up included), so no band is shaded.",
            val(HISTORY_SHOWN_S)
        )
    } else {
        format!(
            "Shaded red: where a wheel is off the ground (a total tyre load F_static + F_tyre below zero), in the {} s shown, the start-up from rest included (which the lift-off row leaves out).",
            val(HISTORY_SHOWN_S)
        )
    });
}

/// Fig. 5: the cab PSD maxima and the tones.
fn fig5(out: &mut Output, r: &Runs) {
    let compare_s = &r.s;
    let coupled = &r.coupled;
    let road_only = &r.road_only;
    let exact = &r.exact;
    let (f_engine, engine_amplitude, engine_power) = r.engine;
    let (f_motor, motor_amplitude, motor_power) = r.motor;
    let df = r.df;
    let segments = r.segments;
    let ratio_ride = coupled.ride_max.1 / road_only.ride_max.1;
    out.comparison(&[
        row(
            "PSD maximum (0.5–20 Hz), with engine and motors",
            &format!("{} near 2 Hz", val(stated::PSD_MAX_COUPLED)),
            &format!(
                "{} at {} Hz (Welch); exact {} at {} Hz",
                num(coupled.ride_max.1),
                hz(coupled.ride_max.0),
                num(exact.ride_max.1),
                hz(exact.ride_max.0)
            ),
            &verdict(exact.ride_max.1, stated::PSD_MAX_COUPLED),
            "the tones add nothing near 2 Hz (two rows down), so ours is the road-only maximum, calibrated to the paper's 0.6",
        ),
        row(
            "PSD maximum (0.5–20 Hz), road only",
            &format!("{} near 2 Hz", val(stated::PSD_MAX_ROAD_ONLY)),
            &format!(
                "{} at {} Hz (Welch); exact {} at {} Hz",
                num(road_only.ride_max.1),
                hz(road_only.ride_max.0),
                num(exact.ride_max.1),
                hz(exact.ride_max.0)
            ),
            &verdict(exact.ride_max.1, stated::PSD_MAX_ROAD_ONLY),
            &format!(
                "calibrated (docs/model.md); the Welch estimate of one {} s record is {} the exact value (a {}-segment average scatters by about ±{} %)",
                val(compare_s.duration_s - compare_s.settle_s()),
                ratio(road_only.ride_max.1, exact.ride_max.1),
                segments,
                num_digits(100.0 / segments.sqrt(), 2)
            ),
        ),
        row(
            "coupled / road-only PSD maximum",
            &num_digits(stated::PSD_MAX_COUPLED / stated::PSD_MAX_ROAD_ONLY, 3),
            &num_digits(ratio_ride, 4),
            &verdict(ratio_ride, stated::PSD_MAX_COUPLED / stated::PSD_MAX_ROAD_ONLY),
            "the model is linear: sinusoidal forces at 37.5 and 120 Hz add power at 37.5 and 120 Hz only, so the PSD near 2 Hz is the road's with or without them; the paper's rise needs a coupling its equations (8)–(19) do not have",
        ),
        row(
            "spike at the engine frequency",
            "\"obvious\" at 37.5 Hz",
            &format!(
                "{} at {} Hz ({} Hz bins); tone amplitude {} m/s², power {} (m/s²)²",
                num(coupled.density_at(f_engine)),
                hz(f_engine),
                num(df),
                num(engine_amplitude),
                num(engine_power)
            ),
            "yes",
            "eq. 1 with the paper's 1500 rpm gives 37.5 Hz only for λZ/τ = 1.5 (six cylinders, not the text's four: docs/model.md, departure 10)",
        ),
        row(
            "spike at the motor frequency",
            "\"obvious\" at 120 Hz",
            &format!(
                "{} at {} Hz; tone amplitude {} m/s², power {} (m/s²)²",
                num(coupled.density_at(f_motor)),
                hz(f_motor),
                num(motor_amplitude),
                num(motor_power)
            ),
            "yes",
            "eq. 4: 2 × 1200 rpm × 3 pole pairs / 60; the six forces are in phase (docs/model.md: the upper bound of their effect)",
        ),
    ]);
    out.summary(
        "Fig. 5: cab PSD with and without the engine and motors",
        if agrees(exact.ride_max.1, stated::PSD_MAX_ROAD_ONLY) {
            "partly"
        } else {
            "no"
        },
        &format!(
            "road-only maximum {} at {} Hz (exact; paper 0.6 near 2 Hz, calibrated); with the engine and motors ×{} (paper ×1.42: impossible in a linear model); spikes at 37.5 and 120 Hz as in the paper",
            num_digits(exact.ride_max.1, 3),
            hz(exact.ride_max.0),
            num_digits(ratio_ride, 3)
        ),
    );
}

/// Fig. 5's figures: the cab PSD to 150 Hz and over the body modes.
fn fig5_figures(out: &mut Output, r: &Runs) {
    let coupled = &r.coupled;
    let road_only = &r.road_only;
    let exact = &r.exact;
    let paper_points = |coupled_label: &str, road_label: &str| {
        vec![
            Mark::Point {
                x: stated::MEASURED_PEAK.0,
                y: stated::PSD_MAX_COUPLED,
                label: coupled_label.to_string(),
            },
            Mark::Point {
                x: stated::MEASURED_PEAK.0,
                y: stated::PSD_MAX_ROAD_ONLY,
                label: road_label.to_string(),
            },
        ]
    };
    let mut chart = Chart::new(
        "Fig. 5, ours: cab PSD, 0–150 Hz (Welch)",
        Axis::linear("frequency [Hz]").range(0.0, 150.0),
        Axis::linear("PSD of a_cab [(m/s²)²/Hz]"),
    )
    .series(Series::new(
        "engine and motors on",
        coupled.psd_points(0.0, 150.0),
    ))
    .series(Series::new("road only", road_only.psd_points(0.0, 150.0)).dash(Dash::Dashed));
    for m in paper_points("paper (a): 0.85", "paper (b): 0.6") {
        chart = chart.mark(m);
    }
    out.figure(
        "fig05-cab-psd.svg",
        "Fig. 5, ours: cab PSD to 150 Hz",
        chart,
    );
    let mut chart = Chart::new(
        "Fig. 5, ours: cab PSD, body modes (Welch and exact)",
        Axis::linear("frequency [Hz]").range(0.0, 10.0),
        Axis::linear("PSD of a_cab [(m/s²)²/Hz]"),
    )
    .series(Series::new(
        "engine and motors on, Welch",
        coupled.psd_points(0.0, 10.0),
    ))
    .series(Series::new("road only, Welch", road_only.psd_points(0.0, 10.0)).dash(Dash::Dashed))
    .series(
        Series::new("exact (spectral method)", exact.psd_points(0.0, 10.0))
            .colour("#000000")
            .dash(Dash::Dotted),
    );
    for m in paper_points("paper (a): 0.85", "paper (b): 0.6") {
        chart = chart.mark(m);
    }
    out.figure(
        "fig05-cab-psd-body.svg",
        "Fig. 5, ours: cab PSD 0–10 Hz",
        chart,
    );
    out.text(&format!(
        "Ours reproduces the shape: a body peak near {} Hz and spikes at exactly 37.5 and 120 Hz. \
         It does not reproduce the amplitudes: the paper's steady maxima (0.4–0.5 m/s²) are \
         too small for its own PSD, and its rise of the 2 Hz maximum from 0.6 to 0.85 with the \
         engine and motors is impossible in a linear model driven by tones far above 2 Hz.",
        hz(exact.ride_max.0)
    ));
}

/// Fig. 7 and 8: the measured cab PSD against the coupled run.
fn fig7_8(out: &mut Output, r: &Runs) {
    let coupled = &r.coupled;
    let road_only = &r.road_only;
    let exact = &r.exact;
    let (f_engine, _, engine_power) = r.engine;
    let (f_motor, _, motor_power) = r.motor;
    let df = r.df;
    let total = coupled.rms * coupled.rms;
    let band = coupled.band(stated::MEASURED_BAND_HZ.0, stated::MEASURED_BAND_HZ.1);
    let band_road = road_only.band(stated::MEASURED_BAND_HZ.0, stated::MEASURED_BAND_HZ.1);
    let enbw = 1.5 * df;
    out.heading("Fig. 7–9: the measured cab PSD against the coupled model");
    out.text(
        "The paper measured the cab on a grade-D gravel road at 30 km/h (sensors at 2560 Hz, \
         three runs averaged); Fig. 7 is the history, Fig. 8 the PSD, Fig. 9 the PSD cut at \
         0.2 (m/s²)²/Hz. Ours is the coupled run above. A tone's PSD height depends on the \
         resolution (for a Hann window, height = power / (1.5 Δf)); the paper gives no \
         resolution, so the tone rows compare powers where they can.",
    );
    let spike_power = |d: f64| d * enbw;
    out.comparison(&[
        row(
            "measured peak",
            &format!("{} at {} Hz", val(stated::MEASURED_PEAK.1), hz(stated::MEASURED_PEAK.0)),
            &format!(
                "{} at {} Hz (Welch); exact {} at {} Hz",
                num(coupled.ride_max.1),
                hz(coupled.ride_max.0),
                num(exact.ride_max.1),
                hz(exact.ride_max.0)
            ),
            &verdict(exact.ride_max.1, stated::MEASURED_PEAK.1),
            "the measured 0.85 equals the paper's coupled simulation; ours equals its road-only one, which the tones cannot raise (Fig. 5)",
        ),
        row(
            "spike near 37 Hz",
            &val(stated::MEASURED_ENGINE_SPIKE.1),
            &format!(
                "{} at {} Hz, a tone of power {} (m/s²)²; a 0.09 spike at our resolution would be {}",
                num(coupled.density_at(f_engine)),
                hz(f_engine),
                num(engine_power),
                num(spike_power(stated::MEASURED_ENGINE_SPIKE.1))
            ),
            &format!(
                "frequency yes; height {} at our resolution",
                ratio(coupled.density_at(f_engine), stated::MEASURED_ENGINE_SPIKE.1)
            ),
            "a spike's height scales with 1/Δf and the paper gives no Δf, so only the order of magnitude compares",
        ),
        row(
            "spike near 120 Hz",
            &val(stated::MEASURED_MOTOR_SPIKE.1),
            &format!(
                "{} at {} Hz, a tone of power {} (m/s²)²; a 0.06 spike at our resolution would be {}",
                num(coupled.density_at(f_motor)),
                hz(f_motor),
                num(motor_power),
                num(spike_power(stated::MEASURED_MOTOR_SPIKE.1))
            ),
            &format!(
                "frequency yes; height {} at our resolution",
                ratio(coupled.density_at(f_motor), stated::MEASURED_MOTOR_SPIKE.1)
            ),
            &format!(
                "measured, the engine spike is the larger; ours, the motors' is {} times the engine's in power: six in-phase 15.6 kN forces, four of them on the rear bogie, which has no suspension between the beams and the frame",
                num_digits(motor_power / engine_power, 3)
            ),
        ),
        row(
            "power in 1–20 Hz",
            "\"mainly\"",
            &format!(
                "{} % of the variance (road only: {} %)",
                num_digits(100.0 * band / total, 3),
                num_digits(100.0 * band_road / (road_only.rms * road_only.rms), 3)
            ),
            if band / total > 0.5 { "yes" } else { "no" },
            "the rest is the 120 Hz tone",
        ),
    ]);
    out.summary(
        "Fig. 7–9: measured cab PSD",
        "partly",
        &format!(
            "peak frequency {} Hz against 2 Hz, most power below 20 Hz, spikes at 37.5 and 120 Hz; our 120 Hz spike is far larger than the measured one (in-phase motors)",
            hz(exact.ride_max.0)
        ),
    );
}

/// Fig. 9: the coupled cab PSD cut at 0.2 (m/s²)²/Hz.
fn fig9(out: &mut Output, r: &Runs) {
    let coupled = &r.coupled;
    let (f_motor, ..) = r.motor;
    let mut chart = Chart::new(
        format!(
            "Fig. 9, ours: coupled cab PSD cut at 0.2 (ours at 120 Hz: {})",
            num_digits(coupled.density_at(f_motor), 3)
        ),
        Axis::linear("frequency [Hz]").range(0.0, 150.0),
        Axis::linear("PSD of a_cab [(m/s²)²/Hz]").range(0.0, 0.2),
    )
    .series(Series::new(
        "engine and motors on, Welch",
        coupled.psd_points(0.0, 150.0),
    ));
    for (f, d, label) in [
        (
            stated::MEASURED_ENGINE_SPIKE.0,
            stated::MEASURED_ENGINE_SPIKE.1,
            "measured: 0.09 near 37 Hz",
        ),
        (
            stated::MEASURED_MOTOR_SPIKE.0,
            stated::MEASURED_MOTOR_SPIKE.1,
            "measured: 0.06 near 120 Hz",
        ),
    ] {
        chart = chart.mark(Mark::Point {
            x: f,
            y: d,
            label: label.to_string(),
        });
    }
    out.figure(
        "fig09-cab-psd-cut.svg",
        "Fig. 9, ours: coupled cab PSD cut at 0.2",
        chart,
    );
}
