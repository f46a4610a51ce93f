//! Every preset (plus a spectral run and a CSV time series) gives the results it gave before
//! the engine moved into this crate: every field and value, timings aside. The stored results
//! and the commands that wrote them are in `tests/results-before/`.

use agrivib_scenarios::{run, ScenarioRequest};
use flate2::read::GzDecoder;
use serde_json::{json, Value};
use std::io::Read;
use std::path::Path;

/// Relative tolerance on every number (on an array element, relative to the array's largest
/// magnitude, so that PSD bins near zero are held to the same absolute accuracy as the peak).
/// The move itself gives bit-identical numbers; faster arithmetic that reorders sums (another
/// FFT size, a modal stepper) moves the last few digits, 1e-13 or so, and 1e-9 is far above
/// that and far below the 4 significant digits any document prints.
const TOLERANCE: f64 = 1e-9;

fn stored(name: &str) -> Value {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/results-before/{name}.json.gz"));
    let mut text = String::new();
    GzDecoder::new(std::fs::File::open(&path).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Fields added to the results since they were stored, each checked by its own tests: the
/// comparison leaves them out of the new result (and only them), so that every stored field
/// must still be there with its value. Each is a path of member names from a run's result
/// (or a compare side's, or a compare's own for `scenario.…`); `*` stands for every member
/// (every channel).
const ADDED_FIELDS: &[&str] = &[
    // issue 16: lift-off over the analysed time (scenarios/src/tests.rs)
    "lift_off",
    // issue 12: the ISO 2631-1 assessment of each acceleration channel and the daily exposure
    // it is made for (model/src/analysis/iso2631.rs tests, scenarios/src/tests.rs,
    // tests/python/test_analysis_scipy.py)
    "channels.*.iso2631",
    // issue 12: one-third-octave band spectra (model/src/analysis/octave.rs tests,
    // scenarios/src/ride_tests.rs, tests/python/test_analysis_scipy.py)
    "channels.*.third_octave",
    // issue 12: the warnings (lift-off's own warning, block passages) and the series filter,
    // which the presets turn off (scenarios/src/ride_tests.rs)
    "warnings",
    "scenario.time_series.filter",
    "scenario.exposure_h",
];

/// Removes every `timings` member (wall-clock, not a function of the scenario).
fn without_timings(v: &mut Value) {
    if let Value::Object(map) = v {
        map.remove("timings");
        map.values_mut().for_each(without_timings);
    }
}

/// Removes the member at `path` (names, `*` for every member); whether it was there.
fn remove_path(v: &mut Value, path: &[&str]) -> bool {
    let Value::Object(map) = v else { return false };
    match path {
        [] => false,
        [last] => map.remove(*last).is_some(),
        ["*", rest @ ..] => map
            .values_mut()
            .fold(false, |found, m| remove_path(m, rest) | found),
        [name, rest @ ..] => map.get_mut(*name).is_some_and(|m| remove_path(m, rest)),
    }
}

/// Removes the [`ADDED_FIELDS`] of the results (a run's, or a compare side's); whether any
/// was there.
fn without_added_fields(v: &mut Value) -> bool {
    let mut found = false;
    for field in ADDED_FIELDS {
        let path: Vec<&str> = field.split('.').collect();
        found |= remove_path(v, &path);
    }
    if let Value::Object(map) = v {
        for side in ["coupled", "road_only"] {
            if let Some(side) = map.get_mut(side) {
                found |= without_added_fields(side);
            }
        }
    }
    found
}

fn compare(path: &str, before: &Value, now: &Value, scale: Option<f64>) -> Result<(), String> {
    match (before, now) {
        (Value::Object(a), Value::Object(b)) => {
            let (ka, kb): (Vec<_>, Vec<_>) = (a.keys().collect(), b.keys().collect());
            if ka != kb {
                return Err(format!("{path}: fields {ka:?} became {kb:?}"));
            }
            a.iter()
                .try_for_each(|(k, v)| compare(&format!("{path}.{k}"), v, &b[k], None))
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(format!("{path}: {} entries became {}", a.len(), b.len()));
            }
            let largest = a
                .iter()
                .filter_map(Value::as_f64)
                .fold(0.0f64, |m, x| m.max(x.abs()));
            a.iter()
                .zip(b)
                .enumerate()
                .try_for_each(|(i, (x, y))| compare(&format!("{path}[{i}]"), x, y, Some(largest)))
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let scale = scale.unwrap_or(x.abs().max(y.abs()));
            if (x - y).abs() <= TOLERANCE * scale {
                Ok(())
            } else {
                Err(format!("{path}: {x} became {y}"))
            }
        }
        (Value::String(a), Value::String(b)) if path.ends_with(".csv") => compare_csv(path, a, b),
        (a, b) if a == b => Ok(()),
        (a, b) => Err(format!("{path}: {a} became {b}")),
    }
}

/// A CSV time series: the same header, and every cell within the tolerance of its column's
/// largest magnitude.
fn compare_csv(path: &str, before: &str, now: &str) -> Result<(), String> {
    let table = |text: &str| -> (String, Vec<Vec<f64>>) {
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("").to_string();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|c| c.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        (header, rows)
    };
    let ((ha, a), (hb, b)) = (table(before), table(now));
    if ha != hb || a.len() != b.len() {
        return Err(format!(
            "{path}: header {ha:?} / {} rows became {hb:?} / {} rows",
            a.len(),
            b.len()
        ));
    }
    let columns = a.first().map_or(0, Vec::len);
    for c in 0..columns {
        let largest = a.iter().fold(0.0f64, |m, r| m.max(r[c].abs()));
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            // Written so that a NaN on either side is a difference.
            let within = (x[c] - y[c]).abs() <= TOLERANCE * largest;
            if !within {
                return Err(format!(
                    "{path}: row {i}, column {c}: {} became {}",
                    x[c], y[c]
                ));
            }
        }
    }
    Ok(())
}

