//! `agrivib paper DIR`: every figure and table of the paper beside ours, in `DIR/report.md`
//! with SVG figures beside it (`cargo xtask paper` writes `docs/paper`).
//!
//! The paper's scenarios run as presets through [`agrivib_scenarios::run()`], the code that serves them;
//! the rest (the road's PSD against Sq(n), the modes, a stiffness sweep by the spectral
//! method) calls the model crate directly. DIR's `report.md`, `timings.txt` and `*.svg` are
//! deleted and written again, so nothing stale survives a change of figures.
//!
//! Everything but `timings.txt` (wall-clock seconds per section) is a deterministic function
//! of the code: numbers are printed to four significant digits and SVG coordinates to 0.1 px,
//! so rounding differences between machines (1e-15 relative) never show. A test
//! (`tests/tests/paper.rs`) regenerates the report and compares it with the committed one.
//!
//! The verdicts ("yes", "no", with the ratio) are computed from the numbers; the sentences
//! that explain them are written for the model as it is, so a change that moves a number
//! should be read against them when the report is regenerated.

use crate::chart::{Axis, Chart, Dash, Mark, Series};
use crate::ReportError;
use agrivib_model::analysis::{rms, welch_psd, WelchSettings};
use agrivib_model::response::{damped_modes, natural_frequencies, road_response_psd};
use agrivib_model::road::{grade_gq_n0, road_psd, Harmonics, Road, ROAD_GRID_STEP, ROAD_N0};
use agrivib_model::vehicle::DOFS;
use agrivib_model::{output_index, Parameters, StateSpace, Vehicle};
use agrivib_scenarios::limits::DEFAULT_SAMPLE_RATE_HZ;
use agrivib_scenarios::request::preset_scenario;
use agrivib_scenarios::{
    time_series_columns, Block, CompareResult, Method, PsdSettings, RunResult, Scenario,
    ScenarioResult, SeriesFormat, TimeSeriesRequest,
};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The presets the paper's results come from (`scenarios/*.json`).
const PRESET_ROAD: &str = "paper-random-road-d-30kmh";
const PRESET_COMPARE: &str = "paper-coupled-vs-road-only";
const PRESET_BLOCKS: &str = "paper-two-block-10kmh";

/// The paper's numbers, from its text (its figures are images: only what the text states is
/// compared).
mod stated {
    /// Fig. 4(a): largest cab acceleration of the start-up, m/s².
    pub const STARTUP_MAX: f64 = 2.5;
    /// Fig. 4: "after 1 s" the vibration is steady, s.
    pub const STARTUP_END_S: f64 = 1.0;
    /// Fig. 4(a), (b): steady maximum with and without the engine and motors, m/s².
    pub const STEADY_MAX_COUPLED: f64 = 0.5;
    pub const STEADY_MAX_ROAD_ONLY: f64 = 0.4;
    /// Fig. 5(a), (b): PSD maximum with and without the engine and motors, (m/s²)²/Hz.
    pub const PSD_MAX_COUPLED: f64 = 0.85;
    pub const PSD_MAX_ROAD_ONLY: f64 = 0.6;
    /// Fig. 8: measured peak "at 2 Hz", Hz and (m/s²)²/Hz.
    pub const MEASURED_PEAK: (f64, f64) = (2.0, 0.85);
    /// Fig. 9: measured spikes near the engine and the motor frequencies, Hz and (m/s²)²/Hz.
    pub const MEASURED_ENGINE_SPIKE: (f64, f64) = (37.0, 0.09);
    pub const MEASURED_MOTOR_SPIKE: (f64, f64) = (120.0, 0.06);
    /// Fig. 8: the measured power lies "mainly" in this band, Hz.
    pub const MEASURED_BAND_HZ: (f64, f64) = (1.0, 20.0);
    /// Table 1: (point, our output, test RMS, simulated RMS), m/s².
    pub const TABLE_1: [(&str, &str, f64, f64); 4] = [
        ("cab", "a_cab", 0.2801, 0.2967),
        (
            "upper fulcrum of the left suspension",
            "a_susp_fl",
            0.3124,
            0.3019,
        ),
        ("rear frame", "a_rear_frame", 0.4933, 0.5123),
        (
            "upper fulcrum of the left motor",
            "a_motor_fl",
            0.7123,
            0.7506,
        ),
    ];
    /// Fig. 10, 11: times of the two fluctuations, s (English text; the Chinese says 4.3, 11).
    pub const FLUCTUATION_S: (f64, f64) = (4.5, 12.0);
    pub const FLUCTUATION_S_CHINESE: (f64, f64) = (4.3, 11.0);
    /// Fig. 10 (simulation) and Fig. 11 (test): the fluctuations' peaks, m/s².
    pub const FLUCTUATION_PEAKS_SIMULATED: (f64, f64) = (1.29, 2.06);
    pub const FLUCTUATION_PEAKS_TEST: (f64, f64) = (0.93, 1.41);
    /// Fig. 12: cab PSD peak, (Hz, dB), test and simulation.
    pub const FIG12_TEST: (f64, f64) = (1.75, 40.26);
    pub const FIG12_SIMULATED: (f64, f64) = (1.98, 46.1);
    /// Fig. 12: "both power spectra are concentrated" in this band, Hz.
    pub const FIG12_BAND_HZ: (f64, f64) = (1.0, 5.0);
}

