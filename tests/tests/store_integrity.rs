//! Start-up integrity: a server never starts empty over a store that was there. A 0-byte
//! file, a foreign file, a foreign SQLite database, a damaged WAL (its header, or a frame
//! before a commit) and a page that fails `PRAGMA quick_check` each stop the start with a
//! non-zero exit and a message that says what is wrong (once) and how to recover; the files are
//! left as they were. Each case is checked against a store that starts (the same store
//! before the damage, or once the damage is undone), so that a refusal is the damage's.

mod server_support;
mod store_support;

use server_support::{short_random_road, Server, TempDir};
use std::path::Path;
use std::time::Duration;
use store_support::{database, refused_start, wal};

const FINISH: Duration = Duration::from_secs(180);

/// Asserts a refused start whose message has every one of `words`, and the move-aside advice.
fn assert_refused(dir: &Path, words: &[&str]) -> String {
    let (code, stderr) = refused_start(dir);
    assert_ne!(code, 0, "a refused start exits non-zero: {stderr}");
    for word in words.iter().chain(&["To recover", "mv "]) {
        assert!(stderr.contains(word), "`{word}` is not in: {stderr}");
    }
    assert_eq!(
        stderr.matches("To recover").count(),
        1,
        "said once: {stderr}"
    );
    stderr
}

/// A store with one successful job, left by a kill -9 (its last transactions in the WAL).
fn store_with_a_job(dir: &Path) -> String {
    let mut server = Server::start(dir, &["--workers", "1"]);
    let client = server.client();
    let id = client.submit(&short_random_road(2.0));
    assert_eq!(client.wait_finished(&id, FINISH)["status"], "successful");
    server.kill9();
    id
}

#[test]
fn an_empty_file_where_the_store_was_is_refused() {
    let dir = TempDir::new("integrity-empty");
    std::fs::write(database(&dir.0), b"").unwrap();
    assert_refused(&dir.0, &["empty (0-byte)"]);
    assert_eq!(std::fs::metadata(database(&dir.0)).unwrap().len(), 0);
    // Moved aside as the message says, a new store starts.
    std::fs::rename(database(&dir.0), dir.0.join("agrivib.sqlite3.damaged")).unwrap();
    let server = Server::start(&dir.0, &[]);
    assert_eq!(server.client().get("/healthz").status, 200);
}

#[test]
fn a_foreign_file_or_a_foreign_database_is_refused() {
    let dir = TempDir::new("integrity-foreign");
    let text = b"name,value\nnot,a database\n".repeat(100);
    std::fs::write(database(&dir.0), &text).unwrap();
    assert_refused(&dir.0, &["not an SQLite database"]);
    assert_eq!(
        std::fs::read(database(&dir.0)).unwrap(),
        text,
        "left as it was"
    );

    std::fs::remove_file(database(&dir.0)).unwrap();
    {
        let other = rusqlite::Connection::open(database(&dir.0)).unwrap();
        other
            .execute_batch("CREATE TABLE invoices (id INTEGER PRIMARY KEY, total REAL);")
            .unwrap();
    }
    assert_refused(&dir.0, &["not an agrivib store", "invoices"]);
}

#[test]
fn a_damaged_wal_is_refused_and_undoing_the_damage_starts_with_every_job() {
    let dir = TempDir::new("integrity-wal");
    let id = store_with_a_job(&dir.0);
    let original = std::fs::read(wal(&dir.0)).unwrap();
    assert!(
        original.len() > 32 + 2 * (24 + 4096),
        "the jobs are in the WAL ({} bytes)",
        original.len()
    );

    let mut header = original.clone();
    header[20] ^= 0x5a; // a salt: the header's checksum fails
    std::fs::write(wal(&dir.0), &header).unwrap();
    assert_refused(&dir.0, &["WAL", "damaged", "checksum"]);
    assert_eq!(
        std::fs::read(wal(&dir.0)).unwrap(),
        header,
        "left as it was"
    );

    let mut frame = original.clone();
    frame[32 + 24 + 2000] ^= 0x5a; // inside the first frame's page
    std::fs::write(wal(&dir.0), &frame).unwrap();
    assert_refused(&dir.0, &["WAL", "frame 1 fails its checksum", "committed"]);

    std::fs::write(wal(&dir.0), &original).unwrap();
    let server = Server::start(&dir.0, &[]);
    assert_eq!(server.client().status(&id)["status"], "successful");
}

#[test]
fn a_page_that_fails_quick_check_is_refused() {
    let dir = TempDir::new("integrity-page");
    let id = store_with_a_job(&dir.0);
    let page = {
        let db = rusqlite::Connection::open(database(&dir.0)).unwrap();
        db.query_row("PRAGMA wal_checkpoint(TRUNCATE)", [], |_| Ok(()))
            .unwrap();
        let size: i64 = db.query_row("PRAGMA page_size", [], |r| r.get(0)).unwrap();
        let root: i64 = db
            .query_row(
                "SELECT rootpage FROM sqlite_schema WHERE name = 'jobs'",
                [],
                |r| r.get(0),
            )
            .unwrap();
        ((root - 1) * size) as u64
    };
    let original = std::fs::read(database(&dir.0)).unwrap();
    let mut damaged = original.clone();
    // The jobs table's root page: its b-tree header and first cell pointers become garbage.
    for (i, byte) in damaged[page as usize..page as usize + 24]
        .iter_mut()
        .enumerate()
    {
        *byte = 0xa5 ^ i as u8;
    }
    std::fs::write(database(&dir.0), &damaged).unwrap();
    assert_refused(&dir.0, &["is damaged"]);
    assert_eq!(std::fs::read(database(&dir.0)).unwrap(), damaged);

    std::fs::write(database(&dir.0), &original).unwrap();
    let server = Server::start(&dir.0, &[]);
    assert_eq!(server.client().status(&id)["status"], "successful");
}
