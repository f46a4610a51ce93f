//! Wk weighting and ISO 2631-1 comfort measures of a signal for cross-checks against numpy and
//! scipy (`tests/python/test_analysis_scipy.py`).
//!
//! `cargo run --release -q -p agrivib-model --example comfort_cli -- <sample_rate_hz>` reads the
//! acceleration [m/s²] as whitespace-separated numbers on stdin and prints one JSON object
//! `{"weighted": [...], "comfort": {"weighted_rms", "vdv", "mtvv", "reaction"}}` on stdout. A
//! refused input prints its message on stderr and exits with status 1.

use std::io::Read;
use std::process::ExitCode;

use agrivib_model::analysis::{check_sample_rate, comfort, wk_weighted};

const USAGE: &str = "usage: comfort_cli <sample_rate_hz> < signal";

fn run(args: &[String]) -> Result<String, String> {
    if args.len() != 1 {
        return Err(USAGE.to_string());
    }
    let sample_rate_hz = args[0]
        .parse::<f64>()
        .map_err(|e| format!("sample_rate_hz `{}`: {e}", args[0]))?;
    check_sample_rate(sample_rate_hz).map_err(|e| e.to_string())?;
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| format!("reading stdin: {e}"))?;
    let signal = text
        .split_whitespace()
        .enumerate()
        .map(|(i, s)| {
            s.parse::<f64>()
                .map_err(|e| format!("sample {i} `{s}`: {e}"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    let out = serde_json::json!({
        "weighted": wk_weighted(&signal, sample_rate_hz),
        "comfort": comfort(&signal, sample_rate_hz),
    });
    Ok(out.to_string())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("{message}");
            ExitCode::FAILURE
        }
    }
}
