//! Wk weighting and ISO 2631-1 comfort measures of a signal for cross-checks against numpy and
//! scipy (`tests/python/test_analysis_scipy.py`).
//!
//! `cargo run --release -q -p agrivib-model --example comfort_cli -- <sample_rate_hz>
//! [<exposure_h>]` reads the acceleration [m/s²] as whitespace-separated numbers on stdin and
//! prints one JSON object `{"weighted": [...], "comfort": {"weighted_rms", "vdv", "mtvv",
//! "peak", "reaction"}, "assessment": {…}}` on stdout, the assessment that of
//! `agrivib_model::analysis::assess` for a daily exposure of `exposure_h` hours (default 8).
//! A refused input prints its message on stderr and exits with status 1.

use std::io::Read;
use std::process::ExitCode;

use agrivib_model::analysis::{assess, check_sample_rate, comfort, wk_weighted, WeightedMeasures};

const USAGE: &str = "usage: comfort_cli <sample_rate_hz> [<exposure_h>] < signal";

fn run(args: &[String]) -> Result<String, String> {
    if !(1..=2).contains(&args.len()) {
        return Err(USAGE.to_string());
    }
    let exposure_h = match args.get(1) {
        Some(text) => match text.parse::<f64>() {
            Ok(v) if v > 0.0 && v.is_finite() => v,
            _ => return Err(format!("exposure_h `{text}`: must be a number > 0 (hours)")),
        },
        None => agrivib_model::analysis::iso2631::DEFAULT_EXPOSURE_H,
    };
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
    let measures = comfort(&signal, sample_rate_hz);
    let assessment = assess(
        &WeightedMeasures {
            weighted_rms: measures.weighted_rms,
            weighted_peak: Some(measures.peak),
            mtvv: Some(measures.mtvv),
            vdv: Some(measures.vdv),
            duration_s: signal.len() as f64 / sample_rate_hz,
        },
        exposure_h,
    );
    let out = serde_json::json!({
        "weighted": wk_weighted(&signal, sample_rate_hz),
        "comfort": measures,
        "assessment": assessment,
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
