//! Request bodies and headers: the JSON of a POST, the `Idempotency-Key`, `Prefer: wait`, and the canonical
//! form of a body that decides whether two requests are the same.

use super::limits::{MAX_IDEMPOTENCY_KEY_BYTES, MAX_PREFER_WAIT_S};
use super::problem::Problem;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::http::{header, HeaderMap, StatusCode};
use serde_json::Value;

/// A new job or batch id: 128 random bits in the UUID v4 layout.
pub fn new_id() -> String {
    let mut bytes: [u8; 16] = rand::random();
    bytes[6] = (bytes[6] & 0x0f) | 0x40;
    bytes[8] = (bytes[8] & 0x3f) | 0x80;
    let hex: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// JSON with object keys sorted at every level: the form whose equality means "same body".
pub fn canonical_json(value: &Value) -> String {
    match value {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            let members: Vec<String> = keys
                .into_iter()
                .map(|k| format!("{}:{}", Value::String(k.clone()), canonical_json(&map[k])))
                .collect();
            format!("{{{}}}", members.join(","))
        }
        Value::Array(items) => format!(
            "[{}]",
            items
                .iter()
                .map(canonical_json)
                .collect::<Vec<_>>()
                .join(",")
        ),
        other => other.to_string(),
    }
}

/// The JSON document of a POST: `Content-Type: application/json` (or `…+json`), at most
/// [`MAX_BODY_BYTES`], valid JSON.
pub fn json_body(
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Value, Problem> {
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .map(|v| String::from_utf8_lossy(v.as_bytes()).into_owned());
    let essence = content_type.as_deref().map(|v| {
        v.split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase()
    });
    let is_json = essence.as_deref().is_some_and(|e| {
        e == "application/json" || (e.starts_with("application/") && e.ends_with("+json"))
    });
    if !is_json {
        return Err(Problem::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-media-type",
            "Unsupported media type",
            "the body must be JSON, sent with `Content-Type: application/json`",
        )
        .field("Content-Type", content_type.unwrap_or_default()));
    }
    let bytes = body?;
    if bytes.is_empty() {
        return Err(Problem::new(
            StatusCode::BAD_REQUEST,
            "invalid-json",
            "Invalid JSON",
            "the request body is empty",
        )
        .field("body", ""));
    }
    serde_json::from_slice(&bytes).map_err(|e| {
        Problem::new(
            StatusCode::BAD_REQUEST,
            "invalid-json",
            "Invalid JSON",
            format!("the body is not valid JSON: {e}"),
        )
        .field("body", format!("line {}, column {}", e.line(), e.column()))
    })
}

/// The `Idempotency-Key` header, if any, checked.
pub fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, Problem> {
    let Some(value) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let invalid = |reason: &str| {
        Problem::new(
            StatusCode::BAD_REQUEST,
            "invalid-header",
            "Invalid header",
            format!("Idempotency-Key: {reason}"),
        )
        .field(
            "Idempotency-Key",
            String::from_utf8_lossy(value.as_bytes()).into_owned(),
        )
    };
    let key = value
        .to_str()
        .map_err(|_| invalid("must be visible ASCII"))?
        .trim();
    if key.is_empty() || key.len() > MAX_IDEMPOTENCY_KEY_BYTES {
        return Err(invalid(&format!(
            "must be 1 to {MAX_IDEMPOTENCY_KEY_BYTES} characters"
        )));
    }
    Ok(Some(key.to_string()))
}

/// The `wait` preference of a status request (`Prefer: wait=N`, RFC 7240 §4.3): how long
/// to hold the answer for the job to end, at most [`MAX_PREFER_WAIT_S`] s. Other preferences
/// in the header are ignored; a `wait` that is not a whole number of seconds in range is a 400
/// naming the header and its value.
pub fn prefer_wait(headers: &HeaderMap) -> Result<Option<u64>, Problem> {
    for value in headers.get_all("prefer") {
        let text = String::from_utf8_lossy(value.as_bytes()).into_owned();
        for preference in text.split(',') {
            // A preference's parameters (`; …`) are not the wait's.
            let token = preference.split(';').next().unwrap_or("").trim();
            let Some((name, seconds)) = token.split_once('=') else {
                continue;
            };
            if !name.trim().eq_ignore_ascii_case("wait") {
                continue;
            }
            let seconds = seconds.trim().trim_matches('"');
            return match seconds.parse::<u64>() {
                Ok(n) if n <= MAX_PREFER_WAIT_S && seconds.bytes().all(|b| b.is_ascii_digit()) => {
                    Ok(Some(n))
                }
                _ => Err(Problem::new(
                    StatusCode::BAD_REQUEST,
                    "invalid-header",
                    "Invalid header",
                    format!(
                        "Prefer: wait must be a whole number of seconds from 0 to \
                         {MAX_PREFER_WAIT_S}, not `{seconds}`"
                    ),
                )
                .field("Prefer", text.clone())),
            };
        }
    }
    Ok(None)
}

/// What an idempotency key is bound to: the route and the canonical body.
pub fn fingerprint(path: &str, document: &Value) -> String {
    format!("POST {path}\n{}", canonical_json(document))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_json_ignores_key_order_and_spacing() {
        let a: Value = serde_json::from_str(r#"{"b": [1, {"d": 2, "c": 3}], "a": "x"}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"a":"x","b":[1,{"c":3,"d":2}]}"#).unwrap();
        assert_eq!(canonical_json(&a), canonical_json(&b));
        assert_eq!(canonical_json(&b), r#"{"a":"x","b":[1,{"c":3,"d":2}]}"#);
    }

    #[test]
    fn ids_look_like_uuid_v4() {
        let id = new_id();
        assert_eq!(id.len(), 36);
        assert_eq!(&id[14..15], "4");
        assert_ne!(id, new_id());
    }
}
