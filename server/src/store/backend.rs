//! [`Store`]: the SQLite store or the PostgreSQL one behind one set of methods, so that the
//! HTTP handlers and the queue are the same over both.
//!
//! The methods a worker uses on a running job take its lease (`None` on SQLite, where one
//! process owns the store and its queue is in memory): on PostgreSQL a write under a lease
//! that has passed to another worker changes nothing.

use super::postgres::{PgStore, Reaped};
use super::space::{Condition, StoreLimits, StoreUsage, Stored};
use super::{
    IdempotencyKey, JobRecord, KeyTarget, ListFilter, NewJob, Recovery, SqliteStore, Status,
    StoreError,
};
use std::path::Path;
use std::time::Duration;

/// The job store, embedded (SQLite) or shared (PostgreSQL).
pub enum Store {
    Sqlite(SqliteStore),
    Postgres(PgStore),
}

/// A job a worker took from the shared queue.
#[derive(Debug, Clone)]
pub struct Claim {
    pub id: String,
    /// Names the worker's hold on the job in every write it makes to it.
    pub lease_id: String,
    /// The scenario as stored (JSON).
    pub scenario: String,
}

/// A random lease id (128 bits, hex).
pub(super) fn new_lease_id() -> String {
    format!("{:032x}", rand::random::<u128>())
}

/// Calls the same method on whichever store this is.
macro_rules! either {
    ($self:ident, $store:ident => $call:expr) => {
        match $self {
            Store::Sqlite($store) => $call,
            Store::Postgres($store) => $call,
        }
    };
}

impl Store {
    /// Opens (or creates) the SQLite store in `dir` with the default limits.
    pub fn open(dir: &Path) -> Result<Store, StoreError> {
        SqliteStore::open(dir).map(Store::Sqlite)
    }

    /// Opens (or creates) the SQLite store in `dir` ([`SqliteStore::open_with`]).
    pub fn open_with(dir: &Path, limits: StoreLimits) -> Result<Store, StoreError> {
        SqliteStore::open_with(dir, limits).map(Store::Sqlite)
    }

    /// Connects to the PostgreSQL store at `url` ([`PgStore::connect`]).
    pub fn connect(url: &str, limits: StoreLimits, lease: Duration) -> Result<Store, StoreError> {
        PgStore::connect(url, limits, lease).map(Store::Postgres)
    }

    /// Whether the queue is in the store, shared with other processes (PostgreSQL).
    pub fn is_shared(&self) -> bool {
        matches!(self, Store::Postgres(_))
    }

    /// The PostgreSQL store, when this is one.
    pub fn postgres(&self) -> Option<&PgStore> {
        match self {
            Store::Postgres(store) => Some(store),
            Store::Sqlite(_) => None,
        }
    }

    pub fn limits(&self) -> StoreLimits {
        either!(self, s => s.limits())
    }

    pub fn key_target(&self, key: IdempotencyKey<'_>) -> Result<KeyTarget, StoreError> {
        either!(self, s => s.key_target(key))
    }

    /// Inserts the jobs as accepted, in one transaction, together with the idempotency key
    /// ([`SqliteStore::insert_jobs`]).
    pub fn insert_jobs(
        &self,
        jobs: &[NewJob],
        batch_id: Option<&str>,
        key: Option<IdempotencyKey<'_>>,
    ) -> Result<KeyTarget, StoreError> {
        either!(self, s => s.insert_jobs(jobs, batch_id, key))
    }

    pub fn job(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        either!(self, s => s.job(id))
    }

    pub fn list(&self, filter: &ListFilter) -> Result<(Vec<JobRecord>, u64), StoreError> {
        either!(self, s => s.list(filter))
    }

    pub fn scenario(&self, id: &str) -> Result<Option<String>, StoreError> {
        either!(self, s => s.scenario(id))
    }

    pub fn result(&self, id: &str) -> Result<Option<String>, StoreError> {
        either!(self, s => s.result(id))
    }

    pub fn result_part(&self, id: &str, name: &str) -> Result<Option<String>, StoreError> {
        either!(self, s => s.result_part(id, name))
    }

    /// accepted → running; false when the job is no longer accepted.
    pub fn start(&self, id: &str) -> Result<bool, StoreError> {
        either!(self, s => s.start(id))
    }

    /// Records the progress (0–100) of a running job.
    pub fn progress(&self, id: &str, progress: u8) -> Result<(), StoreError> {
        match self {
            Store::Sqlite(s) => s.progress(id, progress),
            Store::Postgres(s) => s.heartbeat(id, None, progress).map(drop),
        }
    }

    /// Writes a running job's progress (and, on PostgreSQL, renews its lease); false when the
    /// job is known to be no longer running under `lease`.
    pub fn heartbeat(
        &self,
        id: &str,
        lease: Option<&str>,
        progress: u8,
    ) -> Result<bool, StoreError> {
        match self {
            Store::Sqlite(s) => s.progress(id, progress).map(|()| true),
            Store::Postgres(s) => s.heartbeat(id, lease, progress),
        }
    }

