//! documentation/index.html: how to use the FMU (the diagram, signs, an external road, the
//! coupling ports, the communication step, the grade codes, fmpy's input-derivative
//! limitation) and every variable, from the variable table. `docs/fmu.md` says the same for
//! readers of the repository.

use crate::description::{
    escape, real, DEFAULT_STEP_SIZE, DEFAULT_STOP_TIME, LOG_CATEGORIES, MODEL_IDENTIFIER,
};
use crate::variables::{VariableTable, VariableType};
use agrivib_model::parameters::ROAD_GRADES;
use agrivib_model::PARAMETER_TABLE;
use std::fmt::Write;

/// The usage sections, HTML (the diagram is `documentation/vehicle.svg` in the archive).
const USAGE: &str = r#"<h2>The vehicle</h2>
<p><img src="vehicle.svg" alt="side and top view: wheels 1-6, the frames, the balance beams, the engine, the cab and the hitch, with the sign rules" style="max-width:100%"></p>
<p>x forward, y left, z up; origin at G, the sprung mass's centre of gravity. Every
displacement is measured from static equilibrium (gravity does not appear), up positive.
<code>alpha</code> &gt; 0 lifts the rear (nose down); <code>theta_1</code>, <code>theta_2</code>,
<code>theta_e</code> &gt; 0 lift the left side; <code>beta_1</code>, <code>beta_2</code> &gt; 0
lift a balance beam's rear end. Wheels: 1 front left, 2 front right, 3 middle left,
4 middle right, 5 rear left, 6 rear right (left track 1, 3, 5; right track 2, 4, 6). Forces
are positive up; a tyre load is positive in compression and is the change from the static
load.</p>
<h2>Driving it with an external road</h2>
<p>Leave <code>road_grade</code> = 0 (none) and the blocks at height 0, and set
<code>z_road_i</code> (m) and <code>v_road_i</code> (m/s) for each wheel (they add to the
built-in sources when those are on). A wheel meets a road point later than the front axle:
with the speed u and the profile q(s) of its track, <code>z_road_1(t) = q_left(u t)</code>,
<code>z_road_3(t) = q_left(u t - (L1 + L2))</code>, <code>z_road_5(t) = q_left(u t - (L1 + L2 +
L3))</code>, and 2, 4, 6 likewise on the right track. <code>v_road_i</code> must be the time
derivative of <code>z_road_i</code> (u times the profile's slope): the tyre damping reads it,
and an inconsistent one is a force the road would not make. Set input derivatives
(<code>fmi2SetRealInputDerivatives</code>, order 1) so that the inputs ramp over a step instead
of being held.</p>
<h2>Coupling ports</h2>
<p>Inputs <code>F_cab</code> (on the front frame at the cab point, x = L6) and
<code>F_hitch</code> (on the rear frame at the hitch, L_hitch behind the rear axle), positive
up; outputs <code>z_cab</code>, <code>v_cab</code>, <code>a_cab</code> and <code>z_hitch</code>,
<code>v_hitch</code>, <code>a_hitch</code>. A seat, a cab suspension or an implement couples
both ways: force in, motion out at the same point. The accelerations depend directly on both
forces (ModelStructure), so a subsystem whose force depends on the acceleration closes an
algebraic loop; <code>fmi2GetDirectionalDerivative</code> gives its exact Jacobian (the
model's D matrix) and <code>fmi2GetRealOutputDerivatives</code> (orders 1 and 2) the motion's
derivatives for extrapolation over a step. The repository's
<code>examples/cosim_seat_two_way.py</code> couples a seat and operator this way.</p>
<h2>Choosing the communication step and the output interval</h2>
<p>The built-in engine (37.5 Hz) and motor (120 Hz) tones need at least 256 samples per
second (twice 120 Hz, rounded up): an output interval of 1/2560 s (the default experiment's
step) resolves them; fmpy's default output interval (stop time / 500: 0.025 s for 20 s, 40 Hz)
aliases them into false low-frequency content. The integration itself is exact at any step:
<code>fmpy simulate AgriVehicle11Dof.fmu --output-interval 0.000390625</code>. One
<code>fmi2DoStep</code> is refused when it would take more than 1 000 000 exact sub-steps on the
built-in road (one per 1/32 m of travel): at 60 m/s that is a step of at most 520 s.</p>
<h2>Road grades</h2>
<p><code>road_grade</code> is an enumeration read and written as an Integer: none = 0, A = 1,
B = 2, C = 3, D = 4, E = 5, F = 6, G = 7, H = 8. Importers take the integer, not the letter:
<code>fmpy simulate AgriVehicle11Dof.fmu --start-values road_grade 4 engine_excitation true</code>.</p>
<h2>fmpy and input derivatives</h2>
<p>fmpy's <code>simulate_fmu(..., set_input_derivatives=True)</code> is broken for FMUs that do
not have exactly 9 continuous inputs (fmpy 0.3.23 and later); this FMU has 21. Without it fmpy
holds each input over a step (exact for the held values). To ramp the inputs, drive the FMU
with <code>fmpy.fmi2.FMU2Slave</code>: before each <code>doStep</code> call
<code>setReal(inputs, values)</code> and <code>setRealInputDerivatives(inputs, [1] * n,
slopes)</code>.</p>
<h2>Limits</h2>
<p>Every parameter has a physical range (the table's range column; <code>min</code> and
<code>max</code> in the modelDescription) enforced at the set, at
<code>fmi2ExitInitializationMode</code> and when a serialized state is read. An output that is
not finite (an input so large that the response overflows) is an error naming it.</p>
"#;

/// documentation/index.html: what the FMU is, how to use it, and every variable.
pub fn documentation_html(table: &VariableTable) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    writeln!(h, "<title>{MODEL_IDENTIFIER}</title>").unwrap();
    h.push_str(
        "<style>body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em}\
         table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;\
         text-align:left;vertical-align:top}th{background:#eee}code{font-size:95%}</style>\n",
    );
    h.push_str("</head>\n<body>\n");
    writeln!(h, "<h1>{MODEL_IDENTIFIER}</h1>").unwrap();
    writeln!(
        h,
        "<p>FMI 2.0 co-simulation FMU (agrivib-fmu {}), GUID <code>{}</code>.</p>",
        env!("CARGO_PKG_VERSION"),
        escape(&table.guid())
    )
    .unwrap();
    h.push_str(
        "<p>The 11-degree-of-freedom coupled ride-vibration model of a six-wheel articulated \
         electric-drive agricultural vehicle: sprung mass (bounce, pitch, front and rear frame \
         roll), front wheels, balance beams and engine. The model is linear and is stepped \
         exactly (matrix exponential) at any communication step; the built-in road, engine and \
         motor sources are switched on by parameters, and the inputs add to them. Inputs vary \
         linearly over a step when their first derivatives are set \
         (<code>fmi2SetRealInputDerivatives</code>, order 1). Outputs that are accelerations or \
         tyre loads depend directly on the inputs.</p>\n",
    );
    writeln!(
        h,
        "<p>Default experiment: 0 to {} s, communication step {} s. Parameters are fixed: set \
         them before <code>fmi2ExitInitializationMode</code>, where an invalid set is refused \
         with a message naming the parameter and its value.</p>",
        real(DEFAULT_STOP_TIME),
        real(DEFAULT_STEP_SIZE)
    )
    .unwrap();
    h.push_str(USAGE);
    h.push_str(
        "<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>value reference</th>\
                <th>causality</th><th>variability</th><th>type</th><th>unit</th>\
                <th>display unit</th><th>default</th><th>range</th><th>description</th></tr>\n",
    );
    for v in &table.variables {
        let kind = match v.kind {
            VariableType::Real => "Real",
            VariableType::Integer => "Integer",
            VariableType::Boolean => "Boolean",
            VariableType::Enumeration => "Enumeration (RoadGrade)",
        };
        let default = match (v.kind, v.start) {
            (_, None) => "calculated".to_string(),
            (VariableType::Boolean, Some(s)) => (s != 0.0).to_string(),
            (VariableType::Enumeration, Some(s)) => {
                format!("{} ({})", s as i64, ROAD_GRADES[s as usize])
            }
            (VariableType::Integer, Some(s)) => (s as i64).to_string(),
            (VariableType::Real, Some(s)) => real(s),
        };
        let range = match v.source {
            crate::variables::Source::Parameter(i) => {
                let info = &PARAMETER_TABLE[i];
                format!("{} … {}", real(info.min), real(info.max))
            }
            _ => String::new(),
        };
        writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{kind}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&v.name),
            v.value_reference,
            v.causality.name(),
            v.causality.variability(),
            escape(&v.unit),
            escape(v.display_unit.as_deref().unwrap_or("")),
            escape(&default),
            escape(&range),
            escape(&v.description),
        )
        .unwrap();
    }
    h.push_str("</table>\n<h2>Road grades</h2>\n<p>");
    let grades: Vec<String> = ROAD_GRADES
        .iter()
        .enumerate()
        .map(|(i, g)| format!("{i} = {g}"))
        .collect();
    h.push_str(&escape(&grades.join(", ")));
    h.push_str("</p>\n<h2>Log categories</h2>\n<ul>\n");
    for (name, description) in LOG_CATEGORIES {
        writeln!(h, "<li><code>{name}</code>: {}</li>", escape(description)).unwrap();
    }
    h.push_str("</ul>\n</body>\n</html>\n");
    h
}
