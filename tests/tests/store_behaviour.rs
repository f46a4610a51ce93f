//! The job store's behaviour, the same on both stores: every test here runs on the SQLite
//! store (a fresh data directory) and on the PostgreSQL one (a fresh database of the tests'
//! throw-away cluster), through the one `Store` interface the server uses. A job's life, a
//! late result refused, idempotency keys, listing, result parts, the per-job limit and the
//! quota. Then what only the shared store has: claims and leases, and the quota's running
//! total kept equal to the documents' bytes.
//!
//! What stays SQLite-only, and why: the file itself (its lock, `store_lock.rs`; its integrity
//! at start, `store_integrity.rs`; a full disk under it, `store_disk.rs`; VACUUM giving space
//! back to the file system, in `store_storage.rs`; its schema version in `user_version` and
//! the migration to incremental vacuum, in the server's unit tests) and its recovery at start
//! (one process owns the file, so every running job is its own; the shared store's
//! counterpart, leases that pass, is tested here and in `cluster.rs`).

mod server_support;

use agrivib::store::space::{Condition, StoreLimits, Stored};
use agrivib::store::{IdempotencyKey, KeyTarget, ListFilter, NewJob, Status, Store};
use server_support::postgres::shared;
use server_support::TempDir;
use std::time::Duration;

/// The lease of the PostgreSQL stores here (the lease tests wait it out), s.
const LEASE: Duration = Duration::from_secs(1);

fn default_limits() -> StoreLimits {
    StoreLimits {
        max_store_bytes: 1_000_000_000,
        max_result_bytes: 100_000_000,
    }
}

/// Runs `check` on a fresh SQLite store, then on a fresh PostgreSQL one; `name` names both.
fn on_both_stores(name: &str, limits: StoreLimits, check: impl Fn(&Store)) {
    let dir = TempDir::new(&format!("store-{name}"));
    check(&Store::open_with(&dir.0, limits).expect("open the SQLite store"));
    check(&postgres_store(name, limits));
}

/// A PostgreSQL store on a database of its own (emptied if an earlier run left one).
fn postgres_store(name: &str, limits: StoreLimits) -> Store {
    let cluster = shared();
    let database = format!("store_{name}");
    cluster
        .psql(&format!("DROP DATABASE IF EXISTS {database}"))
        .unwrap();
    let url = cluster.database(&database);
    Store::connect(&url, limits, LEASE).expect("connect the PostgreSQL store")
}

fn new_job(id: &str) -> NewJob {
    NewJob {
        id: id.into(),
        process_id: "scenario".into(),
        scenario: "{}".into(),
    }
}

fn store_name(store: &Store) -> &'static str {
    if store.is_shared() {
        "PostgreSQL"
    } else {
        "SQLite"
    }
}

#[test]
fn a_job_goes_from_accepted_to_successful_with_its_result() {
    on_both_stores("life", default_limits(), |store| {
        store.insert_jobs(&[new_job("a")], None, None).unwrap();
        assert_eq!(store.job("a").unwrap().unwrap().status, Status::Accepted);
        assert!(store.start("a").unwrap());
        assert!(!store.start("a").unwrap(), "a job starts once");
        store.progress("a", 40).unwrap();
        assert_eq!(store.job("a").unwrap().unwrap().progress, 40);
        assert_eq!(store.succeed("a", "{\"x\":1}").unwrap(), Stored::Stored);
        let job = store.job("a").unwrap().unwrap();
        assert_eq!((job.status, job.progress), (Status::Successful, 100));
        assert!(job.started_ms.is_some() && job.finished_ms.is_some());
        assert_eq!(store.result("a").unwrap().as_deref(), Some("{\"x\":1}"));
        assert_eq!(store.scenario("a").unwrap().as_deref(), Some("{}"));
    });
}

#[test]
fn a_dismissed_job_does_not_take_a_late_result() {
    on_both_stores("dismiss", default_limits(), |store| {
        store.insert_jobs(&[new_job("a")], None, None).unwrap();
        store.start("a").unwrap();
        assert_eq!(store.dismiss("a").unwrap(), Some(Status::Running));
        assert_eq!(store.succeed("a", "{}").unwrap(), Stored::Dismissed);
        assert_eq!(store.result("a").unwrap(), None);
        assert_eq!(store.job("a").unwrap().unwrap().status, Status::Dismissed);
        assert_eq!(store.dismiss("nobody").unwrap(), None);
    });
}

#[test]
fn idempotency_keys_replay_or_conflict() {
    on_both_stores("keys", default_limits(), |store| {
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
            other => panic!("{}: {other:?}", store_name(store)),
        }
        assert!(store.job("b").unwrap().is_none());
        let other = IdempotencyKey {
            key: "k",
            fingerprint: "body-2",
        };
        assert_eq!(store.key_target(other).unwrap(), KeyTarget::Conflict);
        store.delete("a").unwrap();
        assert_eq!(store.key_target(key).unwrap(), KeyTarget::Free);
    });
}

