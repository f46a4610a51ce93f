//! The store's own tests: statuses, results and their parts, limits and the quota.

use super::space::{StoreLimits, Stored};
use super::sqlite::{lock, SCHEMA};
use super::*;
use rusqlite::Connection;
use std::path::PathBuf;

/// These are the SQLite store's own tests (the PostgreSQL store's run in tests/tests/cluster.rs
/// and, through the server, in the HTTP suites).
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
fn a_job_goes_from_accepted_to_successful_with_its_result() {
    let (store, dir) = temp_store("life");
    store.insert_jobs(&[new_job("a")], None, None).unwrap();
    assert_eq!(store.job("a").unwrap().unwrap().status, Status::Accepted);
    assert!(store.start("a").unwrap());
    assert!(!store.start("a").unwrap(), "a job starts once");
    store.progress("a", 40).unwrap();
    assert_eq!(store.job("a").unwrap().unwrap().progress, 40);
    assert_eq!(store.succeed("a", "{\"x\":1}").unwrap(), Stored::Stored);
    let job = store.job("a").unwrap().unwrap();
    assert_eq!((job.status, job.progress), (Status::Successful, 100));
    assert_eq!(store.result("a").unwrap().as_deref(), Some("{\"x\":1}"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_dismissed_job_does_not_take_a_late_result() {
    let (store, dir) = temp_store("dismiss");
    store.insert_jobs(&[new_job("a")], None, None).unwrap();
    store.start("a").unwrap();
    assert_eq!(store.dismiss("a").unwrap(), Some(Status::Running));
    assert_eq!(store.succeed("a", "{}").unwrap(), Stored::Dismissed);
    assert_eq!(store.result("a").unwrap(), None);
    assert_eq!(store.job("a").unwrap().unwrap().status, Status::Dismissed);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn idempotency_keys_replay_or_conflict() {
    let (store, dir) = temp_store("keys");
    let key = IdempotencyKey {
        key: "k",
        fingerprint: "body-1",
    };
    assert_eq!(
        store.insert_jobs(&[new_job("a")], None, Some(key)).unwrap(),
        KeyTarget::Free
    );
    match store.insert_jobs(&[new_job("b")], None, Some(key)).unwrap() {
        KeyTarget::Replay(jobs) => assert_eq!(jobs[0].id, "a"),
        other => panic!("{other:?}"),
    }
    assert!(store.job("b").unwrap().is_none());
    let other = IdempotencyKey {
        key: "k",
        fingerprint: "body-2",
    };
    assert_eq!(store.key_target(other).unwrap(), KeyTarget::Conflict);
    store.delete("a").unwrap();
    assert_eq!(store.key_target(key).unwrap(), KeyTarget::Free);
    std::fs::remove_dir_all(dir).ok();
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

#[test]
fn results_over_the_limit_or_the_quota_are_refused_and_a_delete_ends_full() {
    let dir = std::env::temp_dir().join(format!("agrivib-store-quota-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let limits = StoreLimits {
        max_store_bytes: 400_000,
        max_result_bytes: 200_000,
    };
    let store = Store::open_with(&dir, limits).unwrap();
    let jobs: Vec<NewJob> = ["a", "b", "c", "d"].iter().map(|id| new_job(id)).collect();
    store.insert_jobs(&jobs, None, None).unwrap();
    for id in ["a", "b", "c"] {
        store.start(id).unwrap();
    }
    match store.succeed("a", &"x".repeat(250_000)).unwrap() {
        Stored::Refused(reason) => assert!(reason.contains("per-job limit"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        store.condition(),
        None,
        "one large result does not fill the store"
    );
    assert_eq!(
        store.succeed("b", &"y".repeat(190_000)).unwrap(),
        Stored::Stored
    );
    match store.succeed("c", &"z".repeat(190_000)).unwrap() {
        Stored::Refused(reason) => assert!(reason.contains("the store is full"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(store.condition(), Some(space::Condition::Full(_))));
    assert!(matches!(
        store.insert_jobs(&[new_job("e")], None, None),
        Err(StoreError::Full(_))
    ));
    let used = store.usage().unwrap().used_bytes;
    assert!(store.delete("b").unwrap());
    assert_eq!(store.condition(), None);
    assert!(store.usage().unwrap().used_bytes < used - 150_000);
    // The parts count in the quota (not in the per-job limit, which is the result's).
    store.start("d").unwrap();
    let parts = [("plot/a_cab".to_string(), "p".repeat(300_000))];
    match store
        .succeed_with_parts("d", &"w".repeat(100_000), &parts)
        .unwrap()
    {
        Stored::Refused(reason) => assert!(reason.contains("the store is full"), "{reason}"),
        other => panic!("{other:?}"),
    }
    drop(store);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn listing_filters_by_status_and_pages() {
    let (store, dir) = temp_store("list");
    let jobs: Vec<NewJob> = (0..5).map(|i| new_job(&format!("j{i}"))).collect();
    store.insert_jobs(&jobs, None, None).unwrap();
    store.start("j1").unwrap();
    let filter = ListFilter {
        statuses: vec![Status::Accepted],
        limit: 2,
        offset: 1,
        ..ListFilter::default()
    };
    let (page, total) = store.list(&filter).unwrap();
    assert_eq!(total, 4);
    let ids: Vec<&str> = page.iter().map(|j| j.id.as_str()).collect();
    assert_eq!(ids, ["j2", "j3"]);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn parts_are_stored_with_their_result_counted_in_the_quota_and_deleted_with_their_job() {
    let (store, dir) = temp_store("parts");
    store
        .insert_jobs(&[new_job("a"), new_job("b")], None, None)
        .unwrap();
    assert!(store.start("a").unwrap());
    let parts = vec![
        ("plot/a_cab".to_string(), "{\"p\":1}".to_string()),
        ("timeseries.csv".to_string(), "time_s\n0\n".to_string()),
    ];
    assert_eq!(
        store.succeed_with_parts("a", "{}", &parts).unwrap(),
        Stored::Stored
    );
    assert_eq!(
        store.result_part("a", "plot/a_cab").unwrap().as_deref(),
        Some("{\"p\":1}")
    );
    assert_eq!(store.result_part("a", "plot/z_a").unwrap(), None);
    // A result without parts (as an older agrivib stored it) has none.
    assert!(store.start("b").unwrap());
    assert_eq!(store.succeed("b", "{}").unwrap(), Stored::Stored);
    assert_eq!(store.result_part("b", "plot/a_cab").unwrap(), None);
    // The parts go with their job.
    assert!(store.delete("a").unwrap());
    assert_eq!(store.result_part("a", "plot/a_cab").unwrap(), None);
    std::fs::remove_dir_all(dir).ok();
}