/// Relative difference within which a number counts as agreeing with the paper's.
const AGREE_WITHIN: f64 = 0.15;
/// Significant digits of every number in the report.
const DIGITS: usize = 4;
/// Shown length of the time histories from rest (Fig. 2 and 4), s: the paper's plots show
/// the start-up and a few seconds of steady vibration.
const HISTORY_SHOWN_S: f64 = 10.0;
/// Ride-band edges of the PSD maxima, Hz (as the scenario engine's `ride_band`).
const RIDE_BAND_HZ: (f64, f64) = agrivib_scenarios::limits::RIDE_BAND_HZ;
/// Welch segment of the road profile's spatial PSD, samples of the road grid (512 m: a
/// resolution of 1/512 1/m resolves the grade's lowest octave with 8 bins).
const ROAD_PSD_SEGMENT: usize = 16_384;
/// Octaves of the spatial PSD compared with Sq(n): [2^k, 2^(k+1)] 1/m for these k, the
/// octaves wholly inside the paper's band 0.011–2.83 1/m.
const ROAD_OCTAVES: std::ops::RangeInclusive<i32> = -6..=0;
/// A fluctuation's window opens this long before its block reaches the front axle, s (the
/// block's rising edge takes 0.02 s at 10 km/h).
const FLUCTUATION_LEAD_S: f64 = 0.1;
/// Block edge of the sensitivity row of Table 1, m: about a tyre's contact length, which
/// envelopes a block's edge that the single-point contact follows exactly.
const WIDE_BLOCK_EDGE_M: f64 = 0.3;
/// The sweep: front spring K1 = K2 (N/m) and tyre stiffness K7..K12 (N/m), around the defaults.
const SWEEP_FRONT_SPRING: [f64; 5] = [200e3, 300e3, 400e3, 600e3, 800e3];
const SWEEP_TYRE: [f64; 5] = [0.5e6, 0.75e6, 1.0e6, 1.5e6, 2.0e6];
/// The body (bounce with pitch) peak of the sweep is the highest local maximum here, Hz.
const BODY_BAND_HZ: (f64, f64) = (0.5, 3.0);
/// Frequency grid of the sweep's exact PSD, Hz: 0.01 Hz steps over the body modes.
const SWEEP_GRID_HZ: (f64, f64, f64) = (0.2, 8.0, 0.01);
/// Reference accelerations for reading the paper's dB values, m/s²: 1 (no reference),
/// ISO 1683's 1e-6 and the older 1e-5.
const DB_REFERENCES: [(f64, &str); 3] = [
    (1.0, "1 m/s² (PSD re 1 (m/s²)²/Hz)"),
    (1e-5, "1e-5 m/s² (older practice)"),
    (1e-6, "1e-6 m/s² (ISO 1683)"),
];

/// The report: its markdown, its figures (file name, SVG) and the time each section took.
pub struct Report {
    pub markdown: String,
    pub figures: Vec<(String, String)>,
    pub timings: Vec<(String, f64)>,
}

impl Report {
    /// Replaces DIR's report, timings and SVGs with these.
    pub fn write(&self, dir: &Path) -> Result<(), ReportError> {
        let io = |what: &Path, source: std::io::Error| ReportError::Io {
            path: what.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
            let path = entry.map_err(|e| io(dir, e))?.path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name == "report.md" || name == "timings.txt" || name.ends_with(".svg") {
                std::fs::remove_file(&path).map_err(|e| io(&path, e))?;
            }
        }
        let write = |name: &str, text: &str| {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| io(&path, e))
        };
        for (name, svg) in &self.figures {
            write(name, svg)?;
        }
        write("report.md", &self.markdown)?;
        let mut timings = String::from(
            "# wall-clock seconds of `agrivib paper` by section (machine-dependent; not compared)\n",
        );
        let total: f64 = self.timings.iter().map(|(_, s)| s).sum();
        for (section, s) in &self.timings {
            let _ = writeln!(timings, "{section:<28} {s:8.2}");
        }
        let _ = writeln!(timings, "{:<28} {total:8.2}", "total");
        write("timings.txt", &timings)
    }
}

