//! The engine's unit tests: parsing and its errors, defaults, presets, batches, and the run.

use crate::document::MOTOR_PHASES;
use crate::limits::*;
use crate::*;
use agrivib_model::{output_index, Model, Parameters};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A small valid random-road document with `extra` merged in.
fn doc(extra: Value) -> Value {
    let mut d =
        json!({"kind": "random_road", "duration_s": 4, "settle_s": 1, "sample_rate_hz": 256});
    merge_patch(&mut d, &extra);
    d
}

fn parse(d: &Value) -> Scenario {
    Scenario::from_value(d).unwrap_or_else(|e| panic!("{d}: {e}"))
}

fn error(d: Value) -> FieldError {
    Scenario::from_value(&d).expect_err(&format!("{d} must be refused"))
}

fn preset(name: &str, overrides: Option<Value>) -> Result<Scenario, FieldError> {
    let mut request = json!({ "preset": name });
    if let Some(o) = overrides {
        request["overrides"] = o;
    }
    ScenarioRequest::scenario_from(&request)
}

fn run_quietly(s: &Scenario) -> ScenarioResult {
    run(s, &mut |_| true).unwrap()
}

fn single(r: ScenarioResult) -> RunResult {
    match r {
        ScenarioResult::Run(r) => *r,
        _ => panic!("a single run"),
    }
}

#[test]
fn parse_errors_name_the_field_and_the_value() {
    let cases: Vec<(Value, &str, Value)> = vec![
        (json!({"foo": 1}), "foo", json!(1)),
        (json!({"kind": "sprint"}), "kind", json!("sprint")),
        (json!({"speed_kmh": 0}), "speed_kmh", json!(0.0)),
        (json!({"speed_kmh": -5}), "speed_kmh", json!(-5.0)),
        (json!({"speed_kmh": "fast"}), "speed_kmh", json!("fast")),
        (json!({"grade": "Z"}), "grade", json!("Z")),
        (json!({"seed": 1.5}), "seed", json!(1.5)),
        (json!({"seed": 2147483648u64}), "seed", json!(2147483648.0)),
        (json!({"duration_s": 3601}), "duration_s", json!(3601.0)),
        (
            json!({"duration_s": 2000, "sample_rate_hz": 2560}),
            "duration_s",
            json!(2000.0),
        ),
        (
            json!({"sample_rate_hz": 20000}),
            "sample_rate_hz",
            json!(20000.0),
        ),
        (json!({"settle_s": 4}), "settle_s", json!(4.0)),
        (
            json!({"engine": {"force": -1}}),
            "engine.force",
            json!(-1.0),
        ),
        (
            json!({"engine": {"cylinders": 2.5}}),
            "engine.cylinders",
            json!(2.5),
        ),
        (
            json!({"engine": {"turbo": true}}),
            "engine.turbo",
            json!(true),
        ),
        (json!({"engine": {"on": "yes"}}), "engine.on", json!("yes")),
        (
            json!({"motors": {"phases": [0, 0]}}),
            "motors.phases",
            json!([0, 0]),
        ),
        (
            json!({"motors": {"phases": [0, 0, "a", 0, 0, 0]}}),
            "motors.phases[2]",
            json!("a"),
        ),
        (
            json!({"motors": {"on": true}, "sample_rate_hz": 200}),
            "sample_rate_hz",
            json!(200.0),
        ),
        (
            json!({"parameters": {"K1": 0}}),
            "parameters.K1",
            json!(0.0),
        ),
        (
            json!({"parameters": {"K1": "stiff"}}),
            "parameters.K1",
            json!("stiff"),
        ),
        (
            json!({"parameters": {"K99": 1}}),
            "parameters.K99",
            json!(1.0),
        ),
        (
            json!({"parameters": {"road_n_max": 0.001}}),
            "parameters.road_n_max",
            json!(0.001),
        ),
        (
            json!({"parameters": {"speed": 5}}),
            "parameters.speed",
            json!(5.0),
        ),
        (
            json!({"parameters": {"block_1_height": 0.1}}),
            "parameters.block_1_height",
            json!(0.1),
        ),
        (
            json!({"outputs": ["a_cab", "a_bogus"]}),
            "outputs[1]",
            json!("a_bogus"),
        ),
        (
            json!({"outputs": ["a_cab", "a_cab"]}),
            "outputs[1]",
            json!("a_cab"),
        ),
        (json!({"outputs": []}), "outputs", json!([])),
        (
            json!({"blocks": [{"height": 0.1}]}),
            "blocks",
            json!([{"height": 0.1}]),
        ),
        (
            json!({"time_series": {"rate_hz": 100}}),
            "time_series.rate_hz",
            json!(100.0),
        ),
        (
            json!({"time_series": {"format": "xml"}}),
            "time_series.format",
            json!("xml"),
        ),
        (
            json!({"psd": {"max_frequency_hz": 200}}),
            "psd.max_frequency_hz",
            json!(200.0),
        ),
        (json!({"method": "fast"}), "method", json!("fast")),
        (
            json!({"kind": "compare", "engine": {"on": false}, "motors": {"on": false}}),
            "engine.on",
            json!(false),
        ),
        (json!({"kind": "block_test"}), "blocks", json!([])),
        (
            json!({"kind": "block_test", "blocks": [{"position": 3}]}),
            "blocks[0].height",
            Value::Null,
        ),
        (
            json!({"kind": "block_test", "blocks": [{"height": 0.1, "position": "far"}]}),
            "blocks[0].position",
            json!("far"),
        ),
        (
            json!({"kind": "block_test", "blocks": [{"height": 0.1}], "method": "spectral"}),
            "method",
            json!("spectral"),
        ),
        (
            json!({"method": "spectral", "time_series": {}}),
            "time_series",
            json!({"filter": "kaiser", "format": "json", "rate_hz": 256.0}),
        ),
    ];
    for (extra, field, value) in cases {
        let e = error(doc(extra.clone()));
        assert_eq!(e.field, field, "{extra}: {e}");
        assert_eq!(e.value, value, "{extra}: {e}");
        assert!(!e.reason.is_empty());
        assert!(e.to_string().starts_with(&format!("`{field}` = ")), "{e}");
    }
    let e = error(json!([1, 2]));
    assert_eq!(e.field, "");
    assert!(e.to_string().contains("(document)"), "{e}");
    let e = error(json!({}));
    assert_eq!((e.field.as_str(), e.reason.as_str()), ("kind", "required"));
    let e = parse_json("{\"kind\": ").unwrap_err();
    assert!(e.reason.contains("line 1"), "{e}");
}

