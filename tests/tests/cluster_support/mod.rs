//! One API-only server and worker processes over a PostgreSQL database: what the cluster
//! tests (`cluster.rs`) and the cluster benchmark share.

#![allow(dead_code)]

use crate::server_support::postgres::Cluster;
use crate::server_support::{binary, Client, Server, TempDir};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long a worker may take to print its `listening on` line.
const START_TIMEOUT: Duration = Duration::from_secs(30);

/// An `agrivib worker` process, its stderr in `dir/worker-N.log`.
pub struct Worker {
    child: Option<Child>,
    pub log: PathBuf,
    args: Vec<String>,
}

fn signal(pid: u32, signal: i32) {
    // SAFETY: a signal to a child process of ours.
    unsafe { libc::kill(pid as i32, signal) };
}

impl Worker {
    /// Starts `agrivib worker --database URL ARGS… --addr 127.0.0.1:0` and waits until it
    /// takes jobs.
    pub fn start(dir: &Path, index: usize, database: &str, args: &[&str]) -> Worker {
        let mut args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        args.extend(["--database".into(), database.into()]);
        let mut worker = Worker {
            child: None,
            log: dir.join(format!("worker-{index}.log")),
            args,
        };
        worker.restart();
        worker
    }

    /// Starts the worker again (after it stopped) with the same arguments.
    pub fn restart(&mut self) {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .unwrap();
        let mut child = Command::new(binary())
            .arg("worker")
            .args(&self.args)
            .args(["--addr", "127.0.0.1:0"])
            .env_remove("AGRIVIB_DATABASE_URL")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log)
            .spawn()
            .expect("start agrivib worker");
        let stdout = child.stdout.take().unwrap();
        let (sender, receiver) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if line.starts_with("listening on ") {
                    sender.send(()).ok();
                }
            }
        });
        if receiver.recv_timeout(START_TIMEOUT).is_err() {
            child.kill().ok();
            panic!(
                "the worker did not start within {START_TIMEOUT:?}: {}",
                self.log_text()
            );
        }
        self.child = Some(child);
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, |c| c.id())
    }

    /// SIGKILL, as a crash would.
    pub fn kill9(&mut self) {
        if let Some(mut child) = self.child.take() {
            child.kill().ok();
            child.wait().ok();
        }
    }

    pub fn stop_signal(&self) {
        signal(self.pid(), libc::SIGSTOP);
    }

    pub fn continue_signal(&self) {
        signal(self.pid(), libc::SIGCONT);
    }

    /// SIGTERM, and waits (bounded) for the exit; returns whether it exited.
    pub fn terminate(&mut self, timeout: Duration) -> bool {
        let Some(child) = self.child.as_mut() else {
            return true;
        };
        signal(child.id(), libc::SIGTERM);
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Ok(Some(_)) = child.try_wait() {
                self.child = None;
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        if let Some(child) = &self.child {
            // A stopped process does not die of SIGKILL until it is continued.
            signal(child.id(), libc::SIGCONT);
        }
        self.kill9();
    }
}

/// One API-only server and `workers` worker processes of `threads` threads each, over a
/// database of `cluster` made for them; `lease_s` the lease of every process.
pub struct Setup {
    pub server: Server,
    pub workers: Vec<Worker>,
    pub database: String,
    pub dir: TempDir,
}

impl Setup {
    pub fn start(
        cluster: &Cluster,
        name: &str,
        workers: usize,
        threads: usize,
        lease_s: u64,
    ) -> Setup {
        let dir = TempDir::new(name);
        let database = cluster.database(name);
        let lease = lease_s.to_string();
        let server = Server::start(
            &dir.0,
            &[
                "--database",
                &database,
                "--workers",
                "0",
                "--lease-s",
                &lease,
            ],
        );
        let threads = threads.to_string();
        let workers = (0..workers)
            .map(|i| {
                Worker::start(
                    &dir.0,
                    i,
                    &database,
                    &["--workers", &threads, "--lease-s", &lease],
                )
            })
            .collect();
        Setup {
            server,
            workers,
            database,
            dir,
        }
    }

    pub fn client(&self) -> Client {
        self.server.client()
    }

    /// The index of the worker whose pid holds the job's lease now, if one of ours does.
    pub fn holder(&self, cluster: &Cluster, id: &str) -> Option<usize> {
        let holder = job_column(cluster, &self.database, id, "worker_id");
        let pid: u32 = holder.rsplit(':').next()?.parse().ok()?;
        self.workers.iter().position(|w| w.pid() == pid)
    }

    /// Every process's log, for a failure message.
    pub fn logs(&self) -> String {
        let mut text = format!("server:\n{}\n", self.server.log());
        for (i, worker) in self.workers.iter().enumerate() {
            text += &format!("worker {i}:\n{}\n", worker.log_text());
        }
        text
    }
}

/// A column of a job's row, as text.
pub fn job_column(cluster: &Cluster, database_url: &str, id: &str, column: &str) -> String {
    let database = database_url.rsplit('/').next().unwrap();
    cluster
        .psql_on(
            database,
            &format!("SELECT COALESCE({column}::text, '') FROM jobs WHERE id = '{id}'"),
        )
        .unwrap()
}

/// A job's status document, waiting out answers of a server whose database is away (503).
pub fn status_through_outages(client: &Client, id: &str) -> Option<Value> {
    let answer = client.get(&format!("/v1/jobs/{id}"));
    match answer.status {
        200 => Some(answer.json()),
        503 => None,
        other => panic!("GET /v1/jobs/{id}: {other} {}", answer.body),
    }
}

/// Polls until every job is finished, for at most `timeout`; their status documents.
pub fn wait_all_finished(client: &Client, ids: &[String], timeout: Duration) -> Vec<Value> {
    let deadline = Instant::now() + timeout;
    ids.iter()
        .map(|id| loop {
            if let Some(status) = status_through_outages(client, id) {
                if matches!(
                    status["status"].as_str(),
                    Some("successful" | "failed" | "dismissed")
                ) {
                    break status;
                }
            }
            assert!(
                Instant::now() < deadline,
                "job {id} not finished in {timeout:?}"
            );
            std::thread::sleep(Duration::from_millis(50));
        })
        .collect()
}
