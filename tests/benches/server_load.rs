//! The server under load over loopback: jobs per second and p50/p99 latency (submit → result
//! downloaded) of the paper's random-road preset (60 s at 2560 Hz) with 1, 2 and 8 concurrent
//! clients and of its spectral method with 8, each beside the time of one such job alone (in
//! process, no HTTP) and as a share of the compute limit (cores ÷ that time; issue 9 asks
//! ≥ 40 jobs/s and ≥ 150 jobs/s, each ≥ 80 % of its limit).
//!
//! Runs the release binary (`$AGRIVIB_BIN`, else `target/release/agrivib`) with its default
//! worker count (the cores) on a temp data dir. With `$AGRIVIB_BASELINE_BIN` (another build,
//! say that of the commit before a change) it runs each level on both, one after the other,
//! [`PAIRED_ROUNDS`] times, so that the two are compared under the same load. Every loop is
//! bounded in count and time.

#[path = "../tests/server_support/mod.rs"]
mod server_support;

use serde_json::{json, Value};
use server_support::{Client, Server, TempDir, RANDOM_ROAD};
use std::time::{Duration, Instant};

/// (concurrent clients, jobs each) of the 60 s job
const LEVELS: [(usize, usize); 3] = [(1, 5), (2, 4), (8, 4)];
/// (concurrent clients, jobs each) of the spectral job
const SPECTRAL_LEVELS: [(usize, usize); 1] = [(8, 8)];
/// A level that takes longer than this is cut short (and says so).
const LEVEL_TIME_LIMIT: Duration = Duration::from_secs(300);
/// Runs of the job alone, in process.
const ALONE_RUNS: usize = 3;
/// Names a second build to measure beside this one.
const BASELINE_ENV: &str = "AGRIVIB_BASELINE_BIN";
/// Rounds of each level on each build when there are two.
const PAIRED_ROUNDS: usize = 3;

fn job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 60}})
}

fn spectral_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"method": "spectral", "time_series": null}})
}

/// Submits, waits for the end (a long-poll), downloads the result; returns the latency.
fn one_job(client: &Client, job: &Value) -> Duration {
    let started = Instant::now();
    let id = client.submit(job);
    let status = client.wait_finished(&id, LEVEL_TIME_LIMIT);
    assert_eq!(status["status"], "successful", "{status}");
    let result = client.get(&format!("/v1/jobs/{id}/results"));
    assert_eq!(result.status, 200);
    started.elapsed()
}

/// The median time of the job alone, in process (the road cache warm), s.
fn alone_s(job: &Value) -> f64 {
    let scenario =
        agrivib_scenarios::ScenarioRequest::scenario_from(job).expect("the preset parses");
    agrivib_scenarios::run(&scenario, &mut |_| true).expect("the preset runs");
    let mut alone: Vec<Duration> = (0..ALONE_RUNS)
        .map(|_| {
            let started = Instant::now();
            agrivib_scenarios::run(&scenario, &mut |_| true).expect("the preset runs");
            started.elapsed()
        })
        .collect();
    alone.sort();
    alone[ALONE_RUNS / 2].as_secs_f64()
}

/// `clients` clients submitting `jobs_each` jobs each; prints jobs/s, its share of the
/// compute limit `limit` (jobs/s) and the latencies.
fn level(
    server: &Server,
    build: &str,
    job: &Value,
    name: &str,
    clients: usize,
    jobs_each: usize,
    limit: f64,
) {
    let started = Instant::now();
    let mut latencies: Vec<Duration> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..clients)
            .map(|_| {
                let client = server.client().unchecked();
                scope.spawn(move || {
                    let mut mine = Vec::new();
                    for _ in 0..jobs_each {
                        if started.elapsed() > LEVEL_TIME_LIMIT {
                            break;
                        }
                        mine.push(one_job(&client, job));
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
    let cut = if latencies.len() < clients * jobs_each {
        " (cut short)"
    } else {
        ""
    };
    let rate = latencies.len() as f64 / wall.as_secs_f64();
    println!(
        "server_load: {build:<8} {name:<9} {clients:>7} {:>5} {rate:>7.2} {:>6.0} % {:>7.3} {:>7.3}{cut}",
        latencies.len(),
        100.0 * rate / limit,
        percentile(&latencies, 50.0).as_secs_f64(),
        percentile(&latencies, 99.0).as_secs_f64(),
    );
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn main() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (time_job, spectral) = (alone_s(&job()), alone_s(&spectral_job()));
    let (time_limit, spectral_limit) = (cores as f64 / time_job, cores as f64 / spectral);
    println!(
        "server_load: alone, in process: the {RANDOM_ROAD} job (60 s at 2560 Hz) {:.1} ms, its spectral method {:.1} ms (medians of {ALONE_RUNS}); compute limits on {cores} cores: {time_limit:.1} and {spectral_limit:.1} jobs/s",
        time_job * 1e3,
        spectral * 1e3
    );

    let args = ["--queue-capacity", "1000"];
    let dir = TempDir::new("bench");
    let mut servers = vec![("this", Server::start(&dir.0, &args))];
    let baseline_dir = TempDir::new("bench-baseline");
    if let Some(baseline) = std::env::var_os(BASELINE_ENV) {
        let baseline = Server::start_binary(baseline.as_ref(), &baseline_dir.0, &args, &[]);
        servers.push(("baseline", baseline));
    }
    let rounds = if servers.len() > 1 { PAIRED_ROUNDS } else { 1 };
    let workers = servers[0].1.client().get("/healthz").json()["queue"]["workers"].clone();
    println!("server_load: {workers} workers, loopback, latency = submit → result downloaded (status held until the job ends, Prefer: wait={}; a build without it polled every {:?})", server_support::LONG_POLL_S, server_support::POLL_INTERVAL);
    println!("server_load: build    job       clients  jobs  jobs/s  of limit   p50 s   p99 s");
    let spectral_levels =
        SPECTRAL_LEVELS.map(|(c, n)| (spectral_job(), "spectral", c, n, spectral_limit));
    let levels = LEVELS.map(|(c, n)| (job(), "60 s", c, n, time_limit));
    for (job, name, clients, jobs_each, limit) in levels.iter().chain(&spectral_levels) {
        for _ in 0..rounds {
            for (build, server) in &servers {
                level(server, build, job, name, *clients, *jobs_each, *limit);
            }
        }
    }
}