/// Runs everything and builds the report.
pub fn generate() -> Result<Report, ReportError> {
    let mut out = Output::default();
    let mut timings = Vec::new();
    let mut timed =
        |name: &str, out: &mut Output, f: &dyn Fn(&mut Output) -> Result<(), ReportError>| {
            let t = Instant::now();
            let result = f(out);
            timings.push((name.to_string(), t.elapsed().as_secs_f64()));
            result
        };
    timed("fig 2: road", &mut out, &fig2_road)?;
    timed("fig 3: blocks road", &mut out, &fig3_block_road)?;
    timed(
        "fig 4, 5, 7-9: random road",
        &mut out,
        &random_road_sections,
    )?;
    timed("table 1, fig 10-12: blocks", &mut out, &block_sections)?;
    timed("modes", &mut out, &modes_section)?;
    timed("stiffness sweep", &mut out, &sweep_section)?;
    Ok(Report {
        markdown: out.markdown(),
        figures: out.figures,
        timings,
    })
}

// ---------------------------------------------------------------------------------------------
// The document
// ---------------------------------------------------------------------------------------------

/// What the sections produce: their markdown, figures and summary lines.
#[derive(Default)]
struct Output {
    sections: String,
    figures: Vec<(String, String)>,
    /// (item, verdict, one line)
    summary: Vec<[String; 3]>,
}

impl Output {
    fn text(&mut self, s: &str) {
        self.sections.push_str(s);
        self.sections.push_str("\n\n");
    }

    fn heading(&mut self, s: &str) {
        self.text(&format!("## {s}"));
    }

    fn figure(&mut self, name: &str, caption: &str, chart: Chart) {
        self.figures.push((name.to_string(), chart.svg()));
        self.text(&format!("![{caption}]({name})"));
    }

    /// A table of rows "quantity | paper | ours | agree? | why".
    fn comparison(&mut self, rows: &[[String; 5]]) {
        let header = ["quantity", "paper", "ours", "agree?", "why"];
        self.table(&header, rows);
    }

    fn table<const N: usize>(&mut self, header: &[&str; N], rows: &[[String; N]]) {
        let mut t = String::new();
        let cell = |s: &str| s.replace('|', "\\|");
        let _ = writeln!(t, "| {} |", header.map(cell).join(" | "));
        let _ = writeln!(t, "|{}", "---|".repeat(N));
        for row in rows {
            let cells: Vec<String> = row.iter().map(|c| cell(c)).collect();
            let _ = writeln!(t, "| {} |", cells.join(" | "));
        }
        self.text(t.trim_end());
    }

    fn summary(&mut self, item: &str, verdict: &str, line: &str) {
        self.summary
            .push([item.to_string(), verdict.to_string(), line.to_string()]);
    }

    fn markdown(&self) -> String {
        let mut md = String::new();
        md.push_str(INTRODUCTION);
        md.push_str("\n## Summary\n\n");
        md.push_str("| paper's result | reproduced? | in one line |\n|---|---|---|\n");
        for [item, verdict, line] in &self.summary {
            let _ = writeln!(md, "| {item} | {verdict} | {line} |");
        }
        md.push('\n');
        md.push_str(&self.sections);
        md.trim_end().to_string() + "\n"
    }
}

const INTRODUCTION: &str = "\
# Does agrivib reproduce the paper?

Jin, Wei, Sun and Yin, *Multi-system coupling vibration of a distributed electric-drive
agricultural vehicle* (`shared/paper/paper-coupled-vibration-11dof.txt`): each of its figures
and tables that states a number, beside ours. Written by `cargo xtask paper` (`agrivib paper
docs/paper`) from scratch; `tests/tests/paper.rs` checks that this file and its figures are
what the code gives today. Wall-clock times are in `timings.txt`, the one file that differs
between machines.

How to read it:

- **Ours** is the model of `shared/spec/MODEL.md` with its default parameters, run through the
  presets in `scenarios/` (the same code `agrivib run` and the server use) with road seed 1.
  The paper gives no vehicle parameters: the defaults are representative values for a ~15 t
  six-wheel vehicle, calibrated only so that the cab PSD on the grade-D road at 30 km/h peaks
  near the paper's 0.6 (m/s²)²/Hz near 1.7–2 Hz. Nothing below is tuned to a figure; where a
  parameter is varied, the row says which and why.
