//! The SQLite job store: one file under the data directory, one server per directory.

use super::group::GroupWriter;
use super::space::{refusal, Health, StoreLimits, Stored};
use super::{
    integrity, lock as dir_lock, now_ms, IdempotencyKey, JobRecord, KeyTarget, ListFilter, NewJob,
    Recovery, Status, StoreError,
};
use rusqlite::{params, Connection, OptionalExtension};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;
/// The database file inside the data directory.
pub const DATABASE_FILE: &str = "agrivib.sqlite3";
/// How long a statement waits for a lock held by another connection, s.
const BUSY_TIMEOUT: Duration = Duration::from_secs(10);

/// The schema version this binary makes and reads, kept in the file's `user_version` (0 in a
/// store made before versions were kept: the same tables, version 1).
pub const SQLITE_SCHEMA_VERSION: i64 = 1;

pub(super) const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs (
    seq         INTEGER PRIMARY KEY AUTOINCREMENT,
    id          TEXT NOT NULL UNIQUE,
    batch_id    TEXT,
    process_id  TEXT NOT NULL,
    scenario    TEXT NOT NULL,
    status      TEXT NOT NULL,
    message     TEXT NOT NULL DEFAULT '',
    progress    INTEGER NOT NULL DEFAULT 0,
    attempts    INTEGER NOT NULL DEFAULT 0,
    created_ms  INTEGER NOT NULL,
    started_ms  INTEGER,
    finished_ms INTEGER,
    updated_ms  INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs (status, seq);
CREATE INDEX IF NOT EXISTS jobs_by_batch ON jobs (batch_id, seq);
CREATE TABLE IF NOT EXISTS results (
    job_id TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    body   TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS result_parts (
    job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name   TEXT NOT NULL,
    body   TEXT NOT NULL,
    PRIMARY KEY (job_id, name)
);
CREATE TABLE IF NOT EXISTS store_probe (
    id    INTEGER PRIMARY KEY CHECK (id = 1),
    at_ms INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS idempotency_keys (
    key         TEXT PRIMARY KEY,
    fingerprint TEXT NOT NULL,
    job_id      TEXT,
    batch_id    TEXT,
    created_ms  INTEGER NOT NULL
);
";

const RECORD_COLUMNS: &str =
    "id, batch_id, process_id, status, message, progress, created_ms, started_ms, finished_ms, updated_ms";

fn record(row: &rusqlite::Row<'_>) -> rusqlite::Result<JobRecord> {
    let status: String = row.get(3)?;
    Ok(JobRecord {
        id: row.get(0)?,
        batch_id: row.get(1)?,
        process_id: row.get(2)?,
        // The column is only ever written from `Status::as_str`.
        status: Status::parse(&status).unwrap_or(Status::Failed),
        message: row.get(4)?,
        progress: row.get::<_, i64>(5)?.clamp(0, 100) as u8,
        created_ms: row.get(6)?,
        started_ms: row.get(7)?,
        finished_ms: row.get(8)?,
        updated_ms: row.get(9)?,
    })
}

/// The SQLite job store: one connection that writes, with group commit ([`GroupWriter`]), and
/// one that reads (WAL lets them overlap).
pub struct SqliteStore {
    pub(super) writer: GroupWriter,
    pub(super) reader: Mutex<Connection>,
    /// The database file, and the directory it is in.
    pub(super) path: PathBuf,
    pub(super) dir: PathBuf,
    pub(super) limits: StoreLimits,
    pub(super) health: Health,
    /// Held for the store's life; declared last so that the connections close first.
    _lock: dir_lock::DataDirLock,
}

pub(super) fn lock(connection: &Mutex<Connection>) -> MutexGuard<'_, Connection> {
    // A panic while holding the lock leaves SQLite consistent (a transaction rolls back on drop).
    connection
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A new store, made as `NAME.new` and moved into place once complete, so that a crash while
/// making it never leaves a 0-byte or half-made file where a store is expected.
fn create_store(dir: &Path, path: &Path) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let fresh = dir.join(format!("{DATABASE_FILE}.new"));
    for leftover in [fresh.clone(), integrity::wal_path(&fresh)] {
        match std::fs::remove_file(&leftover) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Box::new(e)),
            _ => {}
        }
    }
    {
        let connection = Connection::open(&fresh)?;
        // Before the first table: a database's auto_vacuum mode is fixed when it is made.
        connection.pragma_update(None, "auto_vacuum", "INCREMENTAL")?;
        connection.pragma_update(None, "journal_mode", "WAL")?;
        connection.pragma_update(None, "synchronous", "FULL")?;
        connection.execute_batch(SCHEMA)?;
        // Closing the last connection checkpoints the WAL into the file and removes it.
    }
    std::fs::File::open(&fresh)?.sync_all()?;
    std::fs::rename(&fresh, path)?;
    #[cfg(unix)]
    std::fs::File::open(dir)?.sync_all()?;
    Ok(())
}

