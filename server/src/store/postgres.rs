//! The PostgreSQL job store: one queue shared by any number of servers and workers on any
//! hosts (`--database postgres://…`).
//!
//! A worker takes the oldest accepted job with `FOR UPDATE SKIP LOCKED` and, in the same
//! transaction, marks it running with its worker id, a fresh lease id and a lease deadline on
//! the database's clock (so that the hosts' clocks need not agree). It renews the lease with
//! every progress write; a job whose lease has passed goes back to accepted
//! ([`PgStore::reap_expired`]), or fails once it has been interrupted `MAX_RUN_ATTEMPTS` times.
//! Every write a worker makes to a running job names its lease id, so a worker that lost its
//! lease (it was stopped, cut off, or the job was dismissed) changes nothing: its late result
//! is discarded. A new job is announced with `NOTIFY` (see [`JOBS_CHANNEL`]).
//!
//! The schema is versioned ([`super::migrations`]): a start applies the missing migrations
//! under an advisory lock, and a binary refuses a database whose schema is newer than it knows.
//!
//! Connections come from a small pool of blocking clients (the `postgres` crate): every store
//! call already runs off the async runtime (`spawn_blocking` or a worker thread), as the
//! SQLite store's do. A connection that broke is dropped and a new one made on the next call,
//! so the store reconnects by itself after the database restarts; while it cannot connect,
//! the store is in trouble (503 with `Retry-After`, `/healthz` degraded).

use super::migrations::migrate;
use super::space::{Condition, StoreLimits, StoreUsage, Stored};
use super::{now_ms, IdempotencyKey, JobRecord, KeyTarget, ListFilter, NewJob, Status, StoreError};
use postgres::types::ToSql;
use postgres::{Client, Config, NoTls, Row, Statement, Transaction};
use std::collections::HashMap;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// The channel a new (or handed back) job is announced on.
pub const JOBS_CHANNEL: &str = "agrivib_jobs";
/// The lease of a running job unless told otherwise, s: a worker that has not reported for this
/// long has lost its job to another.
pub const DEFAULT_LEASE_S: u64 = 30;
/// How long a connection attempt may take.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
/// Idle connections kept in the pool, at most.
const MAX_IDLE_CONNECTIONS: usize = 16;
/// The database's clock, ms since the Unix epoch (leases are on it).
const DB_NOW_MS: &str = "(extract(epoch from clock_timestamp()) * 1000)::bigint";

/// The bytes the quota counts, kept by the tables' triggers ([`super::migrations`]).
const USED_BYTES: &str = "SELECT COALESCE(SUM(bytes), 0)::bigint AS bytes FROM stored_bytes";
/// Megabytes, in messages.
const MB: f64 = 1e6;

const RECORD_COLUMNS: &str =
    "id, batch_id, process_id, status, message, progress, created_ms, started_ms, finished_ms, updated_ms";

fn record(row: &Row) -> JobRecord {
    let status: String = row.get(3);
    JobRecord {
        id: row.get(0),
        batch_id: row.get(1),
        process_id: row.get(2),
        // The column is only ever written from `Status::as_str`.
        status: Status::parse(&status).unwrap_or(Status::Failed),
        message: row.get(4),
        progress: row.get::<_, i32>(5).clamp(0, 100) as u8,
        created_ms: row.get(6),
        started_ms: row.get(7),
        finished_ms: row.get(8),
        updated_ms: row.get(9),
    }
}

/// Whether a PostgreSQL error is the connection's or the server's state (it went away, is
/// starting or stopping, is out of resources) rather than a statement's fault: a 503.
pub fn is_connection_error(e: &postgres::Error) -> bool {
    if e.is_closed() {
        return true;
    }
    match e.code() {
        // No SQL state: an I/O or protocol failure on the way.
        None => true,
        // 08 connection exception, 53 insufficient resources, 57 operator intervention
        // (admin shutdown, cannot connect now).
        Some(state) => ["08", "53", "57"]
            .iter()
            .any(|class| state.code().starts_with(class)),
    }
}

/// A job a worker took: its id, its lease and its scenario as stored (JSON).
#[derive(Debug, Clone)]
pub struct PgClaim {
    pub id: String,
    pub lease_id: String,
    pub scenario: String,
}

/// What [`PgStore::reap_expired`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Reaped {
    /// Jobs whose lease passed, back to accepted.
    pub requeued: u64,
    /// Jobs whose lease passed once too often, failed.
    pub failed: u64,
}

