//! `docs/model.md` tells the truth about the model: every table of names and numbers in it that
//! the code also holds is generated here from the code's own tables, and this test fails when
//! the document differs, printing the text it expects.
//!
//! The generated parts sit between `<!-- NAME:begin -->` and `<!-- NAME:end -->` lines; the
//! prose around them is written by hand and left alone. To rewrite the generated parts after
//! changing the model:
//!
//! ```text
//! AGRIVIB_BLESS=1 cargo test --release -p agrivib-model --test docs_model
//! ```

use agrivib_model::parameters::{ParameterKind, ROAD_GRADES};
use agrivib_model::response::natural_frequencies;
use agrivib_model::road::{grade_gq_n0, harmonic_count, ROAD_GRID_STEP, ROAD_N0, ROAD_PERIOD};
use agrivib_model::state_space::{input_names, OutputKind};
use agrivib_model::vehicle::DOFS;
use agrivib_model::{output_table, Parameters, Vehicle, PARAMETER_TABLE};
use std::fmt::Write as _;
use std::path::PathBuf;

fn document_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/model.md")
}

/// A table cell: `|` would end the cell, so it is escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// A unit as printed: `–` for a dimensionless value.
fn unit_cell(unit: &str) -> String {
    if unit.is_empty() {
        "–".to_string()
    } else {
        cell(unit)
    }
}

/// A number as the code holds it (the shortest text that reads back to the same `f64`).
fn number(value: f64) -> String {
    format!("{value}")
}

/// A number to 4 significant digits (for computed frequencies).
fn significant4(value: f64) -> String {
    let digits = 3 - value.abs().log10().floor().clamp(-10.0, 3.0) as i32;
    format!("{value:.*}", digits.max(0) as usize)
}

/// A default in the unit users read it in, where that differs from the SI unit.
fn display_value(value: f64, display_unit: &str) -> String {
    let shown = match display_unit {
        "km/h" => value * 3.6,
        "deg" => value.to_degrees(),
        other => panic!("docs_model.rs does not know the display unit `{other}`: add it"),
    };
    // Rounded to 12 significant digits, so that 30/3.6*3.6 prints as 30.
    let rounded: f64 = format!("{shown:.12e}").parse().unwrap();
    format!("{} {display_unit}", number(rounded))
}

fn kind_name(kind: ParameterKind) -> &'static str {
    match kind {
        ParameterKind::Real => "real",
        ParameterKind::Integer => "integer",
        ParameterKind::Boolean => "Boolean (0/1)",
        ParameterKind::RoadGrade => "grade code",
    }
}

fn output_kind_name(kind: OutputKind) -> &'static str {
    match kind {
        OutputKind::Displacement => "displacement",
        OutputKind::Velocity => "velocity",
        OutputKind::Feedthrough => "feedthrough",
    }
}

fn dofs() -> String {
    let mut s = String::from("| # | name | meaning | unit |\n|---|---|---|---|\n");
    for (i, (name, meaning, unit)) in DOFS.iter().enumerate() {
        writeln!(s, "| {} | `{name}` | {} | {unit} |", i + 1, cell(meaning)).unwrap();
    }
    s
}

fn inputs() -> String {
    let mut s = String::from("| # | name | meaning | unit |\n|---|---|---|---|\n");
    for (i, (name, meaning, unit)) in input_names().iter().enumerate() {
        writeln!(s, "| {} | `{name}` | {} | {unit} |", i + 1, cell(meaning)).unwrap();
    }
    s
}

fn parameters() -> String {
    let mut s =
        String::from("| name | type | unit | default | description |\n|---|---|---|---|---|\n");
    for p in PARAMETER_TABLE {
        let mut default = number(p.default);
        if let Some(display) = p.display_unit {
            write!(default, " (= {})", display_value(p.default, display)).unwrap();
        }
        if p.kind == ParameterKind::RoadGrade {
            let name = ROAD_GRADES.get(p.default as usize).copied().unwrap_or("?");
            write!(default, " ({name})").unwrap();
        }
        writeln!(
            s,
            "| `{}` | {} | {} | {default} | {} |",
            p.name,
            kind_name(p.kind),
            unit_cell(p.unit),
            cell(p.description)
        )
        .unwrap();
    }
    s
}

