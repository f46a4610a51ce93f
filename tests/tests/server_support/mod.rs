//! Runs the real `agrivib` binary as a server on an ephemeral loopback port and talks to it over
//! HTTP; shared by `http.rs`, `http_restart.rs` and `benches/server_load.rs`.
//!
//! Every wait here is bounded in time, and every server is killed when its handle drops.
//! With `AGRIVIB_TEST_STORE=postgres` every server keeps its jobs in a database of a
//! throw-away PostgreSQL cluster ([`postgres`]) instead of its data directory's SQLite file.

#![allow(dead_code)]

pub mod contract;
pub mod postgres;

use serde_json::{json, Value};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long a server may take to print its `listening on` line.
const START_TIMEOUT: Duration = Duration::from_secs(30);
/// One request's time limit.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(60);
/// The longest a status request asks to be held for its job to end (`Prefer: wait`), s.
pub const LONG_POLL_S: u64 = 10;
/// Between two polls of a job's status.
pub const POLL_INTERVAL: Duration = Duration::from_millis(20);
/// The paper's random-road preset.
pub const RANDOM_ROAD: &str = "paper-random-road-d-30kmh";

/// The server binary: `$AGRIVIB_BIN` (set by `cargo xtask test`), else the workspace's
/// `target/release/agrivib`.
pub fn binary() -> PathBuf {
    if let Some(path) = std::env::var_os("AGRIVIB_BIN") {
        let path = PathBuf::from(path);
        assert!(
            path.exists(),
            "AGRIVIB_BIN={} does not exist",
            path.display()
        );
        return path;
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    let path = target.join("release").join("agrivib");
    assert!(
        path.exists(),
        "the server binary {} is missing: run `cargo build --release -p agrivib` \
         (or `cargo xtask test`), or set AGRIVIB_BIN",
        path.display()
    );
    path
}

/// A fresh directory under the system temp dir, deleted on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(name: &str) -> TempDir {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        let path =
            std::env::temp_dir().join(format!("agrivib-{name}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&path).unwrap();
        TempDir(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// An answer: status, headers, body.
#[derive(Debug)]
pub struct Answer {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Answer {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    pub fn json(&self) -> Value {
        serde_json::from_str(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}), status {}: {}", self.status, self.body))
    }

    /// Asserts an RFC 9457 problem with this status; returns it.
    pub fn problem(&self, status: u16) -> Value {
        assert_eq!(
            self.status, status,
            "expected {status}, got {}: {}",
            self.status, self.body
        );
        assert_eq!(
            self.header("content-type"),
            Some("application/problem+json"),
            "not problem+json: {self:?}"
        );
        let p = self.json();
        for key in ["type", "title", "status", "detail", "instance"] {
            assert!(p.get(key).is_some(), "problem without `{key}`: {p}");
        }
        assert_eq!(p["status"], status);
        p
    }
}

/// A blocking HTTP client over loopback that treats every status as an answer.
#[derive(Clone)]
pub struct Client {
    agent: ureq::Agent,
    base: String,
    token: Option<String>,
    /// Hold every answer to the OpenAPI document ([`contract`]); off for the load benchmark,
    /// which measures the server, not the check.
    check_contract: bool,
}

impl Client {
    pub fn new(base: &str) -> Client {
        let agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(REQUEST_TIMEOUT))
            .build()
            .new_agent();
        Client {
            agent,
            base: base.to_string(),
            token: None,
            check_contract: true,
        }
    }

    /// The same client without the OpenAPI check of every answer.
    pub fn unchecked(mut self) -> Client {
        self.check_contract = false;
        self
    }

    pub fn with_token(mut self, token: &str) -> Client {
        self.token = Some(token.to_string());
        self
    }

    /// Sends a request; `headers` are added as given (a body has no content type unless one is
    /// among them).
    pub fn send(&self, method: &str, path: &str, headers: &[(&str, &str)], body: &[u8]) -> Answer {
        let mut request = ureq::http::Request::builder()
            .method(method)
            .uri(format!("{}{path}", self.base));
        if let Some(token) = &self.token {
            request = request.header("authorization", format!("Bearer {token}"));
        }
        for (name, value) in headers {
            request = request.header(*name, *value);
        }
        let body_sent = body;
        let request = request.body(body.to_vec()).expect("a valid request");
        let mut response = self
            .agent
            .run(request)
            .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        let headers = response
            .headers()
            .iter()
            .map(|(n, v)| {
                (
                    n.as_str().to_string(),
                    String::from_utf8_lossy(v.as_bytes()).into_owned(),
                )
            })
            .collect();
        let body = response
            .body_mut()
            .with_config()
            .limit(1 << 30)
            .read_to_string()
            .unwrap_or_else(|e| panic!("{method} {path}: reading the body: {e}"));
        let answer = Answer {
            status: response.status().as_u16(),
            headers,
            body,
        };
        if self.check_contract {
            contract::check(
                method,
                path,
                body_sent,
                answer.status,
                answer.header("content-type"),
                &answer.body,
            );
        }
        answer
    }

    pub fn get(&self, path: &str) -> Answer {
        self.send("GET", path, &[], b"")
    }

    pub fn delete(&self, path: &str) -> Answer {
        self.send("DELETE", path, &[], b"")
    }

    pub fn post_json(&self, path: &str, body: &Value) -> Answer {
        self.send(
            "POST",
            path,
            &[("content-type", "application/json")],
            body.to_string().as_bytes(),
        )
    }

    /// POSTs a job and returns its id, asserting the 202 and its Location.
    pub fn submit(&self, body: &Value) -> String {
        let answer = self.post_json("/v1/jobs", body);
        assert_eq!(answer.status, 202, "{}", answer.body);
        let id = answer.json()["jobID"].as_str().unwrap().to_string();
        assert_eq!(
            answer.header("location"),
            Some(format!("/v1/jobs/{id}").as_str())
        );
        id
    }

    pub fn status(&self, id: &str) -> Value {
        let answer = self.get(&format!("/v1/jobs/{id}"));
        assert_eq!(answer.status, 200, "{}", answer.body);
        answer.json()
    }

    /// Polls until the job's status document satisfies `done`, for at most `timeout`.
    pub fn wait_until(&self, id: &str, timeout: Duration, done: impl Fn(&Value) -> bool) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let status = self.status(id);
            if done(&status) {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "job {id} still {status} after {timeout:?}"
            );
            std::thread::sleep(POLL_INTERVAL);
        }
    }

    /// Waits until the job is finished (successful, failed or dismissed): each status request
    /// asks the server to hold it until the job ends (`Prefer: wait`, at most [`LONG_POLL_S`]
    /// s); a server that does not (an older build: no `Preference-Applied`) is polled every
    /// [`POLL_INTERVAL`].
    pub fn wait_finished(&self, id: &str, timeout: Duration) -> Value {
        let deadline = Instant::now() + timeout;
        let path = format!("/v1/jobs/{id}");
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let wait = format!("wait={}", left.as_secs().clamp(1, LONG_POLL_S));
            let answer = self.send("GET", &path, &[("prefer", &wait)], b"");
            assert_eq!(answer.status, 200, "{}", answer.body);
            let status = answer.json();
            if matches!(
                status["status"].as_str(),
                Some("successful" | "failed" | "dismissed")
            ) {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "job {id} still {status} after {timeout:?}"
            );
            if answer.header("preference-applied").is_none() {
                std::thread::sleep(POLL_INTERVAL);
            }
        }
    }
}

