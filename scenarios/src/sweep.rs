//! Batches that vary one base scenario: a sweep over one field or several at once (the
//! cartesian product of their values), named variants (merge patches of the base, such as two
//! suspensions), or variants each swept. Every job's scenario names what was set in it
//! (`swept`: the field paths and their values, and `variant`), so a batch's summary can
//! tabulate and plot its jobs without knowing the request.
//!
//! Jobs come in a fixed order: variants outermost, then the sweep's fields in the order given,
//! the last fastest. At most [`MAX_BATCH`] jobs; a request over the cap is refused before any
//! scenario is built, naming the count, how it came about and the cap.

use crate::document::Scenario;
use crate::error::{from_value, FieldError};
use crate::limits::{MAX_BATCH, MAX_SWEEP_FIELDS, MAX_VARIANTS, MAX_VARIANT_NAME_CHARS};
use crate::request::{merge_patch, set_path, ScenarioRequest};
use crate::validate::check_batch_work;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

/// One field of the base scenario and the values it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// A path into the scenario: `speed_kmh`, `seed`, `parameters.K1`, `engine.force`,
    /// `motors.phases[2]`, `blocks[0].height`.
    #[schemars(length(min = 1))]
    pub field: String,
    /// 1 to 100 values, each a value of that field.
    #[schemars(length(min = 1, max = MAX_BATCH))]
    pub values: Vec<Value>,
}

/// A sweep: one field (one job per value), or a list of fields swept at once (one job per
/// combination of their values, the cartesian product).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum SweepSpec {
    One(Sweep),
    Many(#[schemars(length(min = 1, max = MAX_SWEEP_FIELDS))] Vec<Sweep>),
}

/// A named parameter set: the base scenario changed by a JSON merge patch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Unique within the batch; the jobs' `swept.variant`.
    #[schemars(length(min = 1, max = MAX_VARIANT_NAME_CHARS))]
    pub name: String,
    /// A JSON merge patch (RFC 7396) of the base scenario, e.g.
    /// `{"parameters": {"K1": 2e5, "C1": 4e3}}`.
    #[serde(default)]
    pub overrides: Map<String, Value>,
}

/// A batch given as one base scenario and what varies in it: a `sweep`, `variants`, or both
/// (each variant swept).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BatchSweep {
    /// The scenario (or preset) that every job starts from.
    #[schemars(with = "ScenarioRequest")]
    pub base: Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<SweepSpec>")]
    pub sweep: Option<Value>,
    /// 1 to 10 named variants of the base, compared side by side.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schemars(length(max = MAX_VARIANTS))]
    pub variants: Vec<Variant>,
}

/// One swept field as read: where it was in the request (for errors) and its values.
struct Axis {
    /// `sweep` (the one-field form) or `sweep[k]`.
    at: String,
    sweep: Sweep,
}

/// The sweep's fields, checked: 1 to [`MAX_SWEEP_FIELDS`], each with 1 to [`MAX_BATCH`]
/// values, no field twice.
fn axes(sweep: &Value) -> Result<Vec<Axis>, FieldError> {
    let axes: Vec<Axis> = match sweep {
        Value::Array(items) => {
            if !(1..=MAX_SWEEP_FIELDS).contains(&items.len()) {
                return Err(FieldError::new(
                    "sweep",
                    sweep.clone(),
                    format!(
                        "a list of 1 to {MAX_SWEEP_FIELDS} fields (has {})",
                        items.len()
                    ),
                ));
            }
            items
                .iter()
                .enumerate()
                .map(|(k, item)| {
                    let at = format!("sweep[{k}]");
                    let sweep: Sweep = from_value(item).map_err(|e| e.within(&at))?;
                    Ok(Axis { at, sweep })
                })
                .collect::<Result<_, FieldError>>()?
        }
        _ => {
            let sweep: Sweep = from_value(sweep).map_err(|e| e.within("sweep"))?;
            vec![Axis {
                at: "sweep".into(),
                sweep,
            }]
        }
    };
    for (k, axis) in axes.iter().enumerate() {
        let values = &axis.sweep.values;
        if !(1..=MAX_BATCH).contains(&values.len()) {
            return Err(FieldError::new(
                format!("{}.values", axis.at),
                values.clone(),
                format!(
                    "must be an array of 1 to {MAX_BATCH} entries (has {})",
                    values.len()
                ),
            ));
        }
        let field = axis.sweep.field.as_str();
        if field == "swept" || field.starts_with("swept.") || field.starts_with("swept[") {
            return Err(FieldError::new(
                format!("{}.field", axis.at),
                field,
                "`swept` holds the labels a batch sets; sweep a field of the scenario",
            ));
        }
        if axes[..k].iter().any(|a| a.sweep.field == field) {
            return Err(FieldError::new(
                format!("{}.field", axis.at),
                field,
                "swept twice: give each field once, with all its values",
            ));
        }
    }
    Ok(axes)
}