#[test]
fn defaults_are_filled_in_and_the_scenario_as_run_parses_back() {
    let s = parse(&json!({"kind": "random_road"}));
    assert_eq!((s.speed_kmh, s.grade, s.seed), (30.0, Grade::D, 1));
    assert_eq!(
        (s.duration_s, s.sample_rate_hz, s.settle_s),
        (60.0, 2560.0, Some(DEFAULT_SETTLE_S))
    );
    assert_eq!(s.method, Method::Time);
    assert_eq!((s.engine.on, s.motors.on), (Some(false), Some(false)));
    assert_eq!(s.outputs, DEFAULT_OUTPUTS);
    // the ride band's upper edge: no tone is on (issue 12: no longer the Nyquist frequency)
    assert_eq!(s.psd.max_frequency_hz, Some(20.0));
    let p = s.model_parameters();
    assert_eq!(p.speed, 30.0 / 3.6);
    assert_eq!(p.road_grade, 4.0);
    assert_eq!(p.engine_frequency(), 37.5);
    let compare = parse(&json!({"kind": "compare"}));
    assert!(compare.engine_on() && compare.motors_on());
    let block =
        parse(&json!({"kind": "block_test", "blocks": [{"height": 0.06}, {"height": 0.09}]}));
    assert_eq!(block.settle_s, Some(0.0));
    let p = block.model_parameters();
    assert_eq!(
        (p.block_1_position, p.block_2_position, p.block_2_height),
        (12.5, 22.5, 0.09)
    );
    assert_eq!(block.blocks[1].position, Some(22.5), "stated as run");

    for name in preset_names() {
        let s = preset(name, None).unwrap();
        let as_run = serde_json::to_value(&s).unwrap();
        assert_eq!(parse(&as_run), s, "{name}");
    }
}

#[test]
fn model_parameters_that_a_field_sets_are_refused_in_parameters_naming_the_field() {
    let s = parse(&doc(json!({"parameters": {"K1": 3e5, "C1": 2000}})));
    assert_eq!(
        s.parameters,
        BTreeMap::from([("C1".to_string(), 2000.0), ("K1".to_string(), 3e5)])
    );
    assert_eq!(
        (s.model_parameters().K1, s.model_parameters().C1),
        (3e5, 2000.0)
    );
    for (name, home) in [
        ("speed", "speed_kmh"),
        ("road_grade", "grade"),
        ("engine_force", "engine.force"),
        ("motor_phase_2", "motors.phases[1]"),
        ("block_edge", "block_edge"),
    ] {
        let e = error(doc(json!({ "parameters": { name: 1 } })));
        assert_eq!(e.field, format!("parameters.{name}"));
        assert!(e.reason.contains(&format!("`{home}`")), "{e}");
    }
}

