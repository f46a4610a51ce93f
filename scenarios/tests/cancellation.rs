//! A run's `progress` callback cancels it in every stage: a `false` returned during the
//! analysis (after the simulation's last call) ends the run with `RunError::Cancelled` at once,
//! without another call; the analysis asks often (between transforms, not once per channel);
//! and the spectral method asks between chunks of frequencies.

use agrivib_scenarios::{run, RunError, ScenarioRequest};
use serde_json::json;
use std::time::{Duration, Instant};

/// The simulation's share of the progress fraction: its calls go up to it, the analysis's are
/// above it.
const SIMULATE_SHARE: f64 = 0.9;

/// Well above the time `run` needs to return once told to stop (it returns straight from
/// the call), even in a debug build on a loaded machine.
const PROMPT: Duration = Duration::from_millis(100);

fn scenario(overrides: serde_json::Value) -> agrivib_scenarios::Scenario {
    ScenarioRequest::scenario_from(
        &json!({"preset": "paper-random-road-d-30kmh", "overrides": overrides}),
    )
    .unwrap()
}

#[test]
fn a_cancel_during_the_analysis_returns_cancelled_at_once() {
    let s = scenario(json!({"duration_s": 40, "time_series": null}));
    let (mut cancelled_at, mut calls_after) = (None, 0);
    let result = run(&s, &mut |f| {
        if cancelled_at.is_some() {
            calls_after += 1;
            return false;
        }
        if f > SIMULATE_SHARE {
            cancelled_at = Some(Instant::now());
            return false;
        }
        true
    });
    let returned = Instant::now();
    assert!(matches!(result, Err(RunError::Cancelled)), "{result:?}");
    let cancelled_at = cancelled_at.expect("the analysis called progress");
    assert_eq!(calls_after, 0, "progress called after it said stop");
    let took = returned - cancelled_at;
    assert!(took < PROMPT, "returned {took:?} after the cancel");
}

#[test]
fn the_analysis_asks_between_transforms_not_once_a_channel() {
    // 4 channels of 30 s analysed: Welch's 2 pairs × 3 segments of 32 768 points (a call every
    // 65 536 points, and one at the end), the Wk's 2 pairs × 2 transforms (a call after each)
    // and the 4 channels' statistics make 12 calls; a check once a channel would be 4.
    let s = scenario(json!({"duration_s": 40, "time_series": null}));
    let mut fractions = Vec::new();
    run(&s, &mut |f| {
        if f > SIMULATE_SHARE {
            fractions.push(f);
        }
        true
    })
    .unwrap();
    assert_eq!(fractions.len(), 12, "{fractions:?}");
    assert!(fractions.windows(2).all(|w| w[0] <= w[1]), "{fractions:?}");
    assert!((fractions.last().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn the_spectral_method_asks_between_chunks_and_can_be_cancelled() {
    // Segments of 100 s at 2560 Hz round down to 2^17 samples: 65 537 bins, computed in 65
    // chunks of 1024, each followed by a call.
    let s = scenario(
        json!({"method": "spectral", "time_series": null, "duration_s": 200,
        "psd": {"segment_s": 100}}),
    );
    let mut calls = 0;
    run(&s, &mut |_| {
        calls += 1;
        true
    })
    .unwrap();
    assert_eq!(calls, 65);
    let mut calls = 0;
    let result = run(&s, &mut |_| {
        calls += 1;
        calls < 3
    });
    assert!(matches!(result, Err(RunError::Cancelled)), "{result:?}");
    assert_eq!(calls, 3);
}
