//! The SQLite store's own tests: its schema version, its migration to incremental vacuum, and
//! its recovery at start. The store's behaviour (statuses, results and their parts, keys,
//! listing, limits and the quota) is tested on both stores, through [`super::Store`], in
//! tests/tests/store_behaviour.rs.

use super::sqlite::{lock, SCHEMA};
use super::*;
use rusqlite::Connection;
use std::path::PathBuf;

type Store = SqliteStore;

fn temp_store(name: &str) -> (Store, PathBuf) {
    let dir = std::env::temp_dir().join(format!(
        "agrivib-store-{name}-{}-{}",
        std::process::id(),
        now_ms()
    ));
    (Store::open(&dir).unwrap(), dir)
}

fn new_job(id: &str) -> NewJob {
    NewJob {
        id: id.into(),
        process_id: "scenario".into(),
        scenario: "{}".into(),
    }
}

#[test]
fn recovery_requeues_interrupted_jobs_and_fails_repeat_offenders() {
    let (store, dir) = temp_store("recover");
    let jobs: Vec<NewJob> = ["a", "b", "c"].iter().map(|id| new_job(id)).collect();
    store.insert_jobs(&jobs, Some("batch"), None).unwrap();
    store.start("a").unwrap();
    let recovery = store.recover(2).unwrap();
    assert_eq!(recovery.queued, ["a", "b", "c"]);
    assert_eq!((recovery.restarted, recovery.failed), (1, 0));
    store.start("a").unwrap();
    let recovery = store.recover(2).unwrap();
    assert_eq!(recovery.queued, ["b", "c"]);
    assert_eq!(recovery.failed, 1);
    let a = store.job("a").unwrap().unwrap();
    assert_eq!(a.status, Status::Failed);
    assert!(a.message.contains("2 times"), "{}", a.message);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_store_gets_this_schema_version_and_a_newer_one_is_refused_untouched() {
    let (store, dir) = temp_store("schema");
    store.insert_jobs(&[new_job("kept")], None, None).unwrap();
    let version: i64 = lock(&store.writer)
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    assert_eq!(version, super::sqlite::SQLITE_SCHEMA_VERSION);
    drop(store);
    Connection::open(dir.join(DATABASE_FILE))
        .unwrap()
        .pragma_update(None, "user_version", 7)
        .unwrap();
    let error = Store::open(&dir).err().expect("a newer schema is refused");
    let message = error.to_string();
    assert!(
        matches!(error, StoreError::Schema(_))
            && message.contains("version 7")
            && message.contains(DATABASE_FILE),
        "{message}"
    );
    let connection = Connection::open(dir.join(DATABASE_FILE)).unwrap();
    let version: i64 = connection
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    let jobs: i64 = connection
        .query_row("SELECT COUNT(*) FROM jobs WHERE id = 'kept'", [], |r| {
            r.get(0)
        })
        .unwrap();
    assert_eq!(
        (version, jobs),
        (7, 1),
        "the refused store is left as it was"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_store_made_without_incremental_vacuum_gets_it_and_keeps_its_jobs() {
    let dir = std::env::temp_dir().join(format!("agrivib-store-old-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    {
        let old = Connection::open(dir.join(DATABASE_FILE)).unwrap();
        old.pragma_update(None, "journal_mode", "WAL").unwrap();
        old.execute_batch(SCHEMA).unwrap();
        old.execute(
            "INSERT INTO jobs (id, process_id, scenario, status, created_ms, updated_ms)
             VALUES ('old', 'scenario', '{}', 'successful', 1, 1)",
            [],
        )
        .unwrap();
        let mode: i64 = old
            .query_row("PRAGMA auto_vacuum", [], |r| r.get(0))
            .unwrap();
        assert_eq!(mode, 0);
    }
    let store = Store::open(&dir).unwrap();
    let mode: i64 = lock(&store.writer)
        .query_row("PRAGMA auto_vacuum", [], |r| r.get(0))
        .unwrap();
    assert_eq!(mode, 2, "incremental");
    assert_eq!(
        store.job("old").unwrap().unwrap().status,
        Status::Successful
    );
    drop(store);
    std::fs::remove_dir_all(dir).ok();
}
