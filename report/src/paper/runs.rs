//! The paper's presets run through the scenario engine, and the channels the sections read.

use crate::chart::{Shade, LIFT_OFF_FILL};
use crate::ReportError;
use agrivib_scenarios::limits::DEFAULT_SAMPLE_RATE_HZ;
use agrivib_scenarios::request::preset_scenario;
use agrivib_scenarios::{
    time_series_columns, Block, ChannelResult, CompareResult, PsdSettings, RunResult, Scenario,
    ScenarioResult, SeriesFormat, TimeSeriesRequest,
};

/// The largest |x| of the samples in `[from_s, to_s)` and its time, s (x sampled at
/// `rate_hz` from t = 0).
pub(super) fn max_abs_in(x: &[f64], rate_hz: f64, from_s: f64, to_s: f64) -> (f64, f64) {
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

/// A preset's scenario, changed by `change`, then validated (every default filled in).
pub(super) fn preset(
    name: &str,
    change: impl FnOnce(&mut Scenario),
) -> Result<Scenario, ReportError> {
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
pub(super) fn preset_as_is(name: &str) -> Result<Scenario, ReportError> {
    preset(name, |_| {})
}

/// A time series of every sample, as JSON arrays.
pub(super) fn full_series() -> Option<TimeSeriesRequest> {
    Some(TimeSeriesRequest {
        rate_hz: Some(DEFAULT_SAMPLE_RATE_HZ),
        format: SeriesFormat::Json,
        // every sample: no decimation, nothing to filter
        filter: None,
    })
}

pub(super) fn run(name: &str, s: &Scenario) -> Result<ScenarioResult, ReportError> {
    agrivib_scenarios::run(s, &mut |_| true).map_err(|source| ReportError::Run {
        name: name.to_string(),
        source,
    })
}

/// A `random_road` or `block_test` run of a preset's scenario.
pub(super) fn run_one(name: &str, s: &Scenario) -> Result<RunResult, ReportError> {
    match run(name, s)? {
        ScenarioResult::Run(r) => Ok(*r),
        _ => Err(ReportError::missing(format!(
            "preset {name}: another kind of result where one run was expected"
        ))),
    }
}

/// A `compare` run of a preset's scenario.
pub(super) fn run_compare(name: &str, s: &Scenario) -> Result<CompareResult, ReportError> {
    match run(name, s)? {
        ScenarioResult::Compare(c) => Ok(*c),
        _ => Err(ReportError::missing(format!(
            "preset {name}: another kind of result where a compare result was expected"
        ))),
    }
}

/// The lift-off of a run in one cell: each wheel with a share above zero, its share of the
/// analysed time, first time and smallest total load; "none" when no wheel leaves the ground.
pub(super) fn lift_off_text(r: &RunResult) -> Result<String, ReportError> {
    use super::format::{num, num_digits, val};
    let l = r
        .lift_off
        .as_ref()
        .ok_or_else(|| ReportError::missing("a time run without its lift-off report"))?;
    let lifted: Vec<String> = l
        .wheels
        .iter()
        .enumerate()
        .filter(|(_, w)| w.share > 0.0)
        .map(|(i, w)| {
            format!(
                "wheel {} {} % (first at {} s, min {} kN)",
                i + 1,
                num_digits(100.0 * w.share, 3),
                val(w.first_s.unwrap_or(f64::NAN)),
                num(w.min_total_load_n / 1e3)
            )
        })
        .collect();
    Ok(if lifted.is_empty() {
        "none".into()
    } else {
        lifted.join("; ")
    })
}

/// The outputs whose histories say where a wheel is off the ground: the total tyre loads.
pub(super) const TYRE_TOTAL_OUTPUTS: [&str; 6] = [
    "F_tyre_total_1",
    "F_tyre_total_2",
    "F_tyre_total_3",
    "F_tyre_total_4",
    "F_tyre_total_5",
    "F_tyre_total_6",
];

/// The bands, s from rest, in which a wheel of any of `runs` is off the ground (a total tyre
/// load `F_tyre_total_i` below zero in its history, the settle time included, which the
/// lift-off report leaves out), up to `to_s`: each run of samples widened by half a sample on
/// either side so that a single sample shows; the first labelled.
pub(super) fn lift_off_shades(runs: &[&RunResult], to_s: f64) -> Result<Vec<Shade>, ReportError> {
    let mut bands: Vec<(f64, f64)> = Vec::new();
    for r in runs {
        let ts = time_series_columns(r)
            .ok_or_else(|| ReportError::missing("a run without its time series"))?;
        let loads: Vec<&Vec<f64>> = TYRE_TOTAL_OUTPUTS
            .iter()
            .map(|name| {
                ts.columns
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, v)| v)
                    .ok_or_else(|| ReportError::missing(format!("a run without {name}")))
            })
            .collect::<Result<_, _>>()?;
        let half = 0.5 / ts.rate_hz;
        let samples = loads.iter().map(|v| v.len()).min().unwrap_or(0);
        let last = ((to_s * ts.rate_hz).floor() as usize + 1).min(samples);
        let mut open: Option<usize> = None;
        for k in 0..=last {
            let off = k < last && loads.iter().any(|v| v[k] < 0.0);
            match (off, open) {
                (true, None) => open = Some(k),
                (false, Some(a)) => {
                    let t = |k: usize| k as f64 / ts.rate_hz;
                    bands.push((t(a) - half, (t(k - 1) + half).min(to_s)));
                    open = None;
                }
                _ => {}
            }
        }
    }
    bands.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(bands
        .into_iter()
        .enumerate()
        .map(|(k, (from, to))| Shade {
            from: from.max(0.0),
            to,
            label: if k == 0 {
                "lift-off".into()
            } else {
                String::new()
            },
            fill: LIFT_OFF_FILL,
        })
        .collect())
}

