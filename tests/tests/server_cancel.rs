//! Cancellation, the time limit and a shutdown reach a running job: DELETE stops its worker
//! (`/healthz` `running` drops) within [`STOP_BOUND`], `--job-timeout-s 1` fails a job within
//! 1.1 s of its start, and SIGTERM exits within 2 s with the running job handed back to
//! accepted and run again at the next start.
//!
//! The long job is a random road whose time is in the stepper (one output, 30 min at
//! 2560 Hz: about 4.6 M steps): the stepper looks at its stop flag every 1 % of its steps,
//! well under [`STOP_BOUND`] here; the analysis after it is not what these bounds measure.

mod server_support;

use serde_json::{json, Value};
use server_support::{Client, Server, TempDir, RANDOM_ROAD};
use std::time::{Duration, Instant};

/// How long a stop may take to reach the worker (a DELETE until `running` drops).
const STOP_BOUND: Duration = Duration::from_millis(1000);

/// A job that spends seconds in the stepper.
fn long_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {
        "duration_s": 1600.0, "settle_s": 10.0, "outputs": ["a_cab"]
    }})
}

fn running_workers(client: &Client) -> u64 {
    let health = client.get("/healthz");
    assert_eq!(health.status, 200, "{}", health.body);
    health.json()["queue"]["running"].as_u64().unwrap()
}

/// Waits until the job is running and has reported progress (it is in the stepper).
fn wait_stepping(client: &Client, id: &str) -> Value {
    client.wait_until(id, Duration::from_secs(60), |s| {
        s["status"] == "running" && s["progress"].as_u64().unwrap_or(0) > 0
    })
}

/// Milliseconds since midnight UTC of an RFC 3339 time `…THH:MM:SS.mmmZ`.
fn ms_of_day(time: &str) -> i64 {
    let clock = time.split('T').nth(1).unwrap().trim_end_matches('Z');
    let mut parts = clock.split(':');
    let h: i64 = parts.next().unwrap().parse().unwrap();
    let m: i64 = parts.next().unwrap().parse().unwrap();
    let s: f64 = parts.next().unwrap().parse().unwrap();
    (h * 3600 + m * 60) * 1000 + (s * 1000.0).round() as i64
}

fn elapsed_ms(from: &str, to: &str) -> i64 {
    (ms_of_day(to) - ms_of_day(from)).rem_euclid(86_400_000)
}

#[test]
fn delete_stops_the_running_worker() {
    let dir = TempDir::new("cancel-delete");
    let server = Server::start(&dir.0, &["--workers", "1"]);
    let client = server.client();
    let id = client.submit(&long_job());
    wait_stepping(&client, &id);
    assert_eq!(running_workers(&client), 1);
    let sent = Instant::now();
    let answer = client.delete(&format!("/v1/jobs/{id}"));
    assert_eq!(answer.status, 200, "{}", answer.body);
    assert_eq!(answer.json()["status"], "dismissed");
    while running_workers(&client) > 0 {
        assert!(
            sent.elapsed() < STOP_BOUND,
            "the worker still runs {:?} after DELETE",
            sent.elapsed()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    eprintln!("DELETE → running 0 in {:?}", sent.elapsed());
    // The worker is free for the next job at once.
    let next = client.submit(&long_job());
    wait_stepping(&client, &next);
    client.delete(&format!("/v1/jobs/{next}"));
    assert_eq!(client.status(&id)["status"], "dismissed");
}

#[test]
fn the_time_limit_fails_a_long_job_within_a_tenth_of_a_second() {
    let dir = TempDir::new("cancel-timeout");
    let server = Server::start(&dir.0, &["--workers", "1", "--job-timeout-s", "1"]);
    let client = server.client();
    let id = client.submit(&long_job());
    let status = client.wait_finished(&id, Duration::from_secs(60));
    assert_eq!(status["status"], "failed", "{status}");
    assert!(
        status["message"]
            .as_str()
            .unwrap()
            .contains("time limit of 1 s"),
        "{status}"
    );
    // The server's own clock: started → finished.
    let ran = elapsed_ms(
        status["started"].as_str().unwrap(),
        status["finished"].as_str().unwrap(),
    );
    eprintln!("time limit 1 s: failed after {ran} ms");
    assert!(
        (1000..=1100).contains(&ran),
        "failed {ran} ms after its start"
    );
    let failed_at = Instant::now();
    while running_workers(&client) > 0 {
        assert!(failed_at.elapsed() < STOP_BOUND, "the worker still runs");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn sigterm_exits_within_two_seconds_and_hands_the_job_back() {
    let dir = TempDir::new("cancel-sigterm");
    let mut server = Server::start(&dir.0, &["--workers", "1"]);
    let client = server.client();
    let running = client.submit(&long_job());
    let waiting = client.submit(&long_job());
    wait_stepping(&client, &running);
    // An idle kept-alive connection does not hold the shutdown up.
    let _ = client.get("/healthz");
    let sent = Instant::now();
    assert!(
        server.terminate(Duration::from_secs(2)),
        "still running 2 s after SIGTERM; log:\n{}",
        server.log()
    );
    eprintln!("SIGTERM → exit in {:?}", sent.elapsed());
    drop(server);

    let server = Server::start(&dir.0, &["--workers", "1"]);
    let client = server.client();
    let again = client.status(&running);
    assert!(
        matches!(again["status"].as_str(), Some("accepted" | "running")),
        "{again}"
    );
    // It runs again from the start: running, with progress reported anew.
    wait_stepping(&client, &running);
    assert_eq!(client.status(&waiting)["status"], "accepted");
    for id in [&running, &waiting] {
        client.delete(&format!("/v1/jobs/{id}"));
    }
}