#[test]
fn a_batch_is_stored_in_order_and_listing_filters_by_status_and_pages() {
    on_both_stores("list", default_limits(), |store| {
        let jobs: Vec<NewJob> = (0..5).map(|i| new_job(&format!("j{i}"))).collect();
        store.insert_jobs(&jobs, Some("batch"), None).unwrap();
        store.start("j1").unwrap();
        let filter = ListFilter {
            statuses: vec![Status::Accepted],
            limit: 2,
            offset: 1,
            ..ListFilter::default()
        };
        let (page, total) = store.list(&filter).unwrap();
        assert_eq!(total, 4, "{}", store_name(store));
        let ids: Vec<&str> = page.iter().map(|j| j.id.as_str()).collect();
        assert_eq!(ids, ["j2", "j3"], "{}", store_name(store));
        let batch = ListFilter {
            batch_id: Some("batch".into()),
            limit: 10,
            ..ListFilter::default()
        };
        let (all, total) = store.list(&batch).unwrap();
        assert_eq!(total, 5);
        let ids: Vec<&str> = all.iter().map(|j| j.id.as_str()).collect();
        assert_eq!(ids, ["j0", "j1", "j2", "j3", "j4"], "the batch's order");
    });
}

#[test]
fn parts_are_stored_with_their_result_and_deleted_with_their_job() {
    on_both_stores("parts", default_limits(), |store| {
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
        assert_eq!(
            store.result_part("a", "timeseries.csv").unwrap().as_deref(),
            Some("time_s\n0\n")
        );
        assert_eq!(store.result_part("a", "plot/z_a").unwrap(), None);
        // A result without parts (as an older agrivib stored it) has none.
        assert!(store.start("b").unwrap());
        assert_eq!(store.succeed("b", "{}").unwrap(), Stored::Stored);
        assert_eq!(store.result_part("b", "plot/a_cab").unwrap(), None);
        // The parts go with their job.
        assert!(store.delete("a").unwrap());
        assert!(!store.delete("a").unwrap(), "deleted once");
        assert_eq!(store.result_part("a", "plot/a_cab").unwrap(), None);
        assert_eq!(store.result("a").unwrap(), None);
    });
}

