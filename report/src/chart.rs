//! Line charts as SVG: series of (x, y) points on linear or log axes, with a title, axis
//! titles, a legend and reference marks (a paper's value beside ours). Hand-written SVG, no
//! dependency, and the same bytes for the same data: coordinates are written to 0.1 px, and
//! every layout decision (ticks, decades, labels) is made from decimal exponents that Rust's
//! own float formatting gives, never from a platform's `log10`.
//!
//! A series with many more points than pixel columns (a long time history) is drawn as the
//! min/max envelope of each column, in the order the points come, so no peak is lost and the
//! file stays small.
//!
//! A chart is a standalone document ([`Chart::svg`]) or one panel of a larger one
//! ([`Chart::render_into`]; [`stack`] puts panels one above the other under a common title and
//! legend). Besides lines and marks a chart can shade x-ranges ([`Shade`]) and, with no data to
//! draw, show a note in place of its axes ([`Chart::note`]).

use std::fmt::Write;

/// Pixel size of a chart when not set, px.
pub const DEFAULT_SIZE: (f64, f64) = (800.0, 400.0);
/// Room for the tick labels and the axis titles, px: left, right, top, bottom.
const MARGIN: (f64, f64, f64, f64) = (78.0, 24.0, 48.0, 52.0);
/// A series is reduced to its per-column envelope beyond this many points per pixel column.
const POINTS_PER_COLUMN: f64 = 2.0;
/// Most decades labelled on a log axis before every other one is skipped.
const MAX_LABELLED_DECADES: i32 = 8;
/// Series colours, in order.
pub const PALETTE: [&str; 6] = [
    "#1f5fa8", "#d2691e", "#2e8b57", "#8b008b", "#b22222", "#666666",
];
/// How far beyond a given axis range data is clamped, as a fraction of the range (of its
/// decades on a log axis).
const OUTSIDE_FRACTION: f64 = 0.05;
/// Rows the labels of vertical marks are staggered over.
const LABEL_ROWS: usize = 3;
/// Colour of reference marks (the paper's values).
const MARK_COLOUR: &str = "#c0392b";

/// How an axis maps values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// base 10; values ≤ 0 are left out (a line breaks there)
    Log,
}

/// One axis: its title (with the unit), its scale and, optionally, a fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub title: String,
    pub scale: Scale,
    /// `(low, high)`; `None` fits the data (and the marks) to tidy limits
    pub range: Option<(f64, f64)>,
}

impl Axis {
    pub fn linear(title: impl Into<String>) -> Axis {
        Axis {
            title: title.into(),
            scale: Scale::Linear,
            range: None,
        }
    }

    pub fn log(title: impl Into<String>) -> Axis {
        Axis {
            title: title.into(),
            scale: Scale::Log,
            range: None,
        }
    }

    /// Fixes the range; data outside it is clipped.
    pub fn range(mut self, low: f64, high: f64) -> Axis {
        self.range = Some((low, high));
        self
    }
}

/// How a series' line is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
}

/// One line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// legend text; an empty label keeps the series out of the legend
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub dash: Dash,
    /// `None` takes the next colour of [`PALETTE`]
    pub colour: Option<&'static str>,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            dash: Dash::Solid,
            colour: None,
        }
    }

    pub fn dash(mut self, dash: Dash) -> Series {
        self.dash = dash;
        self
    }

    pub fn colour(mut self, colour: &'static str) -> Series {
        self.colour = Some(colour);
        self
    }
}

/// A labelled reference drawn over the data (in [`MARK_COLOUR`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// a dashed vertical line at x
    Vertical { x: f64, label: String },
    /// a dashed horizontal line at y
    Horizontal { y: f64, label: String },
    /// a cross at (x, y)
    Point { x: f64, y: f64, label: String },
    /// a dashed vertical line at x in a colour of its own (a series'), its label (if not
    /// empty) staggered like [`Mark::Vertical`]'s
    Rule {
        x: f64,
        label: String,
        colour: &'static str,
    },
    /// a small circle at (x, y) with its label beside it, in the given colour
    Circle {
        x: f64,
        y: f64,
        label: String,
        colour: &'static str,
    },
}

