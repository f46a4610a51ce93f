//! The OpenAPI 3.1 document of the service, served at `/v1/openapi.json`. Every request and
//! response body refers to a schema derived (schemars) from the Rust type that parses or
//! writes it, so the document cannot drift from the code; the limits come from [`super::limits`].

use super::batches::BatchSummary;
use super::catalog::schema_names;
use super::documents::{BatchAccepted, Health, JobList, ModelDocument, PresetList, StatusInfo};
use super::limits::{
    DEFAULT_PAGE_LIMIT, HEALTH_PATH, MAX_BODY_BYTES, MAX_CONCURRENT_RESULT_READS,
    MAX_IDEMPOTENCY_KEY_BYTES, MAX_PAGE_LIMIT, MAX_PREFER_WAIT_S, PROBLEM_JSON, RESULT_READ_WAIT_S,
};
use super::problem::ProblemDocument;
use crate::store::Status;
use agrivib_scenarios::schema::Components;
use agrivib_scenarios::{BatchRequest, Scenario, ScenarioRequest, ScenarioResult};
use serde_json::{json, Map, Value};
use std::sync::OnceLock;

/// The document (built once).
pub fn document() -> &'static Value {
    static DOCUMENT: OnceLock<Value> = OnceLock::new();
    DOCUMENT.get_or_init(build)
}

fn problem(c: &mut Components, description: &str) -> Value {
    json!({
        "description": description,
        "content": {PROBLEM_JSON: {"schema": c.schema::<ProblemDocument>()}}
    })
}

fn content(media_type: &str, schema: Value) -> Value {
    json!({ media_type: {"schema": schema} })
}

fn job_id_parameter() -> Value {
    json!({"name": "id", "in": "path", "required": true, "schema": {"type": "string"},
           "description": "the job's id (jobID)"})
}

/// An operation; every one but the health check may answer 401 (a server with a token).
fn operation(
    c: &mut Components,
    id: &str,
    summary: &str,
    parameters: Vec<Value>,
    request: Option<Value>,
    responses: Value,
) -> Value {
    let mut responses = responses;
    if STORE_OPERATIONS.contains(&id) {
        responses["503"] = store_unavailable(c, id);
    }
    if id != "health" {
        responses["401"] = problem(
            c,
            "the server has a token and the request does not carry it (`Authorization: Bearer <token>`)",
        );
    }
    let mut op = json!({"operationId": id, "summary": summary, "responses": responses});
    if !parameters.is_empty() {
        op["parameters"] = Value::Array(parameters);
    }
    if let Some(schema) = request {
        op["requestBody"] =
            json!({"required": true, "content": content("application/json", schema)});
    }
    if id == "health" {
        op["security"] = json!([]);
    }
    op
}

/// 202 and the errors of a submission.
fn submission_responses(c: &mut Components, accepted: Value, what: &str) -> Value {
    let retry_after =
        json!({"schema": {"type": "integer"}, "description": "seconds before polling"});
    json!({
        "202": {
            "description": what,
            "headers": {
                "Location": {"schema": {"type": "string"}, "description": "where to follow the work"},
                "Retry-After": retry_after,
                "Idempotent-Replayed": {"schema": {"type": "string", "enum": ["true"]},
                    "description": "present when the answer replays an earlier request with the same Idempotency-Key"}
            },
            "content": content("application/json", accepted)
        },
        "400": problem(c, "the body is not JSON, or a header is malformed"),
        "413": problem(c, &format!("the body is larger than {MAX_BODY_BYTES} bytes")),
        "415": problem(c, "the body is not sent as application/json"),
        "422": problem(c, "a field is unknown, of the wrong type or out of range (`field` and `value` name it), or the Idempotency-Key was used with another body"),
        "503": {
            "description": "the queue is full (`queue-full`), or the store's disk cannot take a write now (`store-unavailable`); nothing was stored",
            "headers": {"Retry-After": retry_after},
            "content": content(PROBLEM_JSON, c.schema::<ProblemDocument>())
        },
        "507": problem(c, "the store's quota (--max-store-mb) is used up (`store-full`); delete finished jobs or raise the quota; nothing was stored")
    })
}

/// The operations that read or write the job store: each may answer 503 while the store's
/// disk cannot serve it (and those reading a stored result, 503 `busy` when no turn came).
const STORE_OPERATIONS: [&str; 6] = [
    "list_jobs",
    "get_job",
    "dismiss_job",
    "get_result",
    "get_time_series_csv",
    "get_plot",
];

