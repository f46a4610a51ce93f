//! How the cab PSD peak moves with the front spring and the tyres (spectral method).

use super::format::*;
use super::runs::*;
use super::{stated, Output};
use super::{PRESET_ROAD, RIDE_BAND_HZ};
use crate::chart::{Axis, Chart, Mark, Series};
use crate::ReportError;
use agrivib_model::response::road_response_psd;
use agrivib_model::road::{grade_gq_n0, road_psd};
use agrivib_model::{output_index, Parameters, StateSpace};
use agrivib_scenarios::Scenario;
use std::fmt::Write as _;

/// The sweep: front spring K1 = K2 (N/m) and tyre stiffness K7..K12 (N/m), around the defaults.
const SWEEP_FRONT_SPRING: [f64; 5] = [200e3, 300e3, 400e3, 600e3, 800e3];
const SWEEP_TYRE: [f64; 5] = [0.5e6, 0.75e6, 1.0e6, 1.5e6, 2.0e6];
/// The body (bounce with pitch) peak of the sweep is the highest local maximum here, Hz.
const BODY_BAND_HZ: (f64, f64) = (0.5, 3.0);
/// Frequency grid of the sweep's exact PSD, Hz: 0.01 Hz steps over the body modes.
const SWEEP_GRID_HZ: (f64, f64, f64) = (0.2, 8.0, 0.01);
/// The sweep's results: the cab's exact PSD for each pair of stiffnesses.
struct Sweep {
    s: Scenario,
    base: Parameters,
    grid: Vec<f64>,
    /// Rows of the table: the front spring, then a cell per tyre stiffness.
    table: Vec<Vec<String>>,
    /// (front spring kN/m, body peak Hz) per tyre stiffness.
    by_tyre: Vec<Vec<(f64, f64)>>,
    /// The PSD for each front spring at the default tyres, and for each tyre at the default
    /// front spring.
    by_front: Vec<(f64, Vec<f64>)>,
    by_tyre_curves: Vec<(f64, Vec<f64>)>,
    /// The pairs whose body peak lies in the paper's 1.75–1.98 Hz.
    fitting: Vec<String>,
    body_range: (f64, f64),
    level_span: (f64, f64),
}

