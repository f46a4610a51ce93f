//! The engine's errors: a client's mistake in a document ([`FieldError`], naming the JSON path
//! and the value) and a run that gave no result ([`RunError`]).

use serde::Serialize;
use serde_json::Value;
use std::fmt;

/// Characters of a value shown in a [`FieldError`]'s message (`value` holds it whole).
const MAX_MESSAGE_VALUE_CHARS: usize = 120;

/// A client mistake, naming the field (JSON path like `engine.force`, `blocks[1].height` or
/// `parameters.K1`; empty for the whole document) and the value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FieldError {
    pub field: String,
    pub value: Value,
    pub reason: String,
}

impl FieldError {
    pub fn new(
        field: impl Into<String>,
        value: impl Into<Value>,
        reason: impl Into<String>,
    ) -> Self {
        FieldError {
            field: field.into(),
            value: value.into(),
            reason: reason.into(),
        }
    }

    /// The same error inside a larger document: `prefix.field` (`scenarios[2].grade`).
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = join(prefix, &self.field);
        self
    }

    /// The field, or `(document)` for the whole document.
    pub fn field_name(&self) -> &str {
        if self.field.is_empty() {
            "(document)"
        } else {
            &self.field
        }
    }
}

/// `a` + `.b`, or `a` + `[1]` when `b` starts with an index; either part may be empty.
pub(crate) fn join(prefix: &str, field: &str) -> String {
    match (prefix.is_empty(), field.is_empty()) {
        (true, _) => field.to_string(),
        (false, true) => prefix.to_string(),
        (false, false) if field.starts_with('[') => format!("{prefix}{field}"),
        (false, false) => format!("{prefix}.{field}"),
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // A message, not a copy of the document: long values are cut.
        let mut value = self.value.to_string();
        if value.chars().count() > MAX_MESSAGE_VALUE_CHARS {
            value = value
                .chars()
                .take(MAX_MESSAGE_VALUE_CHARS)
                .collect::<String>()
                + "…";
        }
        write!(f, "`{}` = {value}: {}", self.field_name(), self.reason)
    }
}

impl std::error::Error for FieldError {}

/// Why an accepted scenario did not give a result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The progress callback returned false.
    #[error("cancelled")]
    Cancelled,
    /// An internal failure (validation makes this unreachable; the message says what).
    #[error("failed: {0}")]
    Failed(String),
}

pub(crate) fn failed(e: impl fmt::Display) -> RunError {
    RunError::Failed(e.to_string())
}

/// Parses JSON text; a syntax error is a [`FieldError`] on the whole document (`field` empty)
/// giving the line and column.
pub fn parse_json(text: &str) -> Result<Value, FieldError> {
    serde_json::from_str(text)
        .map_err(|e| FieldError::new("", Value::Null, format!("not valid JSON: {e}")))
}

/// Deserializes a typed document from JSON, naming the JSON path of the first value that does
/// not fit and quoting it from `doc`.
pub fn from_value<T: serde::de::DeserializeOwned>(doc: &Value) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(doc).map_err(|e| {
        let segments: Vec<Segment> = e
            .path()
            .iter()
            .filter_map(|s| match s {
                serde_path_to_error::Segment::Seq { index } => Some(Segment::Index(*index)),
                serde_path_to_error::Segment::Map { key } => Some(Segment::Key(key.clone())),
                _ => None,
            })
            .collect();
        let message = e.inner().to_string();
        let mut field = path_text(&segments);
        let mut value = lookup(doc, &segments).cloned().unwrap_or(Value::Null);
        let reason = if let Some(name) = quoted_after(&message, "missing field ") {
            // serde stops at the object that lacks the field: name the field itself.
            field = join(&field, &name);
            value = Value::Null;
            "required".to_string()
        } else {
            message
        };
        FieldError::new(field, value, reason)
    })
}

/// One step of a JSON path.
enum Segment {
    Key(String),
    Index(usize),
}

fn path_text(segments: &[Segment]) -> String {
    segments.iter().fold(String::new(), |path, s| match s {
        Segment::Key(k) => join(&path, k),
        Segment::Index(i) => format!("{path}[{i}]"),
    })
}

fn lookup<'a>(doc: &'a Value, segments: &[Segment]) -> Option<&'a Value> {
    segments.iter().try_fold(doc, |v, s| match s {
        Segment::Key(k) => v.get(k.as_str()),
        Segment::Index(i) => v.get(*i),
    })
}

/// The `name` of a serde message like "missing field `name`".
fn quoted_after(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}
