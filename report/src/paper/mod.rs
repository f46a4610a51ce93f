//! The paper report: every figure and table of the paper beside ours, as markdown
//! ([`generate`] → [`Report`]) with SVG figures beside it; [`Report::write`] puts them in a
//! directory (`agrivib paper DIR`; `cargo xtask paper` writes `docs/paper`).
//!
//! The paper's scenarios run as presets through [`agrivib_scenarios::run()`], the code that
//! serves them, and are read from its typed results; the rest (the road's PSD against Sq(n),
//! the modes, a stiffness sweep by the spectral method) calls the model crate directly. DIR's
//! `report.md`, `timings.txt` and `*.svg` are deleted and written again, so nothing stale
//! survives a change of figures.
//!
//! Everything but `timings.txt` (wall-clock seconds per section) is a deterministic function
//! of the code: numbers are printed to four significant digits and SVG coordinates to 0.1 px,
//! so rounding differences between machines (1e-15 relative) never show. A test
//! (`report/tests/paper_current.rs`) generates the report and compares it byte for byte with
//! the committed one.
//!
//! The verdicts ("yes", "no", with the ratio) are computed from the numbers; the sentences
//! that explain them are written for the model as it is, so a change that moves a number
//! should be read against them when the report is regenerated.
//!
//! - `road`: Fig. 2 and 3, the roads; `random_road`: Fig. 4, 5 and 7–9; `blocks`:
//!   Table 1 and Fig. 10–12; `modes`; `sweep`: the stiffness sweep.
//! - `runs`: the presets and runs, and the channels the sections read; `format`: how
//!   numbers and verdicts are printed; `stated`: the paper's numbers.

use crate::chart::Chart;
use crate::ReportError;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The presets the paper's results come from (`scenarios/presets/*.json`).
const PRESET_ROAD: &str = "paper-random-road-d-30kmh";
const PRESET_COMPARE: &str = "paper-coupled-vs-road-only";
const PRESET_BLOCKS: &str = "paper-two-block-10kmh";

mod blocks;
mod format;
mod modes;
mod random_road;
mod road;
mod runs;
mod stated;
mod sweep;

/// Relative difference within which a number counts as agreeing with the paper's.
const AGREE_WITHIN: f64 = 0.15;
/// Significant digits of every number in the report.
const DIGITS: usize = 4;
/// Shown length of the time histories from rest (Fig. 2 and 4), s: the paper's plots show
/// the start-up and a few seconds of steady vibration.
const HISTORY_SHOWN_S: f64 = 10.0;
/// Ride-band edges of the PSD maxima, Hz (as the scenario engine's `ride_band`).
const RIDE_BAND_HZ: (f64, f64) = agrivib_scenarios::limits::RIDE_BAND_HZ;

/// The report: its markdown, its figures (file name, SVG) and the time each section took.
pub struct Report {
    /// `report.md`.
    pub markdown: String,
    /// (file name, SVG) of each figure, in the order the report shows them.
    pub figures: Vec<(String, String)>,
    /// (section, wall-clock seconds), for `timings.txt`.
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
    timed("fig 2: road", &mut out, &road::fig2_road)?;
    timed("fig 3: blocks road", &mut out, &road::fig3_block_road)?;
    timed(
        "fig 4, 5, 7-9: random road",
        &mut out,
        &random_road::random_road_sections,
    )?;
    timed(
        "table 1, fig 10-12: blocks",
        &mut out,
        &blocks::block_sections,
    )?;
    timed("modes", &mut out, &modes::modes_section)?;
    timed("stiffness sweep", &mut out, &sweep::sweep_section)?;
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
agricultural vehicle*: each of its figures and tables that states a number, beside ours.
Written by `cargo xtask paper` (`agrivib paper docs/paper`) from scratch;
`report/tests/paper_current.rs` checks that this file and its figures are what the code gives
today. Wall-clock times are in `timings.txt`, the one file that differs between machines.

How to read it:

- **Ours** is the model of [`docs/model.md`](../model.md) with its default parameters, run
  through the presets in `scenarios/presets/` (the same code `agrivib run` and the server use)
  with road seed 1.
  The paper gives no vehicle parameters: the defaults are representative values for a ~15 t
  six-wheel vehicle, calibrated only so that the cab PSD on the grade-D road at 30 km/h peaks
  near the paper's 0.6 (m/s²)²/Hz near 1.7–2 Hz. Nothing below is tuned to a figure; where a
  parameter is varied, the row says which and why.
- The paper's figures are images; only the numbers its text states are compared.
- **agree?** is *yes* when ours is within 15 % of the paper's (the ratio ours/paper is given
  either way), *by construction* where ours was made to follow the paper's definition. PSD
  levels are judged on the exact PSD: a Welch estimate of one record scatters around it.
- The paper is not consistent with itself in places (the last section of
  [`docs/model.md`](../model.md) lists its printed-equation problems as departures 1–13); the
  rows say where that decides the comparison.
- Numbers have four significant digits. PSDs are one-sided, in (m/s²)²/Hz (the paper's
  \"m²/s³\"). Welch estimates use a periodic Hann window, half overlap; the exact PSD is the
  spectral method (`method: spectral`, `road_response_psd`), the expectation a long run
  converges to.
";
