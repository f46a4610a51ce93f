//! `agrivib run BATCH.json`: the jobs of a batch file (the body of `POST /v1/batches`: a list,
//! a sweep over one or more fields, named variants) run one after another, and their summary
//! table printed as JSON or CSV (`--format`), the same table `GET /v1/batches/{id}` answers
//! (without job ids).

use crate::progress::Progress;
use agrivib_scenarios::summary::channel_summaries;
use agrivib_scenarios::{run, BatchRow, Scenario, ScenarioResult, SummaryTable};
use serde_json::Value;

/// How `agrivib run` prints a summary table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The table as JSON (`swept_fields`, `channels`, `jobs`).
    Json,
    /// The table as CSV (`index,jobID,status,<swept fields>`, then per channel rms, a_w,
    /// vdv, a8, verdict).
    Csv,
}

/// Whether a document is a batch (it has `scenarios` or `base`) rather than one scenario.
pub fn is_batch(doc: &Value) -> bool {
    doc.get("scenarios").is_some() || doc.get("base").is_some()
}

/// A summary row of one finished run.
pub fn row(
    index: usize,
    scenario: &Scenario,
    outcome: &Result<ScenarioResult, String>,
) -> BatchRow {
    match outcome {
        Ok(result) => BatchRow {
            index,
            job_id: None,
            status: "successful".into(),
            swept: scenario.swept.clone(),
            message: None,
            channels: channel_summaries(result),
        },
        Err(reason) => BatchRow {
            index,
            job_id: None,
            status: "failed".into(),
            swept: scenario.swept.clone(),
            message: Some(reason.clone()),
            channels: Default::default(),
        },
    }
}

/// Runs the scenarios in order: their summary table, and the warnings of each (`job 3:
/// warning: …`) to print once the progress bar is gone.
pub fn run_all(scenarios: &[Scenario], progress: &mut Progress) -> (SummaryTable, Vec<String>) {
    let n = scenarios.len();
    let mut rows = Vec::with_capacity(n);
    let mut warnings = Vec::new();
    for (i, scenario) in scenarios.iter().enumerate() {
        let what = format!("job {}/{n}", i + 1);
        let outcome = run(scenario, &mut |f| {
            progress.set((i as f64 + f) / n as f64, &what);
            true
        })
        .map_err(|e| e.to_string());
        match &outcome {
            Ok(result) => warnings.extend(
                crate::cli::warning_lines(result)
                    .into_iter()
                    .map(|w| format!("job {i}: {w}")),
            ),
            Err(reason) => warnings.push(format!("job {i}: failed: {reason}")),
        }
        rows.push(row(i, scenario, &outcome));
    }
    (SummaryTable::new(rows), warnings)
}

/// The table as `format` prints it (with a final newline).
pub fn render(table: &SummaryTable, format: Format) -> anyhow::Result<String> {
    Ok(match format {
        Format::Json => serde_json::to_string(table)? + "\n",
        Format::Csv => table.csv(),
    })
}