/// The PostgreSQL store: its connection settings, a pool of idle connections, and its health.
pub struct PgStore {
    config: Config,
    /// The URL without its password, for messages.
    shown: String,
    idle: Mutex<Vec<Connection>>,
    limits: StoreLimits,
    /// A running job's lease.
    lease: Duration,
    /// Why the database cannot be used now (the last connection failure), if it cannot.
    trouble: Mutex<Option<String>>,
    /// Why the quota is used up, as this process last found it (new jobs get 507).
    full: Mutex<Option<String>>,
}

fn hold<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A connection and the statements prepared on it. The frequent statements (a claim, a
/// progress write, a result, a status read) are parsed and planned once per connection, so
/// that each use is one round trip to the database instead of two (prepare, then execute).
struct Connection {
    client: Client,
    prepared: HashMap<String, Statement>,
}

impl std::ops::Deref for Connection {
    type Target = Client;
    fn deref(&self) -> &Client {
        &self.client
    }
}

impl std::ops::DerefMut for Connection {
    fn deref_mut(&mut self) -> &mut Client {
        &mut self.client
    }
}

impl Connection {
    fn new(client: Client) -> Connection {
        Connection {
            client,
            prepared: HashMap::new(),
        }
    }

    /// `sql` prepared on this connection (once).
    fn statement(&mut self, sql: &str) -> Result<Statement, postgres::Error> {
        if let Some(statement) = self.prepared.get(sql) {
            return Ok(statement.clone());
        }
        let statement = self.client.prepare(sql)?;
        self.prepared.insert(sql.to_string(), statement.clone());
        Ok(statement)
    }

    /// Runs the prepared `sql`; the rows it changed.
    fn run(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> Result<u64, postgres::Error> {
        let statement = self.statement(sql)?;
        self.client.execute(&statement, params)
    }

    /// The one row, if any, of the prepared `sql`.
    fn row(
        &mut self,
        sql: &str,
        params: &[&(dyn ToSql + Sync)],
    ) -> Result<Option<Row>, postgres::Error> {
        let statement = self.statement(sql)?;
        self.client.query_opt(&statement, params)
    }

    /// The rows of the prepared `sql`.
    fn rows(
        &mut self,
        sql: &str,
        params: &[&(dyn ToSql + Sync)],
    ) -> Result<Vec<Row>, postgres::Error> {
        let statement = self.statement(sql)?;
        self.client.query(&statement, params)
    }
}

/// A connection taken from the pool; back into it on drop unless it broke.
struct Pooled<'a> {
    store: &'a PgStore,
    connection: Option<Connection>,
}

impl std::ops::Deref for Pooled<'_> {
    type Target = Connection;
    fn deref(&self) -> &Connection {
        self.connection.as_ref().expect("a pooled connection")
    }
}

impl std::ops::DerefMut for Pooled<'_> {
    fn deref_mut(&mut self) -> &mut Connection {
        self.connection.as_mut().expect("a pooled connection")
    }
}

impl Drop for Pooled<'_> {
    fn drop(&mut self) {
        if let Some(connection) = self.connection.take() {
            let mut idle = hold(&self.store.idle);
            if !connection.client.is_closed() && idle.len() < MAX_IDLE_CONNECTIONS {
                idle.push(connection);
            }
        }
    }
}

/// `postgres://user:secret@host/db` shown as `postgres://user@host/db`.
fn without_password(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let credentials = &url[scheme + 3..at];
            let user = credentials.split(':').next().unwrap_or_default();
            format!("{}{user}{}", &url[..scheme + 3], &url[at..])
        }
        _ => url.to_string(),
    }
}

impl PgStore {
    /// Connects to the database at `url`, applies the missing migrations and checks the
    /// schema version. `lease` is how long a running job stays with a worker that does not
    /// report.
    pub fn connect(url: &str, limits: StoreLimits, lease: Duration) -> Result<PgStore, StoreError> {
        let shown = without_password(url);
        let mut config: Config = url.parse().map_err(|e| {
            StoreError::Schema(format!("--database {shown}: not a PostgreSQL URL: {e}"))
        })?;
        config.connect_timeout(CONNECT_TIMEOUT);
        config.application_name("agrivib");
        let store = PgStore {
            config,
            shown,
            idle: Mutex::new(Vec::new()),
            limits,
            lease,
            trouble: Mutex::new(None),
            full: Mutex::new(None),
        };
        let mut client = store.dedicated_connection().map_err(|e| {
            StoreError::Schema(format!(
                "PostgreSQL: cannot connect to {}: {e}",
                store.shown
            ))
        })?;
        migrate(&mut client)?;
        hold(&store.idle).push(Connection::new(client));
        Ok(store)
    }

