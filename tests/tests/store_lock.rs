//! One server per data dir: a second `agrivib serve` on a data dir in use refuses to start,
//! naming the pid of the one that has it, and leaves the first one's jobs alone; a crash
//! releases the lock.

mod server_support;
mod store_support;

use server_support::{short_random_road, Server, TempDir};
use std::time::Duration;
use store_support::refused_start;

const FINISH: Duration = Duration::from_secs(180);

#[test]
fn a_second_server_on_the_same_data_dir_refuses_to_start_and_names_the_first() {
    let dir = TempDir::new("lock");
    let mut first = Server::start(&dir.0, &["--workers", "1"]);
    let client = first.client();
    let id = client.submit(&short_random_road(4.0));

    let (code, stderr) = refused_start(&dir.0);
    assert_ne!(code, 0, "a refused start exits non-zero: {stderr}");
    assert!(
        stderr.contains(&format!("pid {}", first.pid())) && stderr.contains("in use"),
        "the message names the first server's pid ({}): {stderr}",
        first.pid()
    );

    // The first server was not disturbed: its job runs to the end and its result is there.
    assert_eq!(client.wait_finished(&id, FINISH)["status"], "successful");
    assert_eq!(client.get(&format!("/v1/jobs/{id}/results")).status, 200);
    assert_eq!(client.get("/healthz").status, 200);

    // A crash releases the lock: the next server starts on the same dir, with the job.
    first.kill9();
    let second = Server::start(&dir.0, &[]);
    assert_eq!(second.client().status(&id)["status"], "successful");
}