/// A running `agrivib serve` on 127.0.0.1 with an ephemeral port.
pub struct Server {
    child: Child,
    pub base: String,
    pub data_dir: PathBuf,
}

impl Server {
    /// Starts the server on `data_dir` with extra arguments, and waits for its
    /// `listening on http://ADDR` line. Its stderr goes to `data_dir/server.log`.
    pub fn start(data_dir: &Path, args: &[&str]) -> Server {
        Server::start_with_env(data_dir, args, &[])
    }

    pub fn start_with_env(data_dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Server {
        Server::start_binary(&binary(), data_dir, args, env)
    }

    /// [`Server::start_with_env`] of another build than [`binary`] (a bench measuring two
    /// builds in one run).
    pub fn start_binary(
        binary: &Path,
        data_dir: &Path,
        args: &[&str],
        env: &[(&str, &str)],
    ) -> Server {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(data_dir.join("server.log"))
            .unwrap();
        let mut command = Command::new(binary);
        command
            .arg("serve")
            .args(["--addr", "127.0.0.1:0", "--data-dir"])
            .arg(data_dir)
            .args(args)
            .env_remove("AGRIVIB_TOKEN")
            .env_remove("AGRIVIB_DATABASE_URL")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log);
        if postgres::testing_postgres() && !args.contains(&"--database") {
            command.args(["--database", &postgres::database_for(data_dir)]);
            if !args.contains(&"--lease-s") {
                // A restart finds the jobs of a killed server once their lease passes.
                command.args(["--lease-s", &postgres::TEST_LEASE_S.to_string()]);
            }
        }
        for (name, value) in env {
            command.env(name, value);
        }
        let mut child = command.spawn().expect("start the server binary");
        let stdout = child.stdout.take().unwrap();
        let (sender, receiver) = mpsc::channel();
        std::thread::spawn(move || {
            // Keep reading so that the server never blocks on a full pipe.
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if let Some(addr) = line.strip_prefix("listening on ") {
                    sender.send(addr.to_string()).ok();
                }
            }
        });
        let base = match receiver.recv_timeout(START_TIMEOUT) {
            Ok(base) => base,
            Err(_) => {
                child.kill().ok();
                let log = std::fs::read_to_string(data_dir.join("server.log")).unwrap_or_default();
                panic!("the server did not print `listening on` within {START_TIMEOUT:?}; its log:\n{log}");
            }
        };
        assert!(
            base.starts_with("http://127.0.0.1:"),
            "unexpected address {base}"
        );
        Server {
            child,
            base,
            data_dir: data_dir.to_path_buf(),
        }
    }

    /// The server process's id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn client(&self) -> Client {
        Client::new(&self.base)
    }

    /// SIGKILL, as a crash would.
    pub fn kill9(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }

    /// SIGTERM, and waits (bounded) for the process to exit; returns whether it did.
    pub fn terminate(&mut self, timeout: Duration) -> bool {
        Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .ok();
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    pub fn log(&self) -> String {
        std::fs::read_to_string(self.data_dir.join("server.log")).unwrap_or_default()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

/// The random-road preset, shortened to `duration_s` (settle time cut to fit).
pub fn short_random_road(duration_s: f64) -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": duration_s, "settle_s": duration_s / 4.0}})
}

/// A result without its wall-clock `timings` (everything else is deterministic).
pub fn without_timings(mut result: Value) -> Value {
    fn strip(v: &mut Value) {
        if let Some(object) = v.as_object_mut() {
            object.remove("timings");
            for value in object.values_mut() {
                strip(value);
            }
        }
    }
    strip(&mut result);
    result
}