/// A shaded x-range drawn under the grid and the data, its label (if not empty) at its top
/// left.
#[derive(Debug, Clone, PartialEq)]
pub struct Shade {
    pub from: f64,
    pub to: f64,
    pub label: String,
}

/// A chart: one plot area, its series and marks.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub marks: Vec<Mark>,
    pub shades: Vec<Shade>,
    /// drawn in place of the axes when the chart has no series (say why there is no data)
    pub note: Option<String>,
    /// px
    pub size: (f64, f64),
}

impl Chart {
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Chart {
        Chart {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            marks: Vec::new(),
            shades: Vec::new(),
            note: None,
            size: DEFAULT_SIZE,
        }
    }

    pub fn series(mut self, series: Series) -> Chart {
        self.series.push(series);
        self
    }

    pub fn mark(mut self, mark: Mark) -> Chart {
        self.marks.push(mark);
        self
    }

    pub fn size(mut self, width: f64, height: f64) -> Chart {
        self.size = (width, height);
        self
    }

    pub fn shade(mut self, shade: Shade) -> Chart {
        self.shades.push(shade);
        self
    }

    pub fn note(mut self, note: impl Into<String>) -> Chart {
        self.note = Some(note.into());
        self
    }

    /// The chart as a standalone SVG document.
    pub fn svg(&self) -> String {
        let (width, height) = self.size;
        let mut svg = String::new();
        let _ = write!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">"#
        );
        svg.push_str(r#"<rect width="100%" height="100%" fill="white"/>"#);
        self.draw(&mut svg, (0.0, 0.0), (width, height), "plot-area");
        svg.push_str("</svg>\n");
        svg
    }

    /// The chart drawn into `svg` (an open SVG document) as a panel of `width` × `height` px
    /// whose top left corner is at (`x0`, `y0`); the panel's clip path is named after that
    /// corner, so panels at different places of one document do not share it.
    pub fn render_into(&self, svg: &mut String, x0: f64, y0: f64, width: f64, height: f64) {
        let id = format!("plot-area-{x0:.0}-{y0:.0}");
        self.draw(svg, (x0, y0), (width, height), &id);
    }

