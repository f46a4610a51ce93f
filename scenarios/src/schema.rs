//! The JSON Schemas (draft 2020-12) of the documents, derived from the same types that parse
//! them: for editors and form generators, and for the server's OpenAPI 3.1 document.

use crate::request::{BatchRequest, ScenarioRequest};
use crate::result::ScenarioResult;
use crate::Scenario;
use schemars::generate::SchemaSettings;
use schemars::transform::{transform_subschemas, ReplaceBoolSchemas, Transform};
use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde_json::{json, Map, Value};

/// A unit enum whose variants carry doc comments comes out of schemars as a `oneOf` of
/// `{"const": …, "description": …}`; client generators (openapi-python-client among them)
/// read that as "the first value only". This writes it as the plain `{"type": "string",
/// "enum": […]}` with the variants' descriptions listed in the enum's own.
#[derive(Debug, Clone)]
struct ConstOneOfToEnum;

impl Transform for ConstOneOfToEnum {
    fn transform(&mut self, schema: &mut Schema) {
        transform_subschemas(self, schema);
        let Some(branches) = schema.get("oneOf").and_then(Value::as_array) else {
            return;
        };
        let strings: Option<Vec<(String, Option<String>)>> = branches
            .iter()
            .map(|b| {
                let value = b.get("const")?.as_str()?.to_string();
                let doc = b
                    .get("description")
                    .and_then(Value::as_str)
                    .map(str::to_string);
                Some((value, doc))
            })
            .collect();
        let Some(strings) = strings else { return };
        let mut description = schema
            .get("description")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        for (value, doc) in &strings {
            if let Some(doc) = doc {
                description.push_str(&format!("\n- `{value}`: {doc}"));
            }
        }
        let object = schema.ensure_object();
        object.remove("oneOf");
        object.insert("type".into(), json!("string"));
        object.insert(
            "enum".into(),
            json!(strings.iter().map(|(v, _)| v).collect::<Vec<_>>()),
        );
        if !description.is_empty() {
            object.insert("description".into(), json!(description.trim_start()));
        }
    }
}

/// Draft 2020-12 with the transforms every published schema gets: no boolean schemas (`true`
/// for "any value" becomes `{}`, which every generator reads) and plain string enums.
fn settings() -> SchemaSettings {
    let mut no_bool_schemas = ReplaceBoolSchemas::default();
    // `additionalProperties: false` (deny_unknown_fields) stays as it is: every reader knows it.
    no_bool_schemas.skip_additional_properties = true;
    SchemaSettings::draft2020_12()
        .with_transform(no_bool_schemas)
        .with_transform(ConstOneOfToEnum)
}

/// A standalone schema of `T` (definitions under `$defs`).
pub fn schema_of<T: JsonSchema>() -> Value {
    settings()
        .into_generator()
        .into_root_schema_for::<T>()
        .to_value()
}

/// The standalone schemas served for editors, by file name.
pub fn standalone_schemas() -> Vec<(&'static str, Value)> {
    vec![
        ("scenario.json", schema_of::<Scenario>()),
        ("scenario-request.json", schema_of::<ScenarioRequest>()),
        ("batch.json", schema_of::<BatchRequest>()),
        ("result.json", schema_of::<ScenarioResult>()),
    ]
}

/// Collects schemas for an OpenAPI 3.1 document: references point into
/// `#/components/schemas/`.
pub struct Components {
    generator: SchemaGenerator,
}

impl Default for Components {
    fn default() -> Self {
        let settings = settings().with(|s| {
            s.definitions_path = "/components/schemas".into();
        });
        Components {
            generator: settings.into_generator(),
        }
    }
}

impl Components {
    /// A reference to `T`'s schema (or `T`'s schema inline for simple types).
    pub fn schema<T: JsonSchema>(&mut self) -> Value {
        self.generator.subschema_for::<T>().to_value()
    }

    /// Every schema referred to, for `components.schemas`.
    pub fn into_definitions(mut self) -> Map<String, Value> {
        self.generator.take_definitions(true)
    }
}
