//! The job routes: submit one scenario or a batch, list, follow, cancel, and read a
//! successful job's result, plots and time series.

use super::batches::swept_of;
use super::body::{fingerprint, idempotency_key, json_body, new_id, prefer_wait};
use super::documents::{job_path, labelled_status_info, BatchAccepted, JobList, Link, StatusInfo};
use super::limits::{
    DEFAULT_PAGE_LIMIT, MAX_CONCURRENT_RESULT_READS, MAX_PAGE_LIMIT, POLL_RETRY_AFTER_S,
    PROCESS_ID, RESULT_READ_RETRY_AFTER_S, RESULT_READ_WAIT_S,
};
use super::problem::Problem;
use super::{blocking, derived, json_response, App};
use crate::queue::{plot_part, JobEvents, CSV_PART, SHARED_POLL_INTERVAL};
use crate::store::{IdempotencyKey, JobRecord, KeyTarget, ListFilter, NewJob, Status};
use agrivib_scenarios::{BatchRequest, FieldError, Scenario, ScenarioRequest};
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde_json::Value;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::OwnedSemaphorePermit;

/// Runs a scenario-module parser, turning a panic into a 500 rather than a dropped connection.
fn parse_guarded<T>(parse: impl FnOnce() -> Result<T, FieldError>) -> Result<T, Problem> {
    match catch_unwind(AssertUnwindSafe(parse)) {
        Ok(result) => result.map_err(Problem::from),
        Err(_) => Err(Problem::internal(
            "the scenario parser panicked on this document",
        )),
    }
}

/// A job's body: a scenario document, or `{"preset": NAME, "overrides": {...}}`.
fn scenario_of(document: &Value) -> Result<Scenario, Problem> {
    parse_guarded(|| ScenarioRequest::scenario_from(document))
}

/// The values a batch set in a job (`Scenario::swept`).
type Swept = std::collections::BTreeMap<String, Value>;

/// What a submission made (or found, for a replayed idempotency key).
struct Submitted {
    jobs: Vec<JobRecord>,
    batch_id: Option<String>,
    replayed: bool,
}

/// Stores the jobs and queues them, all or none: replay for a known key and body, 422 for a
/// known key with another body, 503 when the queue has no room for all of them.
fn submit(
    app: &App,
    scenarios: Vec<Scenario>,
    batch: bool,
    key: Option<(String, String)>,
) -> Result<Submitted, Problem> {
    let key_conflict = |key: &str| {
        Problem::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "idempotency-key-reused",
            "Idempotency key reused",
            "this Idempotency-Key was used with another request body",
        )
        .field("Idempotency-Key", key)
    };
    let replay = |jobs: Vec<JobRecord>| Submitted {
        batch_id: if batch {
            jobs.first().and_then(|j| j.batch_id.clone())
        } else {
            None
        },
        jobs,
        replayed: true,
    };
    let idempotency = key
        .as_ref()
        .map(|(key, fingerprint)| IdempotencyKey { key, fingerprint });
    if let Some(key) = idempotency {
        match app.store.key_target(key)? {
            KeyTarget::Free => {}
            KeyTarget::Replay(jobs) => return Ok(replay(jobs)),
            KeyTarget::Conflict => return Err(key_conflict(key.key)),
        }
    }
    let reservation = app.queue.try_reserve(scenarios.len()).map_err(|full| {
        Problem::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "queue-full",
            "Queue full",
            format!(
                "the queue holds {} waiting jobs at most and has no room for {}; try again later",
                app.queue.settings().capacity,
                scenarios.len()
            ),
        )
        .retry_after(full.retry_after_s)
    })?;
    let batch_id = batch.then(new_id);
    let mut new_jobs = Vec::with_capacity(scenarios.len());
    for scenario in &scenarios {
        let document = serde_json::to_string(scenario)
            .map_err(|e| Problem::internal(format!("the scenario does not serialise: {e}")))?;
        new_jobs.push(NewJob {
            id: new_id(),
            process_id: PROCESS_ID.to_string(),
            scenario: document,
        });
    }
    match app
        .store
        .insert_jobs(&new_jobs, batch_id.as_deref(), idempotency)?
    {
        KeyTarget::Free => {}
        KeyTarget::Replay(jobs) => return Ok(replay(jobs)),
        KeyTarget::Conflict => return Err(key_conflict(idempotency.map_or("", |k| k.key))),
    }
    let ids: Vec<String> = new_jobs.into_iter().map(|j| j.id).collect();
    reservation.commit(
        ids.iter()
            .cloned()
            .zip(scenarios.into_iter().map(Arc::new))
            .collect(),
    );
    let mut jobs = Vec::with_capacity(ids.len());
    for id in &ids {
        jobs.extend(app.store.job(id)?);
    }
    Ok(Submitted {
        jobs,
        batch_id,
        replayed: false,
    })
}

