//! The one shape an error leaves the server in: RFC 9457 `application/problem+json`
//! ([`ProblemDocument`]), with the offending field and value where there is one. Handlers
//! return [`Problem`]; [`problem_layer`] re-renders every error response, axum's own
//! rejections and unknown routes included, with the request path as `instance`.

use super::limits::{MAX_BODY_BYTES, MAX_REJECTION_TEXT, PROBLEM_JSON};
use crate::store::space::DISK_RETRY_AFTER_S;
use crate::store::StoreError;
use agrivib_scenarios::FieldError;
use axum::body::Body;
use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::extract::Request;
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// OGC API – Processes' exception types, where the spec has one.
const OGC_EXCEPTIONS: &str = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/";

/// An RFC 9457 problem document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProblemDocument {
    /// `urn:agrivib:problem:<kind>`, or an OGC API – Processes exception URI.
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What is wrong, naming the field and the value.
    pub detail: String,
    /// The request path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// The offending field: a JSON path into the body (`engine.force`, `scenarios[2].grade`),
    /// a query parameter or a header.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The offending value (present whenever `field` is, possibly null).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<Value>,
}

/// An RFC 9457 problem: the only shape an error leaves the server in.
#[derive(Debug, Clone)]
pub struct Problem {
    pub status: StatusCode,
    /// The last segment of the type URI (`invalid-field`, `no-such-job`, …).
    pub kind: &'static str,
    pub title: &'static str,
    pub detail: String,
    /// The offending field (a JSON path into the body, a query parameter or a header) and its
    /// value (boxed: the error stays small on the happy path's `Result`).
    pub field: Option<Box<(String, Value)>>,
    pub retry_after_s: Option<u64>,
}

impl Problem {
    pub fn new(
        status: StatusCode,
        kind: &'static str,
        title: &'static str,
        detail: impl Into<String>,
    ) -> Problem {
        Problem {
            status,
            kind,
            title,
            detail: detail.into(),
            field: None,
            retry_after_s: None,
        }
    }

    pub fn field(mut self, field: impl Into<String>, value: impl Into<Value>) -> Problem {
        self.field = Some(Box::new((field.into(), value.into())));
        self
    }

    pub fn retry_after(mut self, seconds: u64) -> Problem {
        self.retry_after_s = Some(seconds);
        self
    }

    pub fn internal(detail: impl Into<String>) -> Problem {
        Problem::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal server error",
            detail,
        )
    }

    pub fn no_such_job(id: &str) -> Problem {
        Problem::new(
            StatusCode::NOT_FOUND,
            "no-such-job",
            "No such job",
            format!("there is no job `{id}`"),
        )
        .field("jobID", id)
    }

    pub fn invalid_query(field: &str, value: &str, reason: &str) -> Problem {
        Problem::new(
            StatusCode::BAD_REQUEST,
            "invalid-query",
            "Invalid query parameter",
            format!("`{field}` = {value:?}: {reason}"),
        )
        .field(field, value)
    }

    pub fn type_uri(&self) -> String {
        match self.kind {
            "no-such-job" | "result-not-ready" => format!("{OGC_EXCEPTIONS}{}", self.kind),
            kind => format!("urn:agrivib:problem:{kind}"),
        }
    }

    /// The problem+json document, with `instance` (the request path) when known.
    pub fn document(&self, instance: Option<&str>) -> ProblemDocument {
        ProblemDocument {
            kind: self.type_uri(),
            title: self.title.to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            instance: instance.map(str::to_string),
            field: self.field.as_ref().map(|f| f.0.clone()),
            value: self.field.as_ref().map(|f| f.1.clone()),
        }
    }

    fn body(&self, instance: Option<&str>) -> String {
        serde_json::to_string(&self.document(instance)).expect("a problem serialises")
    }
}

impl From<FieldError> for Problem {
    fn from(e: FieldError) -> Problem {
        Problem::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid-field",
            "Invalid field",
            e.to_string(),
        )
        .field(e.field, e.value)
    }
}

