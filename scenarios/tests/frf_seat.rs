//! The `frequency_response` kind and the `seat` block through the engine: what the results
//! hold, that the scenario as run parses back to itself, and the refusals.

use agrivib_model::seat::SeatPreset;
use agrivib_model::transfer::{transfer_functions, TransferInput};
use agrivib_model::{output_index, StateSpace};
use agrivib_scenarios::{run, RunResult, Scenario, ScenarioResult};
use serde_json::{json, Value};

fn scenario(doc: Value) -> Scenario {
    Scenario::from_value(&doc).unwrap_or_else(|e| panic!("{e}"))
}

fn refused(doc: Value) -> (String, Value) {
    let e = Scenario::from_value(&doc).expect_err("refused");
    (e.field, e.value)
}

fn parses_back(s: &Scenario) {
    let again = scenario(serde_json::to_value(s).unwrap());
    assert_eq!(&again, s, "the scenario as run parses back to itself");
}

fn one_run(s: &Scenario) -> RunResult {
    match run(s, &mut |_| true).unwrap() {
        ScenarioResult::Run(r) => *r,
        _ => panic!("a single run"),
    }
}

#[test]
fn a_frequency_response_is_the_models_transfer_functions() {
    let s = scenario(json!({
        "kind": "frequency_response", "speed_kmh": 25, "outputs": ["a_cab", "F_tyre_3"],
        "parameters": {"K1": 300e3},
        "seat": {"preset": "air_suspension"},
        "frequency_response": {"inputs": ["road_left", "F_cab", "road_wheel_5"],
                               "f_min_hz": 0.2, "f_max_hz": 40, "points": 64}
    }));
    parses_back(&s);
    let ScenarioResult::FrequencyResponse(r) = run(&s, &mut |_| true).unwrap() else {
        panic!("a frequency response")
    };
    // the result parses back as the same kind (the untagged enum picks it by its fields)
    let text = serde_json::to_string(&ScenarioResult::FrequencyResponse(r.clone())).unwrap();
    let back: ScenarioResult = serde_json::from_str(&text).unwrap();
    assert!(matches!(back, ScenarioResult::FrequencyResponse(_)));
    assert_eq!(r.frequency_hz.len(), 64);
    // 3 inputs × (2 outputs + a_seat)
    assert_eq!(r.transfer_functions.len(), 9);
    let space = StateSpace::new(&s.model_parameters()).unwrap();
    let rows = [
        output_index("a_cab").unwrap(),
        output_index("F_tyre_3").unwrap(),
    ];
    let inputs: Vec<TransferInput> = ["road_left", "F_cab", "road_wheel_5"]
        .iter()
        .map(|n| TransferInput::parse(n).unwrap())
        .collect();
    let h = transfer_functions(&space, &inputs, &rows, &r.frequency_hz);
    let seat = SeatPreset::named("air_suspension").unwrap().seat();
    for (i, input) in ["road_left", "F_cab", "road_wheel_5"].iter().enumerate() {
        for (o, output) in ["a_cab", "F_tyre_3", "a_seat"].iter().enumerate() {
            let t = &r.transfer_functions[3 * i + o];
            assert_eq!((t.input.as_str(), t.output.as_str()), (*input, *output));
            for (k, &f) in r.frequency_hz.iter().enumerate() {
                let want = if o < 2 {
                    h[i][o][k]
                } else {
                    h[i][0][k] * seat.transmissibility(f)
                };
                assert_eq!((t.re[k], t.im[k]), (want.re, want.im), "{input} → {output}");
                assert_eq!(t.magnitude[k], want.norm());
            }
        }
    }
    assert_eq!(r.scenario.parameters["K1"], 300e3);
}

#[test]
fn frequency_response_refusals_name_the_field() {
    let frf = |request: Value| json!({"kind": "frequency_response", "frequency_response": request});
    for (doc, field) in [
        (json!({"kind": "frequency_response"}), "frequency_response"),
        (
            json!({"kind": "random_road", "frequency_response": {"inputs": ["road_left"]}}),
            "frequency_response",
        ),
        (frf(json!({"inputs": []})), "frequency_response.inputs"),
        (
            frf(json!({"inputs": ["road_up"]})),
            "frequency_response.inputs[0]",
        ),
        (
            frf(json!({"inputs": ["F_cab", "F_cab"]})),
            "frequency_response.inputs[1]",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "f_min_hz": -1})),
            "frequency_response.f_min_hz",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "f_min_hz": 3, "f_max_hz": 3})),
            "frequency_response.f_max_hz",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "f_max_hz": 1e6})),
            "frequency_response.f_max_hz",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "points": 1})),
            "frequency_response.points",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "points": 10_001})),
            "frequency_response.points",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "spacing": "octave"})),
            "frequency_response.spacing",
        ),
        (
            frf(json!({"inputs": ["F_cab"], "extra": 1})),
            "frequency_response.extra",
        ),
    ] {
        assert_eq!(refused(doc.clone()).0, field, "{doc}");
    }
}