/// The lift-off row of a section's comparison: `sides` are (label, run).
pub(super) fn lift_off_row(sides: &[(&str, &RunResult)]) -> Result<[String; 5], ReportError> {
    use super::format::num;
    let mut ours = Vec::new();
    for (label, run) in sides {
        ours.push(format!("{label}: {}", lift_off_text(run)?));
    }
    let loads = &sides[0].1.lift_off.as_ref().expect("checked above").wheels;
    Ok(super::format::row(
        "lift-off: share of the analysed time with a tyre's total load F_static + F_tyre below zero",
        "not stated",
        &ours.join(" — "),
        "–",
        &format!(
            "static loads {} kN (front) and {} kN (middle, rear); where the total load is below zero the linear tyre pulls on the road (the paper's model does too), so the results there are not physical",
            num(loads[0].static_load_n / 1e3),
            num(loads[2].static_load_n / 1e3)
        ),
    ))
}

/// A block's start, filled in by validation.
pub(super) fn position(b: &Block) -> f64 {
    b.position.expect("validate fills in the block positions")
}

/// A block's flat top, filled in by validation.
pub(super) fn top_length(b: &Block) -> f64 {
    b.length.expect("validate fills in the block lengths")
}

/// A channel's statistics.
pub(super) fn channel<'a>(r: &'a RunResult, name: &str) -> Result<&'a ChannelResult, ReportError> {
    r.channels
        .get(name)
        .ok_or_else(|| ReportError::missing(format!("result has no channel {name}")))
}

/// One channel of a result: its history (from rest), PSD and statistics.
pub(super) struct Channel {
    pub(super) history: Vec<f64>,
    pub(super) rate_hz: f64,
    pub(super) frequency_hz: Vec<f64>,
    pub(super) density: Vec<f64>,
    /// Bin spacing of the PSD, Hz.
    pub(super) resolution_hz: f64,
    pub(super) rms: f64,
    pub(super) max_abs: f64,
    pub(super) ride_max: (f64, f64),
}

impl Channel {
    pub(super) fn of(result: &RunResult, name: &str) -> Result<Channel, ReportError> {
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
            resolution_hz: match c.psd.settings {
                PsdSettings::Welch { resolution_hz, .. }
                | PsdSettings::Spectral { resolution_hz, .. } => resolution_hz,
            },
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

    /// Density at the bin nearest `f`.
    pub(super) fn density_at(&self, f: f64) -> f64 {
        let k = (f / self.resolution_hz).round() as usize;
        self.density.get(k).copied().unwrap_or(f64::NAN)
    }

    /// `Σ density · df` over the bins in `[lo, hi)`.
    pub(super) fn band(&self, lo: f64, hi: f64) -> f64 {
        self.frequency_hz
            .iter()
            .zip(&self.density)
            .filter(|(&f, _)| f >= lo && f < hi)
            .map(|(_, d)| d)
            .sum::<f64>()
            * self.resolution_hz
    }

    pub(super) fn psd_points(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        self.frequency_hz
            .iter()
            .zip(&self.density)
            .filter(|(&f, _)| f >= lo && f <= hi)
            .map(|(&f, &d)| (f, d))
            .collect()
    }

    pub(super) fn history_points(&self, to_s: f64) -> Vec<(f64, f64)> {
        let n = ((to_s * self.rate_hz).round() as usize + 1).min(self.history.len());
        (0..n)
            .map(|k| (k as f64 / self.rate_hz, self.history[k]))
            .collect()
    }

    /// The highest local maxima of the density in `[lo, hi]`, highest first.
    pub(super) fn local_peaks(&self, lo: f64, hi: f64, count: usize) -> Vec<(f64, f64)> {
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
pub(super) fn tone(
    result: &RunResult,
    name: &str,
    source: &str,
) -> Result<(f64, f64, f64), ReportError> {
    let t = channel(result, name)?
        .tones
        .iter()
        .flatten()
        .find(|t| t.source == source)
        .ok_or_else(|| ReportError::missing(format!("no {source} tone in {name}")))?;
    Ok((t.frequency_hz, t.amplitude, t.power))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_maximum_reports_value_and_time() {
        let x = [0.0, 1.0, -3.0, 2.0];
        assert_eq!(max_abs_in(&x, 1.0, 0.0, 4.0), (3.0, 2.0));
        assert_eq!(max_abs_in(&x, 1.0, 3.0, 4.0), (2.0, 3.0));
    }
}