- The paper's figures are images; only the numbers its text states are compared.
- **agree?** is *yes* when ours is within 15 % of the paper's (the ratio ours/paper is given
  either way), *by construction* where ours was made to follow the paper's definition. PSD
  levels are judged on the exact PSD: a Welch estimate of one record scatters around it.
- The paper is not consistent with itself in places (MODEL.md's last section lists its
  printed-equation problems); the rows say where that decides the comparison.
- Numbers have four significant digits. PSDs are one-sided, in (m/s²)²/Hz (the paper's
  \"m²/s³\"). Welch estimates use a periodic Hann window, half overlap; the exact PSD is the
  spectral method (`method: spectral`, `road_response_psd`), the expectation a long run
  converges to.
";

// ---------------------------------------------------------------------------------------------
// Numbers
// ---------------------------------------------------------------------------------------------

/// `x` to [`DIGITS`] significant digits, fixed notation between 1e-4 and 1e6.
fn num(x: f64) -> String {
    num_digits(x, DIGITS)
}

fn num_digits(x: f64, digits: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return "n/a".into();
    }
    // Rust's formatting is correctly rounded and portable: take the exponent from it.
    let e = format!("{:.*e}", digits - 1, x);
    let exponent: i32 = e
        .split('e')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    if !(-4..6).contains(&exponent) {
        return e;
    }
    let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
    format!("{x:.decimals$}")
}

/// An input or a quoted value (a speed, a height, a duration, the paper's numbers): up to
/// [`DIGITS`] significant digits with trailing zeros dropped.
fn val(x: f64) -> String {
    let s = num(x);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A frequency, Hz, to 0.01 Hz below 100 Hz (bin frequencies print exactly enough).
fn hz(f: f64) -> String {
    num_digits(f, if f < 10.0 { 3 } else { 4 })
}

/// Ratio ours/paper as "×1.23".
fn ratio(ours: f64, paper: f64) -> String {
    format!("×{}", num_digits(ours / paper, 3))
}

/// "yes (×1.05)" within [`AGREE_WITHIN`], else "no (×3.1)".
fn verdict(ours: f64, paper: f64) -> String {
    let r = ours / paper;
    let word = if (r - 1.0).abs() <= AGREE_WITHIN {
        "yes"
    } else {
        "no"
    };
    format!("{word} ({})", ratio(ours, paper))
}

/// Just the word of [`verdict`].
fn agrees(ours: f64, paper: f64) -> bool {
    (ours / paper - 1.0).abs() <= AGREE_WITHIN
}

fn row(quantity: &str, paper: &str, ours: &str, agree: &str, why: &str) -> [String; 5] {
    [quantity, paper, ours, agree, why].map(str::to_string)
}

fn max_abs_in(x: &[f64], rate_hz: f64, from_s: f64, to_s: f64) -> (f64, f64) {
    let (lo, hi) = (
        (from_s * rate_hz).round() as usize,
        ((to_s * rate_hz).round() as usize).min(x.len()),
    );
    let mut best = (0.0, from_s);
    for (k, v) in x.iter().enumerate().take(hi).skip(lo) {
        if v.abs() > best.0 {
            best = (v.abs(), k as f64 / rate_hz);
        }
    }
    best
}

// ---------------------------------------------------------------------------------------------
// Runs through the scenario engine
// ---------------------------------------------------------------------------------------------

/// A preset's scenario, changed by `change`, then validated (every default filled in).
fn preset(name: &str, change: impl FnOnce(&mut Scenario)) -> Result<Scenario, ReportError> {
    let mut s = preset_scenario(name).ok_or_else(|| ReportError::Preset {
        name: name.to_string(),
        source: agrivib_scenarios::FieldError::new("preset", name, "unknown preset"),
    })?;
    change(&mut s);
    s.validate().map_err(|source| ReportError::Preset {
        name: name.to_string(),
        source,
    })?;
    Ok(s)
}

/// The preset's scenario as it is.
fn preset_as_is(name: &str) -> Result<Scenario, ReportError> {
    preset(name, |_| {})
}

/// A time series of every sample, as JSON arrays.
fn full_series() -> Option<TimeSeriesRequest> {
    Some(TimeSeriesRequest {
        rate_hz: Some(DEFAULT_SAMPLE_RATE_HZ),
        format: SeriesFormat::Json,
    })
}

fn run(name: &str, s: &Scenario) -> Result<ScenarioResult, ReportError> {
    agrivib_scenarios::run(s, &mut |_| true).map_err(|source| ReportError::Run {
        name: name.to_string(),
        source,
    })
}

/// A `random_road` or `block_test` run of a preset's scenario.
fn run_one(name: &str, s: &Scenario) -> Result<RunResult, ReportError> {
    match run(name, s)? {
        ScenarioResult::Run(r) => Ok(*r),
        ScenarioResult::Compare(_) => Err(ReportError::missing(format!(
            "preset {name}: a compare result where one run was expected"
        ))),
    }
}

/// A `compare` run of a preset's scenario.
fn run_compare(name: &str, s: &Scenario) -> Result<CompareResult, ReportError> {
    match run(name, s)? {
        ScenarioResult::Compare(c) => Ok(*c),
        ScenarioResult::Run(_) => Err(ReportError::missing(format!(
            "preset {name}: one run where a compare result was expected"
        ))),
    }
}

/// A block's start, filled in by validation.
fn position(b: &Block) -> f64 {
    b.position.expect("validate fills in the block positions")
}

/// A block's flat top, filled in by validation.
fn top_length(b: &Block) -> f64 {
    b.length.expect("validate fills in the block lengths")
}

/// A channel's statistics.
fn channel<'a>(
    r: &'a RunResult,
    name: &str,
) -> Result<&'a agrivib_scenarios::ChannelResult, ReportError> {
    r.channels
        .get(name)
        .ok_or_else(|| ReportError::missing(format!("result has no channel {name}")))
}