    fn draw(&self, svg: &mut String, (x0, y0): (f64, f64), (width, height): (f64, f64), id: &str) {
        let area = Area {
            left: x0 + MARGIN.0,
            top: y0 + MARGIN.2,
            width: width - MARGIN.0 - MARGIN.1,
            height: height - MARGIN.2 - MARGIN.3,
        };
        if let (Some(note), true) = (&self.note, self.series.is_empty()) {
            text(svg, area.left, y0 + 22.0, "start", 14.0, &self.title);
            let _ = write!(
                svg,
                r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#fafafa" stroke="#bbb"/>"##,
                area.left, area.top, area.width, area.height
            );
            text(
                svg,
                area.left + area.width / 2.0,
                area.top + area.height / 2.0,
                "middle",
                13.0,
                note,
            );
            return;
        }
        let x = Mapping::fit(&self.x, self.values(true), area.left, area.width, false);
        let y = Mapping::fit(&self.y, self.values(false), area.top, area.height, true);
        let _ = write!(
            svg,
            r#"<clipPath id="{id}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}"/></clipPath>"#,
            area.left, area.top, area.width, area.height
        );
        text(svg, area.left, y0 + 22.0, "start", 14.0, &self.title);
        for shade in &self.shades {
            let (a, b) = (x.pixel(shade.from), x.pixel(shade.to));
            let (a, b) = (a.max(area.left), b.min(area.left + area.width));
            if b > a {
                let _ = write!(
                    svg,
                    r##"<rect x="{a:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#f0f0f0"/>"##,
                    area.top,
                    b - a,
                    area.height
                );
                if !shade.label.is_empty() {
                    text(svg, a + 4.0, area.top + 14.0, "start", 11.0, &shade.label);
                }
            }
        }
        self.axes(svg, &area, &x, &y);
        let _ = write!(svg, r#"<g clip-path="url(#{id})">"#);
        for (i, s) in self.series.iter().enumerate() {
            let colour = s.colour.unwrap_or(PALETTE[i % PALETTE.len()]);
            for run in line_runs(s, &x, &y, area.width) {
                polyline(svg, &run, colour, s.dash);
            }
        }
        let mut verticals = 0;
        for m in &self.marks {
            draw_mark(svg, m, &area, &x, &y, verticals);
            verticals += match m {
                Mark::Vertical { .. } => 1,
                Mark::Rule { label, .. } => !label.is_empty() as usize,
                _ => 0,
            };
        }
        svg.push_str("</g>");
        self.legend(svg, &area);
    }

    /// Every x (or y) of the series and the marks, for fitting a range.
    fn values(&self, x: bool) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(move |p| if x { p.0 } else { p.1 }))
            .collect();
        for m in &self.marks {
            match (m, x) {
                (Mark::Vertical { x: mx, .. }, true) => v.push(*mx),
                (Mark::Horizontal { y: my, .. }, false) => v.push(*my),
                (Mark::Point { x: mx, .. }, true) => v.push(*mx),
                (Mark::Point { y: my, .. }, false) => v.push(*my),
                (Mark::Rule { x: mx, .. }, true) => v.push(*mx),
                (Mark::Circle { x: mx, .. }, true) => v.push(*mx),
                (Mark::Circle { y: my, .. }, false) => v.push(*my),
                _ => {}
            }
        }
        if x {
            v.extend(self.shades.iter().flat_map(|s| [s.from, s.to]));
        }
        v
    }

    fn axes(&self, svg: &mut String, area: &Area, x: &Mapping, y: &Mapping) {
        let bottom = area.top + area.height;
        for (value, label) in x.ticks() {
            let px = x.pixel(value);
            let _ = write!(
                svg,
                r##"<line x1="{px:.1}" y1="{:.1}" x2="{px:.1}" y2="{bottom:.1}" stroke="#e4e4e4"/>"##,
                area.top
            );
            text(svg, px, bottom + 15.0, "middle", 11.0, &label);
        }
        for (value, label) in y.ticks() {
            let py = y.pixel(value);
            let _ = write!(
                svg,
                r##"<line x1="{:.1}" y1="{py:.1}" x2="{:.1}" y2="{py:.1}" stroke="#e4e4e4"/>"##,
                area.left,
                area.left + area.width
            );
            text(svg, area.left - 5.0, py + 4.0, "end", 11.0, &label);
        }
        let _ = write!(
            svg,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#444"/>"##,
            area.left, area.top, area.width, area.height
        );
        text(
            svg,
            area.left + area.width / 2.0,
            bottom + 34.0,
            "middle",
            12.0,
            &self.x.title,
        );
        let (tx, ty) = (area.left - 60.0, area.top + area.height / 2.0);
        let _ = write!(
            svg,
            r#"<text x="{tx:.1}" y="{ty:.1}" text-anchor="middle" font-size="12" transform="rotate(-90 {tx:.1} {ty:.1})">{}</text>"#,
            escape(&self.y.title)
        );
    }

    fn legend(&self, svg: &mut String, area: &Area) {
        let entries: Vec<(usize, &Series)> = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.label.is_empty())
            .collect();
        if entries.is_empty() {
            return;
        }
        // Width from the longest label at about 7 px a character (12 px sans-serif).
        let longest = entries
            .iter()
            .map(|(_, s)| s.label.chars().count())
            .max()
            .unwrap_or(0);
        let w = 40.0 + 7.0 * longest as f64;
        let h = 8.0 + 16.0 * entries.len() as f64;
        let (x0, y0) = (area.left + area.width - w - 8.0, area.top + 8.0);
        let _ = write!(
            svg,
            r##"<rect x="{x0:.1}" y="{y0:.1}" width="{w:.1}" height="{h:.1}" fill="white" fill-opacity="0.85" stroke="#bbb"/>"##
        );
        for (row, (i, s)) in entries.iter().enumerate() {
            let y = y0 + 14.0 + 16.0 * row as f64;
            let colour = s.colour.unwrap_or(PALETTE[i % PALETTE.len()]);
            polyline(
                svg,
                &[(x0 + 6.0, y - 4.0), (x0 + 30.0, y - 4.0)],
                colour,
                s.dash,
            );
            text(svg, x0 + 36.0, y, "start", 12.0, &s.label);
        }
    }
}