/// A status document, with `Retry-After` while the job is not finished.
fn status_response(status: StatusCode, job: &JobRecord, swept: Swept) -> Response {
    let mut response = json_response(status, &labelled_status_info(job, swept));
    if !job.status.is_finished() {
        response
            .headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from(POLL_RETRY_AFTER_S));
    }
    response
}

fn replay_header(response: &mut Response, replayed: bool) {
    if replayed {
        response
            .headers_mut()
            .insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
}

/// `POST /v1/jobs`: one scenario → 202 with `Location: /v1/jobs/{id}`.
pub async fn submit_job(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let key = idempotency_key(&headers)?;
    let document = json_body(&headers, body)?;
    let scenario = scenario_of(&document)?;
    let swept = scenario.swept.clone();
    let key = key.map(|k| (k, fingerprint("/v1/jobs", &document)));
    let submitted = blocking(move || submit(&app, vec![scenario], false, key)).await?;
    let job = submitted
        .jobs
        .first()
        .ok_or_else(|| Problem::internal("the submitted job is missing from the store"))?;
    accepted(
        status_response(StatusCode::ACCEPTED, job, swept),
        &job_path(&job.id),
        submitted.replayed,
    )
}

/// A `202 Accepted` with where to follow the work (`Location`), when to look (`Retry-After`)
/// and whether it replays an earlier request with the same `Idempotency-Key`.
fn accepted(mut response: Response, location: &str, replayed: bool) -> Result<Response, Problem> {
    let location = HeaderValue::from_str(location).map_err(|e| Problem::internal(e.to_string()))?;
    response.headers_mut().insert(header::LOCATION, location);
    response
        .headers_mut()
        .insert(header::RETRY_AFTER, HeaderValue::from(POLL_RETRY_AFTER_S));
    replay_header(&mut response, replayed);
    Ok(response)
}

/// `POST /v1/batches`: many scenarios, or one over a list of values → 202 with every job.
pub async fn submit_batch(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let key = idempotency_key(&headers)?;
    let document = json_body(&headers, body)?;
    let scenarios = parse_guarded(|| BatchRequest::scenarios_from(&document))?;
    let capacity = app.queue.settings().capacity;
    // The array that made too many jobs, as sent.
    let (count_field, pointer) = if document.get("scenarios").is_some() {
        ("scenarios", "/scenarios")
    } else if document.pointer("/sweep/values").is_some() {
        ("sweep.values", "/sweep/values")
    } else if document.get("sweep").is_some() {
        ("sweep", "/sweep")
    } else {
        ("variants", "/variants")
    };
    if scenarios.is_empty() || scenarios.len() > capacity {
        return Err(Problem::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-field",
            "Invalid field",
            format!(
                "a batch makes 1 to {capacity} jobs (the queue capacity); this one makes {}",
                scenarios.len()
            ),
        )
        .field(
            count_field,
            document.pointer(pointer).cloned().unwrap_or_default(),
        ));
    }
    let key = key.map(|k| (k, fingerprint("/v1/batches", &document)));
    // A replay is of the same body, so of the same jobs with the same labels, in order.
    let labels: Vec<Swept> = scenarios.iter().map(|s| s.swept.clone()).collect();
    let submitted = blocking(move || submit(&app, scenarios, true, key)).await?;
    let batch_id = submitted.batch_id.unwrap_or_default();
    let monitor = format!("/v1/jobs?batch={batch_id}");
    let body = BatchAccepted {
        links: vec![
            Link::new(
                monitor.clone(),
                "monitor",
                "application/json",
                "the batch's jobs",
            ),
            super::batches::summary_link(&batch_id),
        ],
        batch_id,
        number_of_jobs: submitted.jobs.len(),
        jobs: submitted
            .jobs
            .iter()
            .zip(labels)
            .map(|(job, swept)| labelled_status_info(job, swept))
            .collect(),
    };
    accepted(
        json_response(StatusCode::ACCEPTED, &body),
        &monitor,
        submitted.replayed,
    )
}

