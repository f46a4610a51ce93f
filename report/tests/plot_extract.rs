//! A channel's plot drawn from its stored extract ([`channel_extract`]) is the plot drawn from
//! the whole result, byte for byte, for a compare with a CSV time series and a run with a JSON
//! one; and the extract holds only that channel.

use agrivib_report::plot::channel_svg;
use agrivib_scenarios::{channel_extract, run, Scenario, ScenarioResult};
use serde_json::json;

fn result_of(document: serde_json::Value) -> ScenarioResult {
    let scenario = Scenario::from_value(&document).expect("a valid scenario");
    run(&scenario, &mut |_| true).expect("it runs")
}

fn check_every_channel(result: &ScenarioResult) {
    let outputs = result.scenario().outputs.clone();
    let whole = serde_json::to_string(result).unwrap().len();
    for channel in &outputs {
        let extract = channel_extract(result, channel).expect("the channel is there");
        // What the server stores and reads back.
        let stored = serde_json::to_string(&extract).unwrap();
        let read: ScenarioResult = serde_json::from_str(&stored).unwrap();
        assert_eq!(
            channel_svg(&read, channel),
            channel_svg(result, channel),
            "{channel}"
        );
        for (_, side) in read.sides() {
            assert_eq!(side.channels.keys().collect::<Vec<_>>(), [channel]);
        }
        // A channel's share of the arrays, and the parts every channel repeats (the scenario,
        // the statistics): well under the whole for four channels.
        assert!(
            stored.len() * 2 < whole,
            "{channel}: {} of {whole} bytes",
            stored.len()
        );
    }
    assert!(channel_extract(result, "no_such_channel").is_none());
}

#[test]
fn a_compare_with_a_csv_series_plots_the_same_from_its_extracts() {
    let result = result_of(json!({"kind": "compare", "duration_s": 6, "settle_s": 1,
        "time_series": {"rate_hz": 512, "format": "csv"}}));
    assert!(matches!(result, ScenarioResult::Compare(_)));
    check_every_channel(&result);
}

#[test]
fn a_run_with_a_json_series_plots_the_same_from_its_extracts() {
    let result = result_of(json!({"kind": "random_road", "grade": "D", "duration_s": 6,
        "settle_s": 1, "time_series": {"rate_hz": 2560}}));
    check_every_channel(&result);
}
