//! The job store's overhead: jobs/s and p50/p99 latency (submit → result downloaded) of the
//! random-road preset cut to 10 s, through the SQLite store (`serve --workers 1`, and 2) and
//! through PostgreSQL with one API-only server and 1, 2 and 4 `agrivib worker` processes of
//! one thread each, in the same run. On this machine's 2 cores more workers bring no more
//! compute: the figures show what the store costs (issue 13 asks the PostgreSQL store at 1
//! worker ≥ 90 % of SQLite's jobs/s at 1 worker). Then the store's per-job cost: statements and
//! bytes per job as PostgreSQL counted them.
//!
//! Runs the release binary (`$AGRIVIB_BIN`, else `target/release/agrivib`) and a throw-away
//! PostgreSQL cluster (`initdb` needed, as for the tests). Every loop is bounded in count and
//! time.

#[path = "../tests/server_support/mod.rs"]
mod server_support;

#[path = "../tests/cluster_support/mod.rs"]
mod cluster_support;

use cluster_support::Setup;
use serde_json::{json, Value};
use server_support::postgres::Cluster;
use server_support::{Client, Server, TempDir, RANDOM_ROAD};
use std::time::{Duration, Instant};

/// Concurrent clients, and jobs each.
const CLIENTS: usize = 4;
const JOBS_EACH: usize = 6;
/// A level that takes longer than this is cut short (and says so).
const LEVEL_TIME_LIMIT: Duration = Duration::from_secs(300);

fn job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 10, "settle_s": 1}})
}

/// Submits, polls to the end, downloads the result; returns the latency.
fn one_job(client: &Client) -> Duration {
    let started = Instant::now();
    let id = client.submit(&job());
    let status = client.wait_finished(&id, LEVEL_TIME_LIMIT);
    assert_eq!(status["status"], "successful", "{status}");
    assert_eq!(client.get(&format!("/v1/jobs/{id}/results")).status, 200);
    started.elapsed()
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Runs the clients against `base`; prints and returns jobs/s.
fn level(base: &str, name: &str) -> f64 {
    let client = Client::new(base).unchecked();
    one_job(&client); // warm: the road cache, the connections
    let started = Instant::now();
    let mut latencies: Vec<Duration> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..CLIENTS)
            .map(|_| {
                let client = client.clone();
                scope.spawn(move || {
                    let mut mine = Vec::new();
                    for _ in 0..JOBS_EACH {
                        if started.elapsed() > LEVEL_TIME_LIMIT {
                            break;
                        }
                        mine.push(one_job(&client));
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let wall = started.elapsed();
    latencies.sort();
    let cut = if latencies.len() < CLIENTS * JOBS_EACH {
        " (cut short)"
    } else {
        ""
    };
    let rate = latencies.len() as f64 / wall.as_secs_f64();
    println!(
        "cluster_load: {name:<28} {:>5} {rate:>7.2} {:>7.3} {:>7.3}{cut}",
        latencies.len(),
        percentile(&latencies, 50.0).as_secs_f64(),
        percentile(&latencies, 99.0).as_secs_f64(),
    );
    rate
}

fn main() {
    println!(
        "cluster_load: the {RANDOM_ROAD} job cut to 10 s, {CLIENTS} clients × {JOBS_EACH} jobs, \
         loopback, latency = submit → result downloaded (polling every {:?})",
        server_support::POLL_INTERVAL
    );
    println!("cluster_load: store                         jobs  jobs/s   p50 s   p99 s");
    let mut sqlite_1 = 0.0;
    for threads in ["1", "2"] {
        let dir = TempDir::new("cluster-bench-sqlite");
        let server = Server::start(&dir.0, &["--workers", threads, "--queue-capacity", "1000"]);
        let rate = level(&server.base, &format!("SQLite, {threads} worker thread(s)"));
        if threads == "1" {
            sqlite_1 = rate;
        }
    }
    let cluster = Cluster::start("bench");
    for workers in [1, 2, 4] {
        let setup = Setup::start(&cluster, &format!("bench_{workers}"), workers, 1, 30);
        let name = format!("PostgreSQL, {workers} worker process(es)");
        let rate = level(&setup.server.base, &name);
        if workers == 1 {
            println!(
                "cluster_load: PostgreSQL at 1 worker: {:.0} % of SQLite's jobs/s at 1 worker",
                100.0 * rate / sqlite_1
            );
        }
        if workers == 4 {
            per_job_cost(&cluster, &setup);
        }
    }
}

/// The statements and bytes PostgreSQL counted for the last level's jobs, per job.
fn per_job_cost(cluster: &Cluster, setup: &Setup) {
    let database = setup.database.rsplit('/').next().unwrap();
    let query = |sql: &str| cluster.psql_on(database, sql).unwrap();
    let jobs: f64 = query("SELECT COUNT(*) FROM jobs").parse().unwrap();
    let transactions: f64 = query(&format!(
        "SELECT xact_commit + xact_rollback FROM pg_stat_database WHERE datname = '{database}'"
    ))
    .parse()
    .unwrap();
    let written: f64 = query(
        "SELECT (SELECT COALESCE(SUM(octet_length(body)), 0) FROM results)
             + (SELECT COALESCE(SUM(octet_length(body)), 0) FROM result_parts)
             + (SELECT COALESCE(SUM(octet_length(scenario)), 0) FROM jobs)",
    )
    .parse()
    .unwrap();
    println!(
        "cluster_load: per job (4-worker level, {jobs} jobs): {:.1} transactions (statements \
         and reads, polling included), {:.0} kB stored",
        transactions / jobs,
        written / jobs / 1e3
    );
}
