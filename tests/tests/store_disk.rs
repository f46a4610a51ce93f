//! Disk trouble is a failure, never a silent hang. On a 2 MB tmpfs mounted for the test: a
//! result that the disk cannot hold fails its job with the reason; while the store cannot
//! write, new submissions get 503 with `Retry-After` and `/healthz` says `degraded` (503)
//! with the reason; DELETE never answers 500; once space is back the store takes work again.
//!
//! Mounting needs root. Not root: the tests say so on stderr and pass without running (there
//! is no unprivileged way to make a small file system here).

mod server_support;
mod store_support;

use serde_json::{json, Value};
use server_support::{short_random_road, Server, TempDir, RANDOM_ROAD};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use store_support::is_root;

const FINISH: Duration = Duration::from_secs(180);
/// The store's trouble holds 10 s and is probed every 2 s; this leaves room for a busy machine.
const RECOVERY: Duration = Duration::from_secs(60);

/// A tmpfs of `size` mounted on a fresh directory, unmounted on drop.
struct Tmpfs {
    dir: PathBuf,
    _parent: TempDir,
}

impl Tmpfs {
    /// `None` (and a note on stderr) when not root.
    fn mount(name: &str, size: &str) -> Option<Tmpfs> {
        if !is_root() {
            eprintln!("store_disk: not root, so no tmpfs can be mounted: {name} skipped");
            return None;
        }
        let parent = TempDir::new(name);
        let dir = parent.0.join("disk");
        std::fs::create_dir_all(&dir).unwrap();
        let status = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .status()
            .expect("run mount");
        assert!(status.success(), "mount a tmpfs on {}", dir.display());
        Some(Tmpfs {
            dir,
            _parent: parent,
        })
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        Command::new("umount")
            .arg("-l")
            .arg(&self.dir)
            .status()
            .ok();
    }
}

/// A random-road job whose result (its 2560 Hz time series) is about 4 MB.
fn large_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 20, "settle_s": 1,
           "time_series": {"rate_hz": 2560}}})
}

/// A job with a few kB of result.
fn small_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 2, "settle_s": 0.5,
           "time_series": {"rate_hz": 10}}})
}

fn assert_degraded(client: &server_support::Client) -> String {
    let health = client.get("/healthz");
    assert_eq!(health.status, 503, "{}", health.body);
    let health = health.json();
    assert_eq!(health["status"], "degraded", "{health}");
    let reason = health["reason"].as_str().unwrap_or_default().to_string();
    assert!(!reason.is_empty(), "a degraded health says why: {health}");
    reason
}

fn assert_refused_for_the_disk(client: &server_support::Client) {
    let answer = client.post_json("/v1/jobs", &small_job());
    let problem = answer.problem(503);
    assert_eq!(problem["type"], "urn:agrivib:problem:store-unavailable");
    let retry: u64 = answer
        .header("retry-after")
        .and_then(|v| v.parse().ok())
        .expect("a Retry-After in seconds");
    assert!(retry >= 1, "{retry}");
}

/// Waits until `/healthz` is 200 again, then runs a small job to success.
fn assert_recovers(client: &server_support::Client) {
    let deadline = Instant::now() + RECOVERY;
    while client.get("/healthz").status != 200 {
        assert!(
            Instant::now() < deadline,
            "still degraded after {RECOVERY:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let id = client.submit(&small_job());
    assert_eq!(client.wait_finished(&id, FINISH)["status"], "successful");
}

#[test]
fn a_result_the_disk_cannot_hold_fails_its_job_and_the_store_says_so() {
    let Some(disk) = Tmpfs::mount("disk-result", "2m") else {
        return;
    };
    let server = Server::start(&disk.dir, &["--workers", "1"]);
    let client = server.client();
    let id = client.submit(&large_job());
    let status = client.wait_finished(&id, FINISH);
    assert_eq!(status["status"], "failed", "{status}");
    let message = status["message"].as_str().unwrap();
    assert!(
        message.contains("not stored") && message.contains("disk"),
        "{message}"
    );
    assert!(assert_degraded(&client).contains("disk"));
    assert_refused_for_the_disk(&client);
    // The failed job answers, and deleting it is no 500.
    assert_eq!(client.get(&format!("/v1/jobs/{id}/results")).status, 404);
    assert_eq!(client.delete(&format!("/v1/jobs/{id}")).status, 200);
    assert_recovers(&client);
}

/// Writes zeros to `path` until the disk is full.
fn fill(path: &Path) {
    let mut file = std::fs::File::create(path).unwrap();
    let block = vec![0u8; 64 * 1024];
    while file.write_all(&block).is_ok() {}
    let small = vec![0u8; 512];
    while file.write_all(&small).is_ok() {}
    file.sync_all().ok();
}

#[test]
fn a_full_disk_refuses_submissions_with_503_and_delete_never_answers_500() {
    let Some(disk) = Tmpfs::mount("disk-full", "2m") else {
        return;
    };
    let data = disk.dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let server = Server::start(&data, &["--workers", "1"]);
    let client = server.client();
    let done = client.submit(&short_random_road(2.0));
    assert_eq!(client.wait_finished(&done, FINISH)["status"], "successful");

    let filler = disk.dir.join("filler");
    fill(&filler);
    assert_refused_for_the_disk(&client);
    assert!(assert_degraded(&client).contains("could not write"));
    // Reads still answer; a delete either works or is a 503 with Retry-After, never a 500.
    assert_eq!(client.status(&done)["status"], "successful");
    let deleted = client.delete(&format!("/v1/jobs/{done}"));
    match deleted.status {
        200 => {}
        503 => assert!(deleted.header("retry-after").is_some(), "{deleted:?}"),
        other => panic!("DELETE on a full disk answered {other}: {}", deleted.body),
    }

    std::fs::remove_file(&filler).unwrap();
    assert_recovers(&client);
}