fn outputs() -> String {
    let mut s = String::from("| # | name | unit | kind | description |\n|---|---|---|---|---|\n");
    for (i, o) in output_table().iter().enumerate() {
        writeln!(
            s,
            "| {} | `{}` | {} | {} | {} |",
            i + 1,
            o.name,
            unit_cell(o.unit),
            output_kind_name(o.kind),
            cell(&o.description)
        )
        .unwrap();
    }
    s
}

fn grades() -> String {
    let mut s = String::from("| grade | `road_grade` | Gq(n0), m³ |\n|---|---|---|\n");
    for (code, name) in ROAD_GRADES.iter().enumerate() {
        let gq = grade_gq_n0(code as f64);
        let value = if gq == 0.0 {
            "0 (no random road)".to_string()
        } else {
            format!("{}e-6", number((gq * 1e6 * 1e6).round() / 1e6))
        };
        writeln!(s, "| {name} | {code} | {value} |").unwrap();
    }
    s
}

fn derived() -> String {
    let p = Parameters::default();
    let mut s = String::from("| quantity | value with the defaults |\n|---|---|\n");
    let rows = [
        (
            "engine excitation frequency `engine_frequency` (eq. 1)".to_string(),
            format!("{} Hz", number(p.engine_frequency())),
        ),
        (
            "motor excitation frequency `motor_frequency` (eq. 4)".to_string(),
            format!("{} Hz", number(p.motor_frequency())),
        ),
        (
            "delay of the middle axle (wheels 3, 4) behind the front axle, (L1 + L2)/u".into(),
            format!("{} s", significant4(p.axle_distance(3) / p.speed)),
        ),
        (
            "delay of the rear axle (wheels 5, 6) behind the front axle, (L1 + L2 + L3)/u".into(),
            format!("{} s", significant4(p.axle_distance(5) / p.speed)),
        ),
        (
            "road harmonics per track in the band [`road_n_min`, `road_n_max`]".into(),
            format!("{}", harmonic_count(p.road_n_min, p.road_n_max)),
        ),
        (
            "road period (1/Δn) and evaluation grid step".into(),
            format!("{} m, {} m", number(ROAD_PERIOD), number(ROAD_GRID_STEP)),
        ),
        (
            "reference spatial frequency n0".into(),
            format!("{} 1/m", number(ROAD_N0)),
        ),
    ];
    for (what, value) in rows {
        writeln!(s, "| {what} | {value} |").unwrap();
    }
    s
}

fn natural() -> String {
    let vehicle = Vehicle::new(&Parameters::default()).expect("the defaults are valid");
    let f = natural_frequencies(&vehicle);
    let mut s = String::from("| mode | f_n, Hz |\n|---|---|\n");
    for (k, f) in f.iter().enumerate() {
        writeln!(s, "| `f_n_{}` | {} |", k + 1, significant4(*f)).unwrap();
    }
    s
}

/// The generated sections: (marker name, expected content).
fn sections() -> Vec<(&'static str, String)> {
    vec![
        ("dofs", dofs()),
        ("inputs", inputs()),
        ("parameters", parameters()),
        ("outputs", outputs()),
        ("grades", grades()),
        ("derived", derived()),
        ("natural-frequencies", natural()),
        ("static-loads", static_loads()),
    ]
}

/// The static tyre loads at the defaults, kN to 4 significant digits, and their sum.
fn static_loads() -> String {
    let v = Vehicle::new(&Parameters::default()).unwrap();
    let mut out = String::from("| tyre | F_static, kN |\n|---|---|\n");
    for (i, load) in v.static_loads.iter().enumerate() {
        writeln!(
            out,
            "| `F_static_{}` | {} |",
            i + 1,
            significant4(load / 1e3)
        )
        .unwrap();
    }
    let total: f64 = v.static_loads.iter().sum();
    writeln!(
        out,
        "| sum (g × {} kg) | {} |",
        number(v.total_mass()),
        significant4(total / 1e3)
    )
    .unwrap();
    out
}

