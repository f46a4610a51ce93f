//! Tests of the ride-analysis additions of issue 12 in the engine: the `exposure_h` field and
//! the ISO 2631-1 assessment in the results (its arithmetic is tested in
//! `agrivib_model::analysis::iso2631` and against numpy in tests/python/test_analysis_scipy.py).

use crate::document::SeriesFilter;
use crate::*;
use agrivib_model::analysis::iso2631::GoverningMethod;
use serde_json::{json, Value};

fn doc(extra: Value) -> Value {
    let mut d = json!({"kind": "random_road", "duration_s": 6, "settle_s": 1,
        "sample_rate_hz": 256, "outputs": ["a_cab", "F_tyre_1"]});
    merge_patch(&mut d, &extra);
    d
}

fn run_one(d: Value) -> RunResult {
    let s = Scenario::from_value(&d).unwrap_or_else(|e| panic!("{d}: {e}"));
    match run(&s, &mut |_| true).unwrap() {
        ScenarioResult::Run(r) => *r,
        _ => panic!("a single run"),
    }
}

#[test]
fn exposure_h_is_refused_outside_a_day_naming_the_field() {
    for bad in [json!(0), json!(-1), json!(24.5)] {
        let e = Scenario::from_value(&doc(json!({ "exposure_h": bad }))).unwrap_err();
        assert_eq!(e.field, "exposure_h", "{bad}");
        assert!(e.reason.contains("24 h"), "{}", e.reason);
    }
    let e = Scenario::from_value(&doc(json!({"exposure_h": "long"}))).unwrap_err();
    assert_eq!(e.field, "exposure_h");
}

#[test]
fn the_assessment_is_made_for_the_stated_exposure() {
    let default = run_one(doc(json!({})));
    assert_eq!(default.scenario.exposure_h, Some(8.0));
    let two = run_one(doc(json!({"exposure_h": 2})));
    let (a, b) = (
        default.channels["a_cab"].iso2631.as_ref().unwrap(),
        two.channels["a_cab"].iso2631.as_ref().unwrap(),
    );
    // the same record: the same measures, the exposure scaling A(8) by √(2/8) and VDV_exp by
    // (2/8)^¼
    assert_eq!(a.weighted_rms, b.weighted_rms);
    assert_eq!(Some(a.weighted_rms), default.channels["a_cab"].weighted_rms);
    assert_eq!(a.vdv, default.channels["a_cab"].vdv);
    assert_eq!(a.mtvv, default.channels["a_cab"].mtvv);
    assert!((b.health.a8 - a.health.a8 * 0.5).abs() <= 1e-15 * a.health.a8);
    let (va, vb) = (
        a.health.vdv_exposure.unwrap(),
        b.health.vdv_exposure.unwrap(),
    );
    assert!((vb - va * 0.25f64.powf(0.25)).abs() <= 1e-12 * va);
    assert_eq!(b.health.exposure_h, 2.0);
    // a force channel has none
    assert!(default.channels["F_tyre_1"].iso2631.is_none());
}

#[test]
fn the_spectral_method_assesses_a_w_alone() {
    let r = run_one(doc(json!({"method": "spectral", "duration_s": 20})));
    let a = r.channels["a_cab"].iso2631.as_ref().unwrap();
    assert_eq!(Some(a.weighted_rms), r.channels["a_cab"].weighted_rms);
    assert_eq!(a.governing_method, GoverningMethod::Basic);
    assert_eq!(a.basic_method_sufficient, None);
    assert!(a.vdv.is_none() && a.health.vdv_verdict.is_none());
}

#[test]
fn the_block_test_preset_is_not_assessed_by_the_basic_method() {
    // the case: a block test with a crest factor above 9 was graded from a_w
    let s = ScenarioRequest::scenario_from(&json!({"preset": "paper-two-block-10kmh",
        "overrides": {"outputs": ["a_cab"], "time_series": null}}))
    .unwrap();
    let ScenarioResult::Run(r) = run(&s, &mut |_| true).unwrap() else {
        panic!("a run")
    };
    let a = r.channels["a_cab"].iso2631.as_ref().unwrap();
    assert!(a.crest_factor.unwrap() > 9.0);
    assert_eq!(a.basic_method_sufficient, Some(false));
    assert_ne!(a.governing_method, GoverningMethod::Basic);
    assert!(a.comfort.note.contains("6.2.1"), "{}", a.comfort.note);
}

#[test]
fn every_channel_has_its_third_octave_spectrum_weighted_for_accelerations() {
    let r = run_one(doc(json!({})));
    let (a, f) = (
        r.channels["a_cab"].third_octave.as_ref().unwrap(),
        r.channels["F_tyre_1"].third_octave.as_ref().unwrap(),
    );
    // 256 Hz: every band, 0.5 … 80 Hz (upper edge 89.1 Hz ≤ the Nyquist 128 Hz)
    assert_eq!(a.nominal_hz.first(), Some(&0.5));
    assert_eq!(a.nominal_hz.last(), Some(&80.0));
    assert!(a.weighted_power.is_some() && f.weighted_power.is_none());
    let sum: f64 = a.power.iter().sum();
    assert!((sum - a.total_power).abs() <= 1e-12 * sum);
    // the bands hold no more than the record's variance
    assert!(a.total_power <= r.channels["a_cab"].rms.powi(2));
}

