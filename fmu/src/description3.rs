//! The FMI 3.0 modelDescription.xml, generated from the same variable table as the FMI 2.0 one
//! (`description.rs`): the same variables, value references, units and start values, with the
//! FMI 3.0 type elements, capability flags and model structure.
//!
//! Differences from the FMI 2.0 description, and why:
//!
//! - an independent variable `time` (value reference 0, outside every group of the table), as
//!   FMI 3.0 requires;
//! - `Real` becomes `Float64`, `Integer` becomes `Int32`, the road grade an `Enumeration`
//!   (read and written with fmi3GetInt64 / fmi3SetInt64, as FMI 3.0 wants for enumerations);
//! - every variable stays a scalar. FMI 3.0 arrays cannot alias scalars (a variable is either
//!   an array or a scalar and two variables never share a value reference of one type), so
//!   offering `z_road[6]` would mean either dropping the scalar names `z_road_1..6` that the
//!   FMI 2.0 FMU, the tests and the documentation use, or declaring the same inputs twice under
//!   two references (an importer setting both would have no defined result). One table, one
//!   reference per quantity, in both FMUs;
//! - ModelStructure names variables by value reference (FMI 2.0: by index);
//! - the instantiationToken is [`instantiation_token`], derived from the FMI 2.0 GUID (so it
//!   follows every change of the table) with an FMI 3.0 tag: a state serialized by one FMU is
//!   refused by the other.

use crate::description::{
    bounds, escape, log_categories_xml, output_dependencies, real, start_attribute,
    unit_definitions_xml, DEFAULT_STEP_SIZE, DEFAULT_STOP_TIME, MODEL_IDENTIFIER,
};
use crate::variables::{fnv1a64, Causality, Source, Variable, VariableTable, VariableType};
use crate::variables::{FNV_OFFSET, INPUT_BASE};
use agrivib_model::parameters::ROAD_GRADES;
use std::fmt::Write;

/// The value reference of the independent variable `time`.
pub const TIME_VALUE_REFERENCE: u32 = 0;

/// The instantiationToken: a deterministic hash of the FMI 2.0 GUID (itself a hash of the
/// whole table and the crate version) under an FMI 3.0 tag, shaped like a GUID.
pub fn instantiation_token(table: &VariableTable) -> String {
    let text = format!("FMI 3.0 co-simulation\n{}\n", table.guid());
    let a = fnv1a64(text.as_bytes(), FNV_OFFSET);
    let b = fnv1a64(text.as_bytes(), FNV_OFFSET ^ 0x3f3f_0300_3f3f_0300);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The FMI 3.0 element name of a variable's type.
pub fn type_name(kind: VariableType) -> &'static str {
    match kind {
        VariableType::Real => "Float64",
        VariableType::Integer => "Int32",
        VariableType::Boolean => "Boolean",
        VariableType::Enumeration => "Enumeration",
    }
}

fn variable_element(v: &Variable) -> String {
    let mut attrs = format!(
        "name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        escape(&v.name),
        v.value_reference,
        escape(&v.description),
        v.causality.name(),
        v.causality.variability(),
    );
    if let Some(initial) = v.causality.initial() {
        write!(attrs, " initial=\"{initial}\"").unwrap();
    }
    if v.kind == VariableType::Enumeration {
        attrs.push_str(" declaredType=\"RoadGrade\"");
    }
    if v.kind == VariableType::Real {
        if !v.unit.is_empty() {
            write!(attrs, " unit=\"{}\"", escape(&v.unit)).unwrap();
        }
        if let Some(d) = &v.display_unit {
            write!(attrs, " displayUnit=\"{}\"", escape(d)).unwrap();
        }
    }
    format!(
        "<{} {attrs}{}{}/>",
        type_name(v.kind),
        bounds(v),
        start_attribute(v)
    )
}