impl Sweep {
    fn new() -> Result<Sweep, ReportError> {
        let s = preset_as_is(PRESET_ROAD)?;
        let base = s.model_parameters();
        let cab = output_index("a_cab").ok_or_else(|| ReportError::missing("no a_cab output"))?;
        let (lo, hi, step) = SWEEP_GRID_HZ;
        let grid: Vec<f64> = (0..=((hi - lo) / step).round() as usize)
            .map(|k| lo + k as f64 * step)
            .collect();
        let gq = grade_gq_n0(base.road_grade);
        let cab_psd = |front: f64, tyre: f64| -> Result<Vec<f64>, ReportError> {
            let mut p = base;
            for (name, value) in [("K1", front), ("K2", front)] {
                p.set(name, value)?;
            }
            for i in 7..=12 {
                p.set(&format!("K{i}"), tyre)?;
            }
            let space = StateSpace::new(&p)?;
            let psd = road_response_psd(
                &space,
                |n| road_psd(gq, n, p.road_n_min, p.road_n_max),
                &grid,
            );
            Ok(psd.row(cab).iter().copied().collect())
        };
        // The highest local maximum in [a, b] Hz: (frequency, density).
        let peak_in = |d: &[f64], a: f64, b: f64| -> (f64, f64) {
            (1..d.len() - 1)
                .filter(|&k| grid[k] >= a && grid[k] <= b && d[k] > d[k - 1] && d[k] >= d[k + 1])
                .fold((f64::NAN, 0.0), |best, k| {
                    if d[k] > best.1 {
                        (grid[k], d[k])
                    } else {
                        best
                    }
                })
        };
        let mut table = Vec::new();
        let mut by_tyre: Vec<Vec<(f64, f64)>> = vec![Vec::new(); SWEEP_TYRE.len()];
        let (mut by_front, mut by_tyre_curves) = (Vec::new(), Vec::new());
        let mut fitting = Vec::new();
        let mut body_range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut level_span = (f64::INFINITY, f64::NEG_INFINITY);
        for &front in &SWEEP_FRONT_SPRING {
            let mut cells = vec![format!("{} kN/m", val(front / 1e3))];
            for (t, &tyre) in SWEEP_TYRE.iter().enumerate() {
                let d = cab_psd(front, tyre)?;
                let body = peak_in(&d, BODY_BAND_HZ.0, BODY_BAND_HZ.1);
                let highest = peak_in(&d, RIDE_BAND_HZ.0, hi);
                let mut cell = format!("{} Hz ({})", hz(body.0), num_digits(body.1, 3));
                if highest.0 != body.0 {
                    let _ = write!(
                        cell,
                        "; highest {} Hz ({})",
                        hz(highest.0),
                        num_digits(highest.1, 3)
                    );
                }
                cells.push(cell);
                by_tyre[t].push((front / 1e3, body.0));
                body_range = (body_range.0.min(body.0), body_range.1.max(body.0));
                if (stated::FIG12_TEST.0..=stated::FIG12_SIMULATED.0).contains(&body.0) {
                    fitting.push(format!(
                        "{} kN/m with {} MN/m",
                        val(front / 1e3),
                        val(tyre / 1e6)
                    ));
                }
                if tyre == base.K7 {
                    level_span = (level_span.0.min(body.1), level_span.1.max(body.1));
                    by_front.push((front, d.clone()));
                }
                if front == base.K1 {
                    by_tyre_curves.push((tyre, d));
                }
            }
            table.push(cells);
        }
        Ok(Sweep {
            s,
            base,
            grid,
            table,
            by_tyre,
            by_front,
            by_tyre_curves,
            fitting,
            body_range,
            level_span,
        })
    }
}

pub(super) fn sweep_section(out: &mut Output) -> Result<(), ReportError> {
    let w = Sweep::new()?;
    sweep_table(out, &w);
    sweep_figures(out, &w);
    sweep_text(out, &w);
    Ok(())
}

/// The table of body peaks.
fn sweep_table(out: &mut Output, w: &Sweep) {
    let &Sweep {
        ref s,
        base,
        ref table,
        ..
    } = w;
    let (lo, hi, step) = SWEEP_GRID_HZ;
    out.heading("How the cab PSD peak moves with the front spring and the tyres");
    out.text(&format!(
        "Since the paper gives no parameters, this shows how far its peak frequencies pin them \
         down. Exact cab PSD (spectral method, preset `{PRESET_ROAD}`: grade {}, {} km/h) on \
         {} Hz steps from {} to {} Hz; the front spring K1 = K2 and all six tyre stiffnesses \
         K7–K12 are varied around the defaults ({} kN/m, {} MN/m), everything else as default. \
         Each cell: the body peak (the highest local maximum in {}–{} Hz, bounce with pitch) \
         and its density, (m/s²)²/Hz, and the highest peak of all where it lies elsewhere.",
        s.grade.name(),
        val(s.speed_kmh),
        val(step),
        val(lo),
        val(hi),
        val(base.K1 / 1e3),
        val(base.K7 / 1e6),
        val(BODY_BAND_HZ.0),
        val(BODY_BAND_HZ.1),
    ));
    let mut header = vec!["front spring \\ tyres".to_string()];
    header.extend(SWEEP_TYRE.iter().map(|t| format!("{} MN/m", val(t / 1e6))));
    let header: [&str; 6] = std::array::from_fn(|i| header[i].as_str());
    let rows: Vec<[String; 6]> = table
        .iter()
        .map(|r| r.clone().try_into().expect("six cells"))
        .collect();
    out.table(&header, &rows);
}