/// The variants, checked: at most [`MAX_VARIANTS`], each name non-empty, short and unique.
fn check_variants(variants: &[Variant]) -> Result<(), FieldError> {
    if variants.len() > MAX_VARIANTS {
        return Err(FieldError::new(
            "variants",
            json!(variants.iter().map(|v| &v.name).collect::<Vec<_>>()),
            format!("at most {MAX_VARIANTS} variants (has {})", variants.len()),
        ));
    }
    for (i, variant) in variants.iter().enumerate() {
        let name = variant.name.as_str();
        let chars = name.chars().count();
        if chars == 0 || chars > MAX_VARIANT_NAME_CHARS {
            return Err(FieldError::new(
                format!("variants[{i}].name"),
                name,
                format!("1 to {MAX_VARIANT_NAME_CHARS} characters"),
            ));
        }
        if variants[..i].iter().any(|v| v.name == name) {
            return Err(FieldError::new(
                format!("variants[{i}].name"),
                name,
                "used by an earlier variant: each name once",
            ));
        }
    }
    Ok(())
}

/// How many jobs the axes and variants make, and how (`2 variants × 3 × 4`), without
/// overflowing however many values were sent.
fn job_count(axes: &[Axis], variants: usize) -> (usize, String) {
    let mut count = variants.max(1);
    let mut factors: Vec<String> = Vec::new();
    if variants > 0 {
        factors.push(format!("{variants} variants"));
    }
    for axis in axes {
        let n = axis.sweep.values.len();
        count = count.saturating_mul(n);
        factors.push(format!("{n} {}", axis.sweep.field));
    }
    (count, factors.join(" × "))
}