/// The FMI 3.0 modelDescription.xml.
pub fn model_description3_xml(table: &VariableTable) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{MODEL_IDENTIFIER}\" \
         instantiationToken=\"{}\" description=\"{}\" version=\"{}\" \
         generationTool=\"agrivib-fmu {}\" license=\"{}\" variableNamingConvention=\"flat\">",
        instantiation_token(table),
        escape(
            "11-DOF ride-vibration model of a six-wheel articulated electric-drive agricultural \
             vehicle (road, engine and motor excitation), integrated exactly"
        ),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
        escape(env!("CARGO_PKG_LICENSE")),
    )
    .unwrap();
    writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
         canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"true\" \
         providesAdjointDerivatives=\"true\" providesPerElementDependencies=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" maxOutputDerivativeOrder=\"{}\" \
         providesIntermediateUpdate=\"true\" mightReturnEarlyFromDoStep=\"true\" \
         canReturnEarlyAfterIntermediateUpdate=\"true\" hasEventMode=\"false\" \
         providesEvaluateDiscreteStates=\"false\"/>",
        crate::derivatives::MAX_OUTPUT_DERIVATIVE_ORDER
    )
    .unwrap();
    x.push_str(&unit_definitions_xml(table));

    x.push_str("  <TypeDefinitions>\n");
    x.push_str(
        "    <EnumerationType name=\"RoadGrade\" description=\"road grade of ISO 8608 / GB 7031\">\n",
    );
    for (code, name) in ROAD_GRADES.iter().enumerate() {
        let description = if code == 0 {
            "no random road".to_string()
        } else {
            format!("grade {name}")
        };
        writeln!(
            x,
            "      <Item name=\"{}\" value=\"{code}\" description=\"{}\"/>",
            escape(name),
            escape(&description)
        )
        .unwrap();
    }
    x.push_str("    </EnumerationType>\n");
    x.push_str("  </TypeDefinitions>\n");

    x.push_str(&log_categories_xml(|d| d.replace("fmi2", "fmi3")));
    writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(DEFAULT_STOP_TIME),
        real(DEFAULT_STEP_SIZE)
    )
    .unwrap();

    x.push_str("  <ModelVariables>\n");
    writeln!(
        x,
        "    <Float64 name=\"time\" valueReference=\"{TIME_VALUE_REFERENCE}\" \
         description=\"simulation time\" causality=\"independent\" variability=\"continuous\"/>"
    )
    .unwrap();
    for v in &table.variables {
        writeln!(x, "    {}", variable_element(v)).unwrap();
    }
    x.push_str("  </ModelVariables>\n");

    let dependencies = output_dependencies();
    x.push_str("  <ModelStructure>\n");
    for v in &table.variables {
        if let Source::Output(r) = v.source {
            let deps: Vec<String> = dependencies[r]
                .iter()
                .map(|&j| (INPUT_BASE + j as u32).to_string())
                .collect();
            if deps.is_empty() {
                writeln!(
                    x,
                    "    <Output valueReference=\"{}\" dependencies=\"\"/>",
                    v.value_reference
                )
                .unwrap();
            } else {
                let kinds = vec!["fixed"; deps.len()].join(" ");
                writeln!(
                    x,
                    "    <Output valueReference=\"{}\" dependencies=\"{}\" \
                     dependenciesKind=\"{kinds}\"/>",
                    v.value_reference,
                    deps.join(" ")
                )
                .unwrap();
            }
        }
    }
    // Outputs and calculated parameters; without a dependencies attribute an initial unknown
    // depends on every known (true here: the parameters and the inputs).
    for v in &table.variables {
        if matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        ) {
            writeln!(
                x,
                "    <InitialUnknown valueReference=\"{}\"/>",
                v.value_reference
            )
            .unwrap();
        }
    }
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variable_is_declared_with_its_fmi3_type() {
        let table = VariableTable::new();
        let xml = model_description3_xml(&table);
        for v in &table.variables {
            let head = format!(
                "<{} name=\"{}\" valueReference=\"{}\"",
                type_name(v.kind),
                v.name,
                v.value_reference
            );
            assert!(xml.contains(&head), "{head}");
        }
        assert!(xml.contains("causality=\"independent\""));
        assert!(xml.contains(&instantiation_token(&table)));
        assert!(!xml.contains(&table.guid()));
        assert!(!xml.contains("fmi2"));
        // the grade is the enumeration, the seed an Int32
        assert!(xml.contains("<Enumeration name=\"road_grade\""));
        assert!(xml.contains("<Int32 name=\"road_seed\""));
    }

    #[test]
    fn the_token_is_deterministic_and_not_the_guid() {
        let t = VariableTable::new();
        let token = instantiation_token(&t);
        assert_eq!(token, instantiation_token(&t));
        assert_ne!(token, t.guid());
        assert_eq!(token.len(), 38);
    }
}