/// The body peak against the stiffnesses, and the PSDs.
fn sweep_figures(out: &mut Output, w: &Sweep) {
    let &Sweep {
        base,
        ref grid,
        ref by_tyre,
        ref by_front,
        ref by_tyre_curves,
        ..
    } = w;
    let hi = SWEEP_GRID_HZ.1;
    let mut chart = Chart::new(
        "Cab body peak against the front spring (exact, grade D, 30 km/h)",
        Axis::linear("front spring K1 = K2 [kN/m]"),
        Axis::linear("frequency of the body peak [Hz]").range(1.0, 2.5),
    );
    for (t, points) in by_tyre.iter().cloned().enumerate() {
        chart = chart.series(Series::new(
            format!("tyres {} MN/m", val(SWEEP_TYRE[t] / 1e6)),
            points,
        ));
    }
    for (f, label) in [
        (stated::FIG12_TEST.0, "paper: 1.75 Hz measured (Fig. 12)"),
        (
            stated::FIG12_SIMULATED.0,
            "paper: 1.98 Hz simulated (Fig. 12)",
        ),
    ] {
        chart = chart.mark(Mark::Horizontal {
            y: f,
            label: label.to_string(),
        });
    }
    out.figure(
        "sweep-body-peak.svg",
        "Cab body peak against the front spring and the tyres",
        chart,
    );
    let psd_chart = |title: String, curves: Vec<(String, Vec<f64>)>| {
        let mut chart = Chart::new(
            title,
            Axis::linear("frequency [Hz]").range(0.0, hi),
            Axis::linear("PSD of a_cab [(m/s²)²/Hz]"),
        );
        for (label, d) in curves {
            chart = chart.series(Series::new(label, grid.iter().copied().zip(d).collect()));
        }
        chart
    };
    out.figure(
        "sweep-psd-front-spring.svg",
        "Exact cab PSD for each front spring",
        psd_chart(
            format!(
                "Exact cab PSD for each front spring (tyres {} MN/m)",
                val(base.K7 / 1e6)
            ),
            by_front
                .iter()
                .cloned()
                .map(|(front, d)| (format!("K1 = K2 = {} kN/m", val(front / 1e3)), d))
                .collect(),
        ),
    );
    out.figure(
        "sweep-psd-tyres.svg",
        "Exact cab PSD for each tyre stiffness",
        psd_chart(
            format!(
                "Exact cab PSD for each tyre stiffness (front spring {} kN/m)",
                val(base.K1 / 1e3)
            ),
            by_tyre_curves
                .iter()
                .cloned()
                .map(|(tyre, d)| (format!("K7–K12 = {} MN/m", val(tyre / 1e6)), d))
                .collect(),
        ),
    );
}

/// What the sweep shows.
fn sweep_text(out: &mut Output, w: &Sweep) {
    let &Sweep {
        base,
        ref fitting,
        body_range,
        level_span,
        ..
    } = w;
    out.text(&format!(
        "The body peak mostly rises with both the front spring and the tyres (they act in \
         series; where two body modes compete, as at the softest front spring, the higher can \
         take over), and stiffer tyres also raise mode 4 (pitch with bounce, the rear on the bogie's tyres \
         alone) until it carries the cab's highest peak. The paper's 1.75–1.98 Hz holds for {} \
         of these {} pairs ({}), so its peak frequency alone cannot fix the parameters, and no \
         parameter here was moved to match it. The level moves far more than the frequency \
         (×{} from the softest to the stiffest front spring at {} MN/m tyres, the damping \
         fixed): it is the PSD level that the defaults were calibrated to.",
        fitting.len(),
        SWEEP_FRONT_SPRING.len() * SWEEP_TYRE.len(),
        fitting.join("; "),
        num_digits(level_span.1 / level_span.0, 2),
        val(base.K7 / 1e6),
    ));
    out.summary(
        "Sensitivity: front spring and tyres",
        "—",
        &format!(
            "the body peak moves from {} to {} Hz over the sweep; the paper's 1.75–1.98 Hz fits {} of {} stiffness pairs, so it does not pin the parameters down",
            hz(body_range.0),
            hz(body_range.1),
            fitting.len(),
            SWEEP_FRONT_SPRING.len() * SWEEP_TYRE.len()
        ),
    );
}