/// A store made before incremental VACUUM was used is rebuilt with it once (a full VACUUM,
/// which needs about the store's size free on its disk); if that fails the store is served
/// as it is and the rebuild is tried at the next start.
fn enable_incremental_vacuum(connection: &Connection) -> rusqlite::Result<()> {
    const INCREMENTAL: i64 = 2;
    let mode: i64 = connection.query_row("PRAGMA auto_vacuum", [], |r| r.get(0))?;
    if mode == INCREMENTAL {
        return Ok(());
    }
    connection.pragma_update(None, "auto_vacuum", "INCREMENTAL")?;
    match connection.execute_batch("VACUUM") {
        Ok(()) => crate::note!("agrivib: the store now returns deleted space to the disk (incremental VACUUM)"),
        Err(e) => crate::note!(
            "agrivib: warning: turning on incremental VACUUM failed ({e}); deleted space stays in the file until it succeeds at a later start"
        ),
    }
    Ok(())
}

/// Refuses a store whose schema is newer than this binary's (a newer agrivib wrote it), before
/// anything is written to it.
fn check_schema_version(connection: &Connection, path: &Path) -> Result<(), StoreError> {
    let version: i64 = connection.query_row("PRAGMA user_version", [], |r| r.get(0))?;
    if version > SQLITE_SCHEMA_VERSION {
        return Err(StoreError::Schema(format!(
            "{}: the store's schema is version {version}, newer than this agrivib's \
             {SQLITE_SCHEMA_VERSION} (agrivib {}): a newer agrivib made it; run that version \
             (or newer) on this data directory",
            path.display(),
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(())
}

fn open_connection(path: &Path) -> rusqlite::Result<Connection> {
    let connection = Connection::open(path)?;
    connection.busy_timeout(BUSY_TIMEOUT)?;
    connection.pragma_update(None, "journal_mode", "WAL")?;
    connection.pragma_update(None, "synchronous", "FULL")?;
    connection.pragma_update(None, "foreign_keys", "ON")?;
    Ok(connection)
}

impl SqliteStore {
    /// Opens (or creates) the store in `dir` with the default limits.
    pub fn open(dir: &Path) -> Result<SqliteStore, StoreError> {
        SqliteStore::open_with(dir, StoreLimits::default())
    }

    /// Opens (or creates) the store in `dir`, creating the directory if needed: takes the
    /// directory's lock, checks the files and the database ([`integrity`]), makes a missing
    /// store aside and moves it into place, and turns on incremental VACUUM in a store made
    /// before it was used.
    pub fn open_with(dir: &Path, limits: StoreLimits) -> Result<SqliteStore, StoreError> {
        let path = dir.join(DATABASE_FILE);
        let open_error = |source: Box<dyn std::error::Error + Send + Sync>| StoreError::Open {
            path: path.clone(),
            source,
        };
        let damaged = |problem| StoreError::Integrity {
            path: path.clone(),
            problem,
        };
        std::fs::create_dir_all(dir).map_err(|e| open_error(Box::new(e)))?;
        let held = dir_lock::DataDirLock::acquire(dir)?;
        if !integrity::check_files(&path).map_err(damaged)? {
            create_store(dir, &path).map_err(open_error)?;
        }
        let writer = open_connection(&path).map_err(|e| open_error(Box::new(e)))?;
        integrity::check_database(&writer, &path).map_err(damaged)?;
        check_schema_version(&writer, &path)?;
        enable_incremental_vacuum(&writer).map_err(|e| open_error(Box::new(e)))?;
        writer
            .execute_batch(SCHEMA)
            .map_err(|e| open_error(Box::new(e)))?;
        writer
            .pragma_update(None, "user_version", SQLITE_SCHEMA_VERSION)
            .map_err(|e| open_error(Box::new(e)))?;
        let reader = open_connection(&path).map_err(|e| open_error(Box::new(e)))?;
        let writer = GroupWriter::start(writer).map_err(|e| open_error(Box::new(e)))?;
        Ok(SqliteStore {
            writer,
            reader: Mutex::new(reader),
            path,
            dir: dir.to_path_buf(),
            limits,
            health: Health::default(),
            _lock: held,
        })
    }

    pub fn limits(&self) -> StoreLimits {
        self.limits
    }

    /// What `key` stands for, given the fingerprint of the request now using it.
    pub fn key_target(&self, key: IdempotencyKey<'_>) -> Result<KeyTarget, StoreError> {
        self.watch(key_target(&lock(&self.reader), key).map_err(StoreError::from))
    }

    /// Inserts the jobs as accepted, in one transaction, together with the idempotency key.
    /// Returns [`KeyTarget::Free`] when they were inserted, otherwise what the key stood for
    /// (another request with the same key may have committed meanwhile), inserting nothing.
    pub fn insert_jobs(
        &self,
        jobs: &[NewJob],
        batch_id: Option<&str>,
        key: Option<IdempotencyKey<'_>>,
    ) -> Result<KeyTarget, StoreError> {
        let inserted = self.insert_jobs_unwatched(jobs, batch_id, key);
        self.watch(inserted)
    }

    fn insert_jobs_unwatched(
        &self,
        jobs: &[NewJob],
        batch_id: Option<&str>,
        key: Option<IdempotencyKey<'_>>,
    ) -> Result<KeyTarget, StoreError> {
        let now = now_ms();
        // A replay is answered whatever the store's state; new jobs only when it can take them.
        let writable = self.check_writable();
        let jobs = jobs.to_vec();
        let batch_id = batch_id.map(str::to_string);
        let key = key.map(|k| (k.key.to_string(), k.fingerprint.to_string()));
        self.writer.write(move |connection| {
            let key = key
                .as_ref()
                .map(|(key, fingerprint)| IdempotencyKey { key, fingerprint });
            if let Some(key) = key {
                let target = key_target(connection, key)?;
                if target != KeyTarget::Free {
                    return Ok(Ok(target));
                }
            }
            if let Err(refused) = writable {
                return Ok(Err(refused));
            }
            if let Some(key) = key {
                // A key whose jobs were deleted is free again.
                connection.execute("DELETE FROM idempotency_keys WHERE key = ?1", [key.key])?;
                let job_id = super::key_job_id(&jobs, batch_id.as_deref());
                connection.execute(
                    "INSERT INTO idempotency_keys (key, fingerprint, job_id, batch_id, created_ms)
                     VALUES (?1, ?2, ?3, ?4, ?5)",
                    params![key.key, key.fingerprint, job_id, batch_id, now],
                )?;
            }
            let mut insert = connection.prepare_cached(
                "INSERT INTO jobs (id, batch_id, process_id, scenario, status, message, created_ms,
                     updated_ms)
                 VALUES (?1, ?2, ?3, ?4, 'accepted', 'queued', ?5, ?5)",
            )?;
            for job in &jobs {
                insert.execute(params![job.id, batch_id, job.process_id, job.scenario, now])?;
            }
            Ok(Ok(KeyTarget::Free))
        })?
    }

    pub fn job(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        let found = job(&lock(&self.reader), id).map_err(StoreError::from);
        let mut found = self.watch(found)?;
        if let Some(record) = &mut found {
            self.overlay(record);
        }
        Ok(found)
    }

    /// A job whose failure the disk refused reads as failed all the same.
    fn overlay(&self, record: &mut JobRecord) {
        if record.status.is_finished() {
            return;
        }
        if let Some(reason) = self.pending_failure(&record.id) {
            record.status = Status::Failed;
            record.message = reason;
        }
    }

    /// The jobs matching `filter`, oldest first, and how many match in all.
    pub fn list(&self, filter: &ListFilter) -> Result<(Vec<JobRecord>, u64), StoreError> {
        let listed = self.list_unwatched(filter);
        let (mut jobs, total) = self.watch(listed)?;
        jobs.iter_mut().for_each(|record| self.overlay(record));
        Ok((jobs, total))
    }

    fn list_unwatched(&self, filter: &ListFilter) -> Result<(Vec<JobRecord>, u64), StoreError> {
        let mut conditions = Vec::new();
        let mut values: Vec<String> = Vec::new();
        if !filter.statuses.is_empty() {
            let marks: Vec<String> = filter
                .statuses
                .iter()
                .map(|s| {
                    values.push(s.as_str().to_string());
                    format!("?{}", values.len())
                })
                .collect();
            conditions.push(format!("status IN ({})", marks.join(", ")));
        }
        if let Some(batch) = &filter.batch_id {
            values.push(batch.clone());
            conditions.push(format!("batch_id = ?{}", values.len()));
        }
        let condition = if conditions.is_empty() {
            String::new()
        } else {
            format!("WHERE {}", conditions.join(" AND "))
        };
        let connection = lock(&self.reader);
        let total: i64 = connection.query_row(
            &format!("SELECT COUNT(*) FROM jobs {condition}"),
            rusqlite::params_from_iter(values.iter()),
            |row| row.get(0),
        )?;
        let mut statement = connection.prepare(&format!(
            "SELECT {RECORD_COLUMNS} FROM jobs {condition} ORDER BY seq LIMIT {} OFFSET {}",
            filter.limit,
            filter.offset.min(i64::MAX as u64)
        ))?;
        let jobs = statement
            .query_map(rusqlite::params_from_iter(values.iter()), record)?
            .collect::<Result<Vec<_>, _>>()?;
        Ok((jobs, total as u64))
    }

    /// The scenario of a job as stored at submission (JSON).
    pub fn scenario(&self, id: &str) -> Result<Option<String>, StoreError> {
        let found = lock(&self.reader)
            .query_row("SELECT scenario FROM jobs WHERE id = ?1", [id], |row| {
                row.get(0)
            })
            .optional();
        self.watch(found.map_err(StoreError::from))
    }

    /// The result of a successful job (JSON).
    pub fn result(&self, id: &str) -> Result<Option<String>, StoreError> {
        let found = lock(&self.reader)
            .query_row("SELECT body FROM results WHERE job_id = ?1", [id], |row| {
                row.get(0)
            })
            .optional();
        self.watch(found.map_err(StoreError::from))
    }

    /// A part stored beside a result ([`Store::succeed_with_parts`]), when there is one: a
    /// result stored before parts existed, or a part its result does not have, is `None`.
    pub fn result_part(&self, id: &str, name: &str) -> Result<Option<String>, StoreError> {
        let found = lock(&self.reader)
            .query_row(
                "SELECT body FROM result_parts WHERE job_id = ?1 AND name = ?2",
                [id, name],
                |row| row.get(0),
            )
            .optional();
        self.watch(found.map_err(StoreError::from))
    }

    /// accepted → running; false when the job is no longer accepted (dismissed meanwhile).
    pub fn start(&self, id: &str) -> Result<bool, StoreError> {
        let now = now_ms();
        let id = id.to_string();
        let changed = self.writer.write(move |connection| {
            connection.execute(
                "UPDATE jobs SET status = 'running', started_ms = ?2, updated_ms = ?2,
                     progress = 0, attempts = attempts + 1, message = 'running'
                 WHERE id = ?1 AND status = 'accepted'",
                params![id, now],
            )
        });
        Ok(self.watch(changed.map_err(StoreError::from))? == 1)
    }

    /// Records the progress (0–100) of a running job.
    pub fn progress(&self, id: &str, progress: u8) -> Result<(), StoreError> {
        let (id, now) = (id.to_string(), now_ms());
        let written = self.writer.write(move |connection| {
            connection.execute(
                "UPDATE jobs SET progress = ?2, updated_ms = ?3
                 WHERE id = ?1 AND status = 'running'",
                params![id, progress.min(100), now],
            )
        });
        self.watch(written.map_err(StoreError::from)).map(drop)
    }

    /// running → successful, with its result, in one transaction. Nothing is stored when
    /// the job was dismissed meanwhile ([`Stored::Dismissed`]), or when the result is over the
    /// per-job limit, the quota's rest or the disk's free space ([`Stored::Refused`], the
    /// job is left running for the caller to fail).
    pub fn succeed(&self, id: &str, result: &str) -> Result<Stored, StoreError> {
        self.succeed_with_parts(id, result, &[])
    }

    /// [`Store::succeed`], with named parts of the result stored beside it (what a plot or the
    /// CSV reads, so that they need not read the whole result). The per-job limit applies to
    /// the result, the quota and the disk's room to the result and its parts.
    pub fn succeed_with_parts(
        &self,
        id: &str,
        result: &str,
        parts: &[(String, String)],
    ) -> Result<Stored, StoreError> {
        let stored_bytes = result.len() + parts.iter().map(|(_, body)| body.len()).sum::<usize>();
        let (limits, dir) = (self.limits, self.dir.clone());
        let (id, result, parts) = (id.to_string(), result.to_string(), parts.to_vec());
        // The quota is checked on the group's transaction, which holds the writes before it.
        let written = self.writer.write(move |connection| {
            if let Some(refused) = refusal(
                connection,
                limits,
                &dir,
                result.len() as u64,
                stored_bytes as u64,
            ) {
                return Ok(Err(refused));
            }
            store_result(connection, &id, &result, &parts).map(Ok)
        });
        let written = match written {
            Ok(Err(refused)) => return Ok(Stored::Refused(self.refused(refused))),
            Ok(Ok(stored)) => Ok(stored),
            Err(e) => Err(e),
        };
        self.after_result_write(stored_bytes, written.is_ok());
        self.watch(written.map_err(StoreError::from))
    }

    /// accepted or running → failed with `reason`.
    pub fn fail(&self, id: &str, reason: &str) -> Result<bool, StoreError> {
        let now = now_ms();
        let (id, reason) = (id.to_string(), reason.to_string());
        let changed = self.writer.write(move |connection| {
            connection.execute(
                "UPDATE jobs SET status = 'failed', finished_ms = ?3, updated_ms = ?3, message = ?2
                 WHERE id = ?1 AND status IN ('accepted', 'running')",
                params![id, reason, now],
            )
        });
        Ok(self.watch(changed.map_err(StoreError::from))? == 1)
    }

    /// accepted or running → dismissed. Returns the status the job had, or `None` when there is
    /// no such job; a finished job is left as it is (its status is returned).
    pub fn dismiss(&self, id: &str) -> Result<Option<Status>, StoreError> {
        let dismissed = self.dismiss_unwatched(id);
        self.watch(dismissed)
    }

    fn dismiss_unwatched(&self, id: &str) -> Result<Option<Status>, StoreError> {
        let now = now_ms();
        let id = id.to_string();
        let dismissed = self.writer.write(move |connection| {
            let before = job(connection, &id)?.map(|j| j.status);
            if matches!(before, Some(Status::Accepted | Status::Running)) {
                connection.execute(
                    "UPDATE jobs SET status = 'dismissed', finished_ms = ?2, updated_ms = ?2,
                         message = 'dismissed by the client'
                     WHERE id = ?1",
                    params![id, now],
                )?;
            }
            Ok(before)
        });
        Ok(dismissed?)
    }

    /// running → accepted, for a job interrupted by a graceful shutdown (not counted as an
    /// attempt).
    pub fn requeue(&self, id: &str) -> Result<(), StoreError> {
        let (id, now) = (id.to_string(), now_ms());
        let written = self.writer.write(move |connection| {
            connection.execute(
                "UPDATE jobs SET status = 'accepted', started_ms = NULL, progress = 0,
                     attempts = MAX(attempts - 1, 0), updated_ms = ?2,
                     message = 'queued again after a shutdown'
                 WHERE id = ?1 AND status = 'running'",
                params![id, now],
            )
        });
        self.watch(written.map_err(StoreError::from)).map(drop)
    }

    /// Deletes a job, its result and the idempotency keys that point at it, and gives the
    /// space back to the disk.
    pub fn delete(&self, id: &str) -> Result<bool, StoreError> {
        let id = id.to_string();
        let deleted = self.writer.write(move |connection| {
            connection.execute("DELETE FROM idempotency_keys WHERE job_id = ?1", [&id])?;
            let changed = connection.execute("DELETE FROM jobs WHERE id = ?1", [&id])?;
            Ok(changed == 1)
        });
        if deleted.is_ok() {
            self.after_delete();
        }
        self.watch(deleted.map_err(StoreError::from))
    }

    /// Start-up: the jobs left running by a process that died are run again from scratch
    /// (a run is deterministic), unless they have been started `max_attempts` times already, in
    /// which case they are marked failed with the reason. Returns every accepted job, oldest
    /// first, for the queue.
    pub fn recover(&self, max_attempts: u32) -> Result<Recovery, StoreError> {
        let recovered = self.recover_unwatched(max_attempts);
        self.watch(recovered)
    }

    fn recover_unwatched(&self, max_attempts: u32) -> Result<Recovery, StoreError> {
        let now = now_ms();
        let recovered = self.writer.write(move |connection| {
            let failed = connection.execute(
                "UPDATE jobs SET status = 'failed', finished_ms = ?1, updated_ms = ?1,
                     message = 'the server stopped while this job was running, ' || attempts ||
                         ' times; not tried again'
                 WHERE status = 'running' AND attempts >= ?2",
                params![now, max_attempts],
            )?;
            let restarted = connection.execute(
                "UPDATE jobs SET status = 'accepted', started_ms = NULL, progress = 0,
                     updated_ms = ?1,
                     message = 'queued again: the server stopped while this job was running'
                 WHERE status = 'running'",
                params![now],
            )?;
            let mut statement =
                connection.prepare("SELECT id FROM jobs WHERE status = 'accepted' ORDER BY seq")?;
            let queued = statement
                .query_map([], |row| row.get(0))?
                .collect::<Result<Vec<String>, _>>()?;
            Ok(Recovery {
                queued,
                restarted,
                failed,
            })
        });
        Ok(recovered?)
    }

    /// Deletes the jobs finished before `cutoff_ms` (with their results) and the idempotency
    /// keys created before it, and gives the space back to the disk. Returns the number of
    /// jobs deleted.
    pub fn purge_finished_before(&self, cutoff_ms: i64) -> Result<usize, StoreError> {
        let purged = self.writer.write(move |connection| {
            let deleted = connection.execute(
                "DELETE FROM jobs WHERE status IN ('successful', 'failed', 'dismissed')
                     AND finished_ms < ?1",
                [cutoff_ms],
            )?;
            connection.execute(
                "DELETE FROM idempotency_keys WHERE created_ms < ?1",
                [cutoff_ms],
            )?;
            Ok(deleted)
        });
        if matches!(purged, Ok(n) if n > 0) {
            self.after_delete();
        }
        self.watch(purged.map_err(StoreError::from))
    }
}

/// running → successful with its result and its parts (in the caller's savepoint).
fn store_result(
    connection: &Connection,
    id: &str,
    result: &str,
    parts: &[(String, String)],
) -> rusqlite::Result<Stored> {
    let now = now_ms();
    let changed = connection.execute(
        "UPDATE jobs SET status = 'successful', progress = 100, finished_ms = ?2,
             updated_ms = ?2, message = 'finished'
         WHERE id = ?1 AND status = 'running'",
        params![id, now],
    )?;
    if changed != 1 {
        return Ok(Stored::Dismissed);
    }
    connection.execute(
        "INSERT OR REPLACE INTO results (job_id, body) VALUES (?1, ?2)",
        params![id, result],
    )?;
    for (name, body) in parts {
        connection.execute(
            "INSERT OR REPLACE INTO result_parts (job_id, name, body) VALUES (?1, ?2, ?3)",
            params![id, name, body],
        )?;
    }
    Ok(Stored::Stored)
}

fn job(connection: &Connection, id: &str) -> rusqlite::Result<Option<JobRecord>> {
    connection
        .query_row(
            &format!("SELECT {RECORD_COLUMNS} FROM jobs WHERE id = ?1"),
            [id],
            record,
        )
        .optional()
}

fn key_target(connection: &Connection, key: IdempotencyKey<'_>) -> rusqlite::Result<KeyTarget> {
    let stored: Option<(String, Option<String>, Option<String>)> = connection
        .query_row(
            "SELECT fingerprint, job_id, batch_id FROM idempotency_keys WHERE key = ?1",
            [key.key],
            |row| Ok((row.get(0)?, row.get(1)?, row.get(2)?)),
        )
        .optional()?;
    let Some((fingerprint, job_id, batch_id)) = stored else {
        return Ok(KeyTarget::Free);
    };
    if fingerprint != key.fingerprint {
        return Ok(KeyTarget::Conflict);
    }
    let jobs = match (job_id, batch_id) {
        (Some(id), _) => job(connection, &id)?.into_iter().collect(),
        (None, Some(batch)) => {
            let mut statement = connection.prepare(&format!(
                "SELECT {RECORD_COLUMNS} FROM jobs WHERE batch_id = ?1 ORDER BY seq"
            ))?;
            let jobs = statement
                .query_map([batch], record)?
                .collect::<Result<Vec<_>, _>>()?;
            jobs
        }
        (None, None) => Vec::new(),
    };
    Ok(if jobs.is_empty() {
        KeyTarget::Free
    } else {
        KeyTarget::Replay(jobs)
    })
}