#[test]
fn the_spectral_third_octave_holds_the_psd_and_the_tones_in_its_range() {
    let r = run_one(doc(json!({"method": "spectral", "duration_s": 20,
        "engine": {"on": true}, "psd": {"max_frequency_hz": 128}})));
    let c = &r.channels["a_cab"];
    let bands = c.third_octave.as_ref().unwrap();
    let (lo, hi) = (bands.lower_hz[0], *bands.upper_hz.last().unwrap());
    let df = c.psd.frequency_hz[1] - c.psd.frequency_hz[0];
    // the reported PSD runs to Nyquist here, past the last band
    let mut want: f64 = c
        .psd
        .frequency_hz
        .iter()
        .zip(&c.psd.density)
        .filter(|(&f, _)| f >= lo && f < hi)
        .map(|(_, d)| d * df)
        .sum();
    for t in c.tones.as_ref().unwrap() {
        if t.frequency_hz >= lo && t.frequency_hz < hi {
            want += t.power;
        }
    }
    assert!((bands.total_power - want).abs() <= 1e-12 * want);
}

fn block_doc(extra: Value) -> Value {
    let mut d = json!({"kind": "block_test", "duration_s": 6, "sample_rate_hz": 2560,
        "speed_kmh": 10, "grade": "none", "blocks": [{"height": 0.03, "position": 2.0}], "outputs": ["a_cab"]});
    merge_patch(&mut d, &extra);
    d
}

#[test]
fn a_block_test_returns_its_history_by_default_through_the_anti_aliasing_filter() {
    let r = run_one(block_doc(json!({})));
    let ts = r
        .time_series
        .as_ref()
        .expect("a block test's history by default");
    assert_eq!((ts.rate_hz, ts.decimation), (512.0, 5));
    let request = r.scenario.time_series.as_ref().unwrap();
    assert_eq!(request.filter, Some(SeriesFilter::Kaiser));
    let f = ts.filter.as_ref().unwrap();
    assert_eq!(f.kind, "kaiser_fir");
    assert_eq!((f.stopband_edge_hz, f.passband_edge_hz), (256.0, 204.8));
    assert!(f.attenuation_at_nyquist_db >= 80.0, "{f:?}");
    // the filtered series is the decimator's output of the full-rate history
    let full = run_one(block_doc(json!({"time_series": {"rate_hz": 2560}})));
    let all = &full
        .time_series
        .as_ref()
        .unwrap()
        .channels
        .as_ref()
        .unwrap()["a_cab"];
    assert!(
        full.time_series.as_ref().unwrap().filter.is_none(),
        "k = 1: no filter"
    );
    let want = agrivib_model::analysis::decimate::Decimator::new(5).apply(all);
    assert_eq!(ts.channels.as_ref().unwrap()["a_cab"], want);
    // and asked for, unfiltered: every fifth sample
    let raw = run_one(block_doc(
        json!({"time_series": {"rate_hz": 512, "filter": "none"}}),
    ));
    let every_fifth: Vec<f64> = all.iter().step_by(5).copied().collect();
    assert_eq!(
        raw.time_series.as_ref().unwrap().channels.as_ref().unwrap()["a_cab"],
        every_fifth
    );
    assert!(raw.time_series.as_ref().unwrap().filter.is_none());
}

#[test]
fn the_psd_range_defaults_to_the_highest_tone_or_the_ride_band() {
    let s = |extra: Value| Scenario::from_value(&doc(extra)).unwrap();
    assert_eq!(s(json!({})).psd.max_frequency_hz, Some(20.0));
    // the engine's 37.5 Hz × 1.25
    let e = s(json!({"sample_rate_hz": 512, "engine": {"on": true}}));
    assert_eq!(e.psd.max_frequency_hz, Some(46.875));
    // the motors' 120 Hz × 1.25, above the engine's
    let m = s(json!({"sample_rate_hz": 512, "engine": {"on": true}, "motors": {"on": true}}));
    assert_eq!(m.psd.max_frequency_hz, Some(150.0));
    // never past the Nyquist frequency
    let n = s(json!({"sample_rate_hz": 280, "motors": {"on": true}}));
    assert_eq!(n.psd.max_frequency_hz, Some(140.0));
    // given, it stays
    assert_eq!(
        s(json!({"psd": {"max_frequency_hz": 100}}))
            .psd
            .max_frequency_hz,
        Some(100.0)
    );
}

#[test]
fn warnings_name_the_block_passages_the_statistics_miss() {
    // 10 km/h: the front axle reaches the block 2 m ahead at 0.72 s; the middle (3.5 m
    // behind) at 1.98 s, the rear (5 m behind) at 2.52 s
    let r = run_one(block_doc(json!({"duration_s": 2.2, "settle_s": 1})));
    let axles = |r: &RunResult| -> Vec<String> {
        r.warnings
            .iter()
            .filter(|w| w.contains("axle reaches"))
            .cloned()
            .collect()
    };
    let w = axles(&r);
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].starts_with("the front axle reaches block 1 at 0.72 s, inside the settle time of 1 s"),
        "{w:?}"
    );
    assert!(
        w[1].starts_with("the rear axle reaches block 1 at 2.52 s, after the run ends at 2.2 s"),
        "{w:?}"
    );
    // lift-off's own warning is in the list too (a 3 cm block lifts the wheels)
    let lift = r.lift_off.as_ref().unwrap().warning.clone().unwrap();
    assert_eq!(r.warnings.last(), Some(&lift));
    // the whole passage inside the analysed run: nothing to say about the blocks
    assert!(axles(&run_one(block_doc(json!({})))).is_empty());
    // a random road has no block warnings
    assert!(axles(&run_one(doc(json!({})))).is_empty());
}
