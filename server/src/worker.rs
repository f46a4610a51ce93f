//! `agrivib worker`: runs the jobs of a shared PostgreSQL store and serves nothing but an
//! optional `/healthz`. Any number of workers, on any hosts, take jobs from one queue beside
//! the servers that accept them (`agrivib serve --database … --workers 0`).
//!
//! Stopping: SIGINT or SIGTERM stops taking jobs, asks the running ones to stop and hands
//! them back to accepted (their lease released, so another worker takes them at once), within
//! [`SHUTDOWN_BUDGET`]. A worker that dies instead loses its jobs to the others when their
//! lease passes.

use crate::http::catalog;
use crate::http::conn::ConnectionSettings;
use crate::http::limits::HEALTH_PATH;
use crate::http::App;
use crate::queue::{Queue, QueueSettings, DEFAULT_JOB_TIME_LIMIT_S};
use crate::serve::{
    serve_until_signal, shutdown_signal, store_prober, DATABASE_ENV, SHUTDOWN_BUDGET,
};
use crate::store::postgres::DEFAULT_LEASE_S;
use crate::store::space::{StoreLimits, DEFAULT_MAX_RESULT_MB, DEFAULT_MAX_STORE_MB};
use crate::store::Store;
use anyhow::Context;
use std::io::Write;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

/// The options of `agrivib worker`.
#[derive(Debug, Clone, clap::Args)]
pub struct WorkerOptions {
    /// The PostgreSQL database whose jobs to run (postgres://USER@HOST/DB)
    #[arg(long, value_name = "URL", env = DATABASE_ENV, hide_env_values = true)]
    pub database: String,
    /// Worker threads running scenarios [default: the number of cores]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub workers: Option<u16>,
    /// Serve /healthz (and nothing else) on this address
    #[arg(long, value_name = "ADDR")]
    pub addr: Option<SocketAddr>,
    /// Longest run of one job, s
    #[arg(long, value_name = "S", default_value_t = DEFAULT_JOB_TIME_LIMIT_S,
          value_parser = clap::value_parser!(u64).range(1..=7 * 24 * 3600))]
    pub job_timeout_s: u64,
    /// A running job whose worker has not reported for this long goes to another worker, s
    #[arg(long, value_name = "S", default_value_t = DEFAULT_LEASE_S,
          value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub lease_s: u64,
    /// Store quota: results are refused beyond it, MB
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_MAX_STORE_MB,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000_000))]
    pub max_store_mb: u64,
    /// Largest result of one job; a larger one fails the job, MB
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_MAX_RESULT_MB,
          value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub max_result_mb: u64,
}

/// Runs jobs until SIGINT or SIGTERM. Prints one line on stdout once it takes jobs:
/// `listening on http://ADDR` with `--addr`, else `working on URL` (the URL without password).
pub fn work(options: WorkerOptions) -> anyhow::Result<()> {
    const MB: u64 = 1_000_000;
    let limits = StoreLimits {
        max_store_bytes: options.max_store_mb.saturating_mul(MB),
        max_result_bytes: options.max_result_mb.saturating_mul(MB),
    };
    let store = Arc::new(Store::connect(
        &options.database,
        limits,
        Duration::from_secs(options.lease_s),
    )?);
    let settings = QueueSettings {
        workers: options
            .workers
            .map_or_else(QueueSettings::default_workers, usize::from),
        // A worker accepts no job; the servers' queues are bounded.
        capacity: 0,
        job_time_limit: Duration::from_secs(options.job_timeout_s),
    };
    let queue = Queue::start(Arc::clone(&store), settings)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .thread_name("agrivib-health")
        .build()
        .context("tokio runtime")?;
    let shown = store.postgres().map(|pg| pg.url().to_string());
    let worked = runtime.block_on(async {
        tokio::spawn(store_prober(Arc::clone(&store)));
        match options.addr {
            Some(addr) => {
                let listener = tokio::net::TcpListener::bind(addr)
                    .await
                    .with_context(|| format!("listen on {addr}"))?;
                println!("listening on http://{}", listener.local_addr()?);
                std::io::stdout().flush().ok();
                let app = Arc::new(App::new(Arc::clone(&store), Arc::clone(&queue), None));
                let router = axum::Router::new()
                    .route(HEALTH_PATH, axum::routing::get(catalog::health))
                    .with_state(app);
                serve_until_signal(listener, router, ConnectionSettings::default(), &queue).await;
            }
            None => {
                println!("working on {}", shown.unwrap_or_default());
                std::io::stdout().flush().ok();
                shutdown_signal().await;
                let stopping = Arc::clone(&queue);
                tokio::task::spawn_blocking(move || stopping.shutdown(SHUTDOWN_BUDGET))
                    .await
                    .ok();
            }
        }
        anyhow::Ok(())
    });
    runtime.shutdown_timeout(Duration::from_millis(200));
    if worked.is_err() {
        queue.shutdown(SHUTDOWN_BUDGET);
    }
    worked
}