#[test]
fn the_seat_channel_is_the_seat_filter_of_the_cab_floor_and_its_seat_value() {
    let doc = json!({
        "kind": "random_road", "duration_s": 20, "settle_s": 5, "outputs": ["a_cab", "z_a"],
        "seat": {"preset": "mechanical_suspension", "damping_n_s_per_m": 1500},
        "time_series": {"rate_hz": 2560}
    });
    let s = scenario(doc.clone());
    parses_back(&s);
    let r = one_run(&s);
    let seat = r.seat.as_ref().expect("a seat result");
    let preset = SeatPreset::named("mechanical_suspension").unwrap().seat();
    // the preset fills what is not given; the damping given wins
    assert_eq!(seat.mass_kg, preset.mass_kg);
    assert_eq!(seat.stiffness_n_per_m, preset.stiffness_n_per_m);
    assert_eq!(seat.damping_n_s_per_m, 1500.0);
    let ts = r.time_series.as_ref().unwrap().channels.as_ref().unwrap();
    let want = agrivib_model::seat::Seat {
        damping_n_s_per_m: 1500.0,
        ..preset
    }
    .seat_acceleration(&ts["a_cab"], 2560.0);
    assert_eq!(ts["a_seat"], want, "a_seat is the seat's response to a_cab");
    let (floor, top) = (&r.channels["a_cab"], &r.channels["a_seat"]);
    assert_eq!(seat.floor_weighted_rms, floor.weighted_rms.unwrap());
    assert_eq!(seat.seat_weighted_rms, top.weighted_rms.unwrap());
    let value = seat.seat_value_percent.unwrap();
    assert_eq!(
        value,
        100.0 * top.weighted_rms.unwrap() / floor.weighted_rms.unwrap()
    );
    // a suspension seat at 1.8 Hz isolates a tractor's floor: its SEAT value is below 100 %
    assert!(value > 10.0 && value < 100.0, "SEAT {value} %");
    assert!(top.iso2631.is_some());

    // Without a_cab among the outputs, the floor is still simulated: the same seat numbers.
    let mut without = doc.clone();
    without["outputs"] = json!(["z_a"]);
    without.as_object_mut().unwrap().remove("time_series");
    let r2 = one_run(&scenario(without));
    // (to rounding: the Wk weighting pairs other records in its transforms, 1e-16 or so)
    assert!(!r2.channels.contains_key("a_cab"));
    let seat2 = r2.seat.as_ref().unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(seat2.floor_weighted_rms, seat.floor_weighted_rms));
    assert!(close(seat2.seat_weighted_rms, seat.seat_weighted_rms));
    assert!(close(seat2.seat_value_percent.unwrap(), value));

    // Refusals name the field and the value.
    for (seat, field) in [
        (
            json!({"mass_kg": 80, "stiffness_n_per_m": 1e4}),
            "seat.damping_n_s_per_m",
        ),
        (
            json!({"preset": "mechanical_suspension", "mass_kg": 0}),
            "seat.mass_kg",
        ),
        (
            json!({"preset": "mechanical_suspension", "mass_kg": 5000}),
            "seat.mass_kg",
        ),
        (
            json!({"preset": "air_suspension", "stiffness_n_per_m": -1}),
            "seat.stiffness_n_per_m",
        ),
        (json!({"preset": "sofa"}), "seat.preset"),
        (
            json!({"preset": "air_suspension", "height": 1}),
            "seat.height",
        ),
    ] {
        let (got, _) = refused(json!({"kind": "random_road", "seat": seat}));
        assert_eq!(got, field, "{seat}");
    }
    let (field, _) = refused(
        json!({"kind": "random_road", "method": "spectral", "seat": {"preset": "air_suspension"}}),
    );
    assert_eq!(field, "seat");
}
