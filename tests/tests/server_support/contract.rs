//! Every answer the HTTP tests receive is held to the server's own OpenAPI document: the path
//! and method are documented (or the answer is a problem document), the status code is
//! documented for the operation, the media type is the documented one, and a JSON body
//! validates against the documented schema (JSON Schema 2020-12, `$ref`s resolved in the
//! document). A request body that the server accepts (202) validates against the documented
//! request schema. The document is the server crate's own (`agrivib::http::openapi`), the
//! one `/v1/openapi.json` serves.

use jsonschema::Validator;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

fn document() -> &'static Value {
    agrivib::http::openapi::document()
}

/// A validator for a schema of the document, compiled once.
fn validator(schema: &Value) -> std::sync::Arc<Validator> {
    static CACHE: OnceLock<Mutex<HashMap<String, std::sync::Arc<Validator>>>> = OnceLock::new();
    let key = schema.to_string();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(v) = cache.lock().unwrap().get(&key) {
        return v.clone();
    }
    let root = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "allOf": [schema],
        "components": document()["components"],
    });
    let compiled = std::sync::Arc::new(
        jsonschema::options()
            .with_draft(jsonschema::Draft::Draft202012)
            .build(&root)
            .unwrap_or_else(|e| panic!("the document's schema {schema} does not compile: {e}")),
    );
    cache.lock().unwrap().insert(key, compiled.clone());
    compiled
}

fn check_schema(what: &str, schema: &Value, instance: &Value) {
    let errors: Vec<String> = validator(schema)
        .iter_errors(instance)
        .take(5)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    let shown: String = instance.to_string().chars().take(600).collect();
    assert!(
        errors.is_empty(),
        "{what} does not match its documented schema {schema}: {errors:?}\n{shown}"
    );
}

/// The documented path template that `path` (no query) is an instance of.
fn template(path: &str) -> Option<&'static str> {
    let segments: Vec<&str> = path.split('/').collect();
    document()["paths"].as_object()?.keys().find_map(|t| {
        let parts: Vec<&str> = t.split('/').collect();
        let fits = parts.len() == segments.len()
            && parts
                .iter()
                .zip(&segments)
                .all(|(p, s)| (p.starts_with('{') && !s.is_empty()) || p == s);
        fits.then_some(t.as_str())
    })
}

fn media_type(content_type: Option<&str>) -> String {
    content_type
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

/// Checks an answer against the document; `request` is the body sent, if any.
pub fn check(
    method: &str,
    path: &str,
    request: &[u8],
    status: u16,
    content_type: Option<&str>,
    body: &str,
) {
    let what = format!("{method} {path} → {status}");
    let path = path.split('?').next().unwrap_or("");
    let media = media_type(content_type);
    let operation = template(path).and_then(|t| {
        let op = &document()["paths"][t][method.to_ascii_lowercase()];
        op.is_object().then_some(op)
    });
    let Some(operation) = operation else {
        // No such route or method: the answer is a problem document (404, 405, …).
        assert_eq!(media, "application/problem+json", "{what}: {body}");
        let problem = document()["paths"]["/v1/jobs/{id}"]["get"]["responses"]["404"]["content"]
            ["application/problem+json"]["schema"]
            .clone();
        check_schema(&what, &problem, &serde_json::from_str(body).unwrap());
        return;
    };
    let response = &operation["responses"][status.to_string()];
    assert!(
        response.is_object(),
        "{what}: status {status} is not documented for this operation (documented: {:?}): {body}",
        operation["responses"]
            .as_object()
            .map(|r| r.keys().collect::<Vec<_>>())
    );
    if let Some(content) = response["content"].as_object() {
        let Some(entry) = content.get(&media) else {
            panic!(
                "{what}: media type {media:?} is not documented ({:?})",
                content.keys().collect::<Vec<_>>()
            );
        };
        if media.ends_with("json") {
            let instance: Value = serde_json::from_str(body)
                .unwrap_or_else(|e| panic!("{what}: the {media} body is not JSON: {e}"));
            check_schema(&what, &entry["schema"], &instance);
        }
    }
    if status == 202 {
        let schema = &operation["requestBody"]["content"]["application/json"]["schema"];
        let sent: Value = serde_json::from_slice(request).expect("an accepted body is JSON");
        check_schema(&format!("{what}: the request body"), schema, &sent);
    }
}