impl From<StoreError> for Problem {
    /// The disk's trouble is a 503 with `Retry-After` (the request may succeed later), a full
    /// store a 507; anything else is the server's own failure.
    fn from(e: StoreError) -> Problem {
        match e {
            StoreError::Full(reason) => Problem::new(
                StatusCode::INSUFFICIENT_STORAGE,
                "store-full",
                "Store full",
                reason,
            ),
            e if e.is_disk_trouble() => Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "store-unavailable",
                "Store unavailable",
                format!(
                    "the job store cannot write now ({e}); nothing was changed; try again later"
                ),
            )
            .retry_after(DISK_RETRY_AFTER_S),
            e => Problem::internal(e.to_string()),
        }
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let mut response = (self.status, self.body(None)).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(seconds) = self.retry_after_s {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(seconds));
        }
        if self.status == StatusCode::PAYLOAD_TOO_LARGE {
            // The rest of the body is not read, so the connection cannot carry another
            // request: say so, or a client reuses it and loses its next request.
            headers.insert(header::CONNECTION, HeaderValue::from_static("close"));
        }
        // The layer re-renders it with the instance it knows.
        response.extensions_mut().insert(self);
        response
    }
}

fn rejection_problem(status: StatusCode, text: String) -> Problem {
    let (kind, title) = match status {
        StatusCode::NOT_FOUND => ("not-found", "Not found"),
        StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", "Method not allowed"),
        StatusCode::PAYLOAD_TOO_LARGE => ("body-too-large", "Request body too large"),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => ("unsupported-media-type", "Unsupported media type"),
        s if s.is_server_error() => ("internal", "Internal server error"),
        _ => ("bad-request", "Bad request"),
    };
    let detail = if text.trim().is_empty() {
        status.canonical_reason().unwrap_or("error").to_string()
    } else {
        text
    };
    Problem::new(status, kind, title, detail)
}

impl From<BytesRejection> for Problem {
    fn from(rejection: BytesRejection) -> Problem {
        if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
            return Problem::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                "body-too-large",
                "Request body too large",
                format!("the request body is larger than {MAX_BODY_BYTES} bytes"),
            )
            .field("body", format!("> {MAX_BODY_BYTES} bytes"));
        }
        rejection_problem(rejection.status(), rejection.body_text())
    }
}

impl From<PathRejection> for Problem {
    fn from(rejection: PathRejection) -> Problem {
        rejection_problem(StatusCode::BAD_REQUEST, rejection.body_text())
    }
}

impl From<QueryRejection> for Problem {
    fn from(rejection: QueryRejection) -> Problem {
        Problem::new(
            StatusCode::BAD_REQUEST,
            "invalid-query",
            "Invalid query string",
            rejection.body_text(),
        )
    }
}

/// Marks an error status whose body is a document of its own (a degraded `/healthz`), which
/// [`problem_layer`] leaves as it is.
#[derive(Debug, Clone, Copy)]
pub struct DocumentAnswer;

/// The outermost layer: every error response becomes problem+json with `instance` set. A
/// handler's [`Problem`] is re-rendered; an error that axum made itself (unknown route, wrong
/// method, a rejection not mapped) is converted, keeping its headers (`Allow`).
pub async fn problem_layer(request: Request, next: Next) -> Response {
    let instance = request.uri().path().to_string();
    let response = next.run(request).await;
    let status = response.status();
    if let Some(problem) = response.extensions().get::<Problem>().cloned() {
        let (mut parts, _) = response.into_parts();
        parts.extensions.remove::<Problem>();
        parts.headers.remove(header::CONTENT_LENGTH);
        return Response::from_parts(parts, Body::from(problem.body(Some(&instance))));
    }
    if !(status.is_client_error() || status.is_server_error())
        || response.extensions().get::<DocumentAnswer>().is_some()
    {
        return response;
    }
    let (mut parts, body) = response.into_parts();
    let text = axum::body::to_bytes(body, MAX_REJECTION_TEXT)
        .await
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .unwrap_or_default();
    let problem = rejection_problem(status, text);
    parts
        .headers
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, Body::from(problem.body(Some(&instance))))
}