/// The plot area, px.
struct Area {
    left: f64,
    top: f64,
    width: f64,
    height: f64,
}

/// Data range of one axis and its map onto pixels.
struct Mapping {
    scale: Scale,
    /// in data units (log axes: decades as powers of ten)
    low: f64,
    high: f64,
    /// log axes: the integer decades of `low` and `high`
    decades: (i32, i32),
    /// pixel of `low` and pixels per unit (per decade on log axes); y runs upwards
    origin: f64,
    length: f64,
    flip: bool,
    /// the range was given, so data beyond it is clamped (see [`Mapping::pixel`])
    fixed: bool,
}

impl Mapping {
    fn fit(axis: &Axis, values: Vec<f64>, origin: f64, length: f64, flip: bool) -> Mapping {
        let finite = values.into_iter().filter(|v| v.is_finite());
        let (low, high, decades) = match axis.scale {
            Scale::Linear => {
                let (lo, hi) = axis.range.unwrap_or_else(|| {
                    let (lo, hi) = min_max(finite);
                    tidy_range(lo, hi)
                });
                (lo, hi, (0, 0))
            }
            Scale::Log => {
                let (lo, hi) = axis
                    .range
                    .unwrap_or_else(|| min_max(finite.filter(|&v| v > 0.0)));
                let (mut a, mut b) = (decade_floor(lo), decade_ceil(hi));
                if b <= a {
                    (a, b) = (a - 1, a + 1);
                }
                match axis.range {
                    Some(r) => (r.0, r.1, (a, b)),
                    None => (power_of_ten(a), power_of_ten(b), (a, b)),
                }
            }
        };
        Mapping {
            scale: axis.scale,
            low,
            high,
            decades,
            origin,
            length,
            flip,
            fixed: axis.range.is_some(),
        }
    }