#[test]
fn merge_patch_follows_rfc_7396() {
    // RFC 7396, appendix A (a selection).
    for (target, patch, result) in [
        (json!({"a": "b"}), json!({"a": "c"}), json!({"a": "c"})),
        (
            json!({"a": "b"}),
            json!({"b": "c"}),
            json!({"a": "b", "b": "c"}),
        ),
        (json!({"a": "b"}), json!({"a": null}), json!({})),
        (
            json!({"a": "b", "b": "c"}),
            json!({"a": null}),
            json!({"b": "c"}),
        ),
        (json!({"a": ["b"]}), json!({"a": "c"}), json!({"a": "c"})),
        (
            json!({"a": {"b": "c"}}),
            json!({"a": {"b": "d", "c": null}}),
            json!({"a": {"b": "d"}}),
        ),
        (
            json!({"a": [{"b": "c"}]}),
            json!({"a": [1]}),
            json!({"a": [1]}),
        ),
        (json!(["a", "b"]), json!(["c", "d"]), json!(["c", "d"])),
        (json!({"a": "foo"}), json!(null), json!(null)),
        (
            json!({"e": null}),
            json!({"a": 1}),
            json!({"e": null, "a": 1}),
        ),
        (
            json!([1, 2]),
            json!({"a": "b", "c": null}),
            json!({"a": "b"}),
        ),
        (
            json!({}),
            json!({"a": {"bb": {"ccc": null}}}),
            json!({"a": {"bb": {}}}),
        ),
    ] {
        let mut t = target.clone();
        merge_patch(&mut t, &patch);
        assert_eq!(t, result, "{target} + {patch}");
    }
}

#[test]
fn presets_are_the_files_and_take_overrides() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        files += 1;
        let name = path.file_stem().unwrap().to_str().unwrap();
        let embedded =
            preset_document(name).unwrap_or_else(|| panic!("{} is not embedded", path.display()));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            embedded,
            serde_json::from_str::<Value>(&text).unwrap(),
            "{name}: rebuild"
        );
    }
    assert_eq!(files, preset_names().len());
    for name in preset_names() {
        let s = preset(name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let d = s.description.as_deref().unwrap_or("");
        assert!(
            d.contains("Fig.") || d.contains("Table"),
            "{name} cites the paper"
        );
        assert_eq!((s.sample_rate_hz, s.outputs.len()), (2560.0, 4), "{name}");
    }
    let block = preset("paper-two-block-10kmh", None).unwrap();
    assert_eq!(
        (block.kind, block.grade, block.speed_kmh),
        (Kind::BlockTest, Grade::B, 10.0)
    );
    assert_eq!(
        block.blocks[1].position.unwrap() - block.blocks[0].position.unwrap(),
        10.0
    );
    assert_eq!(
        (block.blocks[0].height, block.blocks[1].height),
        (0.06, 0.09)
    );
    let road = preset("paper-random-road-d-30kmh-road-only", None).unwrap();
    assert!(!road.engine_on() && !road.motors_on() && road.grade == Grade::D);

    let s = preset(
        "paper-random-road-d-30kmh",
        Some(json!({"duration_s": 3, "settle_s": 1, "engine": {"on": false}, "time_series": null})),
    )
    .unwrap();
    assert_eq!(
        (s.duration_s, s.engine_on(), s.motors_on()),
        (3.0, false, true)
    );
    assert!(s.time_series.is_none());
    let e = preset("no-such-preset", None).unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.clone()),
        ("preset", json!("no-such-preset"))
    );
    assert_eq!(
        preset("paper-random-road-d-30kmh", Some(json!({"speed_kmh": 0})))
            .unwrap_err()
            .field,
        "speed_kmh"
    );
    assert_eq!(
        preset("paper-random-road-d-30kmh", Some(json!(3)))
            .unwrap_err()
            .field,
        "overrides"
    );
    let e = ScenarioRequest::scenario_from(
        &json!({"preset": "paper-two-block-10kmh", "kind": "random_road"}),
    )
    .unwrap_err();
    assert_eq!(
        e.field, "kind",
        "a preset request has preset and overrides only: {e}"
    );
}