// ---------------------------------------------------------------------------------------------
// jobs

/// `GET /v1/jobs?status=…&batch=…&limit=…&offset=…`
pub async fn list_jobs(
    State(app): State<Arc<App>>,
    query: Result<Query<Vec<(String, String)>>, QueryRejection>,
) -> Result<Response, Problem> {
    let Query(pairs) = query?;
    let mut filter = ListFilter {
        limit: DEFAULT_PAGE_LIMIT,
        ..ListFilter::default()
    };
    for (name, value) in &pairs {
        match name.as_str() {
            "status" => {
                for part in value.split(',').map(str::trim).filter(|p| !p.is_empty()) {
                    let status = Status::parse(part).ok_or_else(|| {
                        Problem::invalid_query(
                            "status",
                            part,
                            "one of accepted, running, successful, failed, dismissed",
                        )
                    })?;
                    if !filter.statuses.contains(&status) {
                        filter.statuses.push(status);
                    }
                }
            }
            "batch" => filter.batch_id = Some(value.clone()),
            "limit" => {
                filter.limit = value
                    .parse()
                    .ok()
                    .filter(|l| (1..=MAX_PAGE_LIMIT).contains(l))
                    .ok_or_else(|| {
                        Problem::invalid_query(
                            "limit",
                            value,
                            &format!("a whole number in 1..={MAX_PAGE_LIMIT}"),
                        )
                    })?;
            }
            "offset" => {
                filter.offset = value
                    .parse()
                    .ok()
                    .filter(|o| *o <= i64::MAX as u64)
                    .ok_or_else(|| Problem::invalid_query("offset", value, "a whole number ≥ 0"))?;
            }
            other => {
                return Err(Problem::invalid_query(
                    other,
                    value,
                    "unknown query parameter; known: status, batch, limit, offset",
                ))
            }
        }
    }
    let page_filter = filter.clone();
    let (jobs, total) = blocking(move || {
        let (jobs, total) = app.store.list(&page_filter)?;
        let jobs: Vec<StatusInfo> = jobs
            .iter()
            .map(|job| Ok(labelled_status_info(job, swept_of(&app.store, &job.id)?)))
            .collect::<Result<_, Problem>>()?;
        Ok((jobs, total))
    })
    .await?;
    let page_link = |offset: u64, rel: &str| -> Link {
        let mut query = format!("limit={}&offset={offset}", filter.limit);
        if !filter.statuses.is_empty() {
            let statuses: Vec<&str> = filter.statuses.iter().map(|s| s.as_str()).collect();
            query.push_str(&format!("&status={}", statuses.join(",")));
        }
        if let Some(batch) = &filter.batch_id {
            query.push_str(&format!("&batch={}", percent_encode(batch)));
        }
        Link::new(format!("/v1/jobs?{query}"), rel, "application/json", rel)
    };
    let mut links = vec![page_link(filter.offset, "self")];
    let returned = jobs.len() as u64;
    if filter.offset.saturating_add(returned) < total {
        links.push(page_link(filter.offset + returned, "next"));
    }
    if filter.offset > 0 {
        links.push(page_link(
            filter.offset.saturating_sub(u64::from(filter.limit)),
            "prev",
        ));
    }
    Ok(json_response(
        StatusCode::OK,
        &JobList {
            jobs,
            number_matched: total,
            number_returned: returned,
            links,
        },
    ))
}

