//! `agrivib run` and `agrivib scenarios` through the built binary: every preset runs (with a
//! short duration), the same scenario gives the same numbers however it is given, and client
//! mistakes exit with status 2 and a message naming the field and the value.
//!
//! The binary is `$AGRIVIB_BIN` (set by `cargo xtask test`) or `target/release/agrivib`; build
//! it first with `cargo build --release -p agrivib`.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The defaults' undamped natural frequencies in MODEL.md, Hz (4 significant digits).
const SPEC_NATURAL_FREQUENCIES_HZ: [f64; 11] = [
    1.519, 1.992, 3.515, 3.856, 6.528, 6.528, 8.022, 8.136, 8.665, 10.29, 12.05,
];
/// A short run of each preset: long enough for the block test's first block (front axle at
/// 4.5 s) and a few Welch segments, short enough for a test.
const SHORT: &str = r#"{"duration_s": 6, "settle_s": 1}"#;

fn binary() -> PathBuf {
    let path = std::env::var_os("AGRIVIB_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/release/agrivib"));
    assert!(
        path.is_file(),
        "no agrivib binary at {}: build it with `cargo build --release -p agrivib` (or set AGRIVIB_BIN)",
        path.display()
    );
    path
}

fn agrivib(args: &[&str]) -> Output {
    Command::new(binary())
        .args(args)
        .output()
        .expect("run agrivib")
}

fn agrivib_stdin(args: &[&str], input: &str) -> Output {
    use std::io::Write;
    let mut child = Command::new(binary())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run agrivib");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The results JSON of a successful run.
fn result(o: &Output) -> Value {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(o)
    );
    serde_json::from_slice(&o.stdout).expect("results JSON on stdout")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("agrivib-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn presets() -> Vec<String> {
    let o = agrivib(&["scenarios"]);
    assert!(o.status.success(), "{}", stderr(&o));
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with(' ') && !l.is_empty())
        .map(str::to_string)
        .collect()
}

/// A client mistake: exit status 2, nothing on stdout, and stderr holding every `expected`.
fn refused(o: &Output, expected: &[&str]) {
    let message = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{message}");
    assert!(o.stdout.is_empty(), "no result on stdout");
    for e in expected {
        assert!(message.contains(e), "stderr should name {e}: {message}");
    }
}

fn check_single(r: &Value, name: &str) {
    assert_eq!(
        r["scenario"]["duration_s"], 6.0,
        "{name}: the override applied"
    );
    for channel in ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl"] {
        let c = &r["channels"][channel];
        let rms = c["rms"].as_f64().unwrap_or(f64::NAN);
        assert!(rms.is_finite() && rms > 0.0, "{name} {channel}: rms {rms}");
        assert!(
            c["weighted_rms"].as_f64().unwrap() > 0.0,
            "{name} {channel}"
        );
        assert!(c["comfort"].is_string(), "{name} {channel}");
        assert!(
            !c["psd"]["density"].as_array().unwrap().is_empty(),
            "{name} {channel}"
        );
        assert!(
            !c["peaks"].as_array().unwrap().is_empty(),
            "{name} {channel}"
        );
    }
}

