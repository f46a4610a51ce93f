//! Axes: the plot area, the map of data onto pixels, ticks and decades, all from the
//! decimal exponents of Rust's float formatting.

use super::*;

/// The plot area, px.
pub(super) struct Area {
    pub(super) left: f64,
    pub(super) top: f64,
    pub(super) width: f64,
    pub(super) height: f64,
}

/// Data range of one axis and its map onto pixels.
pub(super) struct Mapping {
    pub(super) scale: Scale,
    /// in data units (log axes: decades as powers of ten)
    pub(super) low: f64,
    pub(super) high: f64,
    /// log axes: the integer decades of `low` and `high`
    pub(super) decades: (i32, i32),
    /// pixel of `low` and pixels per unit (per decade on log axes); y runs upwards
    pub(super) origin: f64,
    pub(super) length: f64,
    pub(super) flip: bool,
    /// the range was given, so data beyond it is clamped (see [`Mapping::pixel`])
    pub(super) fixed: bool,
}

impl Mapping {
    pub(super) fn fit(
        axis: &Axis,
        values: Vec<f64>,
        origin: f64,
        length: f64,
        flip: bool,
    ) -> Mapping {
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
    pub(super) fn fraction(&self, v: f64) -> f64 {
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
    pub(super) fn pixel(&self, v: f64) -> f64 {
        let f = self.fraction(v);
        let f = if self.fixed {
            f.clamp(-OUTSIDE_FRACTION, 1.0 + OUTSIDE_FRACTION)
        } else {
            f
        };
        self.at_fraction(f)
    }

    pub(super) fn at_fraction(&self, f: f64) -> f64 {
        if self.flip {
            self.origin + self.length - f * self.length
        } else {
            self.origin + f * self.length
        }
    }

    /// Tick values and labels inside the range.
    pub(super) fn ticks(&self) -> Vec<(f64, String)> {
        match self.scale {
            Scale::Linear => {
                let (step, exponent) = nice_step(self.high - self.low);
                let decimals = (-exponent).max(0) as usize;
                // Seven digits and more would run into the axis title: 2.5e8, not 250000000,
                // every tick with the largest one's exponent and the step's digits.
                let largest = self.low.abs().max(self.high.abs());
                let scientific = largest >= 1e6;
                let common = decimal_exponent(largest);
                let digits = (common - exponent).max(0) as usize;
                let first = (self.low / step - 1e-9).ceil() as i64;
                let last = (self.high / step + 1e-9).floor() as i64;
                (first..=last)
                    .map(|k| {
                        let v = k as f64 * step;
                        let label = if scientific && v != 0.0 {
                            format!("{:.digits$}e{common}", v / power_of_ten(common))
                        } else {
                            format!("{v:.decimals$}")
                        };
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

pub(super) fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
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
pub(super) fn tidy_range(lo: f64, hi: f64) -> (f64, f64) {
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
pub(super) fn decimal_exponent(v: f64) -> i32 {
    let s = format!("{:e}", v.abs());
    s.split('e')
        .nth(1)
        .and_then(|e| e.parse().ok())
        .unwrap_or(0)
}

pub(super) fn power_of_ten(k: i32) -> f64 {
    format!("1e{k}").parse().expect("a power of ten parses")
}

/// The largest k with 10^k ≤ v (v > 0).
pub(super) fn decade_floor(v: f64) -> i32 {
    decimal_exponent(v)
}

/// The smallest k with 10^k ≥ v (v > 0).
pub(super) fn decade_ceil(v: f64) -> i32 {
    let k = decimal_exponent(v);
    if v > power_of_ten(k) {
        k + 1
    } else {
        k
    }
}

/// The step 1, 2 or 5 × 10^k that gives about six ticks over `span`, and k.
pub(super) fn nice_step(span: f64) -> (f64, i32) {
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

pub(super) fn decade_label(v: f64) -> String {
    let k = decimal_exponent(v);
    if (-3..=4).contains(&k) {
        let decimals = (-k).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("1e{k}")
    }
}
