//! One-third-octave band spectrum of a signal for cross-checks against numpy
//! (`tests/python/test_analysis_scipy.py`).
//!
//! `cargo run --release -q -p agrivib-model --example octave_cli -- <sample_rate_hz>` reads the
//! signal as whitespace-separated numbers on stdin and prints the JSON of
//! `agrivib_model::analysis::third_octave_spectrum` (weighted too) on stdout. A refused input
//! prints its message on stderr and exits with status 1.

use std::io::Read;
use std::process::ExitCode;

use agrivib_model::analysis::{check_sample_rate, third_octave_spectrum};

fn run(args: &[String]) -> Result<String, String> {
    let [rate] = args else {
        return Err("usage: octave_cli <sample_rate_hz> < signal".to_string());
    };
    let sample_rate_hz = rate
        .parse::<f64>()
        .map_err(|e| format!("sample_rate_hz `{rate}`: {e}"))?;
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
    let spectrum = third_octave_spectrum(&signal, sample_rate_hz, true);
    serde_json::to_string(&spectrum).map_err(|e| e.to_string())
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
