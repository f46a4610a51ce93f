//! `Prefer: wait=N` on a job's status over real HTTP: the answer comes when the job ends (a
//! result, or a cancel), or with the job still running when N s have passed, and a wait out of
//! range is a 400 naming the header and its value.

mod server_support;

use serde_json::{json, Value};
use server_support::{short_random_road, Client, Server, TempDir, RANDOM_ROAD};
use std::time::{Duration, Instant};

/// A job that spends seconds in the stepper: the longest record (1600 s) with unilateral
/// tyres, about 4 s here, where the same with linear tyres and one output now ends in about
/// 1.2 s, within the test's 1 s wait and 0.3 s before its cancel.
fn long_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {
        "duration_s": 1600.0, "settle_s": 10.0, "time_series": null, "tyre_contact": "unilateral"
    }})
}

const FINISH: Duration = Duration::from_secs(120);

/// The status of job `id`, asking to wait `prefer`; the answer and how long it took.
fn status_waiting(client: &Client, id: &str, prefer: &str) -> (server_support::Answer, Duration) {
    let asked = Instant::now();
    let answer = client.send("GET", &format!("/v1/jobs/{id}"), &[("prefer", prefer)], b"");
    (answer, asked.elapsed())
}

#[test]
fn a_waiting_status_comes_when_the_job_ends_or_at_its_deadline() {
    let dir = TempDir::new("wait");
    let server = Server::start(&dir.0, &["--workers", "1"]);
    let client = server.client();

    // Woken by the result: asked before the job ran, answered once it is successful, long
    // before the 30 s (with no wake-up, the answer would come at the deadline).
    let quick = client.submit(&short_random_road(2.0));
    let (answer, took) = status_waiting(&client, &quick, "wait=30");
    assert_eq!(answer.status, 200, "{}", answer.body);
    assert_eq!(answer.json()["status"], "successful", "{}", answer.body);
    assert_eq!(answer.header("preference-applied"), Some("wait=30"));
    assert!(took < Duration::from_secs(10), "took {took:?}");

    // At the deadline the job is still running: the answer is its running status.
    let long = client.submit(&long_job());
    client.wait_until(&long, FINISH, |s| s["status"] == "running");
    let (answer, took) = status_waiting(&client, &long, "wait=1");
    assert_eq!(answer.status, 200, "{}", answer.body);
    assert_eq!(answer.json()["status"], "running", "{}", answer.body);
    assert_eq!(answer.header("preference-applied"), Some("wait=1"));
    assert!(answer.header("retry-after").is_some());
    assert!(took >= Duration::from_secs(1), "answered after {took:?}");

    // Woken by a cancel: a DELETE while the status waits ends the wait with `dismissed`.
    let waiter = {
        let (client, long) = (client.clone(), long.clone());
        std::thread::spawn(move || status_waiting(&client, &long, "respond-async, wait=30"))
    };
    std::thread::sleep(Duration::from_millis(300));
    let cancelled = Instant::now();
    assert_eq!(client.delete(&format!("/v1/jobs/{long}")).status, 200);
    let (answer, took) = waiter.join().unwrap();
    assert_eq!(answer.json()["status"], "dismissed", "{}", answer.body);
    assert_eq!(answer.header("preference-applied"), Some("wait=30"));
    assert!(took < Duration::from_secs(10), "took {took:?}");
    assert!(cancelled.elapsed() < Duration::from_secs(10));

    // wait=0 and no wait answer at once; a preference other than wait is not applied.
    let (answer, _) = status_waiting(&client, &quick, "wait=0");
    assert_eq!(answer.header("preference-applied"), Some("wait=0"));
    let (answer, _) = status_waiting(&client, &quick, "respond-async");
    assert_eq!(answer.status, 200);
    assert_eq!(answer.header("preference-applied"), None);
}

#[test]
fn a_wait_out_of_range_is_a_400_naming_the_header_and_its_value() {
    let dir = TempDir::new("wait-range");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    let id = client.submit(&short_random_road(2.0));
    for prefer in [
        "wait=31",
        "wait=-1",
        "wait=abc",
        "wait=1.5",
        "wait=",
        "respond-async, wait=3600",
    ] {
        let (answer, took) = status_waiting(&client, &id, prefer);
        let problem = answer.problem(400);
        assert_eq!(problem["field"], "Prefer", "{problem}");
        assert_eq!(problem["value"], prefer, "{problem}");
        assert!(
            problem["detail"].as_str().unwrap().contains("30"),
            "{problem}"
        );
        assert!(took < Duration::from_secs(5), "{prefer}: took {took:?}");
    }
    // An unknown job is a 404 whether or not it is waited for.
    let (answer, _) = status_waiting(&client, "no-such-job", "wait=5");
    answer.problem(404);
}