#[test]
fn batches_expand_lists_and_sweeps() {
    let batch = |d: Value| BatchRequest::scenarios_from(&d);
    let list = batch(json!({"scenarios": [
        doc(json!({})),
        {"preset": "paper-two-block-10kmh", "overrides": {"duration_s": 6}},
    ]}))
    .unwrap();
    assert_eq!(list.len(), 2);
    assert_eq!((list[1].kind, list[1].duration_s), (Kind::BlockTest, 6.0));

    let sweep = batch(json!({"base": doc(json!({})), "sweep": {"field": "parameters.K1", "values": [2e5, 4e5, 8e5]}})).unwrap();
    let k1: Vec<f64> = sweep.iter().map(|s| s.model_parameters().K1).collect();
    assert_eq!(k1, [2e5, 4e5, 8e5]);
    let seeds = batch(json!({"base": {"preset": "paper-random-road-d-30kmh"}, "sweep": {"field": "seed", "values": [1, 2, 3]}})).unwrap();
    assert_eq!(seeds.iter().map(|s| s.seed).collect::<Vec<_>>(), [1, 2, 3]);
    let heights = batch(json!({"base": {"preset": "paper-two-block-10kmh"}, "sweep": {"field": "blocks[1].height", "values": [0.05, 0.1]}})).unwrap();
    assert_eq!(heights[1].blocks[1].height, 0.1);

    let e = batch(json!({"scenarios": [doc(json!({})), doc(json!({"grade": "Q"}))]})).unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.clone()),
        ("scenarios[1].grade", json!("Q"))
    );
    let e = batch(json!({"scenarios": [{"preset": "nope"}]})).unwrap_err();
    assert_eq!(e.field, "scenarios[0].preset");
    let e =
        batch(json!({"base": doc(json!({})), "sweep": {"field": "speed_kmh", "values": [10, -1]}}))
            .unwrap_err();
    assert_eq!(
        (e.field.as_str(), e.value.clone()),
        ("sweep.values[1]", json!(-1))
    );
    assert!(e.reason.contains("speed_kmh"), "{e}");
    let e = batch(json!({"base": {"preset": "nope"}, "sweep": {"field": "seed", "values": [1]}}))
        .unwrap_err();
    assert_eq!(e.field, "base.preset");
    let many: Vec<Value> = (0..=MAX_BATCH).map(|_| doc(json!({}))).collect();
    assert_eq!(
        batch(json!({"scenarios": many})).unwrap_err().field,
        "scenarios"
    );
    assert_eq!(
        batch(json!({"scenarios": []})).unwrap_err().field,
        "scenarios"
    );
    assert_eq!(batch(json!({"runs": []})).unwrap_err().field, "runs");
    assert_eq!(
        batch(json!({"base": doc(json!({}))})).unwrap_err().field,
        "sweep"
    );
    assert_eq!(
        batch(json!({"base": doc(json!({})), "sweep": {"field": "seed", "values": [1]}, "scenarios": []}))
            .unwrap_err()
            .field,
        "base"
    );
    assert_eq!(batch(json!([])).unwrap_err().field, "");
}

#[test]
fn compare_reports_both_sides_and_their_ratio() {
    let s = parse(
        &json!({"kind": "compare", "duration_s": 8, "settle_s": 2, "sample_rate_hz": 512, "outputs": ["a_cab", "F_tyre_1"]}),
    );
    let ScenarioResult::Compare(r) = run_quietly(&s) else {
        panic!("a compare result")
    };
    assert_eq!(r.kind, Kind::Compare);
    assert_eq!(r.scenario, s);
    assert!(r.coupled.scenario.engine_on());
    assert!(!r.road_only.scenario.engine_on() && !r.road_only.scenario.motors_on());
    assert_eq!(r.road_only.scenario.seed, r.coupled.scenario.seed);
    for channel in ["a_cab", "F_tyre_1"] {
        let (c, o) = (&r.coupled.channels[channel], &r.road_only.channels[channel]);
        let ratio = &r.ratio[channel];
        assert_eq!(ratio.rms, Some(c.rms / o.rms));
        assert!(c.rms / o.rms > 1.0, "{channel}: the tones add power");
        // The model is linear and the tones (37.5, 120 Hz) lie outside the ride band, so the
        // band is the road's alone on both sides, but for what is left of the tones' start
        // from rest after 2 s (it rings the body modes, which decay as e^-0.94t) and the Hann
        // window's leakage: 3e-6 here.
        assert!(
            (ratio.ride_band_rms.unwrap() - 1.0).abs() < 1e-4,
            "{ratio:?}"
        );
    }
    assert!(
        r.ratio["F_tyre_1"].weighted_rms.is_none(),
        "no comfort weighting of a force"
    );
    assert_eq!(r.coupled.channels["F_tyre_1"].unit, "N");
}

