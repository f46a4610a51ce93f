//! `agrivib serve`: its options, and the service's life: open the store, recover the jobs of
//! the last run, listen, serve until SIGINT or SIGTERM, stop the workers (running jobs go
//! back to accepted for the next start).
//!
//! A shutdown takes at most [`SHUTDOWN_BUDGET`]: the connections get [`conn::DRAIN_BUDGET`]
//! to finish their requests in flight while, at the same time, the workers get the budget to
//! stop (the engine looks at its stop flag every so often of work); a job still computing then
//! is handed back to accepted, to run again at the next start, and the process exits.

use crate::http::conn::{
    self, ConnectionSettings, DEFAULT_HEADER_TIMEOUT_S, DEFAULT_IDLE_TIMEOUT_S,
    DEFAULT_MAX_CONNECTIONS,
};
use crate::http::limits::HEALTH_PATH;
use crate::http::{router, App};
use crate::queue::{Queue, QueueSettings, DEFAULT_JOB_TIME_LIMIT_S, DEFAULT_QUEUE_CAPACITY};
use crate::store::postgres::DEFAULT_LEASE_S;
use crate::store::space::{
    StoreLimits, DEFAULT_MAX_RESULT_MB, DEFAULT_MAX_STORE_MB, PROBE_INTERVAL,
};
use crate::store::Store;
use anyhow::Context;
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// Where `serve` listens unless told otherwise: loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";
/// The data directory unless told otherwise, relative to the working directory.
pub const DEFAULT_DATA_DIR: &str = "data";
/// The environment variable that sets the bearer token when `--token` is not given.
pub const TOKEN_ENV: &str = "AGRIVIB_TOKEN";
/// The environment variable that names the PostgreSQL database when `--database` is not given.
pub const DATABASE_ENV: &str = "AGRIVIB_DATABASE_URL";
/// Finished jobs and their results are deleted this long after they finish, h (0: never).
pub const DEFAULT_RETENTION_H: u64 = 7 * 24;
/// How often finished jobs past their retention are deleted.
const RETENTION_SWEEP_INTERVAL: Duration = Duration::from_secs(600);
/// The longest a shutdown waits for the workers to stop (the process then exits).
pub const SHUTDOWN_BUDGET: Duration = Duration::from_millis(1500);
/// The longest the runtime waits for its blocking tasks (store calls) once serving stopped.
const RUNTIME_SHUTDOWN: Duration = Duration::from_millis(200);

/// The options of `agrivib serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServeOptions {
    /// Address to listen on (port 0: any free port)
    #[arg(long, default_value = DEFAULT_ADDR)]
    pub addr: SocketAddr,
    /// Where the job store lives
    #[arg(long, value_name = "DIR", default_value = DEFAULT_DATA_DIR)]
    pub data_dir: PathBuf,
    /// Keep the jobs in this PostgreSQL database instead of DIR, one queue shared with other
    /// servers and `agrivib worker`s (postgres://USER@HOST/DB)
    #[arg(long, value_name = "URL", env = DATABASE_ENV, hide_env_values = true)]
    pub database: Option<String>,
    /// Bearer token that every API endpoint (not /healthz, not the page at /) requires
    #[arg(long, env = TOKEN_ENV, hide_env_values = true, value_parser = non_empty)]
    pub token: Option<String>,
    /// Worker threads running scenarios (0: none, the API only; with --database) [default: the
    /// number of cores]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(0..=1024))]
    pub workers: Option<u16>,
    /// Jobs waiting at most; beyond it 503
    #[arg(long, value_name = "N", default_value_t = DEFAULT_QUEUE_CAPACITY as u32,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub queue_capacity: u32,
    /// Longest run of one job, s
    #[arg(long, value_name = "S", default_value_t = DEFAULT_JOB_TIME_LIMIT_S,
          value_parser = clap::value_parser!(u64).range(1..=7 * 24 * 3600))]
    pub job_timeout_s: u64,
    /// With --database: a running job whose worker has not reported for this long goes to
    /// another worker, s
    #[arg(long, value_name = "S", default_value_t = DEFAULT_LEASE_S,
          value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub lease_s: u64,
    /// Finished jobs are deleted this long after they finish, h (0: never)
    #[arg(long, value_name = "H", default_value_t = DEFAULT_RETENTION_H,
          value_parser = clap::value_parser!(u64).range(0..=100 * 365 * 24))]
    pub retention_h: u64,
    /// Store quota: results are refused and new jobs get 507 beyond it, MB
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_MAX_STORE_MB,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000_000))]
    pub max_store_mb: u64,
    /// Largest result of one job; a larger one fails the job, MB
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_MAX_RESULT_MB,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub max_result_mb: u64,
    /// A request head must arrive whole within this, s (then 408, or a quiet close if no byte came)
    #[arg(long, value_name = "S", default_value_t = DEFAULT_HEADER_TIMEOUT_S,
          value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub header_timeout_s: u64,
    /// A kept-alive connection without a request (or a stalled body) is closed after this, s
    #[arg(long, value_name = "S", default_value_t = DEFAULT_IDLE_TIMEOUT_S,
          value_parser = clap::value_parser!(u64).range(1..=24 * 3600))]
    pub idle_timeout_s: u64,
    /// Open connections at most (also kept 64 below the descriptor limit); beyond it new
    /// ones wait in the backlog
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_CONNECTIONS,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub max_connections: u32,
}

fn non_empty(text: &str) -> Result<String, String> {
    if text.is_empty() {
        Err("the token may not be empty".into())
    } else {
        Ok(text.to_string())
    }
}

