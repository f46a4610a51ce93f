//! Storage is bounded: a result over the per-job limit fails its job; a result over the quota's
//! rest fails its job and makes the store full (507 for new jobs, `/healthz` degraded) until a
//! job is deleted; deleted space goes back to the disk (the files shrink); and reads of a
//! large result take turns, so that 8 plots of a 50 MB result (about the largest the work model
//! accepts) at once stay under a stated memory bound; a plot reads the part of the result
//! stored for it, the CSV is written from the result, and a result stored without parts (by an
//! older agrivib) is still plotted from the whole.
//!
//! On both stores (`AGRIVIB_TEST_STORE=postgres` runs it on PostgreSQL), but for the files:
//! on PostgreSQL the quota's count of a deleted result drops at once too, while the tables'
//! space is reused by later rows rather than given back to the file system (a `VACUUM FULL`
//! is the database administrator's), so the files' shrinking is the SQLite store's alone.

mod server_support;
mod store_support;

use serde_json::{json, Value};
use server_support::postgres::{database_for, shared, testing_postgres};
use server_support::{Server, TempDir, RANDOM_ROAD};
use std::time::Duration;
use store_support::{database, peak_rss_bytes, store_file_bytes};

const FINISH: Duration = Duration::from_secs(300);
const MB: u64 = 1_000_000;

/// A random-road job whose result (its 2560 Hz time series) is about 4 MB.
fn large_job(seed: u64) -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 20, "settle_s": 1, "seed": seed,
           "time_series": {"rate_hz": 2560}}})
}

/// A job with a few kB of result.
fn small_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 2, "settle_s": 0.5,
           "time_series": {"rate_hz": 10}}})
}

#[test]
fn a_result_over_the_per_job_limit_fails_its_job() {
    let dir = TempDir::new("storage-result-limit");
    let server = Server::start(&dir.0, &["--max-result-mb", "1"]);
    let client = server.client();
    let large = client.submit(&large_job(1));
    let status = client.wait_finished(&large, FINISH);
    assert_eq!(status["status"], "failed", "{status}");
    let message = status["message"].as_str().unwrap();
    assert!(
        message.contains("per-job limit of 1.0 MB") && message.contains("--max-result-mb"),
        "{message}"
    );
    let small = client.submit(&small_job());
    assert_eq!(client.wait_finished(&small, FINISH)["status"], "successful");
}

#[test]
fn a_full_store_refuses_new_jobs_with_507_until_a_job_is_deleted() {
    let dir = TempDir::new("storage-quota");
    let server = Server::start(&dir.0, &["--max-store-mb", "2"]);
    let client = server.client();
    let large = client.submit(&large_job(1));
    let status = client.wait_finished(&large, FINISH);
    assert_eq!(status["status"], "failed", "{status}");
    assert!(
        status["message"]
            .as_str()
            .unwrap()
            .contains("the store is full"),
        "{status}"
    );

    let refused = client.post_json("/v1/jobs", &small_job());
    let problem = refused.problem(507);
    assert_eq!(problem["type"], "urn:agrivib:problem:store-full");
    let detail = problem["detail"].as_str().unwrap();
    assert!(
        detail.contains("--max-store-mb") && detail.contains("DELETE"),
        "the problem says what to do: {detail}"
    );
    let health = client.get("/healthz");
    assert_eq!(health.status, 503);
    assert_eq!(health.json()["status"], "degraded");
    assert_eq!(health.json()["store"]["max_bytes"], 2 * MB);

    assert_eq!(client.delete(&format!("/v1/jobs/{large}")).status, 200);
    assert_eq!(client.get("/healthz").status, 200);
    let small = client.submit(&small_job());
    assert_eq!(client.wait_finished(&small, FINISH)["status"], "successful");
}

#[test]
fn deleted_results_give_their_space_back_to_the_disk() {
    let dir = TempDir::new("storage-vacuum");
    let server = Server::start(&dir.0, &["--workers", "2"]);
    let client = server.client();
    let ids: Vec<String> = (1..=3)
        .map(|seed| client.submit(&large_job(seed)))
        .collect();
    let mut results_bytes = 0;
    for id in &ids {
        assert_eq!(client.wait_finished(id, FINISH)["status"], "successful");
        results_bytes += client.get(&format!("/v1/jobs/{id}/results")).body.len() as u64;
    }
    let on_files = !testing_postgres();
    let before = store_file_bytes(&dir.0);
    assert!(
        !on_files || before >= results_bytes,
        "{before} < {results_bytes}"
    );
    let used_before = client.get("/healthz").json()["store"]["used_bytes"]
        .as_u64()
        .unwrap();
    for id in &ids {
        assert_eq!(client.delete(&format!("/v1/jobs/{id}")).status, 200);
    }
    let after = store_file_bytes(&dir.0);
    let used_after = client.get("/healthz").json()["store"]["used_bytes"]
        .as_u64()
        .unwrap();
    eprintln!(
        "results {results_bytes} B; files {before} B → {after} B; used {used_before} B → {used_after} B"
    );
    assert!(
        !on_files || before - after >= results_bytes * 9 / 10,
        "the files shrank by {} B of the {results_bytes} B deleted",
        before.saturating_sub(after)
    );
    assert!(used_after < used_before - results_bytes * 9 / 10);
}

