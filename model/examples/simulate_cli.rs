//! Runs the shared stepper ([`Simulator`]) on inputs given as JSON, for cross-checks against the
//! independent scipy model (`tests/python/test_model_scipy.py`).
//!
//! `cargo run --release -q -p agrivib-model --example simulate_cli < run.json` reads one JSON
//! object on stdin:
//!
//! ```text
//! {
//!   "parameters": {"name": value, ...},   optional, overrides of the defaults (MODEL.md names)
//!   "h": 0.001,                           step length, s
//!   "steps": 100,                         number of steps (may be 0)
//!   "inputs": [[19 values], ...],         the external input at the start of each step, or
//!   "input": [19 values],                 one input for every step (held, or a ramp, below)
//!   "slopes": [19] or [[19], ...],        optional: du/dt over each step (first-order hold);
//!                                         with "input", step k starts at input + slopes k h
//!   "initial_state": [22 values]          optional, x = [Y; Y'] at t = 0 (rest by default)
//! }
//! ```
//!
//! The input order is `u = [q (6); q' (6); Fd (6); Fe]`; an absent input is zero. It prints
//! `{"time": [...], "states": [[22], ...], "outputs": [[...], ...], "output_names": [...]}`
//! with `steps + 1` rows: row 0 at t = 0 with the first step's input, row k + 1 after step k
//! with the input at the end of that step (`start + slope h`, the held value for a hold), built-in
//! sources added as the FMU does. A refused document or parameter prints its message on stderr
//! and exits with status 1.

use std::io::Read;
use std::process::ExitCode;
use std::sync::Arc;

use agrivib_model::state_space::{output_table, Input, State, INPUT_COUNT, STATE_COUNT};
use agrivib_model::{Model, Parameters, Simulator};
use serde_json::{json, Value};

/// Largest accepted step count: the output is JSON text of ~1 kB per step.
const MAX_STEPS: usize = 1_000_000;

fn vector<const N: usize>(value: &Value, what: &str) -> Result<[f64; N], String> {
    let items = value
        .as_array()
        .ok_or_else(|| format!("{what}: expected an array of {N} numbers"))?;
    if items.len() != N {
        return Err(format!("{what}: expected {N} numbers, got {}", items.len()));
    }
    let mut out = [0.0; N];
    for (i, item) in items.iter().enumerate() {
        out[i] = item
            .as_f64()
            .ok_or_else(|| format!("{what}[{i}]: `{item}` is not a number"))?;
    }
    Ok(out)
}

fn input(value: &Value, what: &str) -> Result<Input, String> {
    Ok(Input::from_column_slice(&vector::<INPUT_COUNT>(
        value, what,
    )?))
}

/// One input per step from `"key": [[19], ...]` (exactly `steps` rows) or `"key": [19]`
/// (the same for every step); `None` when absent.
fn per_step(doc: &Value, key: &str, steps: usize) -> Result<Option<Vec<Input>>, String> {
    let Some(value) = doc.get(key) else {
        return Ok(None);
    };
    let rows = value
        .as_array()
        .ok_or_else(|| format!("{key}: expected an array"))?;
    if rows.first().is_some_and(Value::is_array) {
        if rows.len() != steps {
            return Err(format!("{key}: {} rows for {steps} steps", rows.len()));
        }
        rows.iter()
            .enumerate()
            .map(|(k, row)| input(row, &format!("{key}[{k}]")))
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    } else {
        Ok(Some(vec![input(value, key)?; steps]))
    }
}

fn parameters(doc: &Value) -> Result<Parameters, String> {
    let mut p = Parameters::default();
    if let Some(overrides) = doc.get("parameters") {
        let overrides = overrides
            .as_object()
            .ok_or("parameters: expected an object of name: number")?;
        for (name, value) in overrides {
            let v = value
                .as_f64()
                .or_else(|| value.as_bool().map(|b| if b { 1.0 } else { 0.0 }))
                .ok_or_else(|| format!("parameter `{name}`: `{value}` is not a number"))?;
            p.set(name, v).map_err(|e| e.to_string())?;
        }
    }
    Ok(p)
}

fn run(text: &str) -> Result<String, String> {
    let doc: Value = serde_json::from_str(text).map_err(|e| format!("stdin: {e}"))?;
    let p = parameters(&doc)?;
    let h = doc
        .get("h")
        .and_then(Value::as_f64)
        .ok_or("h: expected the step length in s")?;
    let steps = doc
        .get("steps")
        .and_then(Value::as_u64)
        .ok_or("steps: expected a whole number")? as usize;
    if steps > MAX_STEPS {
        return Err(format!("steps: {steps} is over the limit {MAX_STEPS}"));
    }
    let slopes = per_step(&doc, "slopes", steps)?.unwrap_or_else(|| vec![Input::zeros(); steps]);
    // The input at the start of each step, and the one that row 0 reports (the first step's,
    // or with `input` and no step the given one).
    let (starts, first) = match (doc.get("inputs"), doc.get("input")) {
        (Some(_), Some(_)) => return Err("give either `inputs` or `input`, not both".into()),
        (Some(_), None) => {
            let rows = per_step(&doc, "inputs", steps)?.unwrap_or_default();
            let first = rows.first().copied().unwrap_or_else(Input::zeros);
            (rows, first)
        }
        (None, Some(value)) => {
            // A held input, or a ramp that continues from step to step.
            let first = input(value, "input")?;
            let mut u = first;
            let rows = slopes
                .iter()
                .map(|s| {
                    let start = u;
                    u += s * h;
                    start
                })
                .collect();
            (rows, first)
        }
        (None, None) => (vec![Input::zeros(); steps], Input::zeros()),
    };

    let model = Arc::new(Model::new(&p).map_err(|e| e.to_string())?);
    let mut sim = Simulator::new(model);
    if let Some(value) = doc.get("initial_state") {
        let x = State::from_column_slice(&vector::<STATE_COUNT>(value, "initial_state")?);
        sim.restore(x, 0.0);
    }

    let names: Vec<String> = output_table().into_iter().map(|o| o.name).collect();
    let mut time = Vec::with_capacity(steps + 1);
    let mut states = Vec::with_capacity(steps + 1);
    let mut outputs = Vec::with_capacity(steps + 1);
    let mut record = |sim: &Simulator, u: &Input| {
        time.push(sim.time());
        states.push(sim.state().iter().copied().collect::<Vec<f64>>());
        outputs.push(sim.outputs(u));
    };
    record(&sim, &first);
    for k in 0..steps {
        sim.step(h, &starts[k], &slopes[k])
            .map_err(|e| format!("step {k}: {e}"))?;
        record(&sim, &(starts[k] + slopes[k] * h));
    }
    Ok(json!({
        "time": time,
        "states": states,
        "outputs": outputs,
        "output_names": names,
    })
    .to_string())
}

fn main() -> ExitCode {
    let mut text = String::new();
    if let Err(e) = std::io::stdin().read_to_string(&mut text) {
        eprintln!("reading stdin: {e}");
        return ExitCode::FAILURE;
    }
    match run(&text) {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("{message}");
            ExitCode::FAILURE
        }
    }
}
