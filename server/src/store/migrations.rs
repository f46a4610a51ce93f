//! The PostgreSQL store's schema: versioned migrations, applied at start, and the check that
//! refuses a database migrated by a newer binary.

use super::{now_ms, StoreError};
use postgres::Client;

/// The key of the advisory lock that migrations are applied under.
const MIGRATION_LOCK: i64 = 0x0061_6772_6976_6962; // "agrivib"

/// The schema, one migration per version, applied in order; never edit one that was released,
/// add the next.
pub const MIGRATIONS: &[(i32, &str)] = &[(
    1,
    "CREATE TABLE jobs (
        seq            BIGSERIAL PRIMARY KEY,
        id             TEXT NOT NULL UNIQUE,
        batch_id       TEXT,
        process_id     TEXT NOT NULL,
        scenario       TEXT NOT NULL,
        status         TEXT NOT NULL,
        message        TEXT NOT NULL DEFAULT '',
        progress       INTEGER NOT NULL DEFAULT 0,
        attempts       INTEGER NOT NULL DEFAULT 0,
        created_ms     BIGINT NOT NULL,
        started_ms     BIGINT,
        finished_ms    BIGINT,
        updated_ms     BIGINT NOT NULL,
        worker_id      TEXT,
        lease_id       TEXT,
        lease_until_ms BIGINT
    );
    CREATE INDEX jobs_by_status ON jobs (status, seq);
    CREATE INDEX jobs_by_batch ON jobs (batch_id, seq);
    CREATE TABLE results (
        job_id TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
        body   TEXT NOT NULL
    );
    CREATE TABLE result_parts (
        job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
        name   TEXT NOT NULL,
        body   TEXT NOT NULL,
        PRIMARY KEY (job_id, name)
    );
    CREATE TABLE idempotency_keys (
        key         TEXT PRIMARY KEY,
        fingerprint TEXT NOT NULL,
        job_id      TEXT,
        batch_id    TEXT,
        created_ms  BIGINT NOT NULL
    );",
)];

/// The schema version this binary makes and reads.
pub fn schema_version() -> i32 {
    MIGRATIONS.last().map_or(0, |(version, _)| *version)
}

/// Applies the missing migrations under an advisory lock (two processes starting at once
/// apply each once); refuses a schema newer than this binary's.
pub(super) fn migrate(client: &mut Client) -> Result<(), StoreError> {
    let known = schema_version();
    let mut tx = client.transaction()?;
    tx.execute("SELECT pg_advisory_xact_lock($1)", &[&MIGRATION_LOCK])?;
    tx.batch_execute(
        "CREATE TABLE IF NOT EXISTS schema_version (
             version    INTEGER PRIMARY KEY,
             applied_ms BIGINT NOT NULL
         )",
    )?;
    let current: i32 = tx
        .query_one("SELECT COALESCE(MAX(version), 0) FROM schema_version", &[])?
        .get(0);
    if current > known {
        return Err(StoreError::Schema(format!(
            "PostgreSQL: the database's schema is version {current}, newer than this agrivib's {known} \
             (agrivib {}): a newer agrivib migrated it; run that version (or newer) here too",
            env!("CARGO_PKG_VERSION")
        )));
    }
    for (version, sql) in MIGRATIONS.iter().filter(|(v, _)| *v > current) {
        tx.batch_execute(sql)?;
        tx.execute(
            "INSERT INTO schema_version (version, applied_ms) VALUES ($1, $2)",
            &[version, &now_ms()],
        )?;
        crate::note!("agrivib: database schema migrated to version {version}");
    }
    tx.commit()?;
    Ok(())
}
