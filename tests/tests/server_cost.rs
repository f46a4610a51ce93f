//! The work model's limits at the server: the largest job the model accepts (found by
//! bisection on the same validation the server runs) finishes within the job time limit and
//! its result within the size limit; one step beyond is a 422 naming the field; a batch's
//! total is bounded too.

mod server_support;

use agrivib_scenarios::limits::{MAX_JOB_CPU_S, MAX_RESULT_BYTES};
use agrivib_scenarios::{FieldError, ScenarioRequest};
use serde_json::{json, Value};
use server_support::{Server, TempDir};
use std::time::{Duration, Instant};

/// The default job time limit the servers here keep, s.
const JOB_TIME_LIMIT_S: u64 = agrivib::queue::DEFAULT_JOB_TIME_LIMIT_S;

fn check(doc: &Value) -> Result<(), FieldError> {
    ScenarioRequest::scenario_from(doc).map(|_| ())
}

/// The largest integer `x` in `[lo, hi]` for which `make(x)` is accepted (`make(lo)` is,
/// `make(hi)` is not).
fn largest_accepted(lo: u64, hi: u64, make: impl Fn(u64) -> Value) -> u64 {
    assert!(check(&make(lo)).is_ok(), "{} refused", make(lo));
    assert!(check(&make(hi)).is_err(), "{} accepted", make(hi));
    let (mut lo, mut hi) = (lo, hi);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if check(&make(mid)).is_ok() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn refused_naming(server: &Server, doc: &Value, field: &str) -> Value {
    let answer = server.client().post_json("/v1/jobs", doc);
    let problem = answer.problem(422);
    assert_eq!(problem["field"], field, "{problem}");
    problem
}

#[test]
fn the_largest_compare_runs_within_the_time_limit_and_one_second_more_is_refused() {
    // A compare with the paper's four accelerations: two runs, each stepped and Wk-weighted.
    // One second past the largest, a single output would still fit, so the refusal names
    // `outputs` (the work model's documented order: outputs, sample_rate_hz, duration_s).
    let compare = |duration_s: u64| json!({"kind": "compare", "duration_s": duration_s as f64, "settle_s": 10.0});
    let largest = largest_accepted(20, 1600, compare);
    eprintln!("the largest compare accepted: {largest} s at 2560 Hz, four outputs");
    let dir = TempDir::new("cost-largest");
    let server = Server::start(&dir.0, &[]);
    let problem = refused_naming(&server, &compare(largest + 1), "outputs");
    let detail = problem["detail"].as_str().unwrap();
    assert!(
        detail.contains(&format!(
            "over the limit of {MAX_JOB_CPU_S} s a job: fewer outputs"
        )),
        "{detail}"
    );
    let client = server.client();
    let started = Instant::now();
    let id = client.submit(&compare(largest));
    let status = client.wait_finished(&id, Duration::from_secs(JOB_TIME_LIMIT_S + 60));
    assert_eq!(status["status"], "successful", "{status}");
    let elapsed = started.elapsed();
    let result = client.get(&format!("/v1/jobs/{id}/results")).json();
    eprintln!(
        "it ran in {:.1} s (its timings: {} s) under a time limit of {JOB_TIME_LIMIT_S} s",
        elapsed.as_secs_f64(),
        result["timings"]["total_s"]
    );
    assert!(elapsed < Duration::from_secs(JOB_TIME_LIMIT_S));
}

#[test]
fn too_many_outputs_for_the_time_are_refused_naming_outputs() {
    let eight = json!([
        "a_cab",
        "a_susp_fl",
        "a_rear_frame",
        "a_motor_fl",
        "z_a_ddot",
        "z_w1_ddot",
        "z_w2_ddot",
        "beta_1_ddot"
    ]);
    // 815 s: eight channels fit the memory limit (samples × outputs), not the time.
    let doc = |outputs: &Value| json!({"kind": "compare", "duration_s": 815.0, "outputs": outputs});
    check(&doc(&json!(["a_cab"]))).expect("one output fits");
    let dir = TempDir::new("cost-outputs");
    let server = Server::start(&dir.0, &[]);
    let problem = refused_naming(&server, &doc(&eight), "outputs");
    assert_eq!(problem["value"], eight);
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("fewer outputs"),
        "{problem}"
    );
}

#[test]
fn the_largest_result_fits_the_size_limit_and_one_hertz_more_is_refused() {
    // The spectral method: cheap to run, and its PSD as large as the size limit allows. 100 s
    // segments at 10240 Hz give 2^19-point segments (0.0195 Hz bins); a compare of three
    // channels at 25 bytes a number reaches 64 MiB near 4400 Hz, below the 5120 Hz Nyquist.
    let spectral = |max_frequency_hz: u64| {
        json!({"kind": "compare", "method": "spectral", "sample_rate_hz": 10240.0,
               "duration_s": 200.0, "psd": {"segment_s": 100.0, "max_frequency_hz": max_frequency_hz as f64},
               "outputs": ["a_cab", "z_a", "a_susp_fl"]})
    };
    let largest = largest_accepted(10, 5000, spectral);
    eprintln!("the largest spectral compare accepted reports up to {largest} Hz");
    let dir = TempDir::new("cost-size");
    let server = Server::start(&dir.0, &[]);
    let problem = refused_naming(&server, &spectral(largest + 1), "psd.max_frequency_hz");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("the result would be about"),
        "{problem}"
    );
    let client = server.client();
    let id = client.submit(&spectral(largest));
    let status = client.wait_finished(&id, Duration::from_secs(JOB_TIME_LIMIT_S));
    assert_eq!(status["status"], "successful", "{status}");
    let result = client.get(&format!("/v1/jobs/{id}/results"));
    eprintln!(
        "its result: {} bytes (limit {MAX_RESULT_BYTES})",
        result.body.len()
    );
    assert!((result.body.len() as f64) <= MAX_RESULT_BYTES);
}

#[test]
fn a_batch_over_the_total_is_refused_naming_its_array() {
    let dir = TempDir::new("cost-batch");
    let server = Server::start(&dir.0, &[]);
    // Each job fits on its own; a hundred of them do not.
    let base = json!({"kind": "random_road", "duration_s": 1000.0});
    check(&base).expect("one fits");
    let seeds: Vec<u64> = (1..=100).collect();
    let answer = server.client().post_json(
        "/v1/batches",
        &json!({"base": base, "sweep": {"field": "seed", "values": seeds}}),
    );
    let problem = answer.problem(422);
    assert_eq!(problem["field"], "sweep.values", "{problem}");
    assert!(
        problem["detail"].as_str().unwrap().contains("a batch"),
        "{problem}"
    );
    let answer = server.client().post_json(
        "/v1/batches",
        &json!({"scenarios": vec![base.clone(); 100]}),
    );
    assert_eq!(answer.problem(422)["field"], "scenarios");
    // Nothing was stored.
    let jobs = server.client().get("/v1/jobs").json();
    assert_eq!(jobs["numberMatched"], 0, "{jobs}");
}
