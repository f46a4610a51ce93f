//! Accepted means durable: a kill -9 with jobs queued and running loses none of them, and a
//! stored result survives; a SIGTERM puts the running job back in the queue.

mod server_support;

use serde_json::{json, Value};
use server_support::{short_random_road, Server, TempDir, RANDOM_ROAD};
use std::time::Duration;

const FINISH: Duration = Duration::from_secs(180);

#[test]
fn kill_9_with_jobs_in_flight_loses_none() {
    let dir = TempDir::new("kill9");
    let mut server = Server::start(&dir.0, &["--workers", "2"]);
    let client = server.client();
    let done = client.submit(&short_random_road(2.0));
    assert_eq!(client.wait_finished(&done, FINISH)["status"], "successful");
    let stored_result = client.get(&format!("/v1/jobs/{done}/results")).body;

    // Jobs of about a second each: two run while the rest wait.
    let in_flight: Vec<String> = (0..6)
        .map(|seed| {
            client.submit(
                &json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 120, "seed": seed}}),
            )
        })
        .collect();
    client.wait_until(&in_flight[0], FINISH, |s| s["status"] != "accepted");
    server.kill9();

    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    assert_eq!(
        client.get(&format!("/v1/jobs/{done}/results")).body,
        stored_result,
        "the stored result is intact"
    );
    let list = client.get("/v1/jobs?limit=1000").json();
    assert_eq!(
        list["numberMatched"], 7,
        "every accepted job is still there: {list}"
    );
    for id in &in_flight {
        // Interrupted once, a job runs again from scratch (the run is deterministic).
        let status = client.wait_finished(id, FINISH);
        assert_eq!(status["status"], "successful", "{status}");
        let result = client.get(&format!("/v1/jobs/{id}/results"));
        assert_eq!(result.status, 200);
        assert!(result.json()["channels"]["a_cab"]["rms"].as_f64().unwrap() > 0.0);
    }
    let log = server.log();
    // On PostgreSQL the dead server's jobs come back when their lease passes.
    let caught_running = if server_support::postgres::testing_postgres() {
        log.contains("whose worker stopped reporting are queued again")
    } else {
        log.contains("recovered") && !log.contains("(0 interrupted")
    };
    assert!(caught_running, "a job was caught running: {log}");
}

#[test]
fn sigterm_puts_the_running_job_back_for_the_next_start() {
    let dir = TempDir::new("sigterm");
    let mut server = Server::start(&dir.0, &["--workers", "1"]);
    let client = server.client();
    // Long enough to outlast the second start's 1 s limit: a 600 s job now runs in under 1 s.
    let id = client.submit(
        &json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 1600, "time_series": null}}),
    );
    client.wait_until(&id, FINISH, |s: &Value| s["status"] == "running");
    assert!(
        server.terminate(Duration::from_secs(20)),
        "the server stops on SIGTERM"
    );

    let server = Server::start(&dir.0, &["--workers", "1", "--job-timeout-s", "1"]);
    let client = server.client();
    let status = client.wait_finished(&id, FINISH);
    // It ran again (and met the new, short time limit).
    assert_eq!(status["status"], "failed", "{status}");
    assert!(
        status["message"].as_str().unwrap().contains("time limit"),
        "{status}"
    );
}
