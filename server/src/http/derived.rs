//! A plot or the CSV drawn from what is stored (JSON): the CSV from the whole result (it is not
//! stored: a function of the result, written when asked for), a plot from its channel's stored
//! extract (or from the whole result, for results stored without extracts). At most
//! [`super::limits::MAX_CONCURRENT_RESULT_READS`] run at a time.

use agrivib_scenarios::{time_series_csv, ScenarioResult};

/// A stored result (JSON), parsed.
pub fn parse_stored(body: &str) -> Result<ScenarioResult, String> {
    serde_json::from_str(body).map_err(|e| format!("stored result: {e}"))
}

/// The time series CSV of a stored result; `None` when its scenario asked for no time series.
pub fn stored_csv(body: &str) -> Result<Option<String>, String> {
    Ok(time_series_csv(&parse_stored(body)?))
}

/// The SVG of a channel of a stored result (or of a plot part stored by an older build);
/// `None` when it has no such channel.
pub fn stored_plot(body: &str, channel: &str) -> Result<Option<String>, String> {
    Ok(agrivib_report::plot::channel_svg(
        &parse_stored(body)?,
        channel,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use agrivib_scenarios::{channel_extract, run, ScenarioRequest};
    use serde_json::json;

    /// What a build that stored the CSV served, and what a plot is: the plot drawn from the
    /// stored channel extract, the CSV as the worker wrote it from the result in memory.
    fn as_parts_gave(result: &ScenarioResult, channel: &str) -> (Option<String>, Option<String>) {
        let extract = channel_extract(result, channel).map(|e| serde_json::to_string(&e).unwrap());
        let plot = extract.map(|e| stored_plot(&e, channel).unwrap().unwrap());
        (plot, time_series_csv(result))
    }

    #[test]
    fn the_csv_and_plots_drawn_from_the_stored_result_are_the_bytes_the_stored_parts_gave() {
        let csv_series = json!({"rate_hz": 256, "format": "csv", "filter": "none"});
        let mut documents: Vec<_> = agrivib_scenarios::preset_names()
            .into_iter()
            .map(|name| json!({"preset": name, "overrides": {"duration_s": 2.0, "settle_s": 0.5}}))
            .collect();
        documents.push(json!({"preset": "paper-random-road-d-30kmh",
            "overrides": {"duration_s": 2.0, "settle_s": 0.5, "time_series": csv_series}}));
        let mut csvs = 0;
        for document in documents {
            let scenario = ScenarioRequest::scenario_from(&document).unwrap();
            let result = run(&scenario, &mut |_| true).unwrap();
            let stored = serde_json::to_string(&result).unwrap();
            for channel in &scenario.outputs {
                let (plot, csv) = as_parts_gave(&result, channel);
                let plot = plot.unwrap_or_else(|| panic!("{document}: no plot of {channel}"));
                assert_eq!(
                    stored_plot(&stored, channel).unwrap().as_deref(),
                    Some(plot.as_str()),
                    "{document}: {channel}"
                );
                assert_eq!(stored_csv(&stored).unwrap(), csv, "{document}");
                csvs += usize::from(csv.is_some());
            }
            assert_eq!(stored_plot(&stored, "no_such_channel").unwrap(), None);
        }
        assert!(csvs > 0, "no scenario had a time series");
    }
}