#[test]
fn results_over_the_limit_or_the_quota_are_refused_and_a_delete_ends_full() {
    // 190 kB stored leaves too little for another 190 kB whether the store counts pages in use
    // (SQLite) or the documents' bytes (PostgreSQL).
    let limits = StoreLimits {
        max_store_bytes: 350_000,
        max_result_bytes: 200_000,
    };
    on_both_stores("quota", limits, |store| {
        let name = store_name(store);
        let jobs: Vec<NewJob> = ["a", "b", "c", "d"].iter().map(|id| new_job(id)).collect();
        store.insert_jobs(&jobs, None, None).unwrap();
        for id in ["a", "b", "c"] {
            store.start(id).unwrap();
        }
        match store.succeed("a", &"x".repeat(250_000)).unwrap() {
            Stored::Refused(reason) => assert!(reason.contains("per-job limit"), "{reason}"),
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(
            store.condition(),
            None,
            "{name}: one large result does not fill the store"
        );
        assert_eq!(
            store.succeed("b", &"y".repeat(190_000)).unwrap(),
            Stored::Stored
        );
        match store.succeed("c", &"z".repeat(190_000)).unwrap() {
            Stored::Refused(reason) => assert!(reason.contains("the store is full"), "{reason}"),
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(store.result("c").unwrap(), None, "{name}: nothing stored");
        assert!(matches!(store.condition(), Some(Condition::Full(_))));
        match store.insert_jobs(&[new_job("e")], None, None) {
            Err(e) => assert!(e.to_string().contains("--max-store-mb"), "{name}: {e}"),
            Ok(target) => panic!("{name}: a full store took a job: {target:?}"),
        }
        assert!(store.job("e").unwrap().is_none());
        let used = store.usage().unwrap().used_bytes;
        assert!(store.delete("b").unwrap());
        assert_eq!(store.condition(), None, "{name}");
        assert!(store.usage().unwrap().used_bytes < used - 150_000, "{name}");
        store.insert_jobs(&[new_job("e")], None, None).unwrap();
        // The parts count in the quota (not in the per-job limit, which is the result's).
        store.start("d").unwrap();
        let parts = [("plot/a_cab".to_string(), "p".repeat(300_000))];
        match store
            .succeed_with_parts("d", &"w".repeat(100_000), &parts)
            .unwrap()
        {
            Stored::Refused(reason) => assert!(reason.contains("the store is full"), "{reason}"),
            other => panic!("{name}: {other:?}"),
        }
    });
}

/// The PostgreSQL store's `stored_bytes` total against a scan of every stored document.
fn scanned_bytes(database: &str) -> u64 {
    shared()
        .psql_on(
            database,
            "SELECT (SELECT COALESCE(SUM(octet_length(scenario)), 0) FROM jobs)
                 + (SELECT COALESCE(SUM(octet_length(body)), 0) FROM results)
                 + (SELECT COALESCE(SUM(octet_length(body)), 0) FROM result_parts)",
        )
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn the_shared_stores_running_total_of_bytes_equals_its_documents_bytes() {
    let store = postgres_store("total", default_limits());
    let total = || store.usage().unwrap().used_bytes;
    let check = |after: &str| {
        assert_eq!(total(), scanned_bytes("store_total"), "after {after}");
    };
    let jobs: Vec<NewJob> = (0..6)
        .map(|i| NewJob {
            id: format!("j{i}"),
            process_id: "scenario".into(),
            scenario: format!("{{\"seed\": {}}}", "1".repeat(100 * i)),
        })
        .collect();
    store.insert_jobs(&jobs[..3], Some("b"), None).unwrap();
    let key = IdempotencyKey {
        key: "k",
        fingerprint: "f",
    };
    store.insert_jobs(&jobs[3..], None, Some(key)).unwrap();
    check("inserts");
    assert!(total() > 0);
    for id in ["j0", "j1", "j2", "j3"] {
        store.start(id).unwrap();
    }
    let parts = [
        ("plot/a_cab".to_string(), "p".repeat(5_000)),
        ("timeseries.csv".to_string(), "t".repeat(70_000)),
    ];
    store
        .succeed_with_parts("j0", &"r".repeat(30_000), &parts)
        .unwrap();
    store.succeed("j1", &"s".repeat(3_000)).unwrap();
    store.fail("j2", "failed on purpose").unwrap();
    check("results");
    store.delete("j0").unwrap();
    check("a delete (its result and parts by cascade)");
    assert_eq!(store.purge_finished_before(i64::MAX).unwrap(), 2);
    check("the retention sweep");
    store.dismiss("j3").unwrap();
    store.delete("j3").unwrap();
    check("a dismissal and a delete");
}

#[test]
fn a_claim_takes_the_oldest_job_under_a_lease_that_passes_back_or_fails_it() {
    let store = postgres_store("leases", default_limits());
    let jobs: Vec<NewJob> = ["old", "new"].iter().map(|id| new_job(id)).collect();
    store.insert_jobs(&jobs, None, None).unwrap();
    let first = store.claim("w1").unwrap().expect("a job to claim");
    assert_eq!(first.id, "old", "the oldest first");
    let second = store.claim("w2").unwrap().expect("the other job");
    assert_eq!(second.id, "new");
    assert!(store.claim("w3").unwrap().is_none(), "nothing left");
    assert_eq!(store.waiting().unwrap(), 0);
    // A write under another lease changes nothing.
    assert!(!store.heartbeat("old", Some(&second.lease_id), 10).unwrap());
    assert!(store.heartbeat("old", Some(&first.lease_id), 10).unwrap());
    assert_eq!(store.job("old").unwrap().unwrap().progress, 10);
    assert_eq!(
        store
            .succeed_held("old", Some(&second.lease_id), "{}", &[])
            .unwrap(),
        Stored::Dismissed
    );
    // The lease passes: the job goes back to accepted and its holder's result is refused.
    std::thread::sleep(LEASE + Duration::from_millis(300));
    let reaped = store.reap_expired(2).unwrap();
    assert_eq!((reaped.requeued, reaped.failed), (2, 0));
    assert_eq!(store.job("old").unwrap().unwrap().status, Status::Accepted);
    assert_eq!(
        store
            .succeed_held("old", Some(&first.lease_id), "{}", &[])
            .unwrap(),
        Stored::Dismissed
    );
    // Taken again and lost again: its second start was its last.
    let again = store.claim("w1").unwrap().expect("the job again");
    assert_eq!(again.id, "old");
    std::thread::sleep(LEASE + Duration::from_millis(300));
    let reaped = store.reap_expired(2).unwrap();
    assert_eq!(reaped.failed, 1);
    let old = store.job("old").unwrap().unwrap();
    assert_eq!(old.status, Status::Failed);
    assert!(old.message.contains("2 times"), "{}", old.message);
    // A handed-back job (a stopping worker) is not counted as a start.
    let new = store.claim("w1").unwrap().expect("the other job again");
    store.release(&new.id, Some(&new.lease_id)).unwrap();
    let job = store.job(&new.id).unwrap().unwrap();
    assert_eq!(job.status, Status::Accepted);
    let held = store.claim("w2").unwrap().expect("the handed-back job");
    assert_eq!(
        store
            .succeed_held(&held.id, Some(&held.lease_id), "{\"r\":1}", &[])
            .unwrap(),
        Stored::Stored
    );
    assert_eq!(
        store.result(&held.id).unwrap().as_deref(),
        Some("{\"r\":1}")
    );
}