    /// Fraction 0..1 along the axis.
    fn fraction(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.low) / (self.high - self.low),
            Scale::Log => {
                let (lo, hi) = (self.low.log10(), self.high.log10());
                (v.log10() - lo) / (hi - lo)
            }
        }
    }

    /// The pixel of v. Data beyond a given range is pulled in to just outside it, where the
    /// clip hides it: the line still leaves the plot there, and values that are rounding noise
    /// (a PSD far below a log axis, 1e-30 and machine-dependent) never reach the file.
    fn pixel(&self, v: f64) -> f64 {
        let f = self.fraction(v);
        let f = if self.fixed {
            f.clamp(-OUTSIDE_FRACTION, 1.0 + OUTSIDE_FRACTION)
        } else {
            f
        };
        self.at_fraction(f)
    }

    fn at_fraction(&self, f: f64) -> f64 {
        if self.flip {
            self.origin + self.length - f * self.length
        } else {
            self.origin + f * self.length
        }
    }

    /// Tick values and labels inside the range.
    fn ticks(&self) -> Vec<(f64, String)> {
        match self.scale {
            Scale::Linear => {
                let (step, exponent) = nice_step(self.high - self.low);
                let decimals = (-exponent).max(0) as usize;
                let first = (self.low / step - 1e-9).ceil() as i64;
                let last = (self.high / step + 1e-9).floor() as i64;
                (first..=last)
                    .map(|k| {
                        let v = k as f64 * step;
                        let label = format!("{v:.decimals$}");
                        let label = if label
                            .trim_start_matches('-')
                            .trim_matches(['0', '.'])
                            .is_empty()
                        {
                            "0".to_string()
                        } else {
                            label
                        };
                        (v, label)
                    })
                    .collect()
            }
            Scale::Log => {
                let (a, b) = self.decades;
                let every = if b - a > MAX_LABELLED_DECADES { 2 } else { 1 };
                (a..=b)
                    .filter(|k| (k - a) % every == 0)
                    .map(power_of_ten)
                    .filter(|&v| v >= self.low * (1.0 - 1e-12) && v <= self.high * (1.0 + 1e-12))
                    .map(|v| (v, decade_label(v)))
                    .collect()
            }
        }
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

/// Limits on multiples of the tick step around `[lo, hi]`; a range that starts near 0 starts
/// at 0.
fn tidy_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo == hi {
        (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
    } else {
        (lo, hi)
    };
    let lo = if lo > 0.0 && lo < 0.25 * hi { 0.0 } else { lo };
    let hi = if hi < 0.0 && hi > 0.25 * lo { 0.0 } else { hi };
    let (step, _) = nice_step(hi - lo);
    ((lo / step).floor() * step, (hi / step).ceil() * step)
}

/// The decimal exponent of |v| > 0, from Rust's own (exact, portable) formatting.
fn decimal_exponent(v: f64) -> i32 {
    let s = format!("{:e}", v.abs());
    s.split('e')
        .nth(1)
        .and_then(|e| e.parse().ok())
        .unwrap_or(0)
}

fn power_of_ten(k: i32) -> f64 {
    format!("1e{k}").parse().expect("a power of ten parses")
}

/// The largest k with 10^k ≤ v (v > 0).
fn decade_floor(v: f64) -> i32 {
    decimal_exponent(v)
}

/// The smallest k with 10^k ≥ v (v > 0).
fn decade_ceil(v: f64) -> i32 {
    let k = decimal_exponent(v);
    if v > power_of_ten(k) {
        k + 1
    } else {
        k
    }
}

/// The step 1, 2 or 5 × 10^k that gives about six ticks over `span`, and k.
fn nice_step(span: f64) -> (f64, i32) {
    let raw = span / 6.0;
    let mut k = decimal_exponent(raw);
    let m = raw / power_of_ten(k);
    let mantissa = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        k += 1;
        1.0
    };
    (mantissa * power_of_ten(k), k)
}

fn decade_label(v: f64) -> String {
    let k = decimal_exponent(v);
    if (-3..=4).contains(&k) {
        let decimals = (-k).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("1e{k}")
    }
}

/// The series' points as pixel runs, broken where a log axis meets a value ≤ 0 or a value is
/// not finite; reduced to per-column min/max when x increases and there are many points.
fn line_runs(s: &Series, x: &Mapping, y: &Mapping, width: f64) -> Vec<Vec<(f64, f64)>> {
    let usable = |v: f64, m: &Mapping| v.is_finite() && (m.scale == Scale::Linear || v > 0.0);
    let increasing = s.points.windows(2).all(|w| w[1].0 >= w[0].0);
    let reduce = increasing && s.points.len() as f64 > POINTS_PER_COLUMN * width;
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut column: Option<Column> = None;
    for (seq, &(vx, vy)) in s.points.iter().enumerate() {
        if !usable(vx, x) || !usable(vy, y) {
            if let Some(c) = column.take() {
                c.push_to(&mut run);
            }
            if run.len() > 1 {
                runs.push(std::mem::take(&mut run));
            }
            run.clear();
            continue;
        }
        let (px, py) = (x.pixel(vx), y.pixel(vy));
        if !reduce {
            run.push((px, py));
            continue;
        }
        let index = px.floor() as i64;
        match &mut column {
            Some(c) if c.index == index => c.add(py, seq),
            _ => {
                if let Some(c) = column.take() {
                    c.push_to(&mut run);
                }
                column = Some(Column {
                    index,
                    low: (py, seq),
                    high: (py, seq),
                });
            }
        }
    }
    if let Some(c) = column.take() {
        c.push_to(&mut run);
    }
    if run.len() > 1 {
        runs.push(run);
    }
    runs
}