/// One channel of a result: its history (from rest), PSD and statistics.
struct Channel {
    history: Vec<f64>,
    rate_hz: f64,
    frequency_hz: Vec<f64>,
    density: Vec<f64>,
    rms: f64,
    max_abs: f64,
    ride_max: (f64, f64),
}

impl Channel {
    fn of(result: &RunResult, name: &str) -> Result<Channel, ReportError> {
        let c = channel(result, name)?;
        let (history, rate_hz) = match time_series_columns(result) {
            Some(ts) => (
                ts.columns
                    .into_iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, v)| v)
                    .unwrap_or_default(),
                ts.rate_hz,
            ),
            None => (Vec::new(), 0.0),
        };
        Ok(Channel {
            history,
            rate_hz,
            frequency_hz: c.psd.frequency_hz.clone(),
            density: c.psd.density.clone(),
            rms: c.rms,
            max_abs: c.max_abs.unwrap_or(f64::NAN),
            ride_max: (
                c.ride_band.max_density_frequency_hz.ok_or_else(|| {
                    ReportError::missing(format!("{name} has no density in the ride band"))
                })?,
                c.ride_band.max_density,
            ),
        })
    }

    fn resolution_hz(&self) -> f64 {
        self.frequency_hz[1] - self.frequency_hz[0]
    }

    /// Density at the bin nearest `f`.
    fn density_at(&self, f: f64) -> f64 {
        let k = (f / self.resolution_hz()).round() as usize;
        self.density.get(k).copied().unwrap_or(f64::NAN)
    }

    /// `Σ density · df` over the bins in `[lo, hi)`.
    fn band(&self, lo: f64, hi: f64) -> f64 {
        self.frequency_hz
            .iter()
            .zip(&self.density)
            .filter(|(&f, _)| f >= lo && f < hi)
            .map(|(_, d)| d)
            .sum::<f64>()
            * self.resolution_hz()
    }

    fn psd_points(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        self.frequency_hz
            .iter()
            .zip(&self.density)
            .filter(|(&f, _)| f >= lo && f <= hi)
            .map(|(&f, &d)| (f, d))
            .collect()
    }

    fn history_points(&self, to_s: f64) -> Vec<(f64, f64)> {
        let n = ((to_s * self.rate_hz).round() as usize + 1).min(self.history.len());
        (0..n)
            .map(|k| (k as f64 / self.rate_hz, self.history[k]))
            .collect()
    }

    /// The highest local maxima of the density in `[lo, hi]`, highest first.
    fn local_peaks(&self, lo: f64, hi: f64, count: usize) -> Vec<(f64, f64)> {
        let d = &self.density;
        let mut peaks: Vec<(f64, f64)> = (1..d.len() - 1)
            .filter(|&k| d[k] > d[k - 1] && d[k] >= d[k + 1])
            .map(|k| (self.frequency_hz[k], d[k]))
            .filter(|&(f, _)| f >= lo && f <= hi)
            .collect();
        peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
        peaks.truncate(count);
        peaks
    }
}

/// A tone of a spectral result: (amplitude, power) of `channel` at the source's frequency.
fn tone(result: &RunResult, name: &str, source: &str) -> Result<(f64, f64, f64), ReportError> {
    let t = channel(result, name)?
        .tones
        .iter()
        .flatten()
        .find(|t| t.source == source)
        .ok_or_else(|| ReportError::missing(format!("no {source} tone in {name}")))?;
    Ok((t.frequency_hz, t.amplitude, t.power))
}