/// Peak resident memory of the server while 8 clients fetch plots of one 50 MB result at once,
/// over the server's peak before: at most this. A plot reads its channel's part (a quarter of
/// this compare's arrays, about 12 MB) two at a time, each held as SQLite's text, ours and
/// parsed, and the blocking threads' allocator arenas keep what they freed: 120 MB measured.
/// Reading the whole result for each plot (as before the parts) measured 404 MB, and eight at
/// once without the turns 2.5 GB; so the bound also shows that the plots read their parts.
const PLOT_PEAK_BOUND_BYTES: u64 = 250 * MB;

#[test]
fn eight_plots_of_a_50_mb_result_at_once_stay_under_the_memory_bound() {
    let dir = TempDir::new("storage-plots");
    let id = {
        let server = Server::start(&dir.0, &["--workers", "1"]);
        let client = server.client();
        // Near the largest result the work model accepts (its 64 MiB estimate is from above:
        // 25 bytes a number; this one estimates just under it and stores about 50 MB).
        let id = client.submit(
            &json!({"preset": "paper-coupled-vs-road-only", "overrides": {
            "duration_s": 97, "settle_s": 1, "time_series": {"rate_hz": 2560},
            "psd": {"segment_s": 100, "max_frequency_hz": 840}}}),
        );
        assert_eq!(client.wait_finished(&id, FINISH)["status"], "successful");
        id
    };
    // A fresh process, so that its peak is the reads' and not the run's.
    let server = Server::start(&dir.0, &[]);
    let client = server.client().unchecked();
    let base = peak_rss_bytes(server.pid());
    let plots: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..8)
            .map(|_| {
                let client = client.clone();
                let path = format!("/v1/jobs/{id}/plots/a_cab.svg");
                scope.spawn(move || {
                    let answer = client.get(&path);
                    assert_eq!(answer.status, 200, "{}", answer.body);
                    answer.body
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(plots.iter().all(|p| p == &plots[0] && p.contains("<svg")));
    let peak = peak_rss_bytes(server.pid());
    let size = client.get(&format!("/v1/jobs/{id}/results")).body.len() as u64;
    assert!(size >= 45 * MB, "the result is {size} B");
    eprintln!(
        "result {size} B; server peak RSS {base} B before, {peak} B after 8 concurrent plots"
    );
    // The start-up checks read the WAL (which may hold this whole result) a frame at a time.
    assert!(base < size, "the server peaked at {base} B before any read");
    assert!(
        peak.saturating_sub(base) <= PLOT_PEAK_BOUND_BYTES,
        "8 plots raised the peak by {} MB (bound {} MB)",
        peak.saturating_sub(base) / MB,
        PLOT_PEAK_BOUND_BYTES / MB
    );
}

#[test]
fn plots_and_the_csv_are_the_same_from_their_parts_and_from_the_whole_result() {
    let dir = TempDir::new("storage-parts");
    let job = json!({"preset": "paper-coupled-vs-road-only", "overrides": {
        "duration_s": 4, "settle_s": 1, "time_series": {"rate_hz": 256, "format": "csv"}}});
    let (id, from_parts) = {
        let server = Server::start(&dir.0, &[]);
        let client = server.client();
        let id = client.submit(&job);
        assert_eq!(client.wait_finished(&id, FINISH)["status"], "successful");
        let served = served(&client, &id);
        (id, served)
    };
    // What an older agrivib left: the result without its parts.
    let parts = remove_parts(&dir.0, &id);
    assert_eq!(
        parts, 5,
        "four plots and the key metrics a batch summary reads (the CSV is written when asked for)"
    );
    let server = Server::start(&dir.0, &[]);
    assert_eq!(served(&server.client(), &id), from_parts);
}

/// Deletes every stored part from the store of the server on `dir` (SQLite's file, or its
/// PostgreSQL database); how many the job `id` had.
fn remove_parts(dir: &std::path::Path, id: &str) -> i64 {
    if testing_postgres() {
        let url = database_for(dir);
        let name = url.rsplit('/').next().unwrap();
        let count = shared()
            .psql_on(
                name,
                &format!("SELECT count(*) FROM result_parts WHERE job_id = '{id}'"),
            )
            .unwrap();
        shared().psql_on(name, "DELETE FROM result_parts").unwrap();
        return count.parse().unwrap();
    }
    let connection = rusqlite::Connection::open(database(dir)).unwrap();
    let parts: i64 = connection
        .query_row(
            "SELECT count(*) FROM result_parts WHERE job_id = ?1",
            [id],
            |r| r.get(0),
        )
        .unwrap();
    connection.execute("DELETE FROM result_parts", []).unwrap();
    parts
}

/// The CSV and every channel's plot of a job, as served.
fn served(client: &server_support::Client, id: &str) -> Vec<String> {
    let mut paths = vec![format!("/v1/jobs/{id}/timeseries.csv")];
    for channel in ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl"] {
        paths.push(format!("/v1/jobs/{id}/plots/{channel}.svg"));
    }
    paths
        .iter()
        .map(|path| {
            let answer = client.get(path);
            assert_eq!(answer.status, 200, "{path}: {}", answer.body);
            answer.body
        })
        .collect()
}
