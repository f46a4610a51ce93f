//! `GET /v1/model/frf?input=…&output=…&f_min=…&f_max=…&points=…`: transfer functions of the
//! model, answered at once (no job): the query becomes a `frequency_response` scenario
//! (`agrivib_scenarios::frf`), validated and run as a job would be, and the answer is its
//! result. Its cost is bounded by the points cap (at most `MAX_FRF_POINTS` × 8 inputs
//! factorisations, some ms each thousand).
//!
//! Query parameters: `input` and `output` (required; a comma-separated list each, or the
//! parameter repeated), `f_min`, `f_max` (Hz), `points`, `spacing` (`log`, `linear`),
//! `speed_kmh`, `seat` (a seat preset: adds `a_seat`), and any parameter of the model's table
//! (`GET /v1/model`) by name in SI units, as a scenario's `parameters` takes them. A bad value
//! is a 400 naming the query parameter and its value.

use super::problem::Problem;
use super::{blocking, json_response};
use agrivib_scenarios::{FieldError, Scenario};
use axum::extract::rejection::QueryRejection;
use axum::extract::Query;
use axum::http::StatusCode;
use axum::response::Response;
use serde_json::{json, Map, Value};

/// The query parameters that are not model parameters.
pub const FRF_QUERY_PARAMETERS: [&str; 8] = [
    "input",
    "output",
    "f_min",
    "f_max",
    "points",
    "spacing",
    "speed_kmh",
    "seat",
];

/// `GET /v1/model/frf`
pub async fn model_frf(
    query: Result<Query<Vec<(String, String)>>, QueryRejection>,
) -> Result<Response, Problem> {
    let Query(pairs) = query?;
    let document = scenario_document(&pairs)?;
    let scenario = Scenario::from_value(&document).map_err(query_problem)?;
    let result = blocking(move || {
        agrivib_scenarios::run(&scenario, &mut |_| true)
            .map_err(|e| Problem::internal(format!("the frequency response failed: {e}")))
    })
    .await?;
    Ok(json_response(StatusCode::OK, &result))
}

/// A number of the query: finite.
fn number(name: &str, value: &str) -> Result<f64, Problem> {
    value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| Problem::invalid_query(name, value, "must be a finite number"))
}

/// The `frequency_response` scenario of the query.
fn scenario_document(pairs: &[(String, String)]) -> Result<Value, Problem> {
    let mut inputs = Vec::new();
    let mut outputs = Vec::new();
    let mut request = Map::new();
    let mut parameters = Map::new();
    let mut document = json!({"kind": "frequency_response"});
    let mut seen: Vec<&str> = Vec::new();
    for (name, value) in pairs {
        let list = name == "input" || name == "output";
        if !list && seen.contains(&name.as_str()) {
            return Err(Problem::invalid_query(name, value, "given twice"));
        }
        seen.push(name);
        let split = || {
            value
                .split(',')
                .map(str::trim)
                .filter(|p| !p.is_empty())
                .map(|p| Value::String(p.to_string()))
        };
        match name.as_str() {
            "input" => inputs.extend(split()),
            "output" => outputs.extend(split()),
            "f_min" => {
                request.insert("f_min_hz".into(), json!(number(name, value)?));
            }
            "f_max" => {
                request.insert("f_max_hz".into(), json!(number(name, value)?));
            }
            "points" => {
                let points: u64 = value.trim().parse().map_err(|_| {
                    Problem::invalid_query(name, value, "must be a whole number of frequencies")
                })?;
                request.insert("points".into(), json!(points));
            }
            "spacing" => {
                request.insert("spacing".into(), json!(value));
            }
            "speed_kmh" => document["speed_kmh"] = json!(number(name, value)?),
            "seat" => document["seat"] = json!({"preset": value}),
            parameter => {
                parameters.insert(parameter.to_string(), json!(number(name, value)?));
            }
        }
    }
    for (name, list) in [("input", &inputs), ("output", &outputs)] {
        if list.is_empty() {
            return Err(Problem::invalid_query(
                name,
                "",
                "required: one name or a comma-separated list",
            ));
        }
    }
    request.insert("inputs".into(), Value::Array(inputs));
    document["frequency_response"] = Value::Object(request);
    document["outputs"] = Value::Array(outputs);
    document["parameters"] = Value::Object(parameters);
    Ok(document)
}

/// A scenario's field error as the query parameter that set it: 400, naming it and its value.
fn query_problem(e: FieldError) -> Problem {
    let field = e.field.as_str();
    let name = if let Some(rest) = field.strip_prefix("frequency_response.") {
        match rest.split(['[', '.']).next().unwrap_or(rest) {
            "inputs" => "input",
            "f_min_hz" => "f_min",
            "f_max_hz" => "f_max",
            other => other,
        }
        .to_string()
    } else if field.starts_with("outputs") {
        "output".to_string()
    } else if let Some(parameter) = field.strip_prefix("parameters.") {
        parameter.to_string()
    } else if field.starts_with("seat") {
        "seat".to_string()
    } else {
        field.to_string()
    };
    let value = match &e.value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    Problem::new(
        StatusCode::BAD_REQUEST,
        "invalid-query",
        "Invalid query parameter",
        format!("`{name}` = {value:?}: {}", e.reason),
    )
    .field(name, e.value)
}
