//! The job store's overhead: jobs/s and p50/p99 latency (submit → result downloaded) of the
//! random-road preset cut to 10 s, through the SQLite store (`serve --workers 1`, and 2) and
//! through PostgreSQL with one API-only server and 1, 2 and 4 `agrivib worker` processes of
//! one thread each, in the same run; the 1-worker levels of both stores twice, in turn. On this
//! machine's 2 cores more workers bring no more compute: the figures show what the store costs
//! (issue 13 asks the PostgreSQL store at 1 worker ≥ 90 % of SQLite's jobs/s at 1 worker).
//! Then the store's per-job cost as PostgreSQL counted it (pg_stat_statements, the WAL):
//! statements by kind, their execution time, and the bytes stored and written per job.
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

/// Rounds of the SQLite and PostgreSQL levels at 1 worker, taken in turn, so that a change of
/// the machine's load (other processes share its cores) falls on both alike.
const ROUNDS: usize = 2;

fn main() {
    println!(
        "cluster_load: the {RANDOM_ROAD} job cut to 10 s, {CLIENTS} clients × {JOBS_EACH} jobs, \
         loopback, latency = submit → result downloaded (polling every {:?})",
        server_support::POLL_INTERVAL
    );
    println!("cluster_load: store                         jobs  jobs/s   p50 s   p99 s");
    // The test harness's cluster runs with fsync off; the bench turns it back on (the later
    // setting wins), so that PostgreSQL's commits reach the disk as the SQLite store's do
    // (synchronous = FULL) and the two are compared at the same durability.
    let cluster = Cluster::start_with(
        "bench",
        &[
            "shared_preload_libraries=pg_stat_statements",
            "fsync=on",
            "full_page_writes=on",
        ],
    );
    println!(
        "cluster_load: PostgreSQL fsync = {}, synchronous_commit = {} (SQLite: synchronous = FULL)",
        cluster.psql("SHOW fsync").unwrap(),
        cluster.psql("SHOW synchronous_commit").unwrap()
    );
    let (mut sqlite_1, mut postgres_1) = (Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        sqlite_1.push(sqlite_level(1));
        let setup = Setup::start(&cluster, &format!("bench_1_{round}"), 1, 1, 30);
        let counting = (round == 0).then(|| Counting::start(&cluster, &setup));
        postgres_1.push(level(
            &setup.server.base,
            "PostgreSQL, 1 worker process(es)",
        ));
        if let Some(counting) = counting {
            counting.report(&cluster, &setup);
        }
    }
    let (sqlite, postgres) = (mean(&sqlite_1), mean(&postgres_1));
    println!(
        "cluster_load: PostgreSQL at 1 worker: {:.0} % of SQLite's jobs/s at 1 worker ({} \
         rounds in turn: SQLite {sqlite:.2}, PostgreSQL {postgres:.2} jobs/s)",
        100.0 * postgres / sqlite,
        ROUNDS
    );
    sqlite_level(2);
    for workers in [2, 4] {
        let setup = Setup::start(&cluster, &format!("bench_{workers}"), workers, 1, 30);
        level(
            &setup.server.base,
            &format!("PostgreSQL, {workers} worker process(es)"),
        );
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// A level on a fresh SQLite store with `threads` worker threads; its jobs/s.
fn sqlite_level(threads: usize) -> f64 {
    let dir = TempDir::new("cluster-bench-sqlite");
    let threads = threads.to_string();
    let server = Server::start(&dir.0, &["--workers", &threads, "--queue-capacity", "1000"]);
    level(&server.base, &format!("SQLite, {threads} worker thread(s)"))
}

/// What PostgreSQL counted from the start of a level: the statements (pg_stat_statements)
/// and the WAL it wrote.
struct Counting {
    wal_start: f64,
}

impl Counting {
    fn start(cluster: &Cluster, setup: &Setup) -> Counting {
        let database = setup.database.rsplit('/').next().unwrap();
        cluster
            .psql_on(
                database,
                "CREATE EXTENSION IF NOT EXISTS pg_stat_statements",
            )
            .unwrap();
        cluster
            .psql_on(database, "SELECT pg_stat_statements_reset()")
            .unwrap();
        Counting {
            wal_start: wal_bytes(cluster),
        }
    }

    /// Per job of the level: the statements by kind, the WAL and the documents' bytes.
    fn report(self, cluster: &Cluster, setup: &Setup) {
        let wal = wal_bytes(cluster) - self.wal_start;
        let database = setup.database.rsplit('/').next().unwrap();
        let query = |sql: &str| cluster.psql_on(database, sql).unwrap();
        let jobs: f64 = query("SELECT COUNT(*) FROM jobs").parse().unwrap();
        let stored: f64 = query("SELECT SUM(bytes) FROM stored_bytes")
            .parse()
            .unwrap();
        let statements = query(&format!(
            "SELECT s.calls, round(s.total_exec_time::numeric, 1),
                 regexp_replace(left(s.query, 70), '\\s+', ' ', 'g')
             FROM pg_stat_statements s JOIN pg_database d ON d.oid = s.dbid
             WHERE d.datname = '{database}' AND s.query NOT LIKE '%pg_stat_statements%'
             ORDER BY s.calls DESC"
        ));
        let mut calls = 0.0;
        let mut exec_ms = 0.0;
        for line in statements.lines() {
            let mut fields = line.splitn(3, '|');
            let (n, ms, text) = (fields.next(), fields.next(), fields.next());
            let n: f64 = n.and_then(|n| n.parse().ok()).unwrap_or(0.0);
            let ms: f64 = ms.and_then(|m| m.parse().ok()).unwrap_or(0.0);
            calls += n;
            exec_ms += ms;
            println!(
                "cluster_load:   {:>6.2} /job {:>6.2} ms/job  {}",
                n / jobs,
                ms / jobs,
                text.unwrap_or_default()
            );
        }
        println!(
            "cluster_load: per job (1-worker level, {jobs} jobs): {:.1} statements ({:.2} ms \
             executing in PostgreSQL; the clients' status polls every {:?} included), {:.0} kB \
             of documents stored, {:.0} kB of WAL written",
            calls / jobs,
            exec_ms / jobs,
            server_support::POLL_INTERVAL,
            stored / jobs / 1e3,
            wal / jobs / 1e3
        );
    }
}

/// The cluster's WAL position, bytes.
fn wal_bytes(cluster: &Cluster) -> f64 {
    cluster
        .psql("SELECT pg_wal_lsn_diff(pg_current_wal_lsn(), '0/0')")
        .unwrap()
        .parse()
        .unwrap()
}
