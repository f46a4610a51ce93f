//! The server under load over loopback: jobs per second and p50/p99 latency (submit → result
//! downloaded) of the paper's random-road preset (60 s at 2560 Hz) with 1, 2 and 8 concurrent
//! clients, and the time of one such job alone (in process, no HTTP).
//!
//! Runs the release binary (`$AGRIVIB_BIN`, else `target/release/agrivib`) with its default
//! worker count (the cores) on a temp data dir. Every loop is bounded in count and time.

#[path = "../tests/server_support/mod.rs"]
mod server_support;

use serde_json::{json, Value};
use server_support::{Client, Server, TempDir, RANDOM_ROAD};
use std::time::{Duration, Instant};

/// (concurrent clients, jobs each)
const LEVELS: [(usize, usize); 3] = [(1, 5), (2, 4), (8, 2)];
/// A level that takes longer than this is cut short (and says so).
const LEVEL_TIME_LIMIT: Duration = Duration::from_secs(300);
/// Runs of the job alone, in process.
const ALONE_RUNS: usize = 3;

fn job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 60}})
}

/// Submits, polls to the end, downloads the result; returns the latency.
fn one_job(client: &Client) -> Duration {
    let started = Instant::now();
    let id = client.submit(&job());
    let status = client.wait_finished(&id, LEVEL_TIME_LIMIT);
    assert_eq!(status["status"], "successful", "{status}");
    let result = client.get(&format!("/v1/jobs/{id}/results"));
    assert_eq!(result.status, 200);
    started.elapsed()
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn main() {
    let scenario =
        agrivib_scenarios::ScenarioRequest::scenario_from(&job()).expect("the preset parses");
    let mut alone: Vec<Duration> = (0..ALONE_RUNS)
        .map(|_| {
            let started = Instant::now();
            agrivib_scenarios::run(&scenario, &mut |_| true).expect("the preset runs");
            started.elapsed()
        })
        .collect();
    alone.sort();
    println!(
        "server_load: one {RANDOM_ROAD} job (60 s at 2560 Hz) alone, in process: median {:.3} s of {ALONE_RUNS}",
        alone[ALONE_RUNS / 2].as_secs_f64()
    );

    let dir = TempDir::new("bench");
    let server = Server::start(&dir.0, &["--queue-capacity", "1000"]);
    let workers = server.client().get("/healthz").json()["queue"]["workers"].clone();
    println!("server_load: {workers} workers, loopback, latency = submit → result downloaded (polling every {:?})", server_support::POLL_INTERVAL);
    println!("server_load: clients  jobs  jobs/s   p50 s   p99 s");
    for (clients, jobs_each) in LEVELS {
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
        let cut = if latencies.len() < clients * jobs_each {
            " (cut short)"
        } else {
            ""
        };
        println!(
            "server_load: {clients:>7} {:>5} {:>7.2} {:>7.3} {:>7.3}{cut}",
            latencies.len(),
            latencies.len() as f64 / wall.as_secs_f64(),
            percentile(&latencies, 50.0).as_secs_f64(),
            percentile(&latencies, 99.0).as_secs_f64(),
        );
    }
}
