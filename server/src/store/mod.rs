//! The job store: jobs, their results and idempotency keys, in one SQLite file under the data
//! directory ([`SqliteStore`], the default) or in a PostgreSQL database shared by any number of
//! servers and workers ([`postgres::PgStore`]); [`Store`] is either, with one set of methods.
//!
//! The store is the truth about a job. Every change of status is one conditional `UPDATE`
//! (`… WHERE status = 'running'`), so a worker finishing and a client cancelling at the same
//! moment cannot both win. The file is in WAL mode with `synchronous = FULL`: a commit is on
//! disk when it returns, so a job is durable before its `202` is sent, and a kill -9 or a power
//! cut loses nothing that was acknowledged. Writes that come together share one commit
//! ([`group`]: group commit), each still answered only once it is on disk.
//!
//! By concern: [`sqlite`] (the SQLite store), [`group`] (its writer), [`lock`] (one server per data directory),
//! [`integrity`] (what is checked before the store is served), [`space`] (limits, quota,
//! VACUUM, disk trouble), [`postgres`] (the shared store: migrations, claims and leases).

mod backend;
mod group;
pub mod integrity;
pub mod lock;
pub mod migrations;
pub mod postgres;
pub mod space;
mod sqlite;

pub use backend::{Claim, Store};
pub use sqlite::{SqliteStore, DATABASE_FILE};
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

/// Milliseconds since the Unix epoch, the store's clock.
pub fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as i64)
        .unwrap_or(0)
}

/// The OGC API – Processes status of a job.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Accepted,
    Running,
    Successful,
    Failed,
    Dismissed,
}

impl Status {
    pub const ALL: [Status; 5] = [
        Status::Accepted,
        Status::Running,
        Status::Successful,
        Status::Failed,
        Status::Dismissed,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Status::Accepted => "accepted",
            Status::Running => "running",
            Status::Successful => "successful",
            Status::Failed => "failed",
            Status::Dismissed => "dismissed",
        }
    }

    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|status| status.as_str() == s)
    }

    /// Successful, failed or dismissed: nothing more will happen to the job.
    pub fn is_finished(self) -> bool {
        !matches!(self, Status::Accepted | Status::Running)
    }
}

/// What the store knows of a job, less its scenario and result.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    pub id: String,
    pub batch_id: Option<String>,
    pub process_id: String,
    pub status: Status,
    pub message: String,
    /// 0–100
    pub progress: u8,
    pub created_ms: i64,
    pub started_ms: Option<i64>,
    pub finished_ms: Option<i64>,
    pub updated_ms: i64,
}

/// A job to insert: its id, process and the scenario as run (JSON).
#[derive(Debug, Clone)]
pub struct NewJob {
    pub id: String,
    pub process_id: String,
    pub scenario: String,
}

/// An `Idempotency-Key` and the fingerprint of the request that first used it.
#[derive(Debug, Clone, Copy)]
pub struct IdempotencyKey<'a> {
    pub key: &'a str,
    pub fingerprint: &'a str,
}

/// The job an idempotency key names: the one job of a single submission; a batch's key names
/// its batch instead (`None`).
pub fn key_job_id<'a>(jobs: &'a [NewJob], batch_id: Option<&str>) -> Option<&'a str> {
    match batch_id {
        None => jobs.first().map(|j| j.id.as_str()),
        Some(_) => None,
    }
}

/// What an idempotency key already stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum KeyTarget {
    /// The key is unused (or its jobs are gone).
    Free,
    /// The same request came before: these are its jobs, in order.
    Replay(Vec<JobRecord>),
    /// The key was used for another request.
    Conflict,
}

/// Which jobs to list.
#[derive(Debug, Clone, Default)]
pub struct ListFilter {
    /// Empty: every status.
    pub statuses: Vec<Status>,
    pub batch_id: Option<String>,
    pub limit: u32,
    pub offset: u64,
}

/// What start-up recovery did with the jobs of the last run.
#[derive(Debug, Clone, Default)]
pub struct Recovery {
    /// Accepted jobs, oldest first, to be queued again (running ones reset to accepted).
    pub queued: Vec<String>,
    /// Jobs that were running when the process stopped and are run again from scratch.
    pub restarted: usize,
    /// Jobs marked failed because they were interrupted too often.
    pub failed: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("job store {}: {source}", .path.display())]
    Open {
        path: PathBuf,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error(transparent)]
    Locked(#[from] lock::LockError),
    // Not a `source`: the message holds it, and a chain would print it twice.
    #[error("job store {}: {problem}", .path.display())]
    Integrity {
        path: PathBuf,
        problem: integrity::IntegrityError,
    },
    #[error("job store: {0}")]
    Sql(#[from] rusqlite::Error),
    /// A PostgreSQL store's statement or connection failed.
    #[error("job store (PostgreSQL): {0}")]
    Postgres(#[from] ::postgres::Error),
    /// The database's schema is not one this binary knows (the message names the store).
    #[error("job store: {0}")]
    Schema(String),
    /// The store cannot write now (the disk); try again later.
    #[error("{0}")]
    Unavailable(String),
    /// The store's quota is used up.
    #[error("{0}")]
    Full(String),
}

impl StoreError {
    /// Whether the disk (not a bug, not the request) is the cause: the answer is a 503.
    pub fn is_disk_trouble(&self) -> bool {
        match self {
            StoreError::Sql(e) => space::is_disk_error(e),
            StoreError::Postgres(e) => postgres::is_connection_error(e),
            StoreError::Unavailable(_) => true,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests;
