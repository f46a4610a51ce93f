//! `agrivib run` on a batch file and its summary table: `--format csv|json`, the numbers equal
//! to each job's own `agrivib run`, `--quiet`, and stderr free of any progress bar when it is
//! not a terminal (as here: the tests run without one).
//!
//! The binary is `$AGRIVIB_BIN` or `target/release/agrivib`.

use serde_json::{json, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn binary() -> PathBuf {
    let path = std::env::var_os("AGRIVIB_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/release/agrivib"));
    assert!(path.is_file(), "no agrivib binary at {}", path.display());
    path
}

fn agrivib_stdin(args: &[&str], input: &str) -> Output {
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
    child.wait_with_output().expect("agrivib ends")
}

/// Two variants of a 4 s road, each at two speeds: four jobs of a few ms each; 30 km/h is
/// rough enough for the lift-off warning.
fn batch() -> Value {
    json!({"base": {"kind": "random_road", "duration_s": 4, "settle_s": 1, "sample_rate_hz": 256,
                    "outputs": ["a_cab", "F_tyre_1"]},
           "variants": [{"name": "soft", "overrides": {"parameters": {"K1": 2e5}}}, {"name": "stiff"}],
           "sweep": {"field": "speed_kmh", "values": [10, 30]}})
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

#[test]
fn a_batch_file_prints_its_summary_as_json_with_each_jobs_own_numbers() {
    let out = agrivib_stdin(&["run", "-"], &batch().to_string());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(table["swept_fields"], json!(["variant", "speed_kmh"]));
    assert_eq!(table["jobs"].as_array().unwrap().len(), 4);
    let job = &table["jobs"][2];
    assert_eq!(job["swept"], json!({"variant": "stiff", "speed_kmh": 10}));
    assert_eq!(job["status"], "successful");
    assert!(job.get("jobID").is_none(), "no server, no job id");
    // The same job on its own: the base at 10 km/h.
    let mut single = batch()["base"].clone();
    single["speed_kmh"] = json!(10);
    let alone = agrivib_stdin(&["run", "-", "--quiet"], &single.to_string());
    assert!(alone.status.success());
    let alone: Value = serde_json::from_slice(&alone.stdout).unwrap();
    let (ours, theirs) = (&job["channels"]["a_cab"], &alone["channels"]["a_cab"]);
    assert_eq!(ours["rms"], theirs["rms"]);
    assert_eq!(ours["weighted_rms"], theirs["weighted_rms"]);
    assert_eq!(ours["vdv"], theirs["vdv"]);
    assert_eq!(ours["a8"], theirs["iso2631"]["health"]["a8"]);
    assert_eq!(ours["verdict"], theirs["iso2631"]["health"]["verdict"]);
    // Stderr is not a terminal: the warnings, one line each, and no progress bar.
    let stderr = text(&out.stderr);
    assert!(!stderr.is_empty(), "30 km/h warns of lift-off");
    for line in stderr.lines() {
        assert!(
            line.starts_with("job "),
            "only the jobs' warnings: {line:?}"
        );
    }
    assert!(
        !stderr.contains('\r') && !stderr.contains('\u{1b}'),
        "{stderr:?}"
    );
}

#[test]
fn csv_and_quiet_keep_stderr_clean() {
    let out = agrivib_stdin(
        &["run", "-", "--format", "csv", "--quiet"],
        &batch().to_string(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(text(&out.stderr), "", "--quiet: nothing on stderr");
    let csv = text(&out.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5);
    assert!(
        lines[0].starts_with(
            "index,jobID,status,variant,speed_kmh,F_tyre_1.rms [N],F_tyre_1.a_w [m/s2],"
        ),
        "{}",
        lines[0]
    );
    assert!(lines[0].contains("a_cab.a_w [m/s2],a_cab.vdv [m/s1.75],a_cab.a8 [m/s2],a_cab.verdict"));
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    let labels: Vec<(&str, &str)> = rows.iter().map(|r| (r[3], r[4])).collect();
    assert_eq!(
        labels,
        [
            ("soft", "10"),
            ("soft", "30"),
            ("stiff", "10"),
            ("stiff", "30")
        ]
    );
    // A single scenario's table: one row, no labels.
    let one = agrivib_stdin(
        &["run", "-", "--format", "csv", "--quiet"],
        &batch()["base"].to_string(),
    );
    assert!(one.status.success());
    assert_eq!(text(&one.stdout).lines().count(), 2);
}

#[test]
fn a_batch_mistake_exits_2_naming_the_field() {
    let mut too_many = batch();
    too_many["sweep"] = json!([
        {"field": "seed", "values": (1..=11).collect::<Vec<u32>>()},
        {"field": "speed_kmh", "values": (1..=10).collect::<Vec<u32>>()}]);
    let out = agrivib_stdin(&["run", "-"], &too_many.to_string());
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains(
            "makes 220 jobs (2 variants × 11 seed × 10 speed_kmh), more than the cap of 100"
        ),
        "{stderr}"
    );
    let out = agrivib_stdin(
        &["run", "-", "--overrides", "{\"seed\": 3}"],
        &batch().to_string(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--overrides"));
}
