//! The modelDescription.xml and documentation/index.html, generated from the variable table
//! (no hand-written XML: what the binary does and what the XML declares cannot drift apart).

use crate::variables::{Causality, Variable, VariableTable, VariableType};
use agrivib_model::parameters::{Rule, ROAD_GRADES};
use agrivib_model::state_space::INPUT_COUNT;
use agrivib_model::{Parameters, StateSpace, PARAMETER_TABLE};
use std::f64::consts::PI;
use std::fmt::Write;

/// The model identifier: the binary's name and the `.fmu`'s.
pub const MODEL_IDENTIFIER: &str = "AgriVehicle11Dof";
/// DefaultExperiment: 10 s sampled at 2560 Hz (the analysis rate of the project's PSDs).
pub const DEFAULT_STOP_TIME: f64 = 10.0;
pub const DEFAULT_STEP_SIZE: f64 = 1.0 / 2560.0;

/// Log categories (the Reference FMUs' names plus `logCalls`) and what each reports.
pub const LOG_CATEGORIES: [(&str, &str); 7] = [
    (
        "logEvents",
        "changes of state: initialisation, termination, reset, FMU states",
    ),
    (
        "logCalls",
        "every call of an fmi2 function with its arguments",
    ),
    (
        "logStatusWarning",
        "messages of calls that return fmi2Warning",
    ),
    (
        "logStatusDiscard",
        "messages of calls that return fmi2Discard",
    ),
    ("logStatusError", "messages of calls that return fmi2Error"),
    ("logStatusFatal", "messages of calls that return fmi2Fatal"),
    ("logAll", "all of the above"),
];