#[test]
fn spectral_rms_is_within_the_scatter_of_one_time_domain_realisation() {
    // A realisation's mean square over T scatters about the expected one with relative
    // standard deviation 1/sqrt(B T) for a Gaussian process, B = (∫S df)² / ∫S² df its
    // statistical bandwidth (Bendat & Piersol, Random Data, 8.2); the RMS scatters half as
    // much. The bound is 4 of those standard deviations, B taken from the spectral PSD itself.
    // 64 Hz holds the whole road response (the road band ends at 2.83 1/m × 8.33 m/s =
    // 23.6 Hz) and keeps a 400 s run cheap.
    let d = json!({"kind": "random_road", "duration_s": 410, "settle_s": 10, "sample_rate_hz": 64, "outputs": ["a_cab", "a_rear_frame"]});
    let time = single(run_quietly(&parse(&d)));
    let mut spectral_doc = d.clone();
    spectral_doc["method"] = json!("spectral");
    let spectral = single(run_quietly(&parse(&spectral_doc)));
    assert_eq!(
        time.channels["a_cab"].psd.frequency_hz, spectral.channels["a_cab"].psd.frequency_hz,
        "the same grid"
    );
    let duration = time.analysis.analysed_duration_s;
    for channel in ["a_cab", "a_rear_frame"] {
        let psd = &spectral.channels[channel].psd;
        let PsdSettings::Spectral { resolution_hz, .. } = psd.settings else {
            panic!("spectral settings")
        };
        let df = resolution_hz;
        let (sum, sum_sq) = psd
            .density
            .iter()
            .fold((0.0, 0.0), |(a, b), d| (a + d * df, b + d * d * df));
        let bandwidth = sum * sum / sum_sq;
        let bound = 4.0 / (2.0 * (bandwidth * duration).sqrt());
        let (t, s) = (time.channels[channel].rms, spectral.channels[channel].rms);
        assert!(
            (t / s - 1.0).abs() < bound,
            "{channel}: time {t} vs spectral {s}, bound {bound} (B = {bandwidth} Hz)"
        );
        assert!(bound < 0.1, "the test must be able to fail: {bound}");
        assert!(spectral.channels[channel].max_abs.is_none());
        assert!(spectral.channels[channel].weighted_rms.unwrap() > 0.0);
    }
}

#[test]
fn spectral_tones_are_the_steady_state_of_the_time_run() {
    // The motor tone's power in the Welch estimate (a peak's lobe holds A²/2) equals the
    // frequency response's; no road, so the tones are all there is.
    let d = json!({"kind": "random_road", "grade": "none", "duration_s": 22, "settle_s": 10, "sample_rate_hz": 512,
                   "motors": {"on": true}, "outputs": ["a_cab"], "psd": {"segment_s": 4}});
    let time = single(run_quietly(&parse(&d)));
    let mut sd = d.clone();
    sd["method"] = json!("spectral");
    let spectral = single(run_quietly(&parse(&sd)));
    let tone = &spectral.channels["a_cab"].tones.as_ref().unwrap()[0];
    assert_eq!((tone.source.as_str(), tone.frequency_hz), ("motors", 120.0));
    let peak = &time.channels["a_cab"].peaks[0];
    assert_eq!(peak.frequency_hz, 120.0);
    assert!(
        (peak.power / tone.power - 1.0).abs() < 2e-3,
        "{} vs {}",
        peak.power,
        tone.power
    );
    let (r_time, r_spectral) = (time.channels["a_cab"].rms, spectral.channels["a_cab"].rms);
    assert!(
        (r_time / r_spectral - 1.0).abs() < 1e-3,
        "{r_time} vs {r_spectral}"
    );
}

