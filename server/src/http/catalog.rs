//! The read-only documents: the presets, the model, the JSON Schemas, the OpenAPI document
//! and the health check.

use super::documents::{Health, HealthStatus, Link, ModelDocument, PresetEntry, PresetList};
use super::problem::{DocumentAnswer, Problem};
use super::{json_response, openapi, App};
use crate::store::StoreError;
use agrivib_scenarios::{preset_document, preset_names, schema};
use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::Response;
use serde_json::Value;
use std::sync::{Arc, OnceLock};

/// `GET /v1/scenarios`
pub async fn presets() -> Response {
    let scenarios = preset_names()
        .into_iter()
        .map(|name| PresetEntry {
            name: name.to_string(),
            description: agrivib_scenarios::request::preset_scenario(name)
                .and_then(|s| s.description),
            links: vec![Link::new(
                format!("/v1/scenarios/{name}"),
                "self",
                "application/json",
                name,
            )],
        })
        .collect();
    json_response(StatusCode::OK, &PresetList { scenarios })
}

/// `GET /v1/scenarios/{name}`: the preset's document, ready to POST (and to edit).
pub async fn preset(name: Result<Path<String>, PathRejection>) -> Result<Response, Problem> {
    let Path(name) = name?;
    let document = preset_document(&name).ok_or_else(|| {
        Problem::new(
            StatusCode::NOT_FOUND,
            "no-such-scenario",
            "No such scenario",
            format!(
                "there is no preset `{name}`; known: {}",
                preset_names().join(", ")
            ),
        )
        .field("name", name.as_str())
    })?;
    Ok(json_response(StatusCode::OK, &document))
}

/// The model's parameters (units, defaults, rules), outputs and modes at the defaults.
pub fn model_document() -> &'static ModelDocument {
    static DOCUMENT: OnceLock<ModelDocument> = OnceLock::new();
    DOCUMENT.get_or_init(|| {
        let defaults = agrivib_model::Parameters::default();
        ModelDocument {
            parameters: agrivib_model::PARAMETER_TABLE.to_vec(),
            outputs: agrivib_model::output_table(),
            natural_frequencies_hz: agrivib_model::Vehicle::new(&defaults)
                .map(|v| agrivib_model::response::natural_frequencies(&v).to_vec())
                .unwrap_or_default(),
            damped_modes: agrivib_model::StateSpace::new(&defaults)
                .map(|s| agrivib_model::response::damped_modes(&s))
                .unwrap_or_default(),
            static_tyre_loads_n: agrivib_model::Vehicle::new(&defaults)
                .map(|v| v.static_loads.to_vec())
                .unwrap_or_default(),
        }
    })
}

/// `GET /v1/model`
pub async fn model() -> Response {
    json_response(StatusCode::OK, model_document())
}

/// `GET /v1/openapi.json`
pub async fn openapi() -> Response {
    json_response(StatusCode::OK, openapi::document())
}

/// The schema files served under `/v1/schemas/`.
fn schemas() -> &'static [(&'static str, Value)] {
    static SCHEMAS: OnceLock<Vec<(&'static str, Value)>> = OnceLock::new();
    SCHEMAS.get_or_init(schema::standalone_schemas)
}

/// The names of the schema files, for the OpenAPI document.
pub fn schema_names() -> Vec<&'static str> {
    schemas().iter().map(|(name, _)| *name).collect()
}

/// `GET /v1/schemas/{file}`: a document's JSON Schema (draft 2020-12) on its own.
pub async fn schema_file(file: Result<Path<String>, PathRejection>) -> Result<Response, Problem> {
    let Path(file) = file?;
    let (_, schema) = schemas()
        .iter()
        .find(|(name, _)| *name == file)
        .ok_or_else(|| {
            Problem::new(
                StatusCode::NOT_FOUND,
                "no-such-schema",
                "No such schema",
                format!(
                    "there is no schema `{file}`; known: {}",
                    schema_names().join(", ")
                ),
            )
            .field("file", file.as_str())
        })?;
    Ok(json_response(StatusCode::OK, schema))
}

/// `GET /healthz`: unauthenticated; the queue's counts and the store's sizes; `503` and
/// `degraded` with the reason while the store cannot take new work.
pub async fn health(State(app): State<Arc<App>>) -> Response {
    let store = Arc::clone(&app.store);
    let usage = tokio::task::spawn_blocking(move || store.usage())
        .await
        .unwrap_or_else(|e| Err(StoreError::Unavailable(e.to_string())));
    let (store, read_error) = match usage {
        Ok(usage) => (Some(usage), None),
        Err(e) => (None, Some(format!("the store cannot be read: {e}"))),
    };
    let reason = app
        .store
        .condition()
        .map(|c| c.reason().to_string())
        .or(read_error);
    let (code, status) = match reason {
        None => (StatusCode::OK, HealthStatus::Ok),
        Some(_) => (StatusCode::SERVICE_UNAVAILABLE, HealthStatus::Degraded),
    };
    let mut response = json_response(
        code,
        &Health {
            status,
            reason,
            queue: app.queue.snapshot(),
            store,
        },
    );
    response.extensions_mut().insert(DocumentAnswer);
    response
}