impl BatchSweep {
    /// Expands the batch into validated scenarios, each naming its `swept` values. Errors name
    /// the item: `base.grade`, `sweep.values[3]`, `sweep[1].values[0]`, `variants[1].name`
    /// (the reason then names the field inside).
    pub fn scenarios(&self) -> Result<Vec<Scenario>, FieldError> {
        let base = ScenarioRequest::scenario_document(&self.base).map_err(|e| e.within("base"))?;
        if !base.is_object() {
            return Err(FieldError::new("base", base, "must be a JSON object"));
        }
        let axes =
            match &self.sweep {
                Some(sweep) => axes(sweep)?,
                None if self.variants.is_empty() => return Err(FieldError::new(
                    "sweep",
                    Value::Null,
                    "a batch with `base` needs a `sweep` ({\"field\", \"values\"} or a list of \
                     them) or `variants` ([{\"name\", \"overrides\"}, …])",
                )),
                None => Vec::new(),
            };
        check_variants(&self.variants)?;
        let sent = || match &self.sweep {
            Some(sweep) => ("sweep", sweep.clone()),
            None => ("variants", json!(self.variants)),
        };
        let (count, how) = job_count(&axes, self.variants.len());
        if count > MAX_BATCH {
            let (field, value) = sent();
            return Err(FieldError::new(
                field,
                value,
                format!(
                    "makes {count} jobs ({how}), more than the cap of {MAX_BATCH} jobs a batch: \
                     fewer values or variants"
                ),
            ));
        }
        let variants: Vec<Option<(usize, &Variant)>> = if self.variants.is_empty() {
            vec![None]
        } else {
            self.variants.iter().enumerate().map(Some).collect()
        };
        let mut scenarios = Vec::with_capacity(count);
        for variant in variants {
            let mut doc = base.clone();
            if let Some((_, v)) = variant {
                merge_patch(&mut doc, &Value::Object(v.overrides.clone()));
            }
            // The odometer over the axes' values, the last axis fastest.
            let mut at = vec![0usize; axes.len()];
            loop {
                scenarios.push(self.job(&doc, &axes, &at, variant)?);
                let Some(k) = (0..axes.len())
                    .rev()
                    .find(|&k| at[k] + 1 < axes[k].sweep.values.len())
                else {
                    break;
                };
                at[k] += 1;
                at[k + 1..].iter_mut().for_each(|i| *i = 0);
            }
        }
        let (field, value) = sent();
        let field = if field == "sweep" && axes.len() == 1 && axes[0].at == "sweep" {
            "sweep.values"
        } else {
            field
        };
        let value = if field == "sweep.values" {
            json!(axes[0].sweep.values)
        } else {
            value
        };
        check_batch_work(&scenarios, field, &value)?;
        Ok(scenarios)
    }

    /// One job: the variant's document with each axis at its value, labelled.
    fn job(
        &self,
        variant_doc: &Value,
        axes: &[Axis],
        at: &[usize],
        variant: Option<(usize, &Variant)>,
    ) -> Result<Scenario, FieldError> {
        let mut doc = variant_doc.clone();
        let mut labels = Map::new();
        if let Some((_, v)) = variant {
            labels.insert("variant".into(), Value::String(v.name.clone()));
        }
        for (axis, &i) in axes.iter().zip(at) {
            let value = axis.sweep.values[i].clone();
            set_path(&mut doc, &axis.sweep.field, value.clone()).map_err(|reason| {
                FieldError::new(
                    format!("{}.field", axis.at),
                    axis.sweep.field.as_str(),
                    reason,
                )
            })?;
            labels.insert(axis.sweep.field.clone(), value);
        }
        if let Some(object) = doc.as_object_mut() {
            let swept = object
                .entry("swept")
                .or_insert_with(|| Value::Object(Map::new()));
            match swept.as_object_mut() {
                Some(swept) => swept.extend(labels.clone()),
                None => *swept = Value::Object(labels.clone()),
            }
        }
        Scenario::from_value(&doc).map_err(|e| {
            let inside = format!("as `{}` = {}: {}", e.field_name(), e.value, e.reason);
            // The value of the axis that set the bad field; else the variant; else the job.
            let axis = axes
                .iter()
                .zip(at)
                .find(|(axis, _)| e.field == axis.sweep.field);
            match (axis, variant) {
                (Some((axis, &i)), _) => FieldError::new(
                    format!("{}.values[{i}]", axis.at),
                    axis.sweep.values[i].clone(),
                    inside,
                ),
                _ if axes.len() == 1 && axes[0].at == "sweep" && variant.is_none() => {
                    FieldError::new(
                        format!("sweep.values[{}]", at[0]),
                        axes[0].sweep.values[at[0]].clone(),
                        inside,
                    )
                }
                (None, Some((v, _))) => FieldError::new(
                    format!("variants[{v}].overrides"),
                    json!(self.variants[v].overrides),
                    format!("{inside} (in the job {})", Value::Object(labels.clone())),
                ),
                (None, None) => FieldError::new(
                    "sweep",
                    self.sweep.clone().unwrap_or_default(),
                    format!("{inside} (in the job {})", Value::Object(labels.clone())),
                ),
            }
        })
    }
}
