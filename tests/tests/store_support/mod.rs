//! What the store tests share beyond `server_support`: a server start that is expected to be
//! refused, the store's files, and a process's peak memory.

#![allow(dead_code)]

use crate::server_support::binary;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long a refused start may take to exit.
const REFUSAL_TIMEOUT: Duration = Duration::from_secs(60);

/// The store's database file in a data dir.
pub fn database(dir: &Path) -> PathBuf {
    dir.join("agrivib.sqlite3")
}

pub fn wal(dir: &Path) -> PathBuf {
    dir.join("agrivib.sqlite3-wal")
}

/// The database and WAL files' sizes, bytes.
pub fn store_file_bytes(dir: &Path) -> u64 {
    [database(dir), wal(dir)]
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum()
}

/// Runs `agrivib serve` on `dir` and expects it to exit without listening: returns its exit
/// code and its stderr. Panics if it prints `listening on` or runs past the timeout.
pub fn refused_start(dir: &Path) -> (i32, String) {
    let mut child = Command::new(binary())
        .arg("serve")
        .args(["--addr", "127.0.0.1:0", "--data-dir"])
        .arg(dir)
        .env_remove("AGRIVIB_TOKEN")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the server binary");
    let deadline = Instant::now() + REFUSAL_TIMEOUT;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().ok();
            child.wait().ok();
            panic!(
                "the server on {} did not exit within {REFUSAL_TIMEOUT:?}",
                dir.display()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let (mut stdout, mut stderr) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .ok();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .ok();
    assert!(
        !stdout.contains("listening on"),
        "the server started: {stdout}\n{stderr}"
    );
    (status.code().unwrap_or(-1), stderr)
}

/// A process's peak resident set (`VmHWM`), bytes.
pub fn peak_rss_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .expect("VmHWM in /proc/PID/status");
    let kb: u64 = line
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap();
    kb * 1024
}

/// Whether this process runs as root (it may mount a tmpfs).
pub fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}