/// A unit: name, exponents of (kg, m, s, rad), factor to the base units.
struct UnitDefinition {
    name: &'static str,
    kg: i32,
    m: i32,
    s: i32,
    rad: i32,
    factor: f64,
    display: Option<(&'static str, f64)>,
}

/// Every unit a variable may use. A unit missing here fails the unit test below.
const UNITS: &[UnitDefinition] = &[
    unit("m", 0, 1, 0, 0, 1.0, None),
    unit("kg", 1, 0, 0, 0, 1.0, None),
    unit("kg.m2", 1, 2, 0, 0, 1.0, None),
    unit("N", 1, 1, -2, 0, 1.0, None),
    unit("N/m", 1, 0, -2, 0, 1.0, None),
    unit("N.s/m", 1, 0, -1, 0, 1.0, None),
    unit("rad", 0, 0, 0, 1, 1.0, Some(("deg", 180.0 / PI))),
    unit("m/s", 0, 1, -1, 0, 1.0, Some(("km/h", 3.6))),
    unit("m/s2", 0, 1, -2, 0, 1.0, None),
    unit("rad/s", 0, 0, -1, 1, 1.0, None),
    unit("rad/s2", 0, 0, -2, 1, 1.0, None),
    // revolutions per minute: 2π/60 rad/s
    unit("rpm", 0, 0, -1, 1, 2.0 * PI / 60.0, None),
    unit("1/m", 0, -1, 0, 0, 1.0, None),
    unit("Hz", 0, 0, -1, 0, 1.0, None),
];

const fn unit(
    name: &'static str,
    kg: i32,
    m: i32,
    s: i32,
    rad: i32,
    factor: f64,
    display: Option<(&'static str, f64)>,
) -> UnitDefinition {
    UnitDefinition {
        name,
        kg,
        m,
        s,
        rad,
        factor,
        display,
    }
}

/// Escapes text for an XML attribute or element (and HTML).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A real number as xs:double, round-trip exact.
pub fn real(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() < 1e-4 || v.abs() >= 1e15 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

pub(crate) fn start_attribute(v: &Variable) -> String {
    match (v.kind, v.start) {
        (_, None) => String::new(),
        (VariableType::Real, Some(s)) => format!(" start=\"{}\"", real(s)),
        (VariableType::Integer | VariableType::Enumeration, Some(s)) => {
            format!(" start=\"{}\"", s as i64)
        }
        (VariableType::Boolean, Some(s)) => {
            format!(" start=\"{}\"", if s != 0.0 { "true" } else { "false" })
        }
    }
}

/// min/max of a Real or Integer parameter: its range in the model's parameter table, so that
/// importers can check entries early (the FMU enforces the same range at every set).
pub(crate) fn bounds(v: &Variable) -> String {
    let crate::variables::Source::Parameter(i) = v.source else {
        return String::new();
    };
    let info = &PARAMETER_TABLE[i];
    match v.kind {
        VariableType::Real => format!(" min=\"{}\" max=\"{}\"", real(info.min), real(info.max)),
        VariableType::Integer => {
            format!(" min=\"{}\" max=\"{}\"", info.min as i64, info.max as i64)
        }
        _ => String::new(),
    }
}

fn type_element(v: &Variable) -> String {
    let start = start_attribute(v);
    match v.kind {
        VariableType::Real => {
            let mut attrs = String::new();
            if !v.unit.is_empty() {
                write!(attrs, " unit=\"{}\"", escape(&v.unit)).unwrap();
            }
            if let Some(d) = &v.display_unit {
                write!(attrs, " displayUnit=\"{}\"", escape(d)).unwrap();
            }
            format!("<Real{attrs}{}{start}/>", bounds(v))
        }
        VariableType::Integer => format!("<Integer{}{start}/>", bounds(v)),
        VariableType::Boolean => format!("<Boolean{start}/>"),
        VariableType::Enumeration => {
            format!("<Enumeration declaredType=\"RoadGrade\"{start}/>")
        }
    }
}

/// For each output (in table order), the inputs (indices into `u`) it depends on directly.
///
/// From the model's D matrix: an output depends on input j if `D[r, j] ≠ 0`. An entry can be
/// zero by accident of the default (symmetric) parameters, so D is also assembled for a
/// generic, asymmetric parameter set and the union is taken. Outputs that are states
/// (displacements, velocities, suspension deflections) have a zero row: in a co-simulation
/// FMU they do not depend on the inputs at the same instant.
pub fn output_dependencies() -> Vec<Vec<usize>> {
    let default = Parameters::default();
    let mut generic = default;
    for (i, info) in PARAMETER_TABLE.iter().enumerate() {
        if info.rule == Rule::Positive {
            // a distinct factor in [0.8, 1.2) for every parameter
            let factor = 0.8 + 0.4 * ((i * 37 + 11) % 29) as f64 / 29.0;
            generic.set_index(i, info.default * factor);
        }
    }
    let d_default = StateSpace::new(&default).expect("the defaults are valid").d;
    let d_generic = StateSpace::new(&generic)
        .expect("the generic parameter set is valid")
        .d;
    (0..d_default.nrows())
        .map(|r| {
            (0..INPUT_COUNT)
                .filter(|&j| d_default[(r, j)] != 0.0 || d_generic[(r, j)] != 0.0)
                .collect()
        })
        .collect()
}

/// `<UnitDefinitions>`: every unit a variable of `table` uses (FMI 2.0 and 3.0 write it alike).
pub(crate) fn unit_definitions_xml(table: &VariableTable) -> String {
    let mut x = String::new();
    x.push_str("  <UnitDefinitions>\n");
    for name in table.units() {
        let u = UNITS
            .iter()
            .find(|u| u.name == name)
            .unwrap_or_else(|| panic!("unit `{name}` has no definition"));
        let mut base = String::new();
        for (attr, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                write!(base, " {attr}=\"{e}\"").unwrap();
            }
        }
        if u.factor != 1.0 {
            write!(base, " factor=\"{}\"", real(u.factor)).unwrap();
        }
        writeln!(x, "    <Unit name=\"{}\">", escape(u.name)).unwrap();
        writeln!(x, "      <BaseUnit{base}/>").unwrap();
        if let Some((d, factor)) = u.display {
            writeln!(
                x,
                "      <DisplayUnit name=\"{}\" factor=\"{}\"/>",
                escape(d),
                real(factor)
            )
            .unwrap();
        }
        x.push_str("    </Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n");
    x
}

/// `<LogCategories>`, each description passed through `describe` (the FMI 3.0 description
/// names its own functions).
pub(crate) fn log_categories_xml(describe: impl Fn(&str) -> String) -> String {
    let mut x = String::new();
    x.push_str("  <LogCategories>\n");
    for (name, description) in LOG_CATEGORIES {
        writeln!(
            x,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            escape(&describe(description))
        )
        .unwrap();
    }
    x.push_str("  </LogCategories>\n");
    x
}

/// The modelDescription.xml.
pub fn model_description_xml(table: &VariableTable) -> String {
    let mut x = String::new();
    let guid = table.guid();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_IDENTIFIER}\" guid=\"{guid}\" \
         description=\"{}\" version=\"{}\" generationTool=\"agrivib-fmu {}\" license=\"{}\" \
         variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">",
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
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"true\" \
         maxOutputDerivativeOrder=\"{}\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" \
         providesDirectionalDerivative=\"true\"/>",
        crate::derivatives::MAX_OUTPUT_DERIVATIVE_ORDER
    )
    .unwrap();

    x.push_str(&unit_definitions_xml(table));

    x.push_str("  <TypeDefinitions>\n");
    x.push_str(
        "    <SimpleType name=\"RoadGrade\" description=\"road grade of ISO 8608 / GB 7031\">\n",
    );
    x.push_str("      <Enumeration>\n");
    for (code, name) in ROAD_GRADES.iter().enumerate() {
        let description = if code == 0 {
            "no random road".to_string()
        } else {
            format!("grade {name}")
        };
        writeln!(
            x,
            "        <Item name=\"{}\" value=\"{code}\" description=\"{}\"/>",
            escape(name),
            escape(&description)
        )
        .unwrap();
    }
    x.push_str("      </Enumeration>\n");
    x.push_str("    </SimpleType>\n");
    x.push_str("  </TypeDefinitions>\n");

    x.push_str(&log_categories_xml(|d| d.to_string()));

    writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(DEFAULT_STOP_TIME),
        real(DEFAULT_STEP_SIZE)
    )
    .unwrap();