#[test]
fn time_series_keeps_every_kth_sample_in_json_or_csv() {
    let d = doc(json!({"time_series": {"rate_hz": 256}, "outputs": ["a_cab", "z_a"]}));
    let full = single(run_quietly(&parse(&d)));
    let mut dd = d.clone();
    // unfiltered, to be every fourth sample (the anti-aliasing filter: ride_tests.rs)
    dd["time_series"] = json!({"rate_hz": 64, "format": "json", "filter": "none"});
    let decimated = single(run_quietly(&parse(&dd)));
    let ts = decimated.time_series.as_ref().unwrap();
    assert_eq!(
        (ts.decimation, ts.rate_hz, ts.samples),
        (4, 64.0, 4 * 64 + 1)
    );
    let all_series = full
        .time_series
        .as_ref()
        .unwrap()
        .channels
        .as_ref()
        .unwrap();
    for channel in ["a_cab", "z_a"] {
        let all = &all_series[channel];
        assert_eq!(all.len(), 4 * 256 + 1, "k = 0 ..= steps, from rest");
        if channel == "z_a" {
            assert_eq!(all[0], 0.0, "at rest at t = 0");
        }
        let every_fourth: Vec<f64> = all.iter().step_by(4).copied().collect();
        assert_eq!(ts.channels.as_ref().unwrap()[channel], every_fourth);
    }
    assert_eq!(
        full.channels, decimated.channels,
        "the statistics do not depend on the series"
    );

    dd["time_series"]["format"] = json!("csv");
    let csv = single(run_quietly(&parse(&dd)));
    let text = csv.time_series.as_ref().unwrap().csv.clone().unwrap();
    let lines: Vec<&str> = text.lines().take(3).collect();
    assert_eq!(lines[0], "time_s,a_cab,z_a");
    assert!(
        lines[1].starts_with("0,") && lines[1].ends_with(",0") && lines[2].starts_with("0.015625,"),
        "{lines:?}"
    );
    assert_eq!(time_series_columns(&csv), time_series_columns(&decimated));
    let decimated = ScenarioResult::Run(Box::new(decimated));
    assert_eq!(time_series_csv(&decimated).as_deref(), Some(text.as_str()));
    let none = single(run_quietly(&parse(&doc(json!({})))));
    assert!(time_series_csv(&ScenarioResult::Run(Box::new(none))).is_none());
}

#[test]
fn progress_rises_to_one_and_false_cancels() {
    let s = parse(&doc(json!({})));
    let mut seen = Vec::new();
    run(&s, &mut |f| {
        seen.push(f);
        true
    })
    .unwrap();
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
    assert_eq!(seen.last(), Some(&1.0));
    let mut calls = 0;
    let cancelled = run(&s, &mut |_| {
        calls += 1;
        calls < 3
    });
    assert_eq!(cancelled, Err(RunError::Cancelled));
    let compare = parse(&doc(json!({"kind": "compare", "motors": {"on": false}})));
    let mut last = 0.0;
    run(&compare, &mut |f| {
        assert!(f >= last);
        last = f;
        true
    })
    .unwrap();
    assert_eq!(last, 1.0);
}

#[test]
fn results_hold_what_the_issue_lists() {
    let s = preset("paper-two-block-10kmh", Some(json!({"duration_s": 6, "settle_s": 1, "sample_rate_hz": 512, "time_series": {"rate_hz": 256}}))).unwrap();
    let r = single(run_quietly(&s));
    assert_eq!(r.version, env!("CARGO_PKG_VERSION"));
    assert_eq!(r.scenario, s);
    assert_eq!(r.natural_frequencies_hz.len(), 11);
    assert_eq!(r.excitation_frequencies_hz.motor, 120.0);
    let t = &r.timings;
    assert!([t.build_s, t.simulate_s, t.analyse_s, t.total_s]
        .iter()
        .all(|&x| x >= 0.0));
    for channel in DEFAULT_OUTPUTS {
        let c = &r.channels[channel];
        for (key, v) in [
            ("max_abs", c.max_abs),
            ("crest_factor", c.crest_factor),
            ("weighted_rms", c.weighted_rms),
            ("vdv", c.vdv),
            ("mtvv", c.mtvv),
        ] {
            assert!(v.unwrap() > 0.0, "{channel}.{key}");
        }
        assert!(c.rms > 0.0 && c.comfort.is_some());
        assert_eq!(c.psd.frequency_hz.len(), c.psd.density.len());
        assert!(*c.psd.frequency_hz.last().unwrap() <= 150.0);
        assert!(matches!(c.psd.settings, PsdSettings::Welch { .. }));
        assert!(!c.peaks.is_empty());
    }
    // Deterministic: the same scenario gives the same numbers.
    let again = single(run_quietly(&s));
    assert_eq!(again.channels, r.channels);
    assert_eq!(again.time_series, r.time_series);
}

