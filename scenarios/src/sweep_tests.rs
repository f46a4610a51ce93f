//! Sweeps over several fields, named variants, the job cap, the labels each job carries,
//! and the summary of a run batch.

use crate::limits::MAX_BATCH;
use crate::summary::{channel_summaries, BatchRow, Metric, SummaryTable};
use crate::*;
use serde_json::{json, Value};

/// A small valid random-road document.
fn base() -> Value {
    json!({"kind": "random_road", "duration_s": 4, "settle_s": 1, "sample_rate_hz": 256})
}

fn batch(d: Value) -> Result<Vec<Scenario>, FieldError> {
    BatchRequest::scenarios_from(&d)
}

#[test]
fn a_sweep_over_two_fields_is_their_cartesian_product_last_fastest() {
    let jobs = batch(json!({"base": base(), "sweep": [
        {"field": "speed_kmh", "values": [10, 20]},
        {"field": "parameters.K1", "values": [2e5, 4e5, 8e5]},
    ]}))
    .unwrap();
    let set: Vec<(f64, f64)> = jobs
        .iter()
        .map(|s| (s.speed_kmh, s.model_parameters().K1))
        .collect();
    assert_eq!(
        set,
        [
            (10.0, 2e5),
            (10.0, 4e5),
            (10.0, 8e5),
            (20.0, 2e5),
            (20.0, 4e5),
            (20.0, 8e5)
        ]
    );
    assert_eq!(
        json!(jobs[4].swept),
        json!({"speed_kmh": 20, "parameters.K1": 4e5})
    );
    // The label survives the scenario as run (its serialisation parses back to it).
    let as_run: Scenario = serde_json::from_value(json!(jobs[4])).unwrap();
    assert_eq!(as_run, jobs[4]);
}

#[test]
fn the_one_field_form_labels_its_jobs_and_a_single_job_has_no_labels() {
    let jobs =
        batch(json!({"base": base(), "sweep": {"field": "seed", "values": [7, 8]}})).unwrap();
    assert_eq!(json!(jobs[1].swept), json!({"seed": 8}));
    let single = ScenarioRequest::scenario_from(&base()).unwrap();
    assert!(single.swept.is_empty());
    assert!(json!(single).get("swept").is_none(), "absent when empty");
}

#[test]
fn variants_are_named_parameter_sets_each_swept() {
    let jobs = batch(json!({"base": base(),
        "variants": [
            {"name": "soft", "overrides": {"parameters": {"K1": 2e5}}},
            {"name": "stiff", "overrides": {"parameters": {"K1": 8e5}}}],
        "sweep": {"field": "speed_kmh", "values": [10, 30]}}))
    .unwrap();
    let set: Vec<(String, f64, f64)> = jobs
        .iter()
        .map(|s| {
            (
                s.swept["variant"].as_str().unwrap().to_string(),
                s.speed_kmh,
                s.model_parameters().K1,
            )
        })
        .collect();
    assert_eq!(
        set,
        [
            ("soft".into(), 10.0, 2e5),
            ("soft".into(), 30.0, 2e5),
            ("stiff".into(), 10.0, 8e5),
            ("stiff".into(), 30.0, 8e5)
        ]
    );
    // Variants alone: one job each.
    let alone = batch(json!({"base": base(), "variants": [
        {"name": "a", "overrides": {"grade": "C"}}, {"name": "b"}]}))
    .unwrap();
    assert_eq!(alone.len(), 2);
    assert_eq!(alone[0].grade.name(), "C");
}

