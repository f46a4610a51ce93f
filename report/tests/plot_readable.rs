//! The plots a person reads: units as written (m/s², never m/s2) in every title, axis and
//! legend entry; a block test's time history marks each axle's passage over each block; a
//! compare draws road only dashed over coupled, so both show where they coincide.
//! `AGRIVIB_PLOT_DIR=DIR` also writes the SVGs there, to look at.

use agrivib_report::plot::channel_svg;
use agrivib_scenarios::{run, ScenarioRequest, ScenarioResult};
use serde_json::json;

fn result_of(request: serde_json::Value) -> ScenarioResult {
    let s = ScenarioRequest::scenario_from(&request).unwrap();
    run(&s, &mut |_| true).unwrap()
}

fn keep(name: &str, svg: &str) {
    if let Some(dir) = std::env::var_os("AGRIVIB_PLOT_DIR") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(std::path::Path::new(&dir).join(name), svg).unwrap();
    }
}

#[test]
fn a_block_test_marks_every_passage_and_writes_units_as_printed() {
    let result =
        result_of(json!({"preset": "paper-two-block-10kmh", "overrides": {"duration_s": 14}}));
    let passages = result.scenario().block_passages();
    assert_eq!(passages.len(), 6, "3 axles × 2 blocks: {passages:?}");
    let svg = channel_svg(&result, "a_cab").unwrap();
    keep("block_a_cab.svg", &svg);
    let shown: Vec<_> = passages.iter().filter(|p| p.time_s <= 14.0).collect();
    assert!(shown.len() >= 4, "{passages:?}");
    for p in shown {
        let label = format!("{} axle, block {}", p.axle, p.block);
        assert!(svg.contains(&format!(">{label}</text>")), "no mark {label}");
    }
    assert!(!svg.contains("m/s2"), "every unit written m/s²");
    assert!(svg.contains("a_cab [m/s²]") && svg.contains("(m/s²)²/Hz"));
}

#[test]
fn a_compare_draws_road_only_dashed_over_coupled() {
    let result = result_of(json!({"preset": "paper-coupled-vs-road-only",
        "overrides": {"duration_s": 16, "settle_s": 2, "time_series": {"rate_hz": 256}}}));
    let svg = channel_svg(&result, "a_cab").unwrap();
    keep("compare_a_cab.svg", &svg);
    let coupled = svg.matches(r##"stroke="#1f5fa8""##).count();
    let road_only_dashed = svg
        .split("<polyline")
        .filter(|p| p.contains(r##"stroke="#d2691e""##) && p.contains("stroke-dasharray"))
        .count();
    assert!(coupled > 0 && road_only_dashed >= 3, "{road_only_dashed}");
    assert!(!svg.contains("m/s2"));
}
