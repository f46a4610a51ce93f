//! The HTTP service behind `agrivib serve`, one module per concern:
//!
//! - [`problem`]: the one error shape, RFC 9457 `application/problem+json`;
//! - [`auth`]: the bearer token;
//! - [`body`]: request bodies, the `Idempotency-Key`;
//! - [`documents`]: the answers as types (status, lists, batches, health, model);
//! - [`jobs`]: submit, list, follow, cancel, results, plots, CSV;
//! - [`derived`]: a plot or the CSV, drawn from a stored result when asked for;
//! - [`batches`]: a batch's summary table (JSON, CSV) and its plot;
//! - [`catalog`]: presets, model, schemas, OpenAPI, health;
//! - [`frf`]: the model's transfer functions, answered at once;
//! - [`openapi`]: the OpenAPI 3.1 document, from the same types and [`limits`];
//! - [`conn`]: the accept loop, connection limit and timeouts, and the request heads read
//!   (and refused as problem+json) before hyper sees them.
//!
//! Handlers stay on the async runtime only for parsing and answering; store calls go through
//! `spawn_blocking` and scenario runs through the [`Queue`]'s worker threads. The handlers
//! know scenarios only as `agrivib-scenarios` documents: no physics here.

pub mod auth;
pub mod batches;
pub mod body;
pub mod catalog;
pub mod conn;
pub mod derived;
pub mod documents;
pub mod frf;
pub mod jobs;
pub mod limits;
pub mod openapi;
pub mod problem;

use crate::queue::Queue;
use crate::store::Store;
use axum::extract::DefaultBodyLimit;
use axum::http::{header, Method, StatusCode, Uri};
use axum::middleware;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use limits::{HEALTH_PATH, MAX_BODY_BYTES};
use problem::Problem;
use std::sync::Arc;

/// What the handlers share.
pub struct App {
    pub store: Arc<Store>,
    pub queue: Arc<Queue>,
    pub token: Option<String>,
    /// Turns for the reads of stored results, whole or a part ([`limits::MAX_CONCURRENT_RESULT_READS`]).
    pub result_reads: Arc<tokio::sync::Semaphore>,
}

impl App {
    pub fn new(store: Arc<Store>, queue: Arc<Queue>, token: Option<String>) -> App {
        App {
            store,
            queue,
            token,
            result_reads: Arc::new(tokio::sync::Semaphore::new(
                limits::MAX_CONCURRENT_RESULT_READS,
            )),
        }
    }
}

/// The service's routes (the OpenAPI document lists the same; a test checks each answers).
pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route(HEALTH_PATH, get(catalog::health))
        .route("/v1/openapi.json", get(catalog::openapi))
        .route("/v1/schemas/{file}", get(catalog::schema_file))
        .route("/v1/model", get(catalog::model))
        .route("/v1/model/frf", get(frf::model_frf))
        .route("/v1/scenarios", get(catalog::presets))
        .route("/v1/scenarios/{name}", get(catalog::preset))
        .route("/v1/jobs", get(jobs::list_jobs).post(jobs::submit_job))
        .route(
            "/v1/jobs/{id}",
            get(jobs::job_status).delete(jobs::dismiss_job),
        )
        .route("/v1/jobs/{id}/results", get(jobs::job_results))
        .route("/v1/jobs/{id}/plots/{file}", get(jobs::job_plot))
        .route(
            "/v1/jobs/{id}/timeseries.csv",
            get(jobs::job_time_series_csv),
        )
        .route("/v1/batches", post(jobs::submit_batch))
        .route("/v1/batches/{id}", get(batches::batch_summary))
        .route(
            "/v1/batches/{id}/summary.csv",
            get(batches::batch_summary_csv),
        )
        .route("/v1/batches/{id}/plot.svg", get(batches::batch_plot))
        .merge(crate::web::routes())
        .fallback(unknown_route)
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(middleware::from_fn_with_state(
            Arc::clone(&app),
            auth::auth_layer,
        ))
        .layer(middleware::from_fn(problem::problem_layer))
        .with_state(app)
}

async fn unknown_route(method: Method, uri: Uri) -> Problem {
    Problem::new(
        StatusCode::NOT_FOUND,
        "not-found",
        "Not found",
        format!("no route for {method} {}; see /v1/openapi.json", uri.path()),
    )
}

/// Runs store work (and anything else that blocks) off the async runtime.
async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, Problem> + Send + 'static,
) -> Result<T, Problem> {
    tokio::task::spawn_blocking(work)
        .await
        .unwrap_or_else(|e| Err(Problem::internal(format!("a blocking task failed: {e}"))))
}

/// A JSON answer of any serialisable document.
fn json_response(status: StatusCode, body: &impl serde::Serialize) -> Response {
    match serde_json::to_string(body) {
        Ok(text) => (status, [(header::CONTENT_TYPE, "application/json")], text).into_response(),
        Err(e) => Problem::internal(format!("the answer does not serialise: {e}")).into_response(),
    }
}
