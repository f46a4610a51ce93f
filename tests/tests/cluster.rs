//! The job queue on PostgreSQL with stateless workers: one API-only server
//! (`serve --database … --workers 0`) and three `agrivib worker` processes on a throw-away
//! PostgreSQL cluster. Every job runs exactly once to completion; a worker killed, or stopped
//! past its lease, loses its job to another and its late result is discarded; a database
//! restart is survived; with no worker, jobs wait accepted; a newer schema is refused.
//!
//! The tests run one at a time (they share two cores and a short lease, which a starved
//! process would lose spuriously).

mod cluster_support;
mod server_support;

use agrivib::http::documents::StatusInfo;
use cluster_support::{job_column, wait_all_finished, Setup, Worker};
use serde_json::{json, Value};
use server_support::postgres::{shared, Cluster};
use server_support::{binary, short_random_road, without_timings, RANDOM_ROAD};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The lease of every process here, s: short, so that a lost worker's job moves soon.
const LEASE_S: u64 = 3;
const FINISH: Duration = Duration::from_secs(180);

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A job that runs a few seconds here, long enough to act on a worker while it runs it.
/// A job that runs for a second or more even on a quiet machine (200 s at 2560 Hz), so that a
/// kill, a stop or a cancel lands while it runs: a 40 s job can finish within one
/// progress-write interval (250 ms) of being seen running.
fn long_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 200, "settle_s": 1}})
}

