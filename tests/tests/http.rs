//! The server end to end over real HTTP: every endpoint, every client mistake as problem+json,
//! cancellation, the full queue, idempotency, the time limit, batches, the token, results equal
//! to `agrivib run`, many clients at once, and random bodies that never give a 5xx.

mod server_support;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};
use server_support::{short_random_road, without_timings, Server, TempDir, RANDOM_ROAD};
use std::time::{Duration, Instant};

/// A job that takes seconds (the paper's 60 s at 2560 Hz, repeated): long enough to be caught
/// running.
/// A job that outlasts a 1 s time limit with room to spare (a 600 s job now runs in under
/// a second on a quiet machine).
fn long_job() -> Value {
    json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 1600, "time_series": null}})
}

const FINISH: Duration = Duration::from_secs(120);

fn is_running(status: &Value) -> bool {
    status["status"] == "running"
}

#[test]
fn every_endpoint_answers() {
    let dir = TempDir::new("endpoints");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();

    let health = client.get("/healthz");
    assert_eq!(health.status, 200);
    assert_eq!(health.json()["status"], "ok");

    let model = client.get("/v1/model").json();
    let parameters = model["parameters"].as_array().unwrap();
    assert!(parameters.len() > 20);
    for p in parameters {
        assert!(
            p["name"].is_string() && p["unit"].is_string() && p["default"].is_number(),
            "{p}"
        );
    }
    assert_eq!(
        model["natural_frequencies_hz"].as_array().unwrap().len(),
        11
    );
    assert!(!model["damped_modes"].as_array().unwrap().is_empty());
    // The static tyre loads: six, carrying the weight of the default vehicle (15.1 t).
    let loads: Vec<f64> = model["static_tyre_loads_n"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(loads.len(), 6);
    let total_mass = 11000.0 + 800.0 + 6.0 * 550.0;
    assert!((loads.iter().sum::<f64>() - 9.81 * total_mass).abs() < 1e-6 * 9.81 * total_mass);

    let scenarios = client.get("/v1/scenarios").json();
    let names: Vec<&str> = scenarios["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&RANDOM_ROAD), "{names:?}");
    for name in &names {
        let document = client.get(&format!("/v1/scenarios/{name}"));
        assert_eq!(document.status, 200);
        assert!(document.json().is_object());
    }

    // A job through its whole life.
    let submitted = client.post_json("/v1/jobs", &short_random_road(2.0));
    assert_eq!(submitted.status, 202);
    assert!(submitted.header("retry-after").is_some());
    let first = submitted.json();
    for key in [
        "jobID",
        "status",
        "type",
        "processID",
        "created",
        "updated",
        "progress",
        "links",
    ] {
        assert!(
            first.get(key).is_some(),
            "status document without {key}: {first}"
        );
    }
    let id = first["jobID"].as_str().unwrap().to_string();
    let done = client.wait_finished(&id, FINISH);
    assert_eq!(done["status"], "successful", "{done}");
    assert_eq!(done["progress"], 100);
    for key in ["started", "finished"] {
        assert!(done[key].as_str().unwrap().ends_with('Z'), "{done}");
    }
    assert!(done["links"]
        .as_array()
        .unwrap()
        .iter()
        .any(|l| l["href"] == format!("/v1/jobs/{id}/results")));
    let results = client.get(&format!("/v1/jobs/{id}/results"));
    assert_eq!(results.status, 200);
    assert_eq!(results.header("content-type"), Some("application/json"));
    let results = results.json();
    assert!(results["channels"]["a_cab"]["rms"].as_f64().unwrap() > 0.0);
    let plot = client.get(&format!("/v1/jobs/{id}/plots/a_cab.svg"));
    assert_eq!(plot.status, 200, "{}", plot.body);
    assert_eq!(plot.header("content-type"), Some("image/svg+xml"));
    assert!(plot.body.contains("<svg"));
    // The time series the preset asks for, as CSV: a header and one row per kept sample.
    let csv = client.get(&format!("/v1/jobs/{id}/timeseries.csv"));
    assert_eq!(csv.status, 200, "{}", csv.body);
    assert_eq!(csv.header("content-type"), Some("text/csv"));
    let mut lines = csv.body.lines();
    assert!(lines.next().unwrap().starts_with("time_s,"));
    let samples = results["time_series"]["samples"].as_u64().unwrap();
    assert!(samples > 100, "{}", results["time_series"]);
    assert_eq!(lines.count() as u64, samples);

    // Listing, filtered and paged.
    let second = client.submit(&short_random_road(2.0));
    client.wait_finished(&second, FINISH);
    let list = client.get("/v1/jobs?status=successful&limit=1").json();
    assert_eq!(list["numberMatched"], 2);
    assert_eq!(list["numberReturned"], 1);
    assert_eq!(list["jobs"][0]["jobID"], id.as_str());
    let next = list["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["rel"] == "next")
        .unwrap();
    let page2 = client.get(next["href"].as_str().unwrap()).json();
    assert_eq!(page2["jobs"][0]["jobID"], second.as_str());
    assert_eq!(
        client.get("/v1/jobs?status=failed,dismissed").json()["numberMatched"],
        0
    );

    // Every path of the OpenAPI document exists (a batch's paths take a batch's id).
    let batch = client
        .post_json(
            "/v1/batches",
            &json!({"base": short_random_road(2.0), "sweep": {"field": "seed", "values": [1]}}),
        )
        .json();
    let batch_id = batch["batchID"].as_str().unwrap().to_string();
    client.wait_finished(batch["jobs"][0]["jobID"].as_str().unwrap(), FINISH);
    let openapi = client.get("/v1/openapi.json").json();
    assert_eq!(openapi["openapi"], "3.1.0");
    for (path, operations) in openapi["paths"].as_object().unwrap() {
        let file = if path.starts_with("/v1/schemas/") {
            "scenario.json"
        } else {
            "a_cab.svg"
        };
        let id = if path.starts_with("/v1/batches/") {
            &batch_id
        } else {
            &id
        };
        // the transfer functions take their required input and output in the query
        let query = if path == "/v1/model/frf" {
            "?input=road_both&output=a_cab"
        } else {
            ""
        };
        let concrete = path
            .replace("{id}", id)
            .replace("{name}", RANDOM_ROAD)
            .replace("{file}", file)
            + query;
        for method in operations.as_object().unwrap().keys() {
            if method == "get" {
                let answer = client.get(&concrete);
                assert_eq!(answer.status, 200, "GET {concrete}: {}", answer.body);
            }
        }
    }

    // DELETE of a finished job removes it and its results.
    let deleted = client.delete(&format!("/v1/jobs/{id}"));
    assert_eq!(deleted.status, 200);
    assert_eq!(deleted.json()["status"], "dismissed");
    client.get(&format!("/v1/jobs/{id}")).problem(404);
    client.get(&format!("/v1/jobs/{id}/results")).problem(404);
}

/// Asserts a problem with `status` whose `field` contains `field` (when given).
fn expect_problem(answer: server_support::Answer, status: u16, field: Option<&str>) -> Value {
    let problem = answer.problem(status);
    if let Some(field) = field {
        let named = problem["field"]
            .as_str()
            .unwrap_or_else(|| panic!("no field: {problem}"));
        assert!(
            named.contains(field),
            "field {named:?} is not {field:?}: {problem}"
        );
        assert!(problem.get("value").is_some(), "{problem}");
    }
    problem
}

#[test]
fn every_client_mistake_is_a_4xx_problem_naming_the_field() {
    let dir = TempDir::new("mistakes");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    let json_type = [("content-type", "application/json")];
    let post = |body: &str| client.send("POST", "/v1/jobs", &json_type, body.as_bytes());
    let overrides = |o: Value| json!({"preset": RANDOM_ROAD, "overrides": o});

    let p = expect_problem(post("{\"preset\": "), 400, Some("body"));
    assert!(p["detail"].as_str().unwrap().contains("JSON"));
    assert_eq!(p["instance"], "/v1/jobs");
    expect_problem(post(""), 400, Some("body"));
    expect_problem(
        client.send("POST", "/v1/jobs", &[("content-type", "text/plain")], b"{}"),
        415,
        Some("Content-Type"),
    );
    expect_problem(
        client.send("POST", "/v1/jobs", &[], b"{}"),
        415,
        Some("Content-Type"),
    );
    expect_problem(post("[1, 2]"), 422, None);
    let p = expect_problem(
        client.post_json("/v1/jobs", &json!({"preset": RANDOM_ROAD, "bogus": 1})),
        422,
        Some("bogus"),
    );
    assert_eq!(p["value"], 1);
    expect_problem(
        client.post_json("/v1/jobs", &json!({"kind": "random_road", "speedd": 3})),
        422,
        Some("speedd"),
    );
    let p = expect_problem(
        client.post_json("/v1/jobs", &overrides(json!({"speed_kmh": 0}))),
        422,
        Some("speed_kmh"),
    );
    assert_eq!(p["value"].as_f64(), Some(0.0));
    expect_problem(
        client.post_json("/v1/jobs", &overrides(json!({"speed_kmh": -5}))),
        422,
        Some("speed_kmh"),
    );
    expect_problem(
        client.post_json("/v1/jobs", &overrides(json!({"duration_s": 1e9}))),
        422,
        Some("duration_s"),
    );
    expect_problem(
        client.post_json(
            "/v1/jobs",
            &overrides(json!({"duration_s": 3600, "sample_rate_hz": 10240})),
        ),
        422,
        None,
    );
    let p = expect_problem(
        client.post_json("/v1/jobs", &overrides(json!({"grade": "Z"}))),
        422,
        Some("grade"),
    );
    assert_eq!(p["value"], "Z");
    let p = expect_problem(
        client.post_json("/v1/jobs", &json!({"preset": "no-such-preset"})),
        422,
        Some("preset"),
    );
    assert_eq!(p["value"], "no-such-preset");
    expect_problem(
        client.post_json("/v1/jobs", &json!({"preset": 7})),
        422,
        Some("preset"),
    );
    let big = format!("{{\"description\": \"{}\"}}", "x".repeat(1_200_000));
    expect_problem(post(&big), 413, Some("body"));
    expect_problem(
        client.send(
            "POST",
            "/v1/jobs",
            &[
                ("content-type", "application/json"),
                ("idempotency-key", &"k".repeat(300)),
            ],
            b"{}",
        ),
        400,
        Some("Idempotency-Key"),
    );

    // Batches.
    let batch = |body: Value| client.post_json("/v1/batches", &body);
    expect_problem(batch(json!({"scenarios": []})), 422, Some("scenarios"));
    expect_problem(
        batch(json!({"scenarios": [{"preset": RANDOM_ROAD}, {"preset": "nope"}]})),
        422,
        Some("scenarios[1]"),
    );
    expect_problem(
        batch(
            json!({"base": {"preset": RANDOM_ROAD}, "sweep": {"field": "seed", "values": [1, -1]}}),
        ),
        422,
        Some("sweep.values[1]"),
    );
    let many: Vec<Value> = (0..150).map(|seed| json!(seed)).collect();
    expect_problem(
        batch(json!({"base": {"preset": RANDOM_ROAD}, "sweep": {"field": "seed", "values": many}})),
        422,
        Some("sweep.values"),
    );

    // Unknown things.
    let p = expect_problem(client.get("/v1/jobs/not-a-job"), 404, Some("jobID"));
    assert_eq!(
        p["type"],
        "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/no-such-job"
    );
    expect_problem(client.get("/v1/jobs/not-a-job/results"), 404, Some("jobID"));
    expect_problem(
        client.get("/v1/jobs/not-a-job/plots/a_cab.svg"),
        404,
        Some("jobID"),
    );
    expect_problem(client.delete("/v1/jobs/not-a-job"), 404, Some("jobID"));
    expect_problem(client.get("/v1/scenarios/nope"), 404, Some("name"));
    expect_problem(client.get("/v1/nothing-here"), 404, None);
    expect_problem(client.get("/v1/jobs/%FF"), 400, None);
    let wrong_method = client.send("PUT", "/v1/jobs", &json_type, b"{}");
    assert!(wrong_method.header("allow").is_some(), "{wrong_method:?}");
    expect_problem(wrong_method, 405, None);
    expect_problem(client.send("PATCH", "/healthz", &[], b""), 405, None);

    // Bad queries.
    expect_problem(client.get("/v1/jobs?status=bogus"), 400, Some("status"));
    expect_problem(client.get("/v1/jobs?limit=0"), 400, Some("limit"));
    expect_problem(client.get("/v1/jobs?limit=many"), 400, Some("limit"));
    expect_problem(client.get("/v1/jobs?offset=-1"), 400, Some("offset"));
    expect_problem(client.get("/v1/jobs?colour=red"), 400, Some("colour"));

    // Results and plots of a job that has none yet, or not that channel.
    let id = client.submit(&short_random_road(2.0));
    let early = client.get(&format!("/v1/jobs/{id}/results"));
    if early.status == 404 {
        let p = early.problem(404);
        assert_eq!(
            p["type"],
            "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/result-not-ready"
        );
        assert!(early.header("retry-after").is_some());
    }
    client.wait_finished(&id, FINISH);
    expect_problem(
        client.get(&format!("/v1/jobs/{id}/plots/a_cab.png")),
        404,
        Some("channel"),
    );
    expect_problem(
        client.get(&format!("/v1/jobs/{id}/plots/no_such_channel.svg")),
        404,
        Some("channel"),
    );

    // Nothing above was stored but the one good job.
    assert_eq!(client.get("/v1/jobs").json()["numberMatched"], 1);
    assert!(!server.log().contains("panicked"), "{}", server.log());
}

#[test]
fn a_queued_or_running_job_is_cancelled_by_delete() {
    let dir = TempDir::new("cancel");
    let server = Server::start(&dir.0, &["--workers", "1"]);
    let client = server.client();
    let running = client.submit(&long_job());
    let queued = client.submit(&long_job());
    client.wait_until(&running, FINISH, is_running);
    assert_eq!(client.status(&queued)["status"], "accepted");

    let answer = client.delete(&format!("/v1/jobs/{queued}"));
    assert_eq!(answer.status, 200, "{}", answer.body);
    assert_eq!(answer.json()["status"], "dismissed");
    let answer = client.delete(&format!("/v1/jobs/{running}"));
    assert_eq!(answer.status, 200);
    assert_eq!(answer.json()["status"], "dismissed");

    // The worker is free again: a new job runs to the end at once.
    let next = client.submit(&short_random_road(2.0));
    assert_eq!(client.wait_finished(&next, FINISH)["status"], "successful");
    for id in [&running, &queued] {
        let status = client.status(id);
        assert_eq!(status["status"], "dismissed", "{status}");
        let p = client.get(&format!("/v1/jobs/{id}/results")).problem(404);
        assert!(p["detail"].as_str().unwrap().contains("dismissed"), "{p}");
    }
    assert!(
        client.status(&queued).get("started").is_none(),
        "the queued job never ran"
    );
}

#[test]
fn a_full_queue_answers_503_with_retry_after_and_stores_nothing() {
    let dir = TempDir::new("full");
    let server = Server::start(&dir.0, &["--workers", "1", "--queue-capacity", "2"]);
    let client = server.client();
    let first = client.submit(&long_job());
    client.wait_until(&first, FINISH, is_running);
    let waiting = [client.submit(&long_job()), client.submit(&long_job())];
    let full = client.post_json("/v1/jobs", &long_job());
    let p = full.problem(503);
    assert!(p["type"].as_str().unwrap().ends_with("queue-full"));
    let retry: u64 = full
        .header("retry-after")
        .expect("Retry-After")
        .parse()
        .unwrap();
    assert!((1..=60).contains(&retry));
    // A batch that does not fit is refused whole.
    let batch = client.post_json(
        "/v1/batches",
        &json!({"scenarios": [long_job(), long_job()]}),
    );
    batch.problem(503);
    assert_eq!(client.get("/v1/jobs").json()["numberMatched"], 3);
    assert_eq!(client.get("/healthz").json()["queue"]["waiting"], 2);

    // Room again after a cancel.
    client.delete(&format!("/v1/jobs/{}", waiting[0]));
    let again = client.post_json("/v1/jobs", &long_job());
    assert_eq!(again.status, 202, "{}", again.body);
}

#[test]
fn an_idempotency_key_gives_the_same_job_for_the_same_body() {
    let dir = TempDir::new("idempotency");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    let body = short_random_road(2.0);
    let send = |key: &str, text: &str| {
        client.send(
            "POST",
            "/v1/jobs",
            &[
                ("content-type", "application/json"),
                ("idempotency-key", key),
            ],
            text.as_bytes(),
        )
    };
    let first = send("key-1", &body.to_string());
    assert_eq!(first.status, 202);
    let id = first.json()["jobID"].clone();
    // The same document, keys reordered and spaced differently: the same job.
    let reordered = format!(
        "{{ \"overrides\": {{\"settle_s\": 0.5, \"duration_s\": 2.0}},\n \"preset\": \"{RANDOM_ROAD}\" }}"
    );
    let again = send("key-1", &reordered);
    assert_eq!(again.status, 202, "{}", again.body);
    assert_eq!(again.json()["jobID"], id);
    assert_eq!(again.header("idempotent-replayed"), Some("true"));
    assert_eq!(again.header("location"), first.header("location"));
    // Another body under the same key: 422.
    let other = send("key-1", &short_random_road(3.0).to_string());
    expect_problem(other, 422, Some("Idempotency-Key"));
    // Another key: another job.
    let fresh = send("key-2", &body.to_string());
    assert_ne!(fresh.json()["jobID"], id);
    assert_eq!(client.get("/v1/jobs").json()["numberMatched"], 2);

    // Batches too.
    let batch =
        json!({"base": short_random_road(2.0), "sweep": {"field": "seed", "values": [1, 2]}});
    let send_batch = || {
        client.send(
            "POST",
            "/v1/batches",
            &[
                ("content-type", "application/json"),
                ("idempotency-key", "batch-key"),
            ],
            batch.to_string().as_bytes(),
        )
    };
    let b1 = send_batch().json();
    let b2 = send_batch().json();
    assert_eq!(b1["batchID"], b2["batchID"]);
    assert_eq!(b2["numberOfJobs"], 2);
    assert_eq!(client.get("/v1/jobs").json()["numberMatched"], 4);
}

#[test]
fn a_job_over_its_time_limit_fails_with_the_reason() {
    let dir = TempDir::new("timeout");
    let server = Server::start(&dir.0, &["--job-timeout-s", "1"]);
    let client = server.client();
    let id = client.submit(&long_job());
    let started = Instant::now();
    let status = client.wait_finished(&id, FINISH);
    assert_eq!(status["status"], "failed", "{status}");
    assert!(
        status["message"].as_str().unwrap().contains("time limit"),
        "{status}"
    );
    assert!(started.elapsed() < Duration::from_secs(30));
}

#[test]
fn a_batch_makes_one_job_per_scenario_or_value() {
    let dir = TempDir::new("batch");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    let sweep =
        json!({"base": short_random_road(2.0), "sweep": {"field": "seed", "values": [1, 2, 3]}});
    let answer = client.post_json("/v1/batches", &sweep);
    assert_eq!(answer.status, 202, "{}", answer.body);
    let batch = answer.json();
    let batch_id = batch["batchID"].as_str().unwrap();
    assert_eq!(
        answer.header("location"),
        Some(format!("/v1/jobs?batch={batch_id}").as_str())
    );
    assert_eq!(batch["numberOfJobs"], 3);
    let ids: Vec<String> = batch["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["jobID"].as_str().unwrap().into())
        .collect();
    let mut rms = Vec::new();
    for id in &ids {
        assert_eq!(client.wait_finished(id, FINISH)["status"], "successful");
        let result = client.get(&format!("/v1/jobs/{id}/results")).json();
        rms.push(result["channels"]["a_cab"]["rms"].as_f64().unwrap());
    }
    assert!(
        rms[0] != rms[1] && rms[1] != rms[2],
        "each seed is its own road: {rms:?}"
    );
    let listed = client.get(&format!("/v1/jobs?batch={batch_id}")).json();
    assert_eq!(listed["numberMatched"], 3);

    let list = json!({"scenarios": [short_random_road(2.0), {"preset": RANDOM_ROAD, "overrides": {"duration_s": 2, "settle_s": 0.5, "speed_kmh": 20}}]});
    let answer = client.post_json("/v1/batches", &list);
    assert_eq!(answer.status, 202, "{}", answer.body);
    assert_eq!(answer.json()["numberOfJobs"], 2);
}

#[test]
fn with_a_token_every_endpoint_but_healthz_needs_it() {
    let dir = TempDir::new("token");
    for (args, env) in [
        (vec!["--token", "s3cret-token"], vec![]),
        (vec![], vec![("AGRIVIB_TOKEN", "s3cret-token")]),
    ] {
        let server = Server::start_with_env(&dir.0, &args, &env);
        let anonymous = server.client();
        assert_eq!(anonymous.get("/healthz").status, 200);
        for path in [
            "/v1/model",
            "/v1/jobs",
            "/v1/openapi.json",
            "/v1/nothing-here",
        ] {
            let answer = anonymous.get(path);
            assert!(answer
                .header("www-authenticate")
                .unwrap()
                .starts_with("Bearer"));
            answer.problem(401);
        }
        expect_problem(
            anonymous.post_json("/v1/jobs", &short_random_road(2.0)),
            401,
            Some("Authorization"),
        );
        server
            .client()
            .with_token("wrong")
            .get("/v1/model")
            .problem(401);
        let authorised = server.client().with_token("s3cret-token");
        assert_eq!(authorised.get("/v1/model").status, 200);
        let id = authorised.submit(&short_random_road(2.0));
        assert_eq!(
            authorised.wait_finished(&id, FINISH)["status"],
            "successful"
        );
    }
}

#[test]
fn results_equal_agrivib_run_of_the_same_scenario() {
    let dir = TempDir::new("same-as-cli");
    let server = Server::start(&dir.0, &[]);
    let client = server.client();
    let scenario = short_random_road(3.0);
    let file = dir.0.join("scenario.json");
    std::fs::write(&file, scenario.to_string()).unwrap();
    let output = std::process::Command::new(server_support::binary())
        .arg("run")
        .arg(&file)
        .output()
        .expect("run agrivib run");
    assert!(
        output.status.success(),
        "agrivib run: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let from_cli: Value = serde_json::from_slice(&output.stdout).expect("agrivib run prints JSON");

    let id = client.submit(&scenario);
    assert_eq!(client.wait_finished(&id, FINISH)["status"], "successful");
    let from_server = client.get(&format!("/v1/jobs/{id}/results")).json();
    assert_eq!(without_timings(from_server), without_timings(from_cli));
}

#[test]
fn many_clients_at_once() {
    let dir = TempDir::new("concurrency");
    let server = Server::start(&dir.0, &[]);
    const CLIENTS: usize = 12;
    const JOBS_EACH: usize = 3;
    let ids: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..CLIENTS)
            .map(|c| {
                let client = server.client();
                scope.spawn(move || {
                    let mut mine = Vec::new();
                    for j in 0..JOBS_EACH {
                        let body = json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 1.5, "settle_s": 0.5, "seed": c * 10 + j}});
                        mine.push(client.submit(&body));
                        assert_eq!(client.get("/v1/model").status, 200);
                        assert_eq!(client.get("/v1/jobs?limit=5").status, 200);
                    }
                    for id in &mine {
                        assert_eq!(client.wait_finished(id, FINISH)["status"], "successful");
                        assert_eq!(client.get(&format!("/v1/jobs/{id}/results")).status, 200);
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), CLIENTS * JOBS_EACH);
    let list = server
        .client()
        .get("/v1/jobs?status=successful&limit=1000")
        .json();
    assert_eq!(list["numberMatched"], CLIENTS * JOBS_EACH);
}

/// A random JSON value, at most `depth` levels deep, with scenario-like keys now and then.
fn random_value(rng: &mut StdRng, depth: u32) -> Value {
    const KEYS: [&str; 14] = [
        "preset",
        "overrides",
        "kind",
        "speed_kmh",
        "grade",
        "seed",
        "duration_s",
        "sample_rate_hz",
        "settle_s",
        "parameters",
        "outputs",
        "scenarios",
        "base",
        "sweep",
    ];
    match rng.random_range(0..if depth == 0 { 5 } else { 7 }) {
        0 => Value::Null,
        1 => json!(rng.random_bool(0.5)),
        2 => {
            let choices = [
                0.0,
                -1.0,
                1e308,
                -1e-308,
                2560.0,
                3601.0,
                1e9,
                0.5,
                2147483648.0,
            ];
            json!(if rng.random_bool(0.5) {
                choices[rng.random_range(0..choices.len())]
            } else {
                rng.random_range(-1e6..1e6)
            })
        }
        3 => json!(rng.random_range(i64::MIN..i64::MAX)),
        4 => {
            let strings = [
                "",
                "A",
                "H",
                "Z",
                "random_road",
                "block_test",
                "compare",
                "spectral",
                RANDOM_ROAD,
                "a_cab",
                "\u{0}",
                "é",
            ];
            json!(strings[rng.random_range(0..strings.len())])
        }
        5 => Value::Array(
            (0..rng.random_range(0..4))
                .map(|_| random_value(rng, depth - 1))
                .collect(),
        ),
        _ => {
            let mut object = serde_json::Map::new();
            for _ in 0..rng.random_range(0..5) {
                let key = if rng.random_bool(0.8) {
                    KEYS[rng.random_range(0..KEYS.len())].to_string()
                } else {
                    format!("k{}", rng.random_range(0..100))
                };
                object.insert(key, random_value(rng, depth - 1));
            }
            Value::Object(object)
        }
    }
}

/// A preset document with one field replaced by a random value (mostly invalid, sometimes not).
fn mutated_preset(rng: &mut StdRng, preset: &Value) -> Value {
    let mut document = preset.clone();
    if let Some(object) = document.as_object_mut() {
        let keys: Vec<String> = object.keys().cloned().collect();
        let key = &keys[rng.random_range(0..keys.len())];
        object.insert(key.clone(), random_value(rng, 2));
        // Keep the runs that do get accepted short.
        object.insert("duration_s".into(), json!(rng.random_range(-1.0..3.0)));
    }
    document
}

#[test]
fn random_request_bodies_never_give_a_5xx() {
    const REQUESTS: usize = 300;
    const TIME_LIMIT: Duration = Duration::from_secs(120);
    let dir = TempDir::new("property");
    // Accepted jobs are cut off after a second; the queue never fills.
    let server = Server::start(
        &dir.0,
        &[
            "--workers",
            "1",
            "--job-timeout-s",
            "1",
            "--queue-capacity",
            "100000",
        ],
    );
    let client = server.client();
    let preset = client.get(&format!("/v1/scenarios/{RANDOM_ROAD}")).json();
    let mut rng = StdRng::seed_from_u64(0x5eed_0004);
    let started = Instant::now();
    let mut statuses = std::collections::BTreeMap::new();
    for i in 0..REQUESTS {
        assert!(
            started.elapsed() < TIME_LIMIT,
            "took too long at request {i}"
        );
        let path = ["/v1/jobs", "/v1/batches"][rng.random_range(0..2)];
        let body: Vec<u8> = match rng.random_range(0..5) {
            0 => random_value(&mut rng, 4).to_string().into_bytes(),
            4 => {
                // Mostly valid: a short run with one field set at random.
                let mut overrides =
                    json!({"duration_s": rng.random_range(0.1..3.0), "settle_s": 0});
                let field = [
                    "speed_kmh",
                    "grade",
                    "seed",
                    "sample_rate_hz",
                    "outputs",
                    "engine",
                    "kind",
                    "method",
                ][rng.random_range(0..8)];
                overrides[field] = random_value(&mut rng, 1);
                let job = json!({"preset": RANDOM_ROAD, "overrides": overrides});
                if path == "/v1/batches" {
                    json!({"scenarios": [job]})
                } else {
                    job
                }
                .to_string()
                .into_bytes()
            }
            1 => mutated_preset(&mut rng, &preset).to_string().into_bytes(),
            2 => {
                let mut text = mutated_preset(&mut rng, &preset).to_string().into_bytes();
                let cut = rng.random_range(0..text.len());
                text.truncate(cut);
                text
            }
            _ => (0..rng.random_range(0..64))
                .map(|_| rng.random::<u8>())
                .collect(),
        };
        let content_type = [
            "application/json",
            "application/json; charset=utf-8",
            "text/plain",
            "application/problem+json",
        ][rng.random_range(0..4)];
        let answer = client.send("POST", path, &[("content-type", content_type)], &body);
        assert!(
            answer.status < 500,
            "request {i}: POST {path} {:?} → {} {}",
            String::from_utf8_lossy(&body),
            answer.status,
            answer.body
        );
        if answer.status >= 400 {
            answer.problem(answer.status);
        }
        *statuses.entry(answer.status).or_insert(0) += 1;
    }
    eprintln!("random bodies: statuses {statuses:?}");
    assert!(
        statuses.keys().any(|s| *s >= 400),
        "no request was refused: {statuses:?}"
    );
}