// ---------------------------------------------------------------------------------------------
// Fig. 2: the grade-D road
// ---------------------------------------------------------------------------------------------

fn fig2_road(out: &mut Output) -> Result<(), ReportError> {
    let s = preset_as_is(PRESET_ROAD)?;
    let p = s.model_parameters();
    let road =
        Road::from_parameters(&p).ok_or_else(|| ReportError::missing("the preset has no road"))?;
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
                num(rms(&q1)),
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
        .series(Series::new("q1, front left", mm(&q1)))
        .series(Series::new("q2, front right", mm(&q2)).dash(Dash::Dashed)),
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
        .series(Series::new("left track", estimate(&left)))
        .series(Series::new("right track", estimate(&right)))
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
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Fig. 3: the grade-B road with two blocks
// ---------------------------------------------------------------------------------------------

fn fig3_block_road(out: &mut Output) -> Result<(), ReportError> {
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
         positions, flat tops and edges are ours (MODEL.md).",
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
                "10 m at 10 km/h is 3.6 s, not the paper's 7.5 s (MODEL.md, difference 13)"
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

// ---------------------------------------------------------------------------------------------
// Fig. 4, 5 and 7–9: the grade-D road at 30 km/h, with and without the engine and motors
// ---------------------------------------------------------------------------------------------

fn random_road_sections(out: &mut Output) -> Result<(), ReportError> {
    let compare_s = preset(PRESET_COMPARE, |s| {
        s.outputs = vec!["a_cab".into()];
        s.time_series = full_series();
    })?;
    let compare = run_compare(PRESET_COMPARE, &compare_s)?;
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
    let df = coupled.resolution_hz();
    let segments = match channel(&compare.coupled, "a_cab")?.psd.settings {
        PsdSettings::Welch { segments, .. } => segments as f64,
        PsdSettings::Spectral { .. } => {
            return Err(ReportError::missing(
                "the compare's PSD is no Welch estimate",
            ))
        }
    };

    let fs = coupled.rate_hz;
    let startup = |c: &Channel| max_abs_in(&c.history, fs, 0.0, stated::STARTUP_END_S);
    let early_steady =
        |c: &Channel| max_abs_in(&c.history, fs, stated::STARTUP_END_S, HISTORY_SHOWN_S);
    let (startup_c, startup_r) = (startup(&coupled), startup(&road_only));
    let (early_c, early_r) = (early_steady(&coupled), early_steady(&road_only));
    let crest_r = road_only.max_abs / road_only.rms;
    // What the paper's own PSD implies: our exact ride-band RMS scaled to its 0.6 maximum.
    let paper_psd_rms = exact_ride_rms * (stated::PSD_MAX_ROAD_ONLY / exact.ride_max.1).sqrt();

    // Fig. 4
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
    ]);
    let history_chart = |title: &str, c: &Channel, marks: Vec<Mark>| {
        let mut chart = Chart::new(
            title,
            Axis::linear("time [s]"),
            Axis::linear("a_cab [m/s²]"),
        )
        .series(Series::new("", c.history_points(HISTORY_SHOWN_S)));
        for m in marks {
            chart = chart.mark(m);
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
            &coupled,
            vec![
                level(stated::STARTUP_MAX, "paper: start-up maximum 2.5"),
                level(stated::STEADY_MAX_COUPLED, "paper: steady maximum 0.5"),
                level(-stated::STEADY_MAX_COUPLED, ""),
            ],
        ),
    );
    out.figure(
        "fig04b-cab-road-only.svg",
        "Fig. 4(b), ours: cab acceleration without the engine and motors",
        history_chart(
            "Fig. 4(b), ours: cab acceleration from rest, road only",
            &road_only,
            vec![
                level(stated::STEADY_MAX_ROAD_ONLY, "paper: steady maximum 0.4"),
                level(-stated::STEADY_MAX_ROAD_ONLY, ""),
            ],
        ),
    );

    // Fig. 5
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
                "calibrated (MODEL.md); the Welch estimate of one {} s record is {} the exact value (a {}-segment average scatters by about ±{} %)",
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
            "eq. 1 with the paper's 1500 rpm gives 37.5 Hz only for λZ/τ = 1.5 (six cylinders, not the text's four: MODEL.md, difference 10)",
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
            "eq. 4: 2 × 1200 rpm × 3 pole pairs / 60; the six forces are in phase (MODEL.md: the upper bound of their effect)",
        ),
    ]);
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

    // Fig. 7–9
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
    out.summary(
        "Fig. 7–9: measured cab PSD",
        "partly",
        &format!(
            "peak frequency {} Hz against 2 Hz, most power below 20 Hz, spikes at 37.5 and 120 Hz; our 120 Hz spike is far larger than the measured one (in-phase motors)",
            hz(exact.ride_max.0)
        ),
    );
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Table 1 and Fig. 10–12: the two-block test
// ---------------------------------------------------------------------------------------------