fn check(name: &str, request: Value) {
    let scenario = ScenarioRequest::scenario_from(&request).unwrap();
    let mut now = serde_json::to_value(run(&scenario, &mut |_| true).unwrap()).unwrap();
    let mut before = stored(name);
    without_timings(&mut now);
    without_timings(&mut before);
    assert!(
        !without_added_fields(&mut before.clone()),
        "{name}: a stored result already has an added field"
    );
    without_added_fields(&mut now);
    if let Err(e) = compare("", &before, &now, None) {
        panic!("{name}: {e}");
    }
}

#[test]
fn paper_random_road_d_30kmh() {
    check(
        "paper-random-road-d-30kmh",
        json!({"preset": "paper-random-road-d-30kmh"}),
    );
}

#[test]
fn paper_random_road_d_30kmh_road_only() {
    check(
        "paper-random-road-d-30kmh-road-only",
        json!({"preset": "paper-random-road-d-30kmh-road-only"}),
    );
}

#[test]
fn paper_two_block_10kmh() {
    check(
        "paper-two-block-10kmh",
        json!({"preset": "paper-two-block-10kmh"}),
    );
}

#[test]
fn paper_coupled_vs_road_only() {
    check(
        "paper-coupled-vs-road-only",
        json!({"preset": "paper-coupled-vs-road-only"}),
    );
}

#[test]
fn spectral() {
    check(
        "spectral",
        json!({"preset": "paper-random-road-d-30kmh", "overrides": {"method": "spectral", "time_series": null}}),
    );
}

#[test]
fn csv_time_series() {
    check(
        "csv",
        json!({"preset": "paper-two-block-10kmh", "overrides": {"time_series": {"rate_hz": 256, "format": "csv"}, "outputs": ["a_cab", "F_tyre_1", "z_a"]}}),
    );
}

#[test]
fn every_preset_is_covered() {
    for name in agrivib_scenarios::preset_names() {
        stored(name);
    }
}
