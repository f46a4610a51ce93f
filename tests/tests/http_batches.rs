//! Batches over HTTP: a sweep over two fields and a pair of named variants run as jobs whose
//! status documents name their swept values; the batch's summary (JSON and CSV) gives each
//! job's values, status and key metrics equal to its own results; the plot draws a line per
//! variant; a sweep over the cap is a 422 naming the count and the cap; the summary survives
//! a restart of the server.

mod server_support;

use serde_json::{json, Value};
use server_support::{Server, TempDir};
use std::time::Duration;

const FINISH: Duration = Duration::from_secs(180);

/// A short random road: about 20 ms of CPU a job.
fn base() -> Value {
    json!({"kind": "random_road", "duration_s": 4, "settle_s": 1, "sample_rate_hz": 256,
           "outputs": ["a_cab", "F_tyre_1"]})
}

fn wait_all(client: &server_support::Client, accepted: &Value) -> Vec<String> {
    let ids: Vec<String> = accepted["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["jobID"].as_str().unwrap().to_string())
        .collect();
    for id in &ids {
        assert_eq!(
            client.wait_finished(id, FINISH)["status"],
            "successful",
            "{id}"
        );
    }
    ids
}

#[test]
fn a_two_field_sweep_is_summarised_per_job_as_json_and_csv_and_survives_a_restart() {
    let dir = TempDir::new("batch-summary");
    let mut server = Server::start(&dir.0, &[]);
    let client = server.client();
    let submitted = client.post_json(
        "/v1/batches",
        &json!({"base": base(), "sweep": [
            {"field": "speed_kmh", "values": [10, 20]},
            {"field": "seed", "values": [1, 2, 3]}]}),
    );
    assert_eq!(submitted.status, 202, "{}", submitted.body);
    let accepted = submitted.json();
    assert_eq!(accepted["numberOfJobs"], 6);
    let batch = accepted["batchID"].as_str().unwrap().to_string();
    assert_eq!(
        accepted["jobs"][4]["swept"],
        json!({"speed_kmh": 20, "seed": 2})
    );
    let ids = wait_all(&client, &accepted);
    // Each job's status document names its swept values and links its batch's summary.
    let status = client.status(&ids[4]);
    assert_eq!(status["swept"], json!({"speed_kmh": 20, "seed": 2}));
    assert!(status["links"]
        .as_array()
        .unwrap()
        .iter()
        .any(|l| l["href"] == format!("/v1/batches/{batch}")));
    let listed = client.get(&format!("/v1/jobs?batch={batch}")).json();
    assert_eq!(
        listed["jobs"][5]["swept"],
        json!({"speed_kmh": 20, "seed": 3})
    );

    let summary = client.get(&format!("/v1/batches/{batch}"));
    assert_eq!(summary.status, 200, "{}", summary.body);
    let summary = summary.json();
    assert_eq!(summary["finished"], true);
    assert_eq!(summary["counts"]["successful"], 6);
    assert_eq!(summary["swept_fields"], json!(["seed", "speed_kmh"]));
    assert_eq!(summary["channels"], json!(["F_tyre_1", "a_cab"]));
    for (i, id) in ids.iter().enumerate() {
        let row = &summary["jobs"][i];
        assert_eq!(row["jobID"], id.as_str());
        assert_eq!(row["index"], i);
        assert_eq!(row["status"], "successful");
        let result = client.get(&format!("/v1/jobs/{id}/results")).json();
        assert_eq!(row["swept"], result["scenario"]["swept"]);
        let (ours, theirs) = (&row["channels"]["a_cab"], &result["channels"]["a_cab"]);
        assert_eq!(ours["rms"], theirs["rms"]);
        assert_eq!(ours["weighted_rms"], theirs["weighted_rms"]);
        assert_eq!(ours["vdv"], theirs["vdv"]);
        assert_eq!(ours["a8"], theirs["iso2631"]["health"]["a8"]);
        assert_eq!(ours["verdict"], theirs["iso2631"]["health"]["verdict"]);
        assert_eq!(
            ours["governing_method"],
            theirs["iso2631"]["governing_method"]
        );
        assert_eq!(
            row["channels"]["F_tyre_1"]["rms"],
            result["channels"]["F_tyre_1"]["rms"]
        );
        assert_eq!(row["channels"]["F_tyre_1"]["weighted_rms"], Value::Null);
    }
    // A faster run shakes the cab more (same seed).
    let a_w = |i: usize| {
        summary["jobs"][i]["channels"]["a_cab"]["weighted_rms"]
            .as_f64()
            .unwrap()
    };
    assert!(a_w(3) > a_w(0), "{} vs {}", a_w(3), a_w(0));

    let csv = client.get(&format!("/v1/batches/{batch}/summary.csv"));
    assert_eq!(csv.status, 200);
    assert_eq!(csv.header("content-type"), Some("text/csv"));
    let lines: Vec<&str> = csv.body.lines().collect();
    assert_eq!(lines.len(), 7);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..5],
        ["index", "jobID", "status", "seed", "speed_kmh"]
    );
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}: {header:?}"))
    };
    let row4: Vec<&str> = lines[5].split(',').collect();
    assert_eq!(row4[col("jobID")], ids[4]);
    assert_eq!((row4[col("seed")], row4[col("speed_kmh")]), ("2", "20"));
    assert_eq!(
        row4[col("a_cab.a_w [m/s2]")].parse::<f64>().unwrap(),
        a_w(4)
    );
    assert_eq!(
        row4[col("a_cab.verdict")],
        summary["jobs"][4]["channels"]["a_cab"]["verdict"]
            .as_str()
            .unwrap()
    );

    // The plot: a_w of a_cab against the speed, a line per seed.
    let plot = client.get(&format!("/v1/batches/{batch}/plot.svg?x=speed_kmh"));
    assert_eq!(plot.status, 200, "{}", plot.body);
    assert_eq!(plot.header("content-type"), Some("image/svg+xml"));
    for seed in 1..=3 {
        assert!(
            plot.body
                .contains(&format!("seed = {seed}: weighted_rms [m/s²]")),
            "{}",
            plot.body
        );
    }
    let bad = client.get(&format!("/v1/batches/{batch}/plot.svg?metric=loudness"));
    assert_eq!(bad.problem(400)["field"], "metric");
    let bad = client.get(&format!("/v1/batches/{batch}/plot.svg?x=grade"));
    assert_eq!(bad.problem(400)["field"], "x");
    client.get("/v1/batches/nope").problem(404);

    // Nothing but the jobs is stored: the summary reads the same after a restart.
    assert!(server.terminate(Duration::from_secs(30)));
    let server = Server::start(&dir.0, &[]);
    let again = server.client().get(&format!("/v1/batches/{batch}")).json();
    assert_eq!(again, summary);
}