fn store_unavailable(c: &mut Components, id: &str) -> Value {
    let busy = if matches!(id, "get_result" | "get_time_series_csv" | "get_plot") {
        &format!(", or (`busy`) {MAX_CONCURRENT_RESULT_READS} reads of stored results were running and none ended within {RESULT_READ_WAIT_S} s")[..]
    } else {
        ""
    };
    json!({
        "description": format!("the store's disk cannot serve the request now (`store-unavailable`){busy}; nothing was changed"),
        "headers": {"Retry-After": {"schema": {"type": "integer"}, "description": "seconds before trying again"}},
        "content": content(PROBLEM_JSON, c.schema::<ProblemDocument>())
    })
}

fn paths(c: &mut Components) -> Map<String, Value> {
    let idempotency_key = json!({
        "name": "Idempotency-Key", "in": "header", "required": false,
        "schema": {"type": "string", "minLength": 1, "maxLength": MAX_IDEMPOTENCY_KEY_BYTES},
        "description": "the same key with the same body returns the first request's job(s); \
                        the same key with another body is a 422"
    });
    let status_list = Status::ALL.map(|s| s.as_str()).join(", ");
    let mut paths = Map::new();
    let mut add = |path: &str, method: &str, op: Value| {
        let entry = paths.entry(path.to_string()).or_insert_with(|| json!({}));
        entry[method] = op;
    };

    let ok = |what: &str, schema: Value| json!({"200": {"description": what, "content": content("application/json", schema)}});
    let mut r = ok(
        "up, and the store takes writes (`ok`)",
        c.schema::<Health>(),
    );
    r["503"] = json!({"description": "up, but the store cannot take new work (`degraded`, with the reason): its disk refused a write or has no room, or its quota is used up",
                      "content": content("application/json", c.schema::<Health>())});
    add(
        HEALTH_PATH,
        "get",
        operation(
            c,
            "health",
            "liveness, queue counts and the store's sizes; needs no token",
            vec![],
            None,
            r,
        ),
    );
    let r = json!({"200": {"description": "the OpenAPI document", "content": {"application/json": {"schema": {"type": "object"}}}}});
    add(
        "/v1/openapi.json",
        "get",
        operation(c, "openapi", "this document", vec![], None, r),
    );
    let mut r = json!({"200": {"description": "a JSON Schema, draft 2020-12", "content": {"application/json": {"schema": {"type": "object"}}}}});
    r["404"] = problem(c, "no such schema");
    let file = json!({"name": "file", "in": "path", "required": true, "schema": {"type": "string", "enum": schema_names()}});
    add(
        "/v1/schemas/{file}",
        "get",
        operation(
            c,
            "get_schema",
            "the JSON Schema of a document on its own (for editors and form generators)",
            vec![file],
            None,
            r,
        ),
    );
    let r = ok("the model", c.schema::<ModelDocument>());
    add(
        "/v1/model",
        "get",
        operation(
            c,
            "get_model",
            "the model: parameters with units, defaults and rules; outputs; modes at the defaults",
            vec![],
            None,
            r,
        ),
    );
    let mut r = ok(
        "the transfer functions (a frequency_response result)",
        c.schema::<agrivib_scenarios::frf::FrfResult>(),
    );
    r["400"] = problem(
        c,
        "a query parameter is unknown or out of range (named, with its value)",
    );
    let names = |list: Vec<String>| list.join(", ");
    let inputs = names(
        agrivib_model::transfer::transfer_input_table()
            .into_iter()
            .map(|i| i.name)
            .collect(),
    );
    let frf_parameters = vec![
        json!({"name": "input", "in": "query", "required": true, "schema": {"type": "string"},
               "description": format!("input names, comma-separated (at most {}): {inputs}", agrivib_scenarios::limits::MAX_FRF_INPUTS)}),
        json!({"name": "output", "in": "query", "required": true, "schema": {"type": "string"},
               "description": "output names of the model's table, comma-separated (at most 8); with `seat`, `a_seat` is added"}),
        json!({"name": "f_min", "in": "query", "schema": {"type": "number", "exclusiveMinimum": 0, "default": agrivib_scenarios::frf::DEFAULT_FRF_F_MIN_HZ}, "description": "Hz"}),
        json!({"name": "f_max", "in": "query", "schema": {"type": "number", "maximum": agrivib_scenarios::limits::MAX_FRF_FREQUENCY_HZ, "default": agrivib_scenarios::frf::DEFAULT_FRF_F_MAX_HZ}, "description": "Hz, above f_min"}),
        json!({"name": "points", "in": "query", "schema": {"type": "integer", "minimum": 2, "maximum": agrivib_scenarios::limits::MAX_FRF_POINTS, "default": agrivib_scenarios::frf::DEFAULT_FRF_POINTS}}),
        json!({"name": "spacing", "in": "query", "schema": {"type": "string", "enum": ["log", "linear"], "default": "log"}}),
        json!({"name": "speed_kmh", "in": "query", "schema": {"type": "number"}, "description": "vehicle speed, km/h (the road inputs' axle delays)"}),
        json!({"name": "seat", "in": "query", "schema": {"type": "string", "enum": ["mechanical_suspension", "air_suspension", "cushion_only"]}, "description": "a seat preset on the cab floor: adds the output a_seat"}),
    ];
    debug_assert_eq!(frf_parameters.len(), super::frf::FRF_QUERY_PARAMETERS.len());
    add(
        "/v1/model/frf",
        "get",
        operation(
            c,
            "get_model_frf",
            "transfer functions (magnitude, phase, complex values) of outputs to inputs; any \
             other query parameter is a model parameter by name (SI units)",
            frf_parameters,
            None,
            r,
        ),
    );
    let r = ok(
        "their names, descriptions and links",
        c.schema::<PresetList>(),
    );
    add(
        "/v1/scenarios",
        "get",
        operation(c, "list_presets", "the preset scenarios", vec![], None, r),
    );
    let mut r = ok("the preset's scenario document", c.schema::<Scenario>());
    r["404"] = problem(c, "no such preset");
    let name =
        json!({"name": "name", "in": "path", "required": true, "schema": {"type": "string"}});
    add(
        "/v1/scenarios/{name}",
        "get",
        operation(
            c,
            "get_preset",
            "a preset's scenario document (POST it as is, or edit it)",
            vec![name],
            None,
            r,
        ),
    );

    let accepted = c.schema::<StatusInfo>();
    let r = submission_responses(c, accepted, "stored and queued");
    let body = c.schema::<ScenarioRequest>();
    add(
        "/v1/jobs",
        "post",
        operation(
            c,
            "submit_job",
            "run one scenario (or a preset with overrides) as a job",
            vec![idempotency_key.clone()],
            Some(body),
            r,
        ),
    );
    let accepted = c.schema::<BatchAccepted>();
    let r = submission_responses(c, accepted, "every job stored and queued (all or none)");
    let body = c.schema::<BatchRequest>();
    add("/v1/batches", "post", operation(c, "submit_batch", "many jobs in one request: a list of scenarios, or one scenario swept over the values of one field or of several at once (their cartesian product), and/or named variants of it", vec![idempotency_key], Some(body), r));
    let batch_id = json!({"name": "id", "in": "path", "required": true, "schema": {"type": "string"},
           "description": "the batch's id (batchID)"});
    let mut r = ok(
        "the batch's jobs: swept values, status, key metrics per channel",
        c.schema::<BatchSummary>(),
    );
    r["404"] = problem(c, "no such batch");
    add(
        "/v1/batches/{id}",
        "get",
        operation(
            c,
            "get_batch",
            "a batch's summary table, read from its jobs",
            vec![batch_id.clone()],
            None,
            r,
        ),
    );
    let mut r = json!({"200": {"description": "the summary table", "content": {"text/csv": {"schema": {"type": "string"}}}}});
    r["404"] = problem(c, "no such batch");
    add("/v1/batches/{id}/summary.csv", "get", operation(c, "get_batch_csv", "a batch's summary table as CSV (index, jobID, status, the swept fields, then per channel rms, a_w, vdv, a8 and verdict)", vec![batch_id.clone()], None, r));
    let mut r = json!({"200": {"description": "the plot", "content": {"image/svg+xml": {"schema": {"type": "string"}}}}});
    r["400"] = problem(
        c,
        "an unknown query parameter, or a metric, channel or field the batch cannot plot",
    );
    r["404"] = problem(c, "no such batch");
    let plot_query = vec![
        batch_id,
        json!({"name": "metric", "in": "query", "schema": {"type": "string", "enum": ["rms", "weighted_rms", "vdv", "a8"]},
               "description": "default weighted_rms where the channel has it, else rms"}),
        json!({"name": "channel", "in": "query", "schema": {"type": "string"}, "description": "default a_cab, else the first channel"}),
        json!({"name": "x", "in": "query", "schema": {"type": "string"}, "description": "a swept field with numbers for values; default the first"}),
    ];
    add("/v1/batches/{id}/plot.svg", "get", operation(c, "get_batch_plot", "one metric of one channel against one swept field, a line per combination of the other swept values", plot_query, None, r));

    let mut r = ok("a page of status documents", c.schema::<JobList>());
    r["400"] = problem(c, "an unknown or invalid query parameter");
    let query = vec![
        json!({"name": "status", "in": "query", "schema": {"type": "string"},
               "description": format!("comma-separated statuses ({status_list}), or the parameter repeated")}),
        json!({"name": "batch", "in": "query", "schema": {"type": "string"}, "description": "a batchID"}),
        json!({"name": "limit", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": MAX_PAGE_LIMIT, "default": DEFAULT_PAGE_LIMIT}}),
        json!({"name": "offset", "in": "query", "schema": {"type": "integer", "minimum": 0, "default": 0}}),
    ];
    add(
        "/v1/jobs",
        "get",
        operation(
            c,
            "list_jobs",
            "the jobs, oldest first, filtered and paged",
            query,
            None,
            r,
        ),
    );

    let mut r = ok(
        "the status document (Retry-After while queued or running)",
        c.schema::<StatusInfo>(),
    );
    r["200"]["headers"] = json!({"Preference-Applied": {"schema": {"type": "string"},
        "description": "`wait=N` when the request asked to wait (`Prefer: wait=N`)"}});
    r["400"] = problem(
        c,
        &format!("the Prefer header's wait is not a whole number of seconds from 0 to {MAX_PREFER_WAIT_S} (`Prefer` names the header's value)"),
    );
    r["404"] = problem(c, "no such job");
    let prefer = json!({"name": "Prefer", "in": "header", "required": false,
        "schema": {"type": "string", "examples": ["wait=10"]},
        "description": format!("`wait=N` (RFC 7240), N from 0 to {MAX_PREFER_WAIT_S} s: the answer waits until the job is successful, failed or dismissed, or N s have passed, whichever is first (then it is the status at that moment, accepted or running); other preferences are ignored")});
    add(
        "/v1/jobs/{id}",
        "get",
        operation(
            c,
            "get_job",
            "a job's status",
            vec![job_id_parameter(), prefer],
            None,
            r,
        ),
    );
    let mut r = ok("the status document, dismissed", c.schema::<StatusInfo>());
    r["404"] = problem(c, "no such job");
    add("/v1/jobs/{id}", "delete", operation(c, "dismiss_job", "cancel a queued or running job (it becomes dismissed); delete a finished one and its results", vec![job_id_parameter()], None, r));
    let mut r = ok(
        "the result (a run; a compare of coupled and road only, and of its named variants with their ratios to the first; or transfer functions)",
        c.schema::<ScenarioResult>(),
    );
    r["404"] = problem(c, "no such job; result-not-ready (with Retry-After) while queued or running; no-result if it failed or was dismissed");
    add(
        "/v1/jobs/{id}/results",
        "get",
        operation(
            c,
            "get_result",
            "the result of a successful job (the JSON `agrivib run` prints)",
            vec![job_id_parameter()],
            None,
            r,
        ),
    );
    let mut r = json!({"200": {"description": "the time series", "content": {"text/csv": {"schema": {"type": "string"}}}}});
    r["404"] = problem(
        c,
        "no such job, result not ready, or the scenario asked for no time series",
    );
    add("/v1/jobs/{id}/timeseries.csv", "get", operation(c, "get_time_series_csv", "the time series of a successful job as CSV (time_s, then one column per channel; a compare gives coupled.* and road_only.*, and variant.<name>.* for its variants)", vec![job_id_parameter()], None, r));
    let mut r = json!({"200": {"description": "the plot", "content": {"image/svg+xml": {"schema": {"type": "string"}}}}});
    r["404"] = problem(c, "no such job, result not ready, or no such channel");
    let file = json!({"name": "file", "in": "path", "required": true, "schema": {"type": "string", "pattern": "\\.svg$"}});
    add(
        "/v1/jobs/{id}/plots/{file}",
        "get",
        operation(
            c,
            "get_plot",
            "a channel's time history and PSD as SVG; file is `{channel}.svg`",
            vec![job_id_parameter(), file],
            None,
            r,
        ),
    );
    // A path parameter that is not UTF-8 once percent-decoded is refused before any handler.
    for (path, operations) in paths.iter_mut().filter(|(p, _)| p.contains('{')) {
        for op in operations
            .as_object_mut()
            .into_iter()
            .flat_map(|o| o.values_mut())
        {
            op["responses"]["400"] =
                problem(c, &format!("a path parameter of {path} is not valid UTF-8"));
        }
    }
    paths
}

fn build() -> Value {
    let mut components = Components::default();
    let paths = paths(&mut components);
    json!({
        "openapi": "3.1.0",
        "jsonSchemaDialect": "https://json-schema.org/draft/2020-12/schema",
        "info": {
            "title": "agrivib scenario server",
            "version": env!("CARGO_PKG_VERSION"),
            "description": "Runs ride-vibration scenarios of the 11-DOF agricultural-vehicle model as \
                            asynchronous jobs (OGC API – Processes style). Errors are RFC 9457 \
                            problem+json naming the offending field and value."
        },
        "servers": [{"url": "/"}],
        "security": [{"bearer": []}],
        "paths": paths,
        "components": {
            "securitySchemes": {"bearer": {"type": "http", "scheme": "bearer",
                "description": "required when the server runs with --token or AGRIVIB_TOKEN"}},
            "schemas": components.into_definitions(),
        }
    })
}