fn block_sections(out: &mut Output) -> Result<(), ReportError> {
    let off = |s: &mut Scenario| {
        s.time_series = full_series();
        s.engine.on = Some(false);
        s.motors.on = Some(false);
    };
    let s = preset(PRESET_BLOCKS, |s| s.time_series = full_series())?;
    let full = run_one(PRESET_BLOCKS, &s)?;
    let road = run_one(PRESET_BLOCKS, &preset(PRESET_BLOCKS, off)?)?;
    let wide = preset(PRESET_BLOCKS, |s| {
        off(s);
        s.block_edge = Some(WIDE_BLOCK_EDGE_M);
    })?;
    let wide = run_one(PRESET_BLOCKS, &wide)?;
    let p = s.model_parameters();

    // Table 1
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
            num(rms_of(&full, channel)?),
            num(rms_of(&road, channel)?),
            num(rms_of(&wide, channel)?),
            verdict(rms_of(&full, channel)?, simulated),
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
            "agree? (ours / paper simulation)",
        ],
        &rows,
    );
    let motor_tone_rms = rms_of(&full, "a_motor_fl")?;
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
        num_digits(rms_of(&road, "a_cab")? / stated::TABLE_1[0].3, 2),
        num_digits(rms_of(&road, "a_rear_frame")? / stated::TABLE_1[2].3, 2),
        val(s.blocks[1].height),
        num_digits(p.speed, 3),
        val(p.C1),
        val(WIDE_BLOCK_EDGE_M),
        num_digits(
            100.0 * (1.0 - rms_of(&wide, "a_cab")? / rms_of(&road, "a_cab")?),
            2
        ),
        num_digits(rms_of(&road, "a_rear_frame")? / rms_of(&road, "a_cab")?, 3),
        num_digits(stated::TABLE_1[2].3 / stated::TABLE_1[0].3, 3),
    ));
    out.summary(
        "Table 1: RMS at four points, two blocks",
        "no",
        &format!(
            "cab {} against 0.2967 m/s² (blocks alone {}); left motor {} against 0.7506: the paper's 15.6 kN at 120 Hz cannot give 0.75 m/s² on a wheel",
            num(rms_of(&full, "a_cab")?),
            num(rms_of(&road, "a_cab")?),
            num(rms_of(&full, "a_motor_fl")?)
        ),
    );

    // Fig. 10, 11
    let cab = Channel::of(&full, "a_cab")?;
    let cab_road = Channel::of(&road, "a_cab")?;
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
                "10 m at {} km/h is {} s after the first, not the paper's {} s (MODEL.md, difference 13): its times need {} m, or {} km/h",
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
    let mut chart = Chart::new(
        "Fig. 10, ours: cab acceleration over the two blocks",
        Axis::linear("time [s]").range(0.0, s.duration_s),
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

    // Fig. 12
    let top = cab.local_peaks(stated::FIG12_BAND_HZ.0, stated::FIG12_BAND_HZ.1, 3);
    let listed: Vec<String> = top
        .iter()
        .map(|(f, d)| format!("{} at {} Hz", num(*d), hz(*f)))
        .collect();
    let df = cab.resolution_hz();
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
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Modes and the stiffness sweep
// ---------------------------------------------------------------------------------------------

/// Share of each DOF in a mode's kinetic energy, `v_j (M v)_j / vᵀ M v`, of the undamped modes.
fn mode_shapes(v: &Vehicle) -> Vec<(f64, Vec<(usize, f64)>)> {
    let l = v.mass.cholesky().expect("M positive definite").l();
    let l_inv = l.try_inverse().expect("L invertible");
    let reduced = l_inv * v.stiffness * l_inv.transpose();
    let reduced = (reduced + reduced.transpose()) * 0.5;
    let eigen = reduced.symmetric_eigen();
    let mut modes: Vec<(f64, Vec<(usize, f64)>)> = (0..eigen.eigenvalues.len())
        .map(|i| {
            let f = eigen.eigenvalues[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI);
            let shape = l_inv.transpose() * eigen.eigenvectors.column(i);
            let momentum = v.mass * shape;
            let energy: f64 = shape.dot(&momentum);
            let mut shares: Vec<(usize, f64)> = (0..shape.len())
                .map(|j| (j, shape[j] * momentum[j] / energy))
                .collect();
            shares.sort_by(|a, b| b.1.total_cmp(&a.1));
            (f, shares)
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    modes
}

fn modes_section(out: &mut Output) -> Result<(), ReportError> {
    let p = Parameters::default();
    let v = Vehicle::new(&p)?;
    let f = natural_frequencies(&v);
    let space = StateSpace::new(&p)?;
    let damped = damped_modes(&space);
    let shapes = mode_shapes(&v);
    out.heading("Modes of the default vehicle");
    out.text(
        "The paper gives no parameters and no modes. Ours, from the defaults of MODEL.md: \
         undamped (K v = ω² M v) with the DOFs that hold most of each mode's kinetic energy, \
         and the damped modes (eigenvalues of A). MODEL.md lists the same undamped frequencies \
         and a test holds them. The cab sits on the centre line, so of the body modes it feels \
         bounce and pitch (modes 1 and 4), not the frames' roll (modes 2 and 3); the paper's cab \
         PSD peaks (1.75 Hz measured, 1.98 Hz simulated, about 2 Hz in Fig. 8) are near our \
         mode 1.",
    );
    let mut rows = Vec::new();
    for (i, (fi, shares)) in shapes.iter().enumerate() {
        let main: Vec<String> = shares
            .iter()
            .filter(|(_, s)| *s >= 0.1)
            .take(3)
            .map(|(j, s)| format!("`{}` {} %", DOFS[*j].0, num_digits(100.0 * s, 2)))
            .collect();
        rows.push([format!("{}", i + 1), num(f[i]), main.join(", ")]);
        debug_assert!((fi - f[i]).abs() < 1e-6 * f[i]);
    }
    out.table(&["mode", "undamped, Hz", "kinetic energy (≥ 10 %)"], &rows);
    let rows: Vec<[String; 4]> = damped
        .iter()
        .enumerate()
        .map(|(i, m)| {
            [
                format!("{}", i + 1),
                num(m.natural_frequency_hz),
                num(m.damped_frequency_hz),
                num_digits(m.damping_ratio, 3),
            ]
        })
        .collect();
    out.table(
        &["damped mode", "|λ|/2π, Hz", "damped, Hz", "damping ratio"],
        &rows,
    );
    out.summary(
        "Modes",
        "—",
        &format!(
            "the paper gives none; ours: bounce with pitch at {} Hz (damped {} Hz, ζ {}), the cab's PSD peak; the paper's peaks are at 1.75–2 Hz",
            num(f[0]),
            num(damped[0].damped_frequency_hz),
            num_digits(damped[0].damping_ratio, 2)
        ),
    );
    Ok(())
}

fn sweep_section(out: &mut Output) -> Result<(), ReportError> {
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
        .into_iter()
        .map(|r| r.try_into().expect("six cells"))
        .collect();
    out.table(&header, &rows);
    let mut chart = Chart::new(
        "Cab body peak against the front spring (exact, grade D, 30 km/h)",
        Axis::linear("front spring K1 = K2 [kN/m]"),
        Axis::linear("frequency of the body peak [Hz]").range(1.0, 2.5),
    );
    for (t, points) in by_tyre.into_iter().enumerate() {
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
                .into_iter()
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
                .into_iter()
                .map(|(tyre, d)| (format!("K7–K12 = {} MN/m", val(tyre / 1e6)), d))
                .collect(),
        ),
    );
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
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_four_significant_digits_from_portable_formatting() {
        assert_eq!(num(0.29674), "0.2967");
        assert_eq!(num(1.43412), "1.434");
        assert_eq!(num(20.988), "20.99");
        assert_eq!(num(25300.0), "25300");
        assert_eq!(num(9.99996), "10.00");
        assert_eq!(num(4.07e-8), "4.070e-8");
        assert_eq!(num(-0.5), "-0.5000");
        assert_eq!(hz(1.5625), "1.56");
        assert_eq!(verdict(1.1, 1.0), "yes (×1.10)");
        assert_eq!(verdict(6.2, 1.0), "no (×6.20)");
    }

    #[test]
    fn the_window_maximum_reports_value_and_time() {
        let x = [0.0, 1.0, -3.0, 2.0];
        assert_eq!(max_abs_in(&x, 1.0, 0.0, 4.0), (3.0, 2.0));
        assert_eq!(max_abs_in(&x, 1.0, 3.0, 4.0), (2.0, 3.0));
    }
}