    /// The database, as given but without its password.
    pub fn url(&self) -> &str {
        &self.shown
    }

    pub fn limits(&self) -> StoreLimits {
        self.limits
    }

    pub fn lease(&self) -> Duration {
        self.lease
    }

    /// A new connection, not from the pool (the `LISTEN` of a worker keeps its own).
    pub fn dedicated_connection(&self) -> Result<Client, postgres::Error> {
        self.config.connect(NoTls)
    }

    fn connection(&self) -> Result<Pooled<'_>, StoreError> {
        let pooled = hold(&self.idle).pop();
        let connection = match pooled {
            Some(connection) if !connection.client.is_closed() => connection,
            _ => Connection::new(self.config.connect(NoTls)?),
        };
        Ok(Pooled {
            store: self,
            connection: Some(connection),
        })
    }

    /// Passes `result` on, noting the database's trouble (or its end).
    fn watch<T>(&self, result: Result<T, StoreError>) -> Result<T, StoreError> {
        let mut trouble = hold(&self.trouble);
        match &result {
            Err(StoreError::Postgres(e)) if is_connection_error(e) => {
                if trouble.is_none() {
                    crate::note!("agrivib: store degraded: {}: {e}", self.shown);
                    // Every idle connection went with the database.
                    hold(&self.idle).clear();
                }
                *trouble = Some(format!("the database {} cannot be used: {e}", self.shown));
            }
            Ok(_) if trouble.is_some() => {
                *trouble = None;
                crate::note!("agrivib: the database {} answers again", self.shown);
            }
            _ => {}
        }
        result
    }

    /// Runs `work` on a pooled connection, watched.
    fn with<T>(
        &self,
        work: impl FnOnce(&mut Connection) -> Result<T, postgres::Error>,
    ) -> Result<T, StoreError> {
        let done = self
            .connection()
            .and_then(|mut connection| work(&mut connection).map_err(StoreError::from));
        self.watch(done)
    }

    /// Why the store cannot take work now, if it cannot.
    pub fn condition(&self) -> Option<Condition> {
        if let Some(reason) = hold(&self.trouble).clone() {
            return Some(Condition::Trouble(reason));
        }
        hold(&self.full).clone().map(Condition::Full)
    }

    /// Refuses new jobs while the tables hold the quota or more (whichever process stored
    /// the results that filled it).
    fn check_quota(&self) -> Result<(), StoreError> {
        let (used, refused) = self.quota_state()?;
        self.note_quota(used, refused)
    }

    /// The bytes of the stored documents (scenarios, results and their parts): what the quota
    /// counts. Not the tables' size, which PostgreSQL does not shrink at a delete (the space is
    /// reused by later rows), so that a delete frees quota at once, as on SQLite. Kept as a
    /// running total by the tables' triggers ([`super::migrations`]), so reading it costs the
    /// same however many jobs the store holds.
    /// And why the store is full since a result was refused for the quota, if it is.
    fn quota_state(&self) -> Result<(u64, Option<String>), StoreError> {
        self.with(|client| {
            let row = client.row(
                &format!("SELECT ({USED_BYTES}), (SELECT reason FROM store_full)"),
                &[],
            )?;
            Ok(row.map_or((0, None), |row| {
                (row.get::<_, i64>(0).max(0) as u64, row.get(1))
            }))
        })
    }

    /// Notes whether the store is full: `used` bytes fill the quota, or a result was refused
    /// for it (`refused`, until a job is deleted). New jobs are refused while it is.
    fn note_quota(&self, used: u64, refused: Option<String>) -> Result<(), StoreError> {
        if let Some(reason) = refused {
            *hold(&self.full) = Some(reason.clone());
            return Err(StoreError::Full(reason));
        }
        if used < self.limits.max_store_bytes {
            *hold(&self.full) = None;
            return Ok(());
        }
        let reason = self.full_reason(used);
        *hold(&self.full) = Some(reason.clone());
        Err(StoreError::Full(reason))
    }

    pub fn key_target(&self, key: IdempotencyKey<'_>) -> Result<KeyTarget, StoreError> {
        self.with(|client| {
            let mut tx = client.transaction()?;
            key_target(&mut tx, key)
        })
    }

    /// Inserts the jobs as accepted with the idempotency key, in one transaction, and
    /// announces them to the workers.
    pub fn insert_jobs(
        &self,
        jobs: &[NewJob],
        batch_id: Option<&str>,
        key: Option<IdempotencyKey<'_>>,
    ) -> Result<KeyTarget, StoreError> {
        let now = now_ms();
        let Some(key) = key else {
            return self.insert_unkeyed(jobs, batch_id, now);
        };
        // A replay is answered whatever the quota; new jobs only when it has room.
        let target = self.key_target(key)?;
        if target != KeyTarget::Free {
            return Ok(target);
        }
        self.check_quota()?;
        let key = Some(key);
        self.with(|client| {
            let mut tx = client.transaction()?;
            if let Some(key) = key {
                // Two servers taking the same key at once: the second waits, then replays.
                tx.execute("SELECT pg_advisory_xact_lock(hashtext($1))", &[&key.key])?;
                let target = key_target(&mut tx, key)?;
                if target != KeyTarget::Free {
                    return Ok(target);
                }
                tx.execute("DELETE FROM idempotency_keys WHERE key = $1", &[&key.key])?;
                let job_id = super::key_job_id(jobs, batch_id);
                tx.execute(
                    "INSERT INTO idempotency_keys (key, fingerprint, job_id, batch_id, created_ms)
                     VALUES ($1, $2, $3, $4, $5)",
                    &[&key.key, &key.fingerprint, &job_id, &batch_id, &now],
                )?;
            }
            let insert = tx.prepare(
                "INSERT INTO jobs (id, batch_id, process_id, scenario, status, message,
                     created_ms, updated_ms)
                 VALUES ($1, $2, $3, $4, 'accepted', 'queued', $5, $5)",
            )?;
            for job in jobs {
                tx.execute(
                    &insert,
                    &[&job.id, &batch_id, &job.process_id, &job.scenario, &now],
                )?;
            }
            tx.execute(&format!("NOTIFY {JOBS_CHANNEL}"), &[])?;
            tx.commit()?;
            Ok(KeyTarget::Free)
        })
    }

    /// Inserts jobs without an idempotency key: one statement (one round trip) that checks the
    /// quota, inserts them in order and announces them.
    fn insert_unkeyed(
        &self,
        jobs: &[NewJob],
        batch_id: Option<&str>,
        now: i64,
    ) -> Result<KeyTarget, StoreError> {
        let ids: Vec<&str> = jobs.iter().map(|j| j.id.as_str()).collect();
        let processes: Vec<&str> = jobs.iter().map(|j| j.process_id.as_str()).collect();
        let scenarios: Vec<&str> = jobs.iter().map(|j| j.scenario.as_str()).collect();
        let max_bytes = self.limits.max_store_bytes.min(i64::MAX as u64) as i64;
        let (inserted, used, refused) = self.with(|client| {
            let row = client.row(
                &format!(
                    "WITH used AS ({USED_BYTES}),
                     added AS (
                         INSERT INTO jobs (id, batch_id, process_id, scenario, status, message,
                             created_ms, updated_ms)
                         SELECT job.id, $4::text, job.process, job.scenario, 'accepted',
                             'queued', $5::bigint, $5::bigint
                         FROM unnest($1::text[], $2::text[], $3::text[]) WITH ORDINALITY
                             AS job (id, process, scenario, n)
                         WHERE (SELECT bytes FROM used) < $6::bigint
                             AND NOT EXISTS (SELECT 1 FROM store_full)
                         ORDER BY job.n
                         RETURNING 1),
                     announced AS (
                         SELECT pg_notify('{JOBS_CHANNEL}', '')
                         WHERE EXISTS (SELECT 1 FROM added))
                     SELECT (SELECT COUNT(*) FROM added), (SELECT bytes FROM used),
                         (SELECT COUNT(*) FROM announced), (SELECT reason FROM store_full)"
                ),
                &[&ids, &processes, &scenarios, &batch_id, &now, &max_bytes],
            )?;
            Ok(row.map_or((0, 0, None), |row| {
                (row.get::<_, i64>(0), row.get::<_, i64>(1), row.get(3))
            }))
        })?;
        self.note_quota(used.max(0) as u64, refused)?;
        if inserted as usize != jobs.len() {
            // The quota had room when the statement began, so every job went in: anything else
            // is not a state this store can be in.
            return Err(StoreError::Schema(format!(
                "PostgreSQL: {inserted} of {} jobs were inserted",
                jobs.len()
            )));
        }
        Ok(KeyTarget::Free)
    }

    pub fn job(&self, id: &str) -> Result<Option<JobRecord>, StoreError> {
        self.with(|client| {
            let row = client.row(
                &format!("SELECT {RECORD_COLUMNS} FROM jobs WHERE id = $1"),
                &[&id],
            )?;
            Ok(row.as_ref().map(record))
        })
    }

    /// The jobs matching `filter`, oldest first, and how many match in all.
    pub fn list(&self, filter: &ListFilter) -> Result<(Vec<JobRecord>, u64), StoreError> {
        let statuses: Vec<String> = filter
            .statuses
            .iter()
            .map(|s| s.as_str().to_string())
            .collect();
        let any_status = statuses.is_empty();
        let limit = i64::from(filter.limit);
        let offset = filter.offset.min(i64::MAX as u64) as i64;
        self.with(|client| {
            let condition = "($1 OR status = ANY($2)) AND ($3::text IS NULL OR batch_id = $3)";
            let total: i64 = client
                .query_one(
                    &format!("SELECT COUNT(*) FROM jobs WHERE {condition}"),
                    &[&any_status, &statuses, &filter.batch_id],
                )?
                .get(0);
            let rows = client.query(
                &format!(
                    "SELECT {RECORD_COLUMNS} FROM jobs WHERE {condition}
                     ORDER BY seq LIMIT $4 OFFSET $5"
                ),
                &[&any_status, &statuses, &filter.batch_id, &limit, &offset],
            )?;
            Ok((rows.iter().map(record).collect(), total as u64))
        })
    }

    fn one_text(&self, sql: &str, args: &[&str]) -> Result<Option<String>, StoreError> {
        self.with(|client| {
            let params: Vec<&(dyn ToSql + Sync)> =
                args.iter().map(|a| a as &(dyn ToSql + Sync)).collect();
            Ok(client.row(sql, &params)?.map(|row| row.get(0)))
        })
    }

    pub fn scenario(&self, id: &str) -> Result<Option<String>, StoreError> {
        self.one_text("SELECT scenario FROM jobs WHERE id = $1", &[id])
    }

    pub fn result(&self, id: &str) -> Result<Option<String>, StoreError> {
        self.one_text("SELECT body FROM results WHERE job_id = $1", &[id])
    }

    pub fn result_part(&self, id: &str, name: &str) -> Result<Option<String>, StoreError> {
        self.one_text(
            "SELECT body FROM result_parts WHERE job_id = $1 AND name = $2",
            &[id, name],
        )
    }

    /// Accepted jobs in the whole cluster (the bounded queue counts them).
    pub fn waiting(&self) -> Result<u64, StoreError> {
        self.with(|client| {
            let n: i64 = client
                .rows("SELECT COUNT(*) FROM jobs WHERE status = 'accepted'", &[])?
                .first()
                .map_or(0, |row| row.get(0));
            Ok(n as u64)
        })
    }

    /// Takes the oldest accepted job for `worker`: running, with a fresh lease, in one
    /// transaction; `None` when no job is waiting (or every waiting one is being taken).
    pub fn claim(&self, worker: &str) -> Result<Option<PgClaim>, StoreError> {
        let lease_id = crate::store::backend::new_lease_id();
        let lease_ms = self.lease.as_millis() as i64;
        let now = now_ms();
        self.with(|client| {
            let row = client.row(
                &format!(
                    "UPDATE jobs SET status = 'running', started_ms = $4, updated_ms = $4,
                         progress = 0, attempts = attempts + 1, message = 'running',
                         worker_id = $1, lease_id = $2, lease_until_ms = {DB_NOW_MS} + $3
                     WHERE seq = (SELECT seq FROM jobs WHERE status = 'accepted'
                                  ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED)
                     RETURNING id, scenario"
                ),
                &[&worker, &lease_id, &lease_ms, &now],
            )?;
            Ok(row.map(|row| PgClaim {
                id: row.get(0),
                lease_id: lease_id.clone(),
                scenario: row.get(1),
            }))
        })
    }

    /// accepted → running without a lease (a job nobody else runs).
    pub fn start(&self, id: &str) -> Result<bool, StoreError> {
        let now = now_ms();
        self.with(|client| {
            let changed = client.execute(
                "UPDATE jobs SET status = 'running', started_ms = $2, updated_ms = $2,
                     progress = 0, attempts = attempts + 1, message = 'running'
                 WHERE id = $1 AND status = 'accepted'",
                &[&id, &now],
            )?;
            Ok(changed == 1)
        })
    }

    /// Writes a running job's progress and renews its lease; false when the job is no longer
    /// running under `lease` (dismissed, failed, or taken by another worker).
    pub fn heartbeat(
        &self,
        id: &str,
        lease: Option<&str>,
        progress: u8,
    ) -> Result<bool, StoreError> {
        let lease_ms = self.lease.as_millis() as i64;
        let progress = i32::from(progress.min(100));
        let now = now_ms();
        self.with(|client| {
            // Not waiting for the commit to reach the disk (`synchronous_commit` off for this
            // one transaction, set in the statement itself so that the write stays one round
            // trip): a progress write lost in a crash of the database costs a lease that ends
            // early (the job runs again, to the same result), and the state changes that matter
            // (accepted, the claim, the result, a failure) are all committed durably.
            let changed = client.run(
                &format!(
                    "WITH relaxed AS (SELECT set_config('synchronous_commit', 'off', true))
                     UPDATE jobs SET progress = GREATEST(progress, $3), updated_ms = $4,
                         lease_until_ms = {DB_NOW_MS} + $5
                     FROM relaxed
                     WHERE id = $1 AND status = 'running' AND ($2::text IS NULL OR lease_id = $2)"
                ),
                &[&id, &lease, &progress, &now, &lease_ms],
            )?;
            Ok(changed == 1)
        })
    }

    /// running (under `lease`) → successful with its result and parts, in one statement (one
    /// round trip): the job's row, its result and its parts are written together only if the
    /// job is still running under `lease` and the quota has room for them. [`Stored::Dismissed`]
    /// when the job is no longer running under that lease: nothing is stored. A result over
    /// the per-job limit or the quota is refused.
    pub fn succeed(
        &self,
        id: &str,
        lease: Option<&str>,
        result: &str,
        parts: &[(String, String)],
    ) -> Result<Stored, StoreError> {
        let limits = self.limits;
        if result.len() as u64 > limits.max_result_bytes {
            return Ok(Stored::Refused(format!(
                "the result is {:.1} MB, over the per-job limit of {:.1} MB (--max-result-mb); ask \
                 for less (a shorter duration, a lower time_series rate, fewer outputs)",
                result.len() as f64 / MB,
                limits.max_result_bytes as f64 / MB
            )));
        }
        let stored_bytes = result.len() + parts.iter().map(|(_, b)| b.len()).sum::<usize>();
        let stored_bytes = stored_bytes as i64;
        let max_bytes = limits.max_store_bytes.min(i64::MAX as u64) as i64;
        let names: Vec<&str> = parts.iter().map(|(name, _)| name.as_str()).collect();
        let bodies: Vec<&str> = parts.iter().map(|(_, body)| body.as_str()).collect();
        let now = now_ms();
        let (changed, used) = self.with(|client| {
            let row = client.row(
                &format!(
                    "WITH used AS ({USED_BYTES}),
                     done AS (
                         UPDATE jobs SET status = 'successful', progress = 100,
                             finished_ms = $3, updated_ms = $3, message = 'finished',
                             lease_until_ms = NULL
                         WHERE id = $1 AND status = 'running'
                             AND ($2::text IS NULL OR lease_id = $2)
                             AND (SELECT bytes FROM used) + $7::bigint <= $8::bigint
                         RETURNING id),
                     result AS (
                         INSERT INTO results (job_id, body) SELECT id, $4::text FROM done
                         ON CONFLICT (job_id) DO UPDATE SET body = EXCLUDED.body),
                     parts AS (
                         INSERT INTO result_parts (job_id, name, body)
                         SELECT done.id, part.name, part.body
                         FROM done, unnest($5::text[], $6::text[]) AS part (name, body)
                         ON CONFLICT (job_id, name) DO UPDATE SET body = EXCLUDED.body)
                     SELECT (SELECT COUNT(*) FROM done), (SELECT bytes FROM used)"
                ),
                &[
                    &id,
                    &lease,
                    &now,
                    &result,
                    &names,
                    &bodies,
                    &stored_bytes,
                    &max_bytes,
                ],
            )?;
            Ok(row.map_or((0, 0), |row| (row.get::<_, i64>(0), row.get::<_, i64>(1))))
        })?;
        if changed == 1 {
            return Ok(Stored::Stored);
        }
        let used = used.max(0) as u64;
        if used.saturating_add(stored_bytes as u64) <= limits.max_store_bytes {
            return Ok(Stored::Dismissed);
        }
        let reason = format!(
            "the store is full: it holds {:.1} MB of its {:.1} MB quota (--max-store-mb) and \
             this result takes {:.1} MB; delete finished jobs (DELETE /v1/jobs/{{id}}) or \
             raise --max-store-mb",
            used as f64 / MB,
            limits.max_store_bytes as f64 / MB,
            stored_bytes as f64 / MB
        );
        // Full for every server until a job is deleted (as on SQLite), not only here.
        self.with(|client| {
            client.run(
                "INSERT INTO store_full (reason) VALUES ($1)
                 ON CONFLICT (only_row) DO UPDATE SET reason = EXCLUDED.reason",
                &[&reason],
            )
        })?;
        *hold(&self.full) = Some(reason.clone());
        Ok(Stored::Refused(reason))
    }

    /// Why new jobs are refused when the store holds `used` bytes.
    fn full_reason(&self, used: u64) -> String {
        format!(
            "the store is full: it holds {:.1} MB of its {:.1} MB quota (--max-store-mb); delete \
             finished jobs (DELETE /v1/jobs/{{id}}) or raise --max-store-mb",
            used as f64 / MB,
            self.limits.max_store_bytes as f64 / MB
        )
    }

    /// The store's sizes: the documents' bytes (the quota counts them) and the tables' size
    /// on the database's disk (which this process cannot see the free space of).
    pub fn usage(&self) -> Result<StoreUsage, StoreError> {
        let (used, refused) = self.quota_state()?;
        // `/healthz` reads the condition next: as the database has it, whichever process
        // filled the store.
        self.note_quota(used, refused).ok();
        let on_disk = self.with(|client| {
            let bytes: i64 = client
                .query_one(
                    "SELECT (pg_total_relation_size('jobs') + pg_total_relation_size('results')
                         + pg_total_relation_size('result_parts')
                         + pg_total_relation_size('idempotency_keys'))::bigint",
                    &[],
                )?
                .get(0);
            Ok(bytes.max(0) as u64)
        })?;
        Ok(StoreUsage {
            used_bytes: used,
            max_bytes: self.limits.max_store_bytes,
            file_bytes: on_disk,
            free_disk_bytes: None,
        })
    }

    /// accepted, or running (under `lease`), → failed with `reason`.
    pub fn fail(&self, id: &str, lease: Option<&str>, reason: &str) -> Result<bool, StoreError> {
        let now = now_ms();
        self.with(|client| {
            let changed = client.run(
                "UPDATE jobs SET status = 'failed', finished_ms = $3, updated_ms = $3,
                     message = $4, lease_until_ms = NULL
                 WHERE id = $1 AND (status = 'accepted'
                     OR (status = 'running' AND ($2::text IS NULL OR lease_id = $2)))",
                &[&id, &lease, &now, &reason],
            )?;
            Ok(changed == 1)
        })
    }

    /// accepted or running → dismissed; the status it had (`None`: no such job).
    pub fn dismiss(&self, id: &str) -> Result<Option<Status>, StoreError> {
        let now = now_ms();
        self.with(|client| {
            let mut tx = client.transaction()?;
            let before: Option<String> = tx
                .query_opt("SELECT status FROM jobs WHERE id = $1 FOR UPDATE", &[&id])?
                .map(|row| row.get(0));
            let before = before.map(|s| Status::parse(&s).unwrap_or(Status::Failed));
            if matches!(before, Some(Status::Accepted | Status::Running)) {
                tx.execute(
                    "UPDATE jobs SET status = 'dismissed', finished_ms = $2, updated_ms = $2,
                         message = 'dismissed by the client', lease_until_ms = NULL
                     WHERE id = $1",
                    &[&id, &now],
                )?;
            }
            tx.commit()?;
            Ok(before)
        })
    }

    /// running (under `lease`) → accepted, for a job handed back by a stopping worker (not
    /// counted as an attempt); announced to the other workers.
    pub fn release(&self, id: &str, lease: Option<&str>) -> Result<(), StoreError> {
        let now = now_ms();
        self.with(|client| {
            let mut tx = client.transaction()?;
            tx.execute(
                "UPDATE jobs SET status = 'accepted', started_ms = NULL, progress = 0,
                     attempts = GREATEST(attempts - 1, 0), updated_ms = $3,
                     message = 'queued again after a shutdown',
                     worker_id = NULL, lease_id = NULL, lease_until_ms = NULL
                 WHERE id = $1 AND status = 'running' AND ($2::text IS NULL OR lease_id = $2)",
                &[&id, &lease, &now],
            )?;
            tx.execute(&format!("NOTIFY {JOBS_CHANNEL}"), &[])?;
            tx.commit()
        })
    }

    /// Deletes a job, its result and the keys that point at it.
    pub fn delete(&self, id: &str) -> Result<bool, StoreError> {
        self.with(|client| {
            let mut tx = client.transaction()?;
            tx.execute("DELETE FROM idempotency_keys WHERE job_id = $1", &[&id])?;
            let changed = tx.execute("DELETE FROM jobs WHERE id = $1", &[&id])?;
            tx.commit()?;
            *hold(&self.full) = None;
            Ok(changed == 1)
        })
    }

    /// Running jobs whose lease has passed: back to accepted (announced), or failed with the
    /// reason once they have been started `max_attempts` times.
    pub fn reap_expired(&self, max_attempts: u32) -> Result<Reaped, StoreError> {
        let now = now_ms();
        let max_attempts = max_attempts as i32;
        self.with(|client| {
            let mut tx = client.transaction()?;
            let failed = tx.execute(
                &format!(
                    "UPDATE jobs SET status = 'failed', finished_ms = $1, updated_ms = $1,
                         message = 'its worker stopped reporting while this job was running, ' ||
                             attempts || ' times (lease expired); not tried again',
                         lease_until_ms = NULL
                     WHERE status = 'running' AND lease_until_ms < {DB_NOW_MS}
                         AND attempts >= $2"
                ),
                &[&now, &max_attempts],
            )?;
            let requeued = tx.execute(
                &format!(
                    "UPDATE jobs SET status = 'accepted', started_ms = NULL, progress = 0,
                         updated_ms = $1, worker_id = NULL, lease_id = NULL,
                         lease_until_ms = NULL,
                         message = 'queued again: its worker stopped reporting (lease expired)'
                     WHERE status = 'running' AND lease_until_ms < {DB_NOW_MS}"
                ),
                &[&now],
            )?;
            if requeued > 0 {
                tx.execute(&format!("NOTIFY {JOBS_CHANNEL}"), &[])?;
            }
            tx.commit()?;
            Ok(Reaped { requeued, failed })
        })
    }

    /// Deletes the jobs finished before `cutoff_ms` and the keys made before it.
    pub fn purge_finished_before(&self, cutoff_ms: i64) -> Result<usize, StoreError> {
        self.with(|client| {
            let mut tx = client.transaction()?;
            let deleted = tx.execute(
                "DELETE FROM jobs WHERE status IN ('successful', 'failed', 'dismissed')
                     AND finished_ms < $1",
                &[&cutoff_ms],
            )?;
            tx.execute(
                "DELETE FROM idempotency_keys WHERE created_ms < $1",
                &[&cutoff_ms],
            )?;
            tx.commit()?;
            if deleted > 0 {
                *hold(&self.full) = None;
            }
            Ok(deleted as usize)
        })
    }

    /// Periodic: a store in trouble tries the database again.
    pub fn probe(&self) {
        if hold(&self.trouble).is_some() {
            self.with(|client| client.simple_query("SELECT 1").map(drop))
                .ok();
        }
    }
}

fn key_target(
    tx: &mut Transaction<'_>,
    key: IdempotencyKey<'_>,
) -> Result<KeyTarget, postgres::Error> {
    let Some(row) = tx.query_opt(
        "SELECT fingerprint, job_id, batch_id FROM idempotency_keys WHERE key = $1",
        &[&key.key],
    )?
    else {
        return Ok(KeyTarget::Free);
    };
    let (fingerprint, job_id, batch_id): (String, Option<String>, Option<String>) =
        (row.get(0), row.get(1), row.get(2));
    if fingerprint != key.fingerprint {
        return Ok(KeyTarget::Conflict);
    }
    let rows = match (job_id, batch_id) {
        (Some(id), _) => tx.query(
            &format!("SELECT {RECORD_COLUMNS} FROM jobs WHERE id = $1"),
            &[&id],
        )?,
        (None, Some(batch)) => tx.query(
            &format!("SELECT {RECORD_COLUMNS} FROM jobs WHERE batch_id = $1 ORDER BY seq"),
            &[&batch],
        )?,
        (None, None) => Vec::new(),
    };
    Ok(if rows.is_empty() {
        KeyTarget::Free
    } else {
        KeyTarget::Replay(rows.iter().map(record).collect())
    })
}