/// One pixel column of a reduced series: its extreme pixels and where they came in the series.
struct Column {
    index: i64,
    low: (f64, usize),
    high: (f64, usize),
}

impl Column {
    fn add(&mut self, py: f64, seq: usize) {
        if py < self.low.0 {
            self.low = (py, seq);
        }
        if py > self.high.0 {
            self.high = (py, seq);
        }
    }

    /// The extremes at the column's centre, in series order.
    fn push_to(&self, run: &mut Vec<(f64, f64)>) {
        let px = self.index as f64 + 0.5;
        let (first, second) = if self.low.1 <= self.high.1 {
            (self.low.0, self.high.0)
        } else {
            (self.high.0, self.low.0)
        };
        run.push((px, first));
        if second != first {
            run.push((px, second));
        }
    }
}

fn polyline(svg: &mut String, points: &[(f64, f64)], colour: &str, dash: Dash) {
    let mut p = String::new();
    for &(x, y) in points {
        let _ = write!(p, "{x:.1},{y:.1} ");
    }
    let dash = match dash {
        Dash::Solid => "",
        Dash::Dashed => r#" stroke-dasharray="6 4""#,
        Dash::Dotted => r#" stroke-dasharray="2 3""#,
    };
    let _ = write!(
        svg,
        r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.2" stroke-linejoin="round"{dash}/>"#,
        p.trim_end()
    );
}

/// Draws a mark; `vertical_index` counts the vertical marks before it, whose labels are
/// staggered so that neighbours do not overwrite each other.
fn draw_mark(
    svg: &mut String,
    mark: &Mark,
    area: &Area,
    x: &Mapping,
    y: &Mapping,
    vertical_index: usize,
) {
    let dashed = |svg: &mut String, (x1, y1): (f64, f64), (x2, y2): (f64, f64)| {
        let _ = write!(
            svg,
            r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{MARK_COLOUR}" stroke-dasharray="4 3"/>"#
        );
    };
    let coloured_label = |svg: &mut String,
                          px: f64,
                          py: f64,
                          anchor: &str,
                          s: &str,
                          colour: &str| {
        let _ = write!(
            svg,
            r#"<text x="{px:.1}" y="{py:.1}" text-anchor="{anchor}" font-size="11" fill="{colour}" stroke="white" stroke-width="3" paint-order="stroke">{}</text>"#,
            escape(s)
        );
    };
    let label = |svg: &mut String, px: f64, py: f64, anchor: &str, s: &str| {
        coloured_label(svg, px, py, anchor, s, MARK_COLOUR)
    };
    let right = area.left + area.width;
    match mark {
        Mark::Vertical { x: v, label: s } => {
            let px = x.pixel(*v);
            dashed(svg, (px, area.top), (px, area.top + area.height));
            let row = (vertical_index % LABEL_ROWS) as f64;
            label(svg, px + 3.0, area.top + 12.0 + 13.0 * row, "start", s);
        }
        Mark::Horizontal { y: v, label: s } => {
            let py = y.pixel(*v);
            dashed(svg, (area.left, py), (right, py));
            label(svg, area.left + 4.0, py - 3.0, "start", s);
        }
        Mark::Point {
            x: vx,
            y: vy,
            label: s,
        } => {
            let (px, py) = (x.pixel(*vx), y.pixel(*vy));
            let _ = write!(
                svg,
                r#"<path d="M{:.1},{:.1}L{:.1},{:.1}M{:.1},{:.1}L{:.1},{:.1}" stroke="{MARK_COLOUR}" stroke-width="2"/>"#,
                px - 5.0,
                py - 5.0,
                px + 5.0,
                py + 5.0,
                px - 5.0,
                py + 5.0,
                px + 5.0,
                py - 5.0
            );
            let anchor = if px > area.left + 0.75 * area.width {
                "end"
            } else {
                "start"
            };
            let dx = if anchor == "end" { -8.0 } else { 8.0 };
            label(svg, px + dx, py - 6.0, anchor, s);
        }
        Mark::Rule {
            x: v,
            label: s,
            colour,
        } => {
            let px = x.pixel(*v);
            let _ = write!(
                svg,
                r#"<line x1="{px:.1}" y1="{:.1}" x2="{px:.1}" y2="{:.1}" stroke="{colour}" stroke-dasharray="4 3"/>"#,
                area.top,
                area.top + area.height
            );
            if !s.is_empty() {
                let row = (vertical_index % LABEL_ROWS) as f64;
                let py = area.top + 12.0 + 13.0 * row;
                if px > area.left + 0.75 * area.width {
                    coloured_label(svg, px - 3.0, py, "end", s, colour);
                } else {
                    coloured_label(svg, px + 3.0, py, "start", s, colour);
                }
            }
        }
        Mark::Circle {
            x: vx,
            y: vy,
            label: s,
            colour,
        } => {
            let (px, py) = (x.pixel(*vx), y.pixel(*vy));
            let _ = write!(
                svg,
                r#"<circle cx="{px:.1}" cy="{py:.1}" r="3" fill="none" stroke="{colour}"/>"#
            );
            let anchor = if px > area.left + 0.75 * area.width {
                "end"
            } else {
                "start"
            };
            let dx = if anchor == "end" { -5.0 } else { 5.0 };
            // above the circle, or below it when that would leave the plot area (the clip)
            let ly = if py - 4.0 < area.top + 11.0 {
                py + 14.0
            } else {
                py - 4.0
            };
            coloured_label(svg, px + dx, ly, anchor, s, colour);
        }
    }
}

