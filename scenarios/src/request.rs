//! What a client sends: a scenario or a preset with overrides ([`ScenarioRequest`]), and
//! batches of them ([`BatchRequest`]: a list, or a base scenario swept and varied,
//! [`crate::sweep`]). The
//! presets are the files in `scenarios/presets/`, embedded at build time (the files are the
//! one source).

use crate::document::Scenario;
use crate::error::{from_value, FieldError};
use crate::limits::MAX_BATCH;
pub use crate::sweep::{BatchSweep, Sweep, SweepSpec, Variant};
use crate::validate::check_batch_work;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

/// The presets: name and document text.
const PRESETS: [(&str, &str); 4] = [
    (
        "paper-random-road-d-30kmh",
        include_str!("../presets/paper-random-road-d-30kmh.json"),
    ),
    (
        "paper-random-road-d-30kmh-road-only",
        include_str!("../presets/paper-random-road-d-30kmh-road-only.json"),
    ),
    (
        "paper-two-block-10kmh",
        include_str!("../presets/paper-two-block-10kmh.json"),
    ),
    (
        "paper-coupled-vs-road-only",
        include_str!("../presets/paper-coupled-vs-road-only.json"),
    ),
];

/// The presets' names, in a fixed order.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(name, _)| *name).collect()
}

/// A preset's document as written in its file.
pub fn preset_document(name: &str) -> Option<Value> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| serde_json::from_str(text).expect("the presets are valid JSON (tested)"))
}

/// A preset's scenario document (as written, not yet validated).
pub fn preset_scenario(name: &str) -> Option<Scenario> {
    preset_document(name).map(|doc| from_value(&doc).expect("the presets parse (tested)"))
}

/// A preset, by name, with its scenario changed by a JSON merge patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PresetRequest {
    /// A preset's name (`GET /v1/scenarios`).
    #[schemars(extend("enum" = preset_names()))]
    pub preset: String,
    /// A JSON merge patch (RFC 7396) applied to the preset's scenario: objects merge
    /// recursively, `null` removes a member (back to its default), other values replace.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overrides: Option<Map<String, Value>>,
}

/// A job: a full scenario, or a preset with overrides. The two are told apart by the
/// `preset` member, which a scenario does not have.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum ScenarioRequest {
    Preset(PresetRequest),
    Scenario(Box<Scenario>),
}

impl ScenarioRequest {
    /// Parses and validates a request into the scenario it asks for.
    pub fn scenario_from(doc: &Value) -> Result<Scenario, FieldError> {
        Scenario::from_value(&Self::scenario_document(doc)?)
    }

    /// The full scenario document of a request: a scenario as given, or the preset's file
    /// with the overrides merged; not yet validated (a sweep sets its field in it).
    pub fn scenario_document(doc: &Value) -> Result<Value, FieldError> {
        if doc.get("preset").is_none() {
            return Ok(doc.clone());
        }
        let request: PresetRequest = from_value(doc)?;
        let mut scenario = preset_document(&request.preset).ok_or_else(|| {
            FieldError::new(
                "preset",
                request.preset.as_str(),
                format!(
                    "unknown preset (the presets are {})",
                    preset_names().join(", ")
                ),
            )
        })?;
        if let Some(patch) = request.overrides {
            merge_patch(&mut scenario, &Value::Object(patch));
        }
        Ok(scenario)
    }
}

/// A JSON merge patch (RFC 7396): objects merge recursively, `null` removes a member, any other
/// value replaces.
pub fn merge_patch(target: &mut Value, patch: &Value) {
    let Value::Object(patch) = patch else {
        *target = patch.clone();
        return;
    };
    if !target.is_object() {
        *target = Value::Object(Map::new());
    }
    let target = target.as_object_mut().expect("made an object");
    for (key, value) in patch {
        if value.is_null() {
            target.remove(key);
        } else {
            merge_patch(target.entry(key.clone()).or_insert(Value::Null), value);
        }
    }
}