fn percent_encode(text: &str) -> String {
    text.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

async fn load_job(app: &Arc<App>, id: &str) -> Result<JobRecord, Problem> {
    let (app, key) = (Arc::clone(app), id.to_string());
    blocking(move || {
        app.store
            .job(&key)?
            .ok_or_else(|| Problem::no_such_job(&key))
    })
    .await
}

/// `GET /v1/jobs/{id}`. With `Prefer: wait=N` the answer waits until the job has ended or
/// `N` s have passed, whichever is first, and says `Preference-Applied: wait=N`.
pub async fn job_status(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
    headers: HeaderMap,
) -> Result<Response, Problem> {
    let Path(id) = id?;
    let wait = prefer_wait(&headers)?;
    let job = match wait {
        None => load_job(&app, &id).await?,
        Some(seconds) => wait_for_end(&app, &id, Duration::from_secs(seconds)).await?,
    };
    let swept = blocking(move || swept_of(&app.store, &id)).await?;
    let mut response = status_response(StatusCode::OK, &job, swept);
    if let Some(seconds) = wait {
        response.headers_mut().insert(
            "preference-applied",
            HeaderValue::from_str(&format!("wait={seconds}")).expect("a header value"),
        );
    }
    Ok(response)
}

/// The job once it has ended, or as it is when `wait` has passed. Woken by whoever ends the
/// job in this process ([`crate::queue::JobEvents`]); on a shared store, where another
/// process may end it, the store is read again every [`SHARED_POLL_INTERVAL`] as well.
async fn wait_for_end(app: &Arc<App>, id: &str, wait: Duration) -> Result<JobRecord, Problem> {
    let deadline = tokio::time::Instant::now() + wait;
    let watch = JobEvents::watch(app.queue.events(), id);
    loop {
        // Made before the read, so that an end written after the read still wakes this.
        let ended = watch.ended.notified();
        tokio::pin!(ended);
        ended.as_mut().enable();
        let job = load_job(app, id).await?;
        let now = tokio::time::Instant::now();
        if job.status.is_finished() || now >= deadline {
            return Ok(job);
        }
        let until = if app.store.is_shared() {
            deadline.min(now + SHARED_POLL_INTERVAL)
        } else {
            deadline
        };
        let _ = tokio::time::timeout_at(until, ended).await;
    }
}

/// `DELETE /v1/jobs/{id}`: a queued job is dismissed at once, a running one is stopped; a
/// finished job is deleted with its results. Answers the status document (dismissed).
pub async fn dismiss_job(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, Problem> {
    let Path(id) = id?;
    let (job, swept) = blocking(move || {
        // Read before a finished job is deleted with its scenario.
        let swept = swept_of(&app.store, &id)?;
        let before = app
            .store
            .dismiss(&id)?
            .ok_or_else(|| Problem::no_such_job(&id))?;
        if before.is_finished() {
            let mut job = app
                .store
                .job(&id)?
                .ok_or_else(|| Problem::no_such_job(&id))?;
            app.store.delete(&id)?;
            job.status = Status::Dismissed;
            job.message = "the job and its results are deleted".into();
            return Ok((job, swept));
        }
        app.queue.cancel(&id, before);
        let job = app
            .store
            .job(&id)?
            .ok_or_else(|| Problem::no_such_job(&id))?;
        Ok((job, swept))
    })
    .await?;
    Ok(status_response(StatusCode::OK, &job, swept))
}

/// Why a job has no result yet (404 `result-not-ready`, with `Retry-After`) or never will.
fn no_result(job: &JobRecord) -> Problem {
    match job.status {
        Status::Accepted | Status::Running => Problem::new(
            StatusCode::NOT_FOUND,
            "result-not-ready",
            "Result not ready",
            format!(
                "job {} is {} ({} %)",
                job.id,
                job.status.as_str(),
                job.progress
            ),
        )
        .field("jobID", job.id.as_str())
        .retry_after(POLL_RETRY_AFTER_S),
        _ => Problem::new(
            StatusCode::NOT_FOUND,
            "no-result",
            "No result",
            format!("job {} is {}: {}", job.id, job.status.as_str(), job.message),
        )
        .field("jobID", job.id.as_str()),
    }
}

/// A turn for a read of a stored result (whole or a part): waits up to [`RESULT_READ_WAIT_S`] for one
/// of the [`MAX_CONCURRENT_RESULT_READS`], then 503 with `Retry-After`.
async fn result_read_turn(app: &Arc<App>) -> Result<OwnedSemaphorePermit, Problem> {
    let turn = Arc::clone(&app.result_reads).acquire_owned();
    match tokio::time::timeout(Duration::from_secs(RESULT_READ_WAIT_S), turn).await {
        Ok(Ok(permit)) => Ok(permit),
        _ => Err(Problem::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "busy",
            "Busy",
            format!(
                "{MAX_CONCURRENT_RESULT_READS} reads of stored results (results, plots, CSV) run at a time and none became free in {RESULT_READ_WAIT_S} s; try again later"
            ),
        )
        .retry_after(RESULT_READ_RETRY_AFTER_S)),
    }
}

/// The job, when it is successful; else why it has no result.
fn successful_job(app: &App, id: &str) -> Result<JobRecord, Problem> {
    let job = app.store.job(id)?.ok_or_else(|| Problem::no_such_job(id))?;
    if job.status != Status::Successful {
        return Err(no_result(&job));
    }
    Ok(job)
}

/// The stored result of a successful job, or why there is none. The caller holds a
/// [`result_read_turn`].
async fn load_result(app: &Arc<App>, id: &str) -> Result<String, Problem> {
    let (app, id) = (Arc::clone(app), id.to_string());
    blocking(move || {
        let job = successful_job(&app, &id)?;
        app.store.result(&id)?.ok_or_else(|| no_result(&job))
    })
    .await
}

/// A stored part of a successful job's result (`Ok((true, part))`: a plot extract or the CSV,
/// stored by builds before these were drawn from the result), or its whole result when it has
/// no such part (`Ok((false, result))`), or why there is none; one look at the job. The caller holds a [`result_read_turn`].
async fn load_part_or_result(
    app: &Arc<App>,
    id: &str,
    part: String,
) -> Result<(bool, String), Problem> {
    let (app, id) = (Arc::clone(app), id.to_string());
    blocking(move || {
        let job = successful_job(&app, &id)?;
        if let Some(body) = app.store.result_part(&id, &part)? {
            return Ok((true, body));
        }
        let body = app.store.result(&id)?.ok_or_else(|| no_result(&job))?;
        Ok((false, body))
    })
    .await
}

/// `GET /v1/jobs/{id}/results`: the result JSON, as `agrivib run` prints it.
pub async fn job_results(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, Problem> {
    let Path(id) = id?;
    let _turn = result_read_turn(&app).await?;
    let body = load_result(&app, &id).await?;
    Ok((
        StatusCode::OK,
        [(header::CONTENT_TYPE, "application/json")],
        body,
    )
        .into_response())
}

/// `GET /v1/jobs/{id}/timeseries.csv`: the result's time series as CSV, when the scenario
/// asked for one (`time_series`).
pub async fn job_time_series_csv(
    State(app): State<Arc<App>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Response, Problem> {
    let Path(id) = id?;
    let _turn = result_read_turn(&app).await?;
    let csv = match load_part_or_result(&app, &id, CSV_PART.to_string()).await? {
        (true, csv) => csv,
        (false, result) => blocking(move || {
            derived::stored_csv(&result)
                .map_err(Problem::internal)?
                .ok_or_else(|| {
                    Problem::new(
                        StatusCode::NOT_FOUND,
                        "no-time-series",
                        "No time series",
                        "the scenario did not ask for one: add \"time_series\": {\"rate_hz\": ...} to it",
                    )
                    .field("time_series", Value::Null)
                })
        })
        .await?,
    };
    Ok((StatusCode::OK, [(header::CONTENT_TYPE, "text/csv")], csv).into_response())
}

/// `GET /v1/jobs/{id}/plots/{channel}.svg`: the channel's time history and PSD.
pub async fn job_plot(
    State(app): State<Arc<App>>,
    path: Result<Path<(String, String)>, PathRejection>,
) -> Result<Response, Problem> {
    let Path((id, file)) = path?;
    let Some(channel) = file.strip_suffix(".svg").map(str::to_string) else {
        return Err(Problem::new(
            StatusCode::NOT_FOUND,
            "no-such-plot",
            "No such plot",
            "plots are served as {channel}.svg",
        )
        .field("channel", file));
    };
    let _turn = result_read_turn(&app).await?;
    let (_, body) = load_part_or_result(&app, &id, plot_part(&channel)).await?;
    let svg = blocking(move || {
        derived::stored_plot(&body, &channel)
            .map_err(Problem::internal)?
            .ok_or_else(|| {
                Problem::new(
                    StatusCode::NOT_FOUND,
                    "no-such-channel",
                    "No such channel",
                    format!("the result has no channel `{channel}`"),
                )
                .field("channel", channel)
            })
    })
    .await?;
    Ok((
        StatusCode::OK,
        [(header::CONTENT_TYPE, "image/svg+xml")],
        svg,
    )
        .into_response())
}
