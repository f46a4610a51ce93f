//! Welch PSD of a signal for cross-checks against scipy (`tests/python/test_analysis_scipy.py`).
//!
//! `cargo run --release -q -p agrivib-model --example welch_cli -- <segment_length> <overlap>
//! <sample_rate_hz>` reads the signal as whitespace-separated numbers on stdin and prints one
//! JSON object `{"frequency_hz": [...], "density": [...]}` (Hz, units²/Hz) on stdout. A refused
//! input prints its message on stderr and exits with status 1.

use std::io::Read;
use std::process::ExitCode;

use agrivib_model::analysis::{welch_psd, WelchSettings};

const USAGE: &str = "usage: welch_cli <segment_length> <overlap> <sample_rate_hz> < signal";

fn run(args: &[String]) -> Result<String, String> {
    if args.len() != 3 {
        return Err(USAGE.to_string());
    }
    let count = |i: usize, name: &str| {
        args[i]
            .parse::<usize>()
            .map_err(|e| format!("{name} `{}`: {e}", args[i]))
    };
    let settings = WelchSettings {
        segment_length: count(0, "segment_length")?,
        overlap: count(1, "overlap")?,
        sample_rate_hz: args[2]
            .parse::<f64>()
            .map_err(|e| format!("sample_rate_hz `{}`: {e}", args[2]))?,
    };
    let signal = read_signal()?;
    let psd = welch_psd(&signal, settings).map_err(|e| e.to_string())?;
    let out = serde_json::json!({ "frequency_hz": psd.frequency_hz, "density": psd.density });
    Ok(out.to_string())
}

/// The signal on stdin; Rust's `f64` parsing is correctly rounded, so a value written with
/// enough digits (Python's `repr`) arrives bit for bit.
fn read_signal() -> Result<Vec<f64>, String> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| format!("reading stdin: {e}"))?;
    text.split_whitespace()
        .enumerate()
        .map(|(i, s)| {
            s.parse::<f64>()
                .map_err(|e| format!("sample {i} `{s}`: {e}"))
        })
        .collect()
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