/// `agrivib run` of a scenario document.
fn cli_result(dir: &std::path::Path, scenario: &Value) -> Value {
    let file = dir.join("scenario.json");
    std::fs::write(&file, scenario.to_string()).unwrap();
    let output = std::process::Command::new(binary())
        .arg("run")
        .arg(&file)
        .output()
        .expect("run agrivib run");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

/// Polls (bounded) until the job's status is `wanted`.
fn wait_status(setup: &Setup, id: &str, wanted: &str, timeout: Duration) -> Value {
    let client = setup.client();
    let deadline = Instant::now() + timeout;
    loop {
        let status = client.status(id);
        if status["status"] == wanted {
            return status;
        }
        assert!(
            Instant::now() < deadline,
            "job {id} not {wanted} within {timeout:?}: {status}\n{}",
            setup.logs()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Polls (bounded) until one of the jobs is `running`: the database restart is then mid-run.
fn wait_any_running(setup: &Setup, ids: &[String], timeout: Duration) {
    let client = setup.client();
    let deadline = Instant::now() + timeout;
    while !ids
        .iter()
        .any(|id| client.status(id)["status"] == "running")
    {
        assert!(
            Instant::now() < deadline,
            "none of the jobs running within {timeout:?}\n{}",
            setup.logs()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sixty_jobs_all_run_once_to_completion_across_three_workers() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let setup = Setup::start(cluster, "sixty", 3, 1, LEASE_S);
    let client = setup.client();
    let ids: Vec<String> = (0..60)
        .map(|i| client.submit(&short_random_road(1.0 + (i % 3) as f64 * 0.5)))
        .collect();
    let finished = wait_all_finished(&client, &ids, FINISH);
    for status in &finished {
        assert_eq!(status["status"], "successful", "{status}\n{}", setup.logs());
    }
    let database = setup.database.rsplit('/').next().unwrap();
    let query = |sql: &str| cluster.psql_on(database, sql).unwrap();
    assert_eq!(query("SELECT COUNT(*) FROM jobs"), "60");
    assert_eq!(
        query("SELECT COUNT(*) FROM jobs WHERE attempts <> 1"),
        "0",
        "every job was started exactly once"
    );
    assert_eq!(
        query("SELECT COUNT(*) FROM results"),
        "60",
        "one result per job"
    );
    let workers: usize = query("SELECT COUNT(DISTINCT worker_id) FROM jobs")
        .parse()
        .unwrap();
    assert!(
        workers >= 2,
        "the jobs were spread over the workers ({workers} took any)"
    );
}

/// The milliseconds of the day of an RFC 3339 time as the server writes it
/// (`YYYY-MM-DDTHH:MM:SS.mmmZ`).
fn ms_of_day(time: &str) -> i64 {
    let clock = time
        .split('T')
        .nth(1)
        .and_then(|t| t.strip_suffix('Z'))
        .unwrap_or_else(|| panic!("not an RFC 3339 UTC time: {time}"));
    let (hms, millis) = clock.split_once('.').unwrap();
    let fields: Vec<i64> = hms.split(':').map(|f| f.parse().unwrap()).collect();
    ((fields[0] * 60 + fields[1]) * 60 + fields[2]) * 1000 + millis.parse::<i64>().unwrap()
}

/// The bound on an idle cluster: a job starts within this of its 202.
const IDLE_START: Duration = Duration::from_millis(100);
/// Jobs submitted one at a time to an idle cluster; the median start is held to the bound.
const IDLE_STARTS: usize = 7;

/// From `created` (the server's clock as it stores the job, before its 202) to `started` (the
/// worker's as it claims it), as both recorded them in the job, not as the test saw them: the
/// median of several is held to the 100 ms. A worker that heard no `NOTIFY` would
/// find each job at its next look, uniformly within the 1 s poll interval, so half of the starts
/// would come after 500 ms; one slow start on a loaded machine does not fail the test, a lost
/// wake-up does.
#[test]
fn on_an_idle_cluster_a_job_starts_within_100_ms_of_its_202() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let setup = Setup::start(cluster, "idle_start", 3, 1, LEASE_S);
    let client = setup.client();
    // The first job also waits for every worker's LISTEN to be in place.
    let first = client.submit(&short_random_road(1.0));
    wait_status(&setup, &first, "successful", FINISH);
    let mut delays: Vec<i64> = (0..IDLE_STARTS)
        .map(|_| {
            let id = client.submit(&short_random_road(1.0));
            let status: StatusInfo =
                serde_json::from_value(wait_status(&setup, &id, "successful", FINISH)).unwrap();
            let created = ms_of_day(&status.created);
            let started = ms_of_day(status.started.as_deref().expect("a started time"));
            (started - created).rem_euclid(86_400_000)
        })
        .collect();
    delays.sort();
    let median = delays[IDLE_STARTS / 2];
    eprintln!("idle start delays (created → started), ms: {delays:?}");
    assert!(
        median <= IDLE_START.as_millis() as i64,
        "the median job started {median} ms after it was stored (all: {delays:?})\n{}",
        setup.logs()
    );
}

#[test]
fn a_job_of_a_killed_worker_is_finished_by_another_after_its_lease() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let mut setup = Setup::start(cluster, "kill9", 3, 1, LEASE_S);
    let client = setup.client();
    let scenario = long_job();
    let id = client.submit(&scenario);
    wait_status(&setup, &id, "running", FINISH);
    let victim = setup
        .holder(cluster, &id)
        .expect("one of our workers holds the job");
    let killed_at = Instant::now();
    setup.workers[victim].kill9();
    let status = wait_status(&setup, &id, "successful", FINISH);
    assert!(
        killed_at.elapsed() >= Duration::from_secs(LEASE_S) / 2,
        "the job moved before its lease could pass: {status}"
    );
    let finisher = setup
        .holder(cluster, &id)
        .expect("one of our workers finished it");
    assert_ne!(finisher, victim);
    assert_eq!(job_column(cluster, &setup.database, &id, "attempts"), "2");
    let stored = client.get(&format!("/v1/jobs/{id}/results")).json();
    assert_eq!(
        without_timings(stored),
        without_timings(cli_result(&setup.dir.0, &scenario))
    );
}

#[test]
fn a_worker_stopped_past_its_lease_has_its_late_result_discarded() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let setup = Setup::start(cluster, "sigstop", 3, 1, LEASE_S);
    let client = setup.client();
    let scenario = long_job();
    let id = client.submit(&scenario);
    wait_status(&setup, &id, "running", FINISH);
    let stopped = setup
        .holder(cluster, &id)
        .expect("one of our workers holds the job");
    setup.workers[stopped].stop_signal();
    wait_status(&setup, &id, "successful", FINISH);
    let finisher = setup
        .holder(cluster, &id)
        .expect("one of our workers finished it");
    assert_ne!(finisher, stopped, "another worker finished the job");
    let stored = client.get(&format!("/v1/jobs/{id}/results")).body;
    setup.workers[stopped].continue_signal();
    // Its next write (a progress report, or the result) finds the lease gone.
    let deadline = Instant::now() + Duration::from_secs(30);
    let log = loop {
        let log = setup.workers[stopped].log_text();
        if log.contains("late result is discarded") || log.contains("no longer this worker's") {
            break log;
        }
        assert!(
            Instant::now() < deadline,
            "the stopped worker never noticed:\n{}",
            setup.logs()
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(log.contains(&id), "{log}");
    std::thread::sleep(Duration::from_millis(500));
    let after = client.get(&format!("/v1/jobs/{id}/results")).body;
    assert_eq!(
        after, stored,
        "the stored result is the other worker's, unchanged"
    );
    assert_eq!(
        job_column(cluster, &setup.database, &id, "worker_id")
            .rsplit(':')
            .next()
            .unwrap(),
        setup.workers[finisher].pid().to_string()
    );
    let stored: Value = serde_json::from_str(&stored).unwrap();
    assert_eq!(
        without_timings(stored),
        without_timings(cli_result(&setup.dir.0, &scenario))
    );
    // The worker that came back takes work again.
    let next = client.submit(&short_random_road(1.0));
    wait_status(&setup, &next, "successful", FINISH);
}

#[test]
fn a_database_restart_mid_run_is_survived_by_every_job() {
    let _turn = one_at_a_time();
    let cluster = Cluster::start("restart");
    let setup = Setup::start(&cluster, "restart", 3, 1, LEASE_S);
    let client = setup.client();
    // Jobs long enough to be in flight when the database goes: a 12 s job now ends in
    // about 50 ms, sooner than the twelve submissions take, so the first job could be past
    // `running` before it was looked at.
    let ids: Vec<String> = (0..12).map(|_| client.submit(&long_job())).collect();
    wait_any_running(&setup, &ids, FINISH);
    cluster.stop_server();
    // While the database is away the server answers 503, never 500.
    let health = client.get("/healthz");
    assert_eq!(health.status, 503, "{}", health.body);
    assert_eq!(
        client.post_json("/v1/jobs", &short_random_road(1.0)).status,
        503
    );
    std::thread::sleep(Duration::from_secs(1));
    cluster.start_server();
    let finished = wait_all_finished(&client, &ids, FINISH);
    for status in &finished {
        assert_eq!(status["status"], "successful", "{status}\n{}", setup.logs());
    }
    let late = client.submit(&short_random_road(1.0));
    wait_status(&setup, &late, "successful", FINISH);
    assert_eq!(client.get("/healthz").status, 200);
}

#[test]
fn with_every_worker_stopped_jobs_wait_accepted_until_one_comes_back() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let mut setup = Setup::start(cluster, "noworker", 3, 1, LEASE_S);
    let client = setup.client();
    let running = client.submit(&long_job());
    wait_status(&setup, &running, "running", FINISH);
    // SIGTERM: each worker hands its job back (lease released) and exits.
    for worker in &mut setup.workers {
        assert!(
            worker.terminate(Duration::from_secs(10)),
            "a worker did not stop on SIGTERM"
        );
    }
    let handed_back = client.status(&running);
    assert_eq!(handed_back["status"], "accepted", "{handed_back}");
    assert_eq!(
        job_column(cluster, &setup.database, &running, "attempts"),
        "0"
    );
    let waiting: Vec<String> = (0..3)
        .map(|_| client.submit(&short_random_road(1.0)))
        .collect();
    std::thread::sleep(Duration::from_secs(LEASE_S + 1));
    for id in waiting.iter().chain([&running]) {
        assert_eq!(client.status(id)["status"], "accepted");
    }
    assert_eq!(client.get("/healthz").json()["queue"]["waiting"], 4);
    setup.workers[0].restart();
    let all: Vec<String> = waiting.iter().cloned().chain([running]).collect();
    for status in wait_all_finished(&client, &all, FINISH) {
        assert_eq!(status["status"], "successful", "{status}");
    }
}

#[test]
fn a_cancel_reaches_a_job_running_on_a_worker_within_a_progress_report() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let setup = Setup::start(cluster, "cancel", 1, 1, LEASE_S);
    let client = setup.client();
    let id = client.submit(&long_job());
    wait_status(&setup, &id, "running", FINISH);
    let cancelled_at = Instant::now();
    assert_eq!(
        client.delete(&format!("/v1/jobs/{id}")).json()["status"],
        "dismissed"
    );
    let deadline = Instant::now() + Duration::from_secs(10);
    while !setup.workers[0]
        .log_text()
        .contains("no longer this worker's")
    {
        assert!(
            Instant::now() < deadline,
            "the worker never stopped:\n{}",
            setup.logs()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let noticed = cancelled_at.elapsed();
    assert!(
        noticed < Duration::from_secs(2),
        "noticed after {noticed:?}"
    );
    // The one worker thread is free again at once.
    let next = client.submit(&short_random_road(1.0));
    wait_status(&setup, &next, "successful", Duration::from_secs(30));
    assert_eq!(client.status(&id)["status"], "dismissed");
}

#[test]
fn an_older_binary_refuses_a_newer_schema_and_a_worker_needs_a_database() {
    let _turn = one_at_a_time();
    let cluster = shared();
    let database = cluster.database("newer_schema");
    let worker_dir = server_support::TempDir::new("newer-schema");
    // The first start migrates; then the schema is made "newer" than this binary.
    drop(Worker::start(
        &worker_dir.0,
        0,
        &database,
        &["--workers", "1"],
    ));
    cluster
        .psql_on("newer_schema", "INSERT INTO schema_version VALUES (999, 0)")
        .unwrap();
    for command in ["serve", "worker"] {
        let output = std::process::Command::new(binary())
            .args([command, "--database", &database])
            .args(if command == "serve" {
                &["--addr", "127.0.0.1:0"][..]
            } else {
                &[][..]
            })
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{command}: {stderr}");
        let known = agrivib::store::migrations::schema_version();
        assert!(
            stderr.contains(&format!(
                "schema is version 999, newer than this agrivib's {known}"
            )),
            "{command}: {stderr}"
        );
        assert!(!String::from_utf8_lossy(&output.stdout).contains("listening on"));
    }
    let output = std::process::Command::new(binary())
        .arg("worker")
        .env_remove("AGRIVIB_DATABASE_URL")
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--database"));
}