/// A batch given as a list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BatchList {
    /// 1 to 100 scenarios or presets.
    #[schemars(with = "Vec<ScenarioRequest>", length(min = 1, max = MAX_BATCH))]
    pub scenarios: Vec<Value>,
}

/// `POST /v1/batches`: a list of scenarios, or a base scenario with a sweep and/or variants;
/// told apart by the `scenarios` member.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum BatchRequest {
    List(BatchList),
    Sweep(BatchSweep),
}

impl BatchRequest {
    /// Expands a batch request into validated scenarios (at most [`MAX_BATCH`]). Errors name
    /// the item: `scenarios[2].speed_kmh`, `base.grade`, `sweep.values[3]`,
    /// `sweep[1].values[0]`, `variants[0].name` (the reason then names the field inside).
    pub fn scenarios_from(doc: &Value) -> Result<Vec<Scenario>, FieldError> {
        if !doc.is_object() {
            return Err(FieldError::new(
                "",
                doc.clone(),
                "must be a JSON object: {\"scenarios\": [...]} or {\"base\": ..., \"sweep\": {\"field\", \"values\"}}",
            ));
        }
        let length_error = |field: &str, values: &[Value]| {
            FieldError::new(
                field,
                values.to_vec(),
                format!(
                    "must be an array of 1 to {MAX_BATCH} entries (has {})",
                    values.len()
                ),
            )
        };
        if doc.get("scenarios").is_some() || doc.get("base").is_none() {
            let list: BatchList = from_value(doc)?;
            if !(1..=MAX_BATCH).contains(&list.scenarios.len()) {
                return Err(length_error("scenarios", &list.scenarios));
            }
            let scenarios: Vec<Scenario> = list
                .scenarios
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    ScenarioRequest::scenario_from(item)
                        .map_err(|e| e.within(&format!("scenarios[{i}]")))
                })
                .collect::<Result<_, _>>()?;
            check_batch_work(&scenarios, "scenarios", &json!(list.scenarios))?;
            return Ok(scenarios);
        }
        let batch: BatchSweep = from_value(doc)?;
        batch.scenarios()
    }
}

/// One step of a path: an object key or an array index.
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// Splits `a.b[2].c` (or `a.b.2.c`) into steps.
fn path_steps(path: &str) -> Option<Vec<Step<'_>>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() && rest.is_empty() {
            return None;
        }
        if !key.is_empty() {
            match key.parse::<usize>() {
                Ok(i) => steps.push(Step::Index(i)),
                Err(_) => steps.push(Step::Key(key)),
            }
        }
        while !rest.is_empty() {
            let close = rest.find(']')?;
            steps.push(Step::Index(rest[1..close].parse().ok()?));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return None;
            }
        }
    }
    Some(steps)
}

/// Sets `path` in `doc`, creating missing objects on the way (array elements must exist).
pub(crate) fn set_path(doc: &mut Value, path: &str, value: Value) -> Result<(), String> {
    let steps = path_steps(path).ok_or_else(|| "not a path like `parameters.K1`".to_string())?;
    let mut v = doc;
    for (n, step) in steps.iter().enumerate() {
        let last = n + 1 == steps.len();
        v = match step {
            Step::Key(k) => {
                if v.is_null() {
                    *v = Value::Object(Map::new());
                }
                let obj = v
                    .as_object_mut()
                    .ok_or(format!("`{k}` is not inside an object"))?;
                let slot = obj.entry(k.to_string()).or_insert(Value::Null);
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            Step::Index(i) => {
                let arr = v
                    .as_array_mut()
                    .ok_or(format!("[{i}] is not inside an array"))?;
                let len = arr.len();
                let slot = arr
                    .get_mut(*i)
                    .ok_or(format!("[{i}] is past the end of an array of {len}"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
        };
    }
    Err("empty path".into())
}
