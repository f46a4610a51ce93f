//! The HTTP service's limits and fixed values, shared by the handlers and the OpenAPI
//! document (so the document states what the handlers enforce).

/// The largest request body, bytes (larger: 413).
pub const MAX_BODY_BYTES: usize = 1024 * 1024;
/// The longest `Idempotency-Key`, bytes.
pub const MAX_IDEMPOTENCY_KEY_BYTES: usize = 255;
/// Jobs per page of `GET /v1/jobs` by default, and at most.
pub const DEFAULT_PAGE_LIMIT: u32 = 100;
pub const MAX_PAGE_LIMIT: u32 = 1000;
/// The `Retry-After` of a job that is queued or running, s.
pub const POLL_RETRY_AFTER_S: u64 = 1;
/// The longest a status request may ask to be held for its job to end (`Prefer: wait=N`), s.
pub const MAX_PREFER_WAIT_S: u64 = 30;
/// The largest error body of axum's own that is copied into a problem's detail, bytes.
pub const MAX_REJECTION_TEXT: usize = 4096;
/// Every job runs the one process: a scenario.
pub const PROCESS_ID: &str = "scenario";
/// The path that answers without a token.
pub const HEALTH_PATH: &str = "/healthz";
/// The media type of every error.
pub const PROBLEM_JSON: &str = "application/problem+json";
/// Reads that load a whole stored result (the result JSON, a plot, the CSV) at once, at most;
/// each holds the result in memory (and a plot or the CSV its parsed form too), so this bounds
/// the memory they take.
pub const MAX_CONCURRENT_RESULT_READS: usize = 2;
/// How long such a read waits for its turn before it is answered 503, s.
pub const RESULT_READ_WAIT_S: u64 = 30;
/// The `Retry-After` of that 503, s.
pub const RESULT_READ_RETRY_AFTER_S: u64 = 5;