    /// running → successful with its result ([`SqliteStore::succeed`]).
    pub fn succeed(&self, id: &str, result: &str) -> Result<Stored, StoreError> {
        self.succeed_with_parts(id, result, &[])
    }

    /// running → successful with its result and parts ([`SqliteStore::succeed_with_parts`]).
    pub fn succeed_with_parts(
        &self,
        id: &str,
        result: &str,
        parts: &[(String, String)],
    ) -> Result<Stored, StoreError> {
        self.succeed_held(id, None, result, parts)
    }

    /// [`Store::succeed_with_parts`] by the holder of `lease`: [`Stored::Dismissed`] (nothing
    /// stored) when the job is no longer running under it.
    pub fn succeed_held(
        &self,
        id: &str,
        lease: Option<&str>,
        result: &str,
        parts: &[(String, String)],
    ) -> Result<Stored, StoreError> {
        match self {
            Store::Sqlite(s) => s.succeed_with_parts(id, result, parts),
            Store::Postgres(s) => s.succeed(id, lease, result, parts),
        }
    }

    /// accepted or running → failed with `reason`.
    pub fn fail(&self, id: &str, reason: &str) -> Result<bool, StoreError> {
        self.fail_held(id, None, reason)
    }

    /// [`Store::fail`] of a running job by the holder of `lease`.
    pub fn fail_held(
        &self,
        id: &str,
        lease: Option<&str>,
        reason: &str,
    ) -> Result<bool, StoreError> {
        match self {
            Store::Sqlite(s) => s.fail(id, reason),
            Store::Postgres(s) => s.fail(id, lease, reason),
        }
    }

    pub fn dismiss(&self, id: &str) -> Result<Option<Status>, StoreError> {
        either!(self, s => s.dismiss(id))
    }

    /// running → accepted for a job interrupted by a graceful shutdown (not an attempt).
    pub fn requeue(&self, id: &str) -> Result<(), StoreError> {
        self.release(id, None)
    }

    /// [`Store::requeue`] by the holder of `lease`.
    pub fn release(&self, id: &str, lease: Option<&str>) -> Result<(), StoreError> {
        match self {
            Store::Sqlite(s) => s.requeue(id),
            Store::Postgres(s) => s.release(id, lease),
        }
    }

    pub fn delete(&self, id: &str) -> Result<bool, StoreError> {
        either!(self, s => s.delete(id))
    }

    /// Start-up recovery. SQLite: the jobs left running by a process that died are run again
    /// or failed, and every accepted job is returned for the queue. PostgreSQL: only jobs
    /// whose lease has passed are touched (other workers may be running the rest), and the
    /// queue is the table, so nothing is returned.
    pub fn recover(&self, max_attempts: u32) -> Result<Recovery, StoreError> {
        match self {
            Store::Sqlite(s) => s.recover(max_attempts),
            Store::Postgres(s) => s.reap_expired(max_attempts).map(|reaped| Recovery {
                queued: Vec::new(),
                restarted: reaped.requeued as usize,
                failed: reaped.failed as usize,
            }),
        }
    }

    /// Running jobs whose lease has passed go back to accepted, or fail (PostgreSQL; nothing
    /// on SQLite, whose jobs have no lease).
    pub fn reap_expired(&self, max_attempts: u32) -> Result<Reaped, StoreError> {
        match self {
            Store::Sqlite(_) => Ok(Reaped::default()),
            Store::Postgres(s) => s.reap_expired(max_attempts),
        }
    }

    /// Takes the oldest accepted job for `worker` (PostgreSQL; `None` on SQLite, whose queue
    /// is in memory).
    pub fn claim(&self, worker: &str) -> Result<Option<Claim>, StoreError> {
        match self {
            Store::Sqlite(_) => Ok(None),
            Store::Postgres(s) => Ok(s.claim(worker)?.map(|c| Claim {
                id: c.id,
                lease_id: c.lease_id,
                scenario: c.scenario,
            })),
        }
    }

    /// Accepted jobs in the shared queue (PostgreSQL; 0 on SQLite, whose queue counts its own).
    pub fn waiting(&self) -> Result<u64, StoreError> {
        match self {
            Store::Sqlite(_) => Ok(0),
            Store::Postgres(s) => s.waiting(),
        }
    }

    pub fn purge_finished_before(&self, cutoff_ms: i64) -> Result<usize, StoreError> {
        either!(self, s => s.purge_finished_before(cutoff_ms))
    }

    /// Why the store cannot take work now, if it cannot (memory only: safe on the runtime).
    pub fn condition(&self) -> Option<Condition> {
        either!(self, s => s.condition())
    }

    pub fn usage(&self) -> Result<StoreUsage, StoreError> {
        either!(self, s => s.usage())
    }

    /// Remembers a failure the store could not write (SQLite's disk); on PostgreSQL the job's
    /// lease passes and another worker runs it.
    pub fn defer_failure(&self, id: &str, reason: &str) {
        if let Store::Sqlite(s) = self {
            s.defer_failure(id, reason);
        }
    }

    /// Periodic: a store in trouble is tried again.
    pub fn probe(&self) {
        either!(self, s => s.probe())
    }
}
