//! The ISO 2631-1 measures of every preset (weighted RMS, VDV, MTVV) are those stored before
//! the engine weighed its channels two to a transform at a fast FFT size
//! (`tests/results-before/`, written when each channel was weighted alone, padded to the next
//! power of two): the same to 1e-12 relative, far tighter than `results_unchanged`'s 1e-9 on
//! every number. The stored documents are read as the engine's own typed results.

use agrivib_scenarios::{preset_names, run, ChannelResult, ScenarioRequest, ScenarioResult};
use flate2::read::GzDecoder;
use serde_json::json;
use std::path::Path;

/// Relative tolerance on weighted RMS, VDV and MTVV (the bound). Both sides are exact
/// frequency-domain weightings of the same samples; they differ by the FFT's rounding
/// (~1e-15) and by the part of Wk's response that wraps round the padded record (below 4e-16
/// of it with the 20 s floor of `wk_padded_length`).
const TOLERANCE: f64 = 1e-12;

fn stored(name: &str) -> ScenarioResult {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/results-before/{name}.json.gz"));
    let reader = GzDecoder::new(std::fs::File::open(&path).unwrap());
    serde_json::from_reader(reader).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Every channel of a result, named `side/channel` (`run` for a single run).
fn channels(result: &ScenarioResult) -> Vec<(String, &ChannelResult)> {
    let sides = match result {
        ScenarioResult::Run(r) => vec![("run", &r.channels)],
        ScenarioResult::Compare(c) => vec![
            ("coupled", &c.coupled.channels),
            ("road_only", &c.road_only.channels),
        ],
        ScenarioResult::FrequencyResponse(_) => Vec::new(),
    };
    sides
        .into_iter()
        .flat_map(|(side, map)| map.iter().map(move |(n, c)| (format!("{side}/{n}"), c)))
        .collect()
}

/// Runs a preset and compares its measures with the stored ones; returns how many it compared.
fn check(name: &str) -> usize {
    let scenario = ScenarioRequest::scenario_from(&json!({ "preset": name })).unwrap();
    let now = run(&scenario, &mut |_| true).unwrap();
    let before = stored(name);
    let (now, before) = (channels(&now), channels(&before));
    assert_eq!(
        now.iter().map(|c| &c.0).collect::<Vec<_>>(),
        before.iter().map(|c| &c.0).collect::<Vec<_>>(),
        "{name}: channels"
    );
    let mut compared = 0;
    for ((channel, a), (_, b)) in now.iter().zip(&before) {
        for (measure, x, y) in [
            ("weighted_rms", a.weighted_rms, b.weighted_rms),
            ("vdv", a.vdv, b.vdv),
            ("mtvv", a.mtvv, b.mtvv),
        ] {
            match (x, y) {
                (Some(x), Some(y)) => {
                    let relative = (x - y).abs() / y.abs();
                    assert!(
                        relative <= TOLERANCE,
                        "{name} {channel} {measure}: {y} became {x} ({relative:e} relative)"
                    );
                    compared += 1;
                }
                (None, None) => {}
                _ => panic!("{name} {channel} {measure}: {y:?} became {x:?}"),
            }
        }
    }
    compared
}

#[test]
fn weighted_rms_vdv_and_mtvv_are_unchanged_on_every_preset() {
    for name in preset_names() {
        // Every preset has acceleration channels: a preset with nothing to compare would make
        // this test pass without a check.
        assert!(check(name) > 0, "{name}: no measure compared");
    }
}