#[test]
fn the_run_is_the_shared_stepper_with_the_parameters_an_fmu_user_sets() {
    // The FMU's parameters by hand (speed in m/s, grade code, sources on), stepped by
    // agrivib_model::simulation::run at h = 1/rate from t = 0: the scenario's full-rate
    // history is the same, bit for bit.
    let s = parse(&doc(
        json!({"grade": "C", "seed": 7, "speed_kmh": 20, "sample_rate_hz": 512,
        "engine": {"on": true, "phase": 0.3}, "motors": {"on": true, "phases": [0, 1, 2, 3, 4, 5]},
        "parameters": {"K1": 350e3}, "time_series": {}, "outputs": ["a_cab", "F_tyre_5"]}),
    ));
    let r = single(run_quietly(&s));
    let mut p = Parameters {
        speed: 20.0 / 3.6,
        road_grade: 3.0,
        road_seed: 7.0,
        engine_excitation: 1.0,
        engine_phase: 0.3,
        motor_excitation: 1.0,
        K1: 350e3,
        ..Parameters::default()
    };
    for (i, name) in MOTOR_PHASES.iter().enumerate() {
        p.set(name, i as f64).unwrap();
    }
    assert_eq!(s.model_parameters(), p);
    let channels = [
        output_index("a_cab").unwrap(),
        output_index("F_tyre_5").unwrap(),
    ];
    let model = Arc::new(Model::new(&p).unwrap());
    let series = agrivib_model::simulation::run(model, 4.0, 512.0, &channels, |_| true)
        .unwrap()
        .unwrap();
    let got = r.time_series.unwrap().channels.unwrap();
    for (name, values) in ["a_cab", "F_tyre_5"].iter().zip(&series.values) {
        assert_eq!(&got[*name], values, "{name}");
    }
}

#[test]
fn messages_cut_long_values() {
    let e = FieldError::new("scenarios", json!(vec![1.5; 200]), "unknown field");
    assert!(e.to_string().len() < 200, "{e}");
    assert_eq!(e.value.as_array().unwrap().len(), 200);
}