/// Panels one above the other in one SVG document, each at its own size, under a title and
/// a legend: one line of text a colour swatch, in order.
pub fn stack(panels: &[Chart], title: &str, legend: &[(&str, String)]) -> String {
    const LEFT: f64 = MARGIN.0;
    let header = 38.0 + 14.0 * legend.len() as f64;
    let width = panels.iter().map(|p| p.size.0).fold(0.0, f64::max);
    let height = header + panels.iter().map(|p| p.size.1).sum::<f64>();
    let mut svg = String::new();
    let _ = write!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">"#
    );
    svg.push_str(r#"<rect width="100%" height="100%" fill="white"/>"#);
    text(&mut svg, LEFT, 24.0, "start", 15.0, title);
    for (i, (colour, line)) in legend.iter().enumerate() {
        let y = 44.0 + 14.0 * i as f64;
        let _ = write!(
            svg,
            r#"<line x1="{LEFT:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="2"/>"#,
            y - 4.0,
            LEFT + 18.0,
            y - 4.0
        );
        text(&mut svg, LEFT + 24.0, y, "start", 12.0, line);
    }
    let mut y0 = header;
    for p in panels {
        p.render_into(&mut svg, 0.0, y0, p.size.0, p.size.1);
        y0 += p.size.1;
    }
    svg.push_str("</svg>\n");
    svg
}

/// The smallest multiple of a tidy step (1, 2 or 5 × 10^k, about a sixth of v) at or above
/// v > 0: an axis limit, from the same portable arithmetic as the ticks.
pub fn tidy_limit(v: f64) -> f64 {
    let (step, _) = nice_step(v);
    (v / step).ceil() * step
}

/// The smallest k with 10^k ≥ v > 0, as the ticks place decades.
pub fn decade_above(v: f64) -> i32 {
    decade_ceil(v)
}

/// 10^k, parsed rather than computed, so the same on every machine.
pub fn decade(k: i32) -> f64 {
    power_of_ten(k)
}

/// A text element at (x, y), its content escaped.
pub(crate) fn text(svg: &mut String, x: f64, y: f64, anchor: &str, size: f64, content: &str) {
    let _ = write!(
        svg,
        r#"<text x="{x:.1}" y="{y:.1}" text-anchor="{anchor}" font-size="{size}">{}</text>"#,
        escape(content)
    );
}