/// The document with the section `name` replaced by `content`, or why it cannot be.
fn replace_section(text: &str, name: &str, content: &str) -> Result<String, String> {
    let begin = format!("<!-- {name}:begin -->\n");
    let end = format!("<!-- {name}:end -->");
    let start = text
        .find(&begin)
        .ok_or_else(|| format!("marker `{}` not found", begin.trim_end()))?
        + begin.len();
    let stop = text[start..]
        .find(&end)
        .ok_or_else(|| format!("marker `{end}` not found after its begin marker"))?
        + start;
    if text[stop + end.len()..].contains(&begin) {
        return Err(format!("marker `{}` appears twice", begin.trim_end()));
    }
    Ok(format!("{}{content}{}", &text[..start], &text[stop..]))
}

#[test]
fn generated_sections_of_docs_model_md_match_the_code() {
    let path = document_path();
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut expected = text.clone();
    let mut stale = Vec::new();
    for (name, content) in sections() {
        let updated = replace_section(&expected, name, &content)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if updated != expected {
            stale.push((name, content));
        }
        expected = updated;
    }
    if stale.is_empty() {
        return;
    }
    if std::env::var("AGRIVIB_BLESS").as_deref() == Ok("1") {
        // Written beside and renamed over, so that the other tests, running in parallel and
        // reading the document, never see it half written.
        let temporary = path.with_extension(format!("md.{}.tmp", std::process::id()));
        std::fs::write(&temporary, &expected)
            .and_then(|()| std::fs::rename(&temporary, &path))
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        eprintln!(
            "rewrote {} (sections: {})",
            path.display(),
            stale.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
        );
        return;
    }
    let mut message = format!(
        "{} is out of date with the code; rewrite it with\n  \
         AGRIVIB_BLESS=1 cargo test --release -p agrivib-model --test docs_model\n\
         Expected sections:\n",
        path.display()
    );
    for (name, content) in &stale {
        write!(
            message,
            "\n<!-- {name}:begin -->\n{content}<!-- {name}:end -->\n"
        )
        .unwrap();
    }
    panic!("{message}");
}

#[test]
fn replace_section_finds_its_markers() {
    let text = "a\n<!-- x:begin -->\nold\n<!-- x:end -->\nb\n";
    assert_eq!(
        replace_section(text, "x", "new\n").unwrap(),
        "a\n<!-- x:begin -->\nnew\n<!-- x:end -->\nb\n"
    );
    assert!(replace_section(text, "y", "").is_err());
    assert!(replace_section("<!-- x:begin -->\n", "x", "").is_err());
    let twice = format!("{text}{text}");
    assert!(replace_section(&twice, "x", "").is_err());
}

#[test]
fn number_formats() {
    assert_eq!(significant4(1.51912), "1.519");
    assert_eq!(significant4(10.2911), "10.29");
    assert_eq!(significant4(0.42), "0.4200");
    assert_eq!(display_value(30.0 / 3.6, "km/h"), "30 km/h");
    assert_eq!(display_value(0.0, "deg"), "0 deg");
}

/// The document stands alone: it links nothing outside the repository.
#[test]
fn docs_model_md_links_nothing_outside_the_repository() {
    let text = std::fs::read_to_string(document_path()).unwrap();
    for forbidden in ["../shared", "shared/spec", "shared/paper"] {
        assert!(
            !text.contains(forbidden),
            "docs/model.md mentions `{forbidden}`"
        );
    }
    assert!(
        text.contains("vehicle.svg"),
        "docs/model.md shows the diagram"
    );
}

/// The diagram is a self-contained SVG: no script, no external font, image or style sheet.
#[test]
fn vehicle_svg_is_self_contained() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/vehicle.svg");
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.trim_start().starts_with("<svg") || svg.trim_start().starts_with("<?xml"));
    assert!(svg.trim_end().ends_with("</svg>"));
    for forbidden in [
        "<script",
        "@import",
        "@font-face",
        "href=\"http",
        "url(http",
        "<image",
    ] {
        assert!(
            !svg.contains(forbidden),
            "docs/vehicle.svg contains `{forbidden}`"
        );
    }
}