    x.push_str("  <ModelVariables>\n");
    for (index, v) in table.variables.iter().enumerate() {
        let initial = v
            .causality
            .initial()
            .map(|i| format!(" initial=\"{i}\""))
            .unwrap_or_default();
        writeln!(
            x,
            "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" \
             description=\"{}\" causality=\"{}\" variability=\"{}\"{initial}>\n      {}\n    \
             </ScalarVariable>",
            index + 1,
            escape(&v.name),
            v.value_reference,
            escape(&v.description),
            v.causality.name(),
            v.causality.variability(),
            type_element(v),
        )
        .unwrap();
    }
    x.push_str("  </ModelVariables>\n");

    // ScalarVariable indices are 1-based positions in ModelVariables.
    let index_of_input = |j: usize| {
        table
            .variables
            .iter()
            .position(|v| v.source == crate::variables::Source::Input(j))
            .expect("every input is in the table")
            + 1
    };
    let dependencies = output_dependencies();
    x.push_str("  <ModelStructure>\n");
    x.push_str("    <Outputs>\n");
    for (index, v) in table.variables.iter().enumerate() {
        if let crate::variables::Source::Output(r) = v.source {
            let deps: Vec<String> = dependencies[r]
                .iter()
                .map(|&j| index_of_input(j).to_string())
                .collect();
            let kinds = vec!["fixed"; deps.len()].join(" ");
            if deps.is_empty() {
                writeln!(
                    x,
                    "      <Unknown index=\"{}\" dependencies=\"\"/>",
                    index + 1
                )
                .unwrap();
            } else {
                writeln!(
                    x,
                    "      <Unknown index=\"{}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>",
                    index + 1,
                    deps.join(" ")
                )
                .unwrap();
            }
        }
    }
    x.push_str("    </Outputs>\n");
    // Outputs (initial = calculated) and calculated parameters, by index; without a
    // dependencies attribute an initial unknown depends on every known (true here: the
    // parameters and the inputs).
    x.push_str("    <InitialUnknowns>\n");
    for (index, v) in table.variables.iter().enumerate() {
        if matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        ) {
            writeln!(x, "      <Unknown index=\"{}\"/>", index + 1).unwrap();
        }
    }
    x.push_str("    </InitialUnknowns>\n");
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_is_defined_and_the_xml_names_every_variable() {
        let table = VariableTable::new();
        let xml = model_description_xml(&table);
        for v in &table.variables {
            assert!(xml.contains(&format!("name=\"{}\"", v.name)), "{}", v.name);
        }
        assert!(xml.contains("<Unit name=\"rpm\">"));
        assert!(xml.contains(&table.guid()));
        let html = crate::documentation::documentation_html(&table);
        assert!(html.contains("<code>a_cab</code>"));
    }

    #[test]
    fn dependencies_follow_feedthrough() {
        let table = VariableTable::new();
        let deps = output_dependencies();
        for v in &table.variables {
            if let crate::variables::Source::Output(r) = v.source {
                let feedthrough =
                    v.output_kind == Some(agrivib_model::state_space::OutputKind::Feedthrough);
                // States never feed through; an acceleration may not either (theta_1 is
                // reached by no input directly: M does not couple it).
                if !feedthrough {
                    assert!(deps[r].is_empty(), "{}", v.name);
                }
            }
        }
        let cab = agrivib_model::output_index("a_cab").unwrap();
        assert!(!deps[cab].is_empty());
        // A tyre load depends on its own road displacement and velocity only.
        let r = agrivib_model::output_index("F_tyre_3").unwrap();
        assert_eq!(deps[r], vec![2, 8]);
    }

    #[test]
    fn escaping() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(real(1.0 / 2560.0), "0.000390625");
        assert_eq!(real(1e-6), "1e-6");
        assert_eq!(real(30.0 / 3.6).parse::<f64>().unwrap(), 30.0 / 3.6);
    }
}