/// Text escaped for SVG content and attributes.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> Chart {
        Chart::new("t", Axis::linear("x [s]"), Axis::log("y [m]"))
            .series(Series::new("a", vec![(0.0, 1e-3), (1.0, 0.1), (2.0, 10.0)]))
            .series(Series::new("b", vec![(0.0, 0.0), (1.0, 1.0)]).dash(Dash::Dashed))
            .mark(Mark::Point {
                x: 1.0,
                y: 2.0,
                label: "paper".into(),
            })
    }

    #[test]
    fn same_data_same_bytes_and_a_legend_entry_per_labelled_series() {
        let (a, b) = (chart().svg(), chart().svg());
        assert_eq!(a, b);
        assert!(a.starts_with("<svg") && a.ends_with("</svg>\n"));
        assert_eq!(
            a.matches("<polyline").count(),
            1 + 2,
            "a's line (b keeps one point on the log axis: no line), two legend swatches"
        );
        assert!(a.contains(">paper</text>"));
    }

    #[test]
    fn log_axis_breaks_at_non_positive_values_and_labels_decades() {
        let svg = chart().svg();
        // series b has (0, 0): a log axis drops it, leaving one point, so no line for b
        assert!(svg.contains(">0.001</text>") && svg.contains(">10</text>"));
        assert!(
            svg.contains(r#"stroke-dasharray="6 4""#),
            "b's legend swatch"
        );
    }

    #[test]
    fn long_series_are_reduced_to_column_envelopes_keeping_the_peak() {
        let n = 100_000;
        let points: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                (
                    i as f64,
                    if i == 54_321 {
                        5.0
                    } else {
                        (i as f64 * 0.1).sin()
                    },
                )
            })
            .collect();
        let svg = Chart::new("long", Axis::linear("x"), Axis::linear("y"))
            .series(Series::new("", points))
            .svg();
        assert!(svg.len() < 40_000, "{} bytes", svg.len());
        // the peak at 5 is the top of the fitted range, the top edge of the plot area
        assert!(
            svg.contains(&format!(",{:.1} ", MARGIN.2))
                || svg.contains(&format!(",{:.1}\"", MARGIN.2))
        );
    }

    #[test]
    fn stacked_panels_have_their_own_clip_and_draw_shades_rules_circles_and_notes() {
        let panel = chart()
            .shade(Shade {
                from: 0.0,
                to: 0.5,
                label: "settle".into(),
            })
            .mark(Mark::Rule {
                x: 1.5,
                label: "tone".into(),
                colour: "#123456",
            })
            .mark(Mark::Circle {
                x: 1.0,
                y: 0.1,
                label: "peak".into(),
                colour: "#123456",
            });
        let empty = Chart::new("e", Axis::linear("x"), Axis::linear("y")).note("no data");
        let svg = stack(&[panel, empty], "title", &[("#000", "legend".into())]);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains(r#"clipPath id="plot-area-0-52""#));
        assert!(svg.contains(r##"fill="#f0f0f0""##) && svg.contains(">settle</text>"));
        assert!(svg.contains(">tone</text>") && svg.contains("<circle"));
        assert!(svg.contains(">no data</text>") && svg.contains(">legend</text>"));
        assert_eq!(
            svg.matches("<clipPath").count(),
            1,
            "a note panel has no plot"
        );
    }

    #[test]
    fn ticks_and_exponents_come_from_formatting() {
        assert_eq!(decimal_exponent(0.001), -3);
        assert_eq!(decimal_exponent(999.0), 2);
        assert_eq!((decade_floor(0.02), decade_ceil(0.02)), (-2, -1));
        assert_eq!(decade_ceil(100.0), 2);
        assert_eq!(nice_step(6.0), (1.0, 0));
        assert_eq!(nice_step(0.12).1, -2);
        assert_eq!(tidy_range(0.3, 9.7), (0.0, 10.0));
    }
}
