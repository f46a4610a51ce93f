//! The PostgreSQL store's schema: versioned migrations, applied at start, and the check that
//! refuses a database migrated by a newer binary.

use super::{now_ms, StoreError};
use postgres::Client;

/// The key of the advisory lock that migrations are applied under.
const MIGRATION_LOCK: i64 = 0x0061_6772_6976_6962; // "agrivib"

/// The schema, one migration per version, applied in order; never edit one that was released,
/// add the next.
pub const MIGRATIONS: &[(i32, &str)] = &[
    (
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
    ),
    (
        2,
        // Results and their parts are stored as written, out of line but not compressed (as
        // SQLite stores them): PostgreSQL's default compression (pglz) took 155 ms of the
        // database's CPU for a 0.9 MB result of the 10 s random-road job, twice the run itself
        // (tests/benches/cluster_load.rs, pg_stat_statements), and saved a quarter of the
        // bytes.
        //
        // The bytes the quota counts, as a running total: summing `octet_length` over every
        // stored document at each insert and each result grew with the store. The total is
        // kept in 16 rows (`stored_bytes`), each transaction adding to the row of its
        // connection's backend, so that concurrent writers do not queue on one row's lock; the
        // store reads their sum. Statement triggers with transition tables keep it, whichever
        // statement (an insert, a result, a delete, its cascade, the retention sweep) changes
        // the rows; `octet_length` of a stored value reads its size, not the value.
        //
        // `store_full`: a result refused for the quota makes the store full for every server
        // (507 for new jobs) until a job is deleted, as on SQLite; deleting a job clears it.
        "ALTER TABLE results ALTER COLUMN body SET STORAGE EXTERNAL;
    ALTER TABLE result_parts ALTER COLUMN body SET STORAGE EXTERNAL;
    CREATE TABLE stored_bytes (
        shard INTEGER PRIMARY KEY,
        bytes BIGINT NOT NULL
    );
    INSERT INTO stored_bytes (shard, bytes) SELECT shard, 0 FROM generate_series(0, 15) AS shard;
    UPDATE stored_bytes SET bytes =
        (SELECT COALESCE(SUM(octet_length(scenario)), 0) FROM jobs)
        + (SELECT COALESCE(SUM(octet_length(body)), 0) FROM results)
        + (SELECT COALESCE(SUM(octet_length(body)), 0) FROM result_parts)
        WHERE shard = 0;
    CREATE FUNCTION agrivib_add_stored_bytes(delta BIGINT) RETURNS void LANGUAGE sql AS $$
        UPDATE stored_bytes SET bytes = bytes + delta
        WHERE delta <> 0 AND shard = pg_backend_pid() % 16
    $$;
    CREATE TABLE store_full (
        only_row BOOLEAN PRIMARY KEY DEFAULT true CHECK (only_row),
        reason   TEXT NOT NULL
    );
    CREATE FUNCTION agrivib_count_scenarios() RETURNS trigger LANGUAGE plpgsql AS $$
    BEGIN
        IF TG_OP = 'INSERT' THEN
            PERFORM agrivib_add_stored_bytes(
                (SELECT COALESCE(SUM(octet_length(scenario)), 0) FROM added));
        ELSE
            PERFORM agrivib_add_stored_bytes(
                -(SELECT COALESCE(SUM(octet_length(scenario)), 0) FROM removed));
            IF EXISTS (SELECT 1 FROM removed) THEN
                DELETE FROM store_full;
            END IF;
        END IF;
        RETURN NULL;
    END $$;
    CREATE FUNCTION agrivib_count_bodies() RETURNS trigger LANGUAGE plpgsql AS $$
    BEGIN
        IF TG_OP IN ('INSERT', 'UPDATE') THEN
            PERFORM agrivib_add_stored_bytes(
                (SELECT COALESCE(SUM(octet_length(body)), 0) FROM added));
        END IF;
        IF TG_OP IN ('UPDATE', 'DELETE') THEN
            PERFORM agrivib_add_stored_bytes(
                -(SELECT COALESCE(SUM(octet_length(body)), 0) FROM removed));
        END IF;
        RETURN NULL;
    END $$;
    CREATE TRIGGER jobs_added AFTER INSERT ON jobs REFERENCING NEW TABLE AS added
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_scenarios();
    CREATE TRIGGER jobs_removed AFTER DELETE ON jobs REFERENCING OLD TABLE AS removed
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_scenarios();
    CREATE TRIGGER results_added AFTER INSERT ON results REFERENCING NEW TABLE AS added
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_bodies();
    CREATE TRIGGER results_changed AFTER UPDATE ON results
        REFERENCING OLD TABLE AS removed NEW TABLE AS added
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_bodies();
    CREATE TRIGGER results_removed AFTER DELETE ON results REFERENCING OLD TABLE AS removed
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_bodies();
    CREATE TRIGGER parts_added AFTER INSERT ON result_parts REFERENCING NEW TABLE AS added
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_bodies();
    CREATE TRIGGER parts_changed AFTER UPDATE ON result_parts
        REFERENCING OLD TABLE AS removed NEW TABLE AS added
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_bodies();
    CREATE TRIGGER parts_removed AFTER DELETE ON result_parts REFERENCING OLD TABLE AS removed
        FOR EACH STATEMENT EXECUTE FUNCTION agrivib_count_bodies();",
    ),
];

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
