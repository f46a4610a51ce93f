//! The JSON Schemas (draft 2020-12) of the documents, derived from the same types that parse
//! them: for editors and form generators, and for the server's OpenAPI 3.1 document.

use crate::request::{BatchRequest, ScenarioRequest};
use crate::result::ScenarioResult;
use crate::Scenario;
use schemars::generate::SchemaSettings;
use schemars::{JsonSchema, SchemaGenerator};
use serde_json::{Map, Value};

/// A standalone schema of `T` (definitions under `$defs`).
pub fn schema_of<T: JsonSchema>() -> Value {
    schemars::schema_for!(T).to_value()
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
        let settings = SchemaSettings::draft2020_12().with(|s| {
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
