//! Samples the random road for cross-checks (`tests/python/test_road.py`).
//!
//! `cargo run --release -q -p agrivib-model --example road_cli -- <grade_code> <seed> <n_min>
//! <n_max> <s0> <ds> <count>` prints one JSON object: the heights (m) and slopes (m/m) of both
//! tracks at `s_j = s0 + j ds` (j = 0 .. count), and the harmonics (frequency in 1/m, amplitude
//! in m, phases in rad). The time `RandomRoad::new` took goes to stderr.

use std::process::ExitCode;
use std::time::Instant;

use agrivib_model::road::{grade_gq_n0, Harmonics, RandomRoad};

const USAGE: &str = "usage: road_cli <grade_code> <seed> <n_min> <n_max> <s0> <ds> <count>";

struct Arguments {
    grade: f64,
    seed: u64,
    n_min: f64,
    n_max: f64,
    s0: f64,
    ds: f64,
    count: usize,
}

fn parse<T: std::str::FromStr>(args: &[String], i: usize, name: &str) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    args[i]
        .parse()
        .map_err(|e| format!("{name} `{}`: {e}", args[i]))
}

fn arguments() -> Result<Arguments, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 7 {
        return Err(format!("expected 7 arguments, got {}", args.len()));
    }
    let a = Arguments {
        grade: parse(&args, 0, "grade_code")?,
        seed: parse(&args, 1, "seed")?,
        n_min: parse(&args, 2, "n_min")?,
        n_max: parse(&args, 3, "n_max")?,
        s0: parse(&args, 4, "s0")?,
        ds: parse(&args, 5, "ds")?,
        count: parse(&args, 6, "count")?,
    };
    if grade_gq_n0(a.grade).is_nan() {
        return Err(format!("grade_code {} is not 0 (none) ... 8 (H)", a.grade));
    }
    Ok(a)
}

fn main() -> ExitCode {
    let a = match arguments() {
        Ok(a) => a,
        Err(message) => {
            eprintln!("{message}\n{USAGE}");
            return ExitCode::FAILURE;
        }
    };
    let start = Instant::now();
    let road = RandomRoad::new(a.grade, a.seed, a.n_min, a.n_max);
    let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
    eprintln!("RandomRoad::new: {elapsed_ms:.1} ms");
    let harmonics = Harmonics::new(a.grade, a.seed, a.n_min, a.n_max);

    let s: Vec<f64> = (0..a.count).map(|j| a.s0 + j as f64 * a.ds).collect();
    let sample = |f: &dyn Fn(f64) -> f64| -> Vec<f64> { s.iter().map(|&s| f(s)).collect() };
    let out = serde_json::json!({
        "left": sample(&|s| road.left.height(s)),
        "right": sample(&|s| road.right.height(s)),
        "left_slope": sample(&|s| road.left.slope(s)),
        "right_slope": sample(&|s| road.right.slope(s)),
        "n": harmonics.n,
        "amplitude": harmonics.amplitude,
        "phase_left": harmonics.phase_left,
        "phase_right": harmonics.phase_right,
    });
    println!("{out}");
    ExitCode::SUCCESS
}