#[test]
fn too_many_jobs_are_refused_naming_the_count_and_the_cap() {
    let values: Vec<u32> = (1..=11).collect();
    let e = batch(json!({"base": base(), "sweep": [
        {"field": "seed", "values": values},
        {"field": "speed_kmh", "values": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]},
    ]}))
    .unwrap_err();
    assert_eq!(e.field, "sweep");
    assert!(
        e.reason.contains(&format!(
            "makes 110 jobs (11 seed × 10 speed_kmh), more than the cap of {MAX_BATCH}"
        )),
        "{}",
        e.reason
    );
    let e = batch(json!({"base": base(),
        "variants": [{"name": "a"}, {"name": "b"}, {"name": "c"}],
        "sweep": {"field": "seed", "values": (1..=34).collect::<Vec<u32>>()}}))
    .unwrap_err();
    assert!(
        e.reason.contains("makes 102 jobs (3 variants × 34 seed)"),
        "{}",
        e.reason
    );
}

#[test]
fn mistakes_in_a_sweep_or_a_variant_name_where_they_are() {
    let field = |d: Value| batch(d).unwrap_err().field;
    assert_eq!(
        field(json!({"base": base(), "sweep": [
            {"field": "speed_kmh", "values": [10]},
            {"field": "seed", "values": [1, -2]}]})),
        "sweep[1].values[1]"
    );
    assert_eq!(
        field(json!({"base": base(), "sweep": [
            {"field": "seed", "values": [1]}, {"field": "seed", "values": [2]}]})),
        "sweep[1].field"
    );
    assert_eq!(field(json!({"base": base(), "sweep": []})), "sweep");
    assert_eq!(
        field(json!({"base": base(), "sweep": [{"field": "seed"}]})),
        "sweep[0].values"
    );
    assert_eq!(
        field(json!({"base": base(), "sweep": {"field": "swept.x", "values": [1]}})),
        "sweep.field"
    );
    assert_eq!(
        field(json!({"base": base(), "variants": [{"name": "a"}, {"name": "a"}]})),
        "variants[1].name"
    );
    assert_eq!(
        field(json!({"base": base(), "variants": [{"name": ""}]})),
        "variants[0].name"
    );
    assert_eq!(
        field(json!({"base": base(), "variants": [{"name": "a", "overrides": {"grade": "Q"}}]})),
        "variants[0].overrides"
    );
    // A base with neither.
    assert_eq!(field(json!({"base": base()})), "sweep");
    // The one-field form keeps its paths.
    assert_eq!(
        field(json!({"base": base(), "sweep": {"field": "speed_kmh", "values": [10, -1]}})),
        "sweep.values[1]"
    );
}

#[test]
fn the_summary_of_a_run_batch_copies_each_jobs_metrics() {
    let jobs = batch(json!({"base": base(), "sweep": [
        {"field": "speed_kmh", "values": [10, 20]}]}))
    .unwrap();
    let rows: Vec<BatchRow> = jobs
        .iter()
        .enumerate()
        .map(|(index, s)| {
            let result = run(s, &mut |_| true).unwrap();
            BatchRow {
                index,
                job_id: None,
                status: "successful".into(),
                swept: s.swept.clone(),
                message: None,
                channels: channel_summaries(&result),
            }
        })
        .collect();
    let table = SummaryTable::new(rows);
    assert_eq!(table.swept_fields, ["speed_kmh"]);
    let a = &table.jobs[1].channels["a_cab"];
    let direct = run(&jobs[1], &mut |_| true).unwrap();
    let ScenarioResult::Run(direct) = direct else {
        panic!("a run")
    };
    let c = &direct.channels["a_cab"];
    assert_eq!(a.rms, c.rms);
    assert_eq!(a.weighted_rms, c.weighted_rms);
    assert_eq!(a.vdv, c.vdv);
    let iso = c.iso2631.as_ref().unwrap();
    assert_eq!(a.a8, Some(iso.health.a8));
    assert_eq!(a.verdict, Some(iso.health.verdict));
    assert_eq!(a.metric(Metric::WeightedRms), c.weighted_rms);
    let csv = table.csv();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert_eq!(row[col("speed_kmh")], "20");
    assert_eq!(row[col("a_cab.rms [m/s2]")].parse::<f64>().unwrap(), c.rms);
    assert_eq!(
        row[col("a_cab.a_w [m/s2]")].parse::<f64>().ok(),
        c.weighted_rms
    );
}