#[test]
fn named_variants_compare_side_by_side_and_a_sweep_over_the_cap_is_refused() {
    let dir = TempDir::new("batch-variants");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    let accepted = client
        .post_json(
            "/v1/batches",
            &json!({"base": base(),
                "variants": [
                    {"name": "soft", "overrides": {"parameters": {"K1": 2e5}}},
                    {"name": "stiff", "overrides": {"parameters": {"K1": 8e5}}}],
                "sweep": {"field": "speed_kmh", "values": [10, 30]}}),
        )
        .json();
    assert_eq!(accepted["numberOfJobs"], 4);
    let batch = accepted["batchID"].as_str().unwrap();
    wait_all(&client, &accepted);
    let summary = client.get(&format!("/v1/batches/{batch}")).json();
    assert_eq!(summary["swept_fields"], json!(["variant", "speed_kmh"]));
    let variants: Vec<&str> = summary["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["swept"]["variant"].as_str().unwrap())
        .collect();
    assert_eq!(variants, ["soft", "soft", "stiff", "stiff"]);
    // The two suspensions give different numbers for the same road and speed.
    let rms = |i: usize| {
        summary["jobs"][i]["channels"]["a_cab"]["rms"]
            .as_f64()
            .unwrap()
    };
    assert_ne!(rms(0), rms(2));
    let plot = client.get(&format!("/v1/batches/{batch}/plot.svg?metric=rms"));
    assert_eq!(plot.status, 200, "{}", plot.body);
    assert!(
        plot.body.contains("variant soft: rms [m/s²]"),
        "{}",
        plot.body
    );
    assert!(plot.body.contains("variant stiff: rms [m/s²]"));

    // 11 × 10 = 110 jobs: more than the cap of 100.
    let over = client.post_json(
        "/v1/batches",
        &json!({"base": base(), "sweep": [
            {"field": "seed", "values": (1..=11).collect::<Vec<u32>>()},
            {"field": "speed_kmh", "values": (1..=10).collect::<Vec<u32>>()}]}),
    );
    let problem = over.problem(422);
    assert_eq!(problem["field"], "sweep");
    let detail = problem["detail"].as_str().unwrap();
    assert!(
        detail.contains("makes 110 jobs (11 seed × 10 speed_kmh), more than the cap of 100"),
        "{detail}"
    );
    let bad = client.post_json(
        "/v1/batches",
        &json!({"base": base(), "sweep": [
            {"field": "speed_kmh", "values": [10]},
            {"field": "seed", "values": [1, -2]}]}),
    );
    assert_eq!(bad.problem(422)["field"], "sweep[1].values[1]");
}