impl ServeOptions {
    /// The store's limits from these options.
    pub fn store_limits(&self) -> StoreLimits {
        const MB: u64 = 1_000_000;
        StoreLimits {
            max_store_bytes: self.max_store_mb.saturating_mul(MB),
            max_result_bytes: self.max_result_mb.saturating_mul(MB),
        }
    }

    /// The queue's settings from these options.
    pub fn queue(&self) -> QueueSettings {
        QueueSettings {
            workers: self
                .workers
                .map_or_else(QueueSettings::default_workers, usize::from),
            capacity: self.queue_capacity as usize,
            job_time_limit: Duration::from_secs(self.job_timeout_s),
        }
    }

    /// The connections' limits and timeouts from these options.
    pub fn connections(&self) -> ConnectionSettings {
        ConnectionSettings {
            header_timeout: Duration::from_secs(self.header_timeout_s),
            idle_timeout: Duration::from_secs(self.idle_timeout_s),
            max_connections: self.max_connections as usize,
        }
    }
}

impl ServeOptions {
    /// Why these options do not go together, if they do not (clap checks each alone).
    pub fn conflict(&self) -> Option<String> {
        (self.workers == Some(0) && self.database.is_none()).then(|| {
            "invalid value '0' for '--workers <N>': a server without --database runs its own \
             jobs, so it needs at least 1 worker (0, the API only, is for a shared database)"
                .to_string()
        })
    }

    /// The store these options name: the PostgreSQL database, or the SQLite file in DIR.
    pub fn open_store(&self) -> Result<Store, crate::store::StoreError> {
        match &self.database {
            Some(url) => {
                Store::connect(url, self.store_limits(), Duration::from_secs(self.lease_s))
            }
            None => Store::open_with(&self.data_dir, self.store_limits()),
        }
    }
}

/// Serves until SIGINT or SIGTERM; prints `listening on http://ADDR` on stdout once it listens.
pub fn serve(options: ServeOptions) -> anyhow::Result<()> {
    let store = Arc::new(options.open_store()?);
    let queue = Queue::start(Arc::clone(&store), options.queue())?;
    if options.token.is_none() && !options.addr.ip().is_loopback() {
        crate::note!(
            "agrivib: warning: listening on {} without a token (--token or ${TOKEN_ENV}); every route but {HEALTH_PATH} is open",
            options.addr
        );
    }
    let app = Arc::new(App::new(
        Arc::clone(&store),
        Arc::clone(&queue),
        options.token.clone(),
    ));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("agrivib-http")
        .build()
        .context("tokio runtime")?;
    let served = runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(options.addr)
            .await
            .with_context(|| format!("listen on {}", options.addr))?;
        let local = listener.local_addr()?;
        println!("listening on http://{local}");
        std::io::stdout().flush().ok();
        tokio::spawn(store_prober(Arc::clone(&store)));
        if options.retention_h > 0 {
            tokio::spawn(retention_sweeper(Arc::clone(&store), options.retention_h));
        }
        serve_until_signal(listener, router(app), options.connections(), &queue).await;
        anyhow::Ok(())
    });
    runtime.shutdown_timeout(RUNTIME_SHUTDOWN);
    if served.is_err() {
        queue.shutdown(SHUTDOWN_BUDGET);
    }
    served
}

/// Serves until SIGINT or SIGTERM, then drains the connections and stops the workers at the
/// same time, within [`SHUTDOWN_BUDGET`].
pub(crate) async fn serve_until_signal(
    listener: tokio::net::TcpListener,
    router: axum::Router,
    settings: ConnectionSettings,
    queue: &Arc<Queue>,
) {
    let (signalled, signal) = tokio::sync::oneshot::channel::<()>();
    let stopping_queue = Arc::clone(queue);
    let stop_workers = async move {
        if signal.await.is_ok() {
            tokio::task::spawn_blocking(move || stopping_queue.shutdown(SHUTDOWN_BUDGET))
                .await
                .ok();
        }
    };
    let serve = conn::serve_connections(listener, router, settings, async move {
        shutdown_signal().await;
        signalled.send(()).ok();
    });
    tokio::join!(serve, stop_workers);
}

/// Deletes finished jobs past their retention, at start and then periodically.
async fn retention_sweeper(store: Arc<Store>, retention_h: u64) {
    let retention_ms = i64::try_from(retention_h.saturating_mul(3_600_000)).unwrap_or(i64::MAX);
    let mut tick = tokio::time::interval(RETENTION_SWEEP_INTERVAL);
    loop {
        tick.tick().await;
        let store = Arc::clone(&store);
        let cutoff = crate::store::now_ms().saturating_sub(retention_ms);
        match tokio::task::spawn_blocking(move || store.purge_finished_before(cutoff)).await {
            Ok(Ok(0)) => {}
            Ok(Ok(n)) => {
                crate::note!("agrivib: deleted {n} jobs past their retention of {retention_h} h")
            }
            Ok(Err(e)) => crate::note!("agrivib: retention sweep: {e}"),
            Err(e) => crate::note!("agrivib: retention sweep: {e}"),
        }
    }
}

/// Probes the store while it is in trouble (and writes the failures the disk refused).
pub(crate) async fn store_prober(store: Arc<Store>) {
    let mut tick = tokio::time::interval(PROBE_INTERVAL);
    loop {
        tick.tick().await;
        let store = Arc::clone(&store);
        tokio::task::spawn_blocking(move || store.probe())
            .await
            .ok();
    }
}

pub(crate) async fn shutdown_signal() {
    let interrupt = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut terminate =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
                .expect("install the SIGTERM handler");
        tokio::select! {
            _ = interrupt => {}
            _ = terminate.recv() => {}
        }
    }
    #[cfg(not(unix))]
    interrupt.await.ok();
    crate::note!("agrivib: shutting down");
}