#[test]
fn scenarios_lists_the_four_paper_presets() {
    let names = presets();
    for expected in [
        "paper-random-road-d-30kmh",
        "paper-random-road-d-30kmh-road-only",
        "paper-two-block-10kmh",
        "paper-coupled-vs-road-only",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
}

#[test]
fn every_preset_runs_with_a_short_duration() {
    for name in presets() {
        let r = result(&agrivib(&["run", "--preset", &name, "--overrides", SHORT]));
        assert!(r["version"].is_string(), "{name}");
        let natural: Vec<f64> = r["natural_frequencies_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (got, want) in natural.iter().zip(SPEC_NATURAL_FREQUENCIES_HZ) {
            assert!((got - want).abs() <= 0.005, "{name}: {natural:?}");
        }
        assert_eq!(natural.len(), 11);
        if r["kind"] == "compare" {
            check_single(&r["coupled"], &name);
            check_single(&r["road_only"], &name);
            let ratio = r["ratio"]["a_cab"]["rms"].as_f64().unwrap();
            let expected = r["coupled"]["channels"]["a_cab"]["rms"].as_f64().unwrap()
                / r["road_only"]["channels"]["a_cab"]["rms"].as_f64().unwrap();
            assert_eq!(ratio, expected, "{name}");
        } else {
            check_single(&r, &name);
        }
    }
}

#[test]
fn a_scenario_gives_the_same_numbers_however_it_is_given() {
    let dir = scratch("same");
    let preset_form = json!({"preset": "paper-random-road-d-30kmh", "overrides": {"duration_s": 4, "settle_s": 1, "time_series": {"rate_hz": 256, "format": "csv"}}});
    let file = dir.join("preset-form.json");
    std::fs::write(&file, preset_form.to_string()).unwrap();
    let from_file = result(&agrivib(&["run", file.to_str().unwrap()]));
    let from_flag = result(&agrivib(&[
        "run",
        "--preset",
        "paper-random-road-d-30kmh",
        "--overrides",
        &preset_form["overrides"].to_string(),
    ]));
    // The scenario as run, written out and run again.
    let as_run = dir.join("as-run.json");
    std::fs::write(&as_run, from_file["scenario"].to_string()).unwrap();
    let again = result(&agrivib(&["run", as_run.to_str().unwrap()]));
    let from_stdin = result(&agrivib_stdin(
        &["run", "-"],
        &from_file["scenario"].to_string(),
    ));
    for other in [&from_flag, &again, &from_stdin] {
        assert_eq!(other["scenario"], from_file["scenario"]);
        assert_eq!(other["channels"], from_file["channels"]);
        assert_eq!(other["time_series"], from_file["time_series"]);
    }
    let csv = from_file["time_series"]["csv"].as_str().unwrap();
    assert!(csv.starts_with("time_s,a_cab,a_susp_fl,a_rear_frame,a_motor_fl\n"));
    assert_eq!(csv.lines().count(), 1 + 4 * 256 + 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn spectral_method_runs_without_simulating() {
    let r = result(&agrivib(&[
        "run",
        "--preset",
        "paper-random-road-d-30kmh",
        "--overrides",
        r#"{"method": "spectral", "time_series": null}"#,
    ]));
    let cab = &r["channels"]["a_cab"];
    assert_eq!(cab["psd"]["settings"]["method"], "spectral");
    assert!(cab["max_abs"].is_null() && r.get("time_series").is_none());
    let tones: Vec<f64> = cab["tones"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["frequency_hz"].as_f64().unwrap())
        .collect();
    assert_eq!(tones, [37.5, 120.0]);
    assert_eq!(r["timings"]["simulate_s"], 0.0);
}

#[test]
fn output_file_and_plots_are_written() {
    let dir = scratch("out");
    let out = dir.join("result.json");
    let plots = dir.join("plots");
    let o = agrivib(&[
        "run",
        "--preset",
        "paper-coupled-vs-road-only",
        "--overrides",
        SHORT,
        "--output",
        out.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "the result goes to --output");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(r["kind"], "compare");
    for channel in ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl"] {
        let svg = std::fs::read_to_string(plots.join(format!("{channel}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("road only"),
            "{channel}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_files_exit_2_naming_the_field_and_the_value() {
    let dir = scratch("bad");
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let missing = dir.join("missing.json");
    refused(
        &agrivib(&["run", missing.to_str().unwrap()]),
        &["missing.json", "cannot read"],
    );
    refused(
        &agrivib(&["run", &write("syntax.json", "{\"kind\": \"random_road\",")]),
        &["not valid JSON", "line 1"],
    );
    refused(
        &agrivib(&["run", &write("list.json", "[1, 2]")]),
        &["must be a JSON object"],
    );
    refused(
        &agrivib(&[
            "run",
            &write("unknown.json", r#"{"kind": "random_road", "turbo": true}"#),
        ]),
        &["`turbo` = true", "unknown field"],
    );
    refused(
        &agrivib(&[
            "run",
            &write("speed.json", r#"{"kind": "random_road", "speed_kmh": 0}"#),
        ]),
        &["`speed_kmh` = 0", "> 0"],
    );
    refused(
        &agrivib(&[
            "run",
            &write("grade.json", r#"{"kind": "random_road", "grade": "Z"}"#),
        ]),
        &["`grade` = \"Z\""],
    );
    refused(
        &agrivib(&[
            "run",
            &write("long.json", r#"{"kind": "random_road", "duration_s": 1e6}"#),
        ]),
        &["`duration_s` = 1000000"],
    );
    refused(
        &agrivib(&[
            "run",
            &write(
                "samples.json",
                r#"{"kind": "random_road", "duration_s": 3000}"#,
            ),
        ]),
        &["`duration_s` = 3000", "steps is over the limit"],
    );
    refused(
        &agrivib(&[
            "run",
            &write(
                "k1.json",
                r#"{"kind": "random_road", "parameters": {"K1": -4}}"#,
            ),
        ]),
        &["`parameters.K1` = -4"],
    );
    refused(
        &agrivib(&[
            "run",
            &write(
                "twice.json",
                r#"{"kind": "random_road", "speed_kmh": 20, "parameters": {"speed": 5}}"#,
            ),
        ]),
        &["`parameters.speed` = 5", "`speed_kmh`"],
    );
    refused(
        &agrivib(&[
            "run",
            &write("preset.json", r#"{"preset": "paper-nothing"}"#),
        ]),
        &["`preset` = \"paper-nothing\"", "paper-two-block-10kmh"],
    );
    refused(
        &agrivib(&["run", "--preset", "paper-nothing"]),
        &["`preset` = \"paper-nothing\""],
    );
    refused(
        &agrivib(&[
            "run",
            "--preset",
            "paper-two-block-10kmh",
            "--overrides",
            r#"{"blocks": []}"#,
        ]),
        &["`blocks` = []"],
    );
    refused(
        &agrivib(&[
            "run",
            "--preset",
            "paper-two-block-10kmh",
            "--overrides",
            "{",
        ]),
        &["--overrides", "not valid JSON"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_commands_exit_2_with_the_usage() {
    refused(&agrivib(&[]), &["Usage: agrivib <COMMAND>"]);
    refused(&agrivib(&["fly"]), &["'fly'", "Usage"]);
    refused(&agrivib(&["run"]), &["<FILE|--preset <NAME>>"]);
    refused(
        &agrivib(&["run", "a.json", "--preset", "x"]),
        &["cannot be used with"],
    );
    refused(&agrivib(&["run", "a.json", "--colour"]), &["'--colour'"]);
    refused(&agrivib(&["run", "--output"]), &["'--output <OUT>'"]);
    refused(&agrivib(&["serve", "--workers", "0"]), &["--workers"]);
    for args in [&[][..], &["fly"], &["run"], &["serve", "--workers", "0"]] {
        let message = stderr(&agrivib(args));
        assert!(
            message.ends_with('\n'),
            "{args:?}: a trailing newline: {message:?}"
        );
    }
}

#[test]
fn every_subcommand_has_help_and_the_binary_a_version() {
    for command in ["serve", "run", "scenarios", "paper"] {
        let o = agrivib(&[command, "--help"]);
        assert!(o.status.success(), "{command} --help: {}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(
            text.contains(&format!("Usage: agrivib {command}")),
            "{text}"
        );
    }
    let o = agrivib(&["--version"]);
    assert_eq!(
        String::from_utf8(o.stdout).unwrap().trim(),
        format!("agrivib {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn the_server_readme_shows_the_serve_options_the_binary_has() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../server/README.md"),
    )
    .unwrap();
    let block = readme
        .split("<!-- serve-help:begin -->\n```text\n")
        .nth(1)
        .and_then(|rest| rest.split("```\n<!-- serve-help:end -->").next())
        .expect("server/README.md has the serve-help block");
    let o = agrivib(&["serve", "--help"]);
    let help = String::from_utf8(o.stdout).unwrap();
    let from_usage = &help[help.find("Usage:").expect("a usage line")..];
    assert_eq!(
        block.trim_end(),
        from_usage.trim_end(),
        "server/README.md's options block is not what `agrivib serve --help` prints"
    );
}