#[test]
fn work_limits_are_checked_before_running() {
    // Sub-steps: a 1 mm block edge is followed every 1/8 mm: at 100 km/h and 1 Hz that is
    // 222 222 sub-steps a step.
    let e = error(
        json!({"kind": "block_test", "blocks": [{"height": 0.1}], "block_edge": 0.001,
                         "speed_kmh": 100, "sample_rate_hz": 1, "duration_s": 3600}),
    );
    assert_eq!(e.field, "duration_s");
    assert!(e.reason.contains("sub-steps"), "{e}");
    let e = error(
        json!({"kind": "random_road", "duration_s": 1600, "outputs": ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl", "z_a"]}),
    );
    assert_eq!(e.field, "outputs");
    let e = error(json!({"kind": "random_road", "duration_s": 1600, "time_series": {}}));
    assert_eq!(e.field, "time_series.rate_hz");
    let e = error(
        json!({"kind": "random_road", "sample_rate_hz": 10240, "duration_s": 200, "psd": {"segment_s": 100, "max_frequency_hz": 5120}}),
    );
    assert_eq!(e.field, "psd.max_frequency_hz");
    parse(
        &json!({"kind": "random_road", "sample_rate_hz": 10240, "duration_s": 200, "psd": {"segment_s": 100, "max_frequency_hz": 1000}}),
    );
    // The paper's rate over a 1600 s averaging fits.
    parse(&json!({"kind": "random_road", "duration_s": 1610}));
}

#[test]
fn results_parse_back_into_their_types() {
    for s in [
        parse(&doc(
            json!({"outputs": ["a_cab", "F_tyre_1"], "time_series": {"rate_hz": 64}}),
        )),
        parse(&doc(json!({"method": "spectral"}))),
        parse(&doc(json!({"kind": "compare", "duration_s": 4}))),
    ] {
        let r = run_quietly(&s);
        let text = serde_json::to_string(&r).unwrap();
        let back: ScenarioResult = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r, "{}", s.kind as u8);
        assert_eq!(back.scenario(), &s);
    }
}

#[test]
fn lift_off_is_reported_per_wheel_from_the_total_tyre_loads() {
    // A grade-E road at 30 km/h lifts the rear wheels (the linear model's tyres pull): the
    // report equals a count over the F_tyre_total histories of the analysed time, and
    // warns. `gravity` is a parameter like any other.
    let totals: Vec<String> = (1..=6).map(|i| format!("F_tyre_total_{i}")).collect();
    let s = parse(&doc(json!({"grade": "E", "duration_s": 20, "settle_s": 2,
        "outputs": totals, "time_series": {}, "parameters": {"gravity": 9.81}})));
    let r = single(run_quietly(&s));
    let l = r.lift_off.as_ref().expect("a time run reports lift-off");
    let series = r.time_series.as_ref().unwrap().channels.as_ref().unwrap();
    let skip = s.settle_samples();
    let fs = s.sample_rate_hz;
    let mut any = Vec::new();
    for (i, w) in l.wheels.iter().enumerate() {
        let analysed = &series[&totals[i]][skip..];
        let below = analysed.iter().filter(|&&f| f < 0.0).count();
        assert_eq!(
            w.share,
            below as f64 / analysed.len() as f64,
            "wheel {}",
            i + 1
        );
        let first = analysed.iter().position(|&f| f < 0.0);
        assert_eq!(w.first_s, first.map(|k| (skip + k) as f64 / fs));
        let min = analysed.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(w.min_total_load_n, min);
        // the static load, from the model (MODEL.md: 37.98 kN front, 18.04 kN rear)
        let kn = if i < 2 { 37.98 } else { 18.04 };
        assert!((w.static_load_n / 1e3 - kn).abs() < 0.005);
        if below > 0 {
            any.push(i + 1);
        }
    }
    assert!(any.contains(&5), "grade E at 30 km/h lifts wheel 5: {l:?}");
    let warning = l.warning.as_deref().unwrap();
    assert!(
        warning.contains("wheel 5") && warning.contains("lift-off"),
        "{warning}"
    );
    // each interval is a run of lifted samples, inside the analysed time
    for [a, b] in &l.intervals_s {
        assert!(*a >= s.settle_s() && a <= b && *b <= s.duration_s);
        let k = (a * fs).round() as usize;
        assert!((0..6).any(|i| series[&totals[i]][k] < 0.0));
    }
    // A smooth road: no lift-off, no warning; the spectral method has no history.
    let calm = single(run_quietly(&parse(&doc(json!({"grade": "A"})))));
    let l = calm.lift_off.unwrap();
    assert!(l.warning.is_none() && l.intervals_s.is_empty());
    assert!(l
        .wheels
        .iter()
        .all(|w| w.share == 0.0 && w.first_s.is_none()));
    let spectral = single(run_quietly(&parse(&doc(json!({"method": "spectral"})))));
    assert!(spectral.lift_off.is_none());
}

#[test]
fn a_contact_patch_filters_the_road_in_both_methods() {
    // `tyre_contact_length` through `parameters`: the time run and the spectral method see the
    // same filtered road. On one realisation the RMS scatters about the exact one, but the
    // patch's effect, the ratio of the RMS with and without it on the same road, does not
    // scatter much: it agrees between the methods within 5 %, and is larger than that.
    let rms = |extra: Value| {
        let mut d = doc(json!({"grade": "D", "duration_s": 60, "settle_s": 10,
            "sample_rate_hz": 128, "outputs": ["a_cab", "a_rear_frame"]}));
        merge_patch(&mut d, &extra);
        let r = single(run_quietly(&parse(&d)));
        [r.channels["a_cab"].rms, r.channels["a_rear_frame"].rms]
    };
    let patch = json!({"parameters": {"tyre_contact_length": 0.5}});
    let time = rms(patch.clone());
    let time_point = rms(json!({}));
    let mut spectral_patch = patch;
    spectral_patch["method"] = json!("spectral");
    let spectral = rms(spectral_patch);
    let spectral_point = rms(json!({"method": "spectral"}));
    for (k, channel) in ["a_cab", "a_rear_frame"].iter().enumerate() {
        let (t, s) = (time[k] / time_point[k], spectral[k] / spectral_point[k]);
        assert!(
            (t / s - 1.0).abs() < 0.05,
            "{channel}: time ratio {t}, spectral {s}"
        );
        assert!(t < 1.0 && s < 1.0, "{channel}: the patch lowers the RMS");
    }
    // the rear frame, stiff on its tyres, feels the patch more than 5 %
    assert!(
        spectral[1] / spectral_point[1] < 0.95,
        "{spectral:?} vs {spectral_point:?}"
    );
}
