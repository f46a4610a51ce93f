//! The page at `/` in a real browser: Debian's headless Chromium driven through chromedriver
//! (W3C WebDriver, `web_support`) against the release binary on an ephemeral loopback port.
//!
//! One browser session runs every check in turn, on a server started with `--token` (so every
//! call the page makes must carry the token) and one worker (so a job can be held in the
//! queue): the token flow; a preset with an override run to its result, whose numbers must be
//! the results JSON's and whose plots must load; a bad speed shown at its field with nothing
//! submitted; a sweep of three speeds; cancelling a queued job; paging through 150 jobs. All
//! along, Chromium's network log records every request the browser makes (none may leave
//! 127.0.0.1) and its console log must hold no error but the HTTP errors the checks provoke
//! on purpose. A screenshot of the result page at 1280×800 goes to `target/web-result.png`.

mod server_support;
mod web_support;

use serde::Deserialize;
use serde_json::{json, Value};
use server_support::{Client, Server, TempDir, RANDOM_ROAD};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use web_support::{Driver, LogEntry, Session};

const TOKEN: &str = "web-s3cret";
/// A wait for something the page shows after a round trip or two.
const SHORT: Duration = Duration::from_secs(15);
/// A wait for jobs to run.
const RUN: Duration = Duration::from_secs(60);
/// The page's jobs per page (`PAGE_SIZE` in app.js).
const PAGE_SIZE: usize = 20;
const WIDTH: u32 = 1280;
const HEIGHT: u32 = 800;

struct Page<'a> {
    session: &'a Session,
    base: String,
    api: Client,
}

impl Page<'_> {
    fn goto(&self, hash: &str) {
        self.session.goto(&format!("{}/{hash}", self.base));
    }

    fn job_count(&self) -> u64 {
        let list = self.api.get("/v1/jobs?limit=1").json();
        list["numberMatched"].as_u64().unwrap()
    }
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"))
}

#[test]
fn the_page_in_a_real_browser() {
    let started = Instant::now();
    let dir = TempDir::new("web");
    let server = Server::start(
        &dir.0,
        &[
            "--token",
            TOKEN,
            "--workers",
            "1",
            "--queue-capacity",
            "256",
        ],
    );
    let driver = Driver::start();
    let session = driver.session(WIDTH, HEIGHT);
    let page = Page {
        session: &session,
        base: server.base.clone(),
        api: server.client().with_token(TOKEN),
    };

    token_flow(&page);
    preset_with_override_to_result(&page);
    bad_speed_is_shown_at_its_field(&page);
    sweep_of_three_speeds(&page);
    cancel_a_queued_job(&page);
    paginate_150_jobs(&page);

    requests_stay_on_loopback(&session, &server.base);
    no_console_errors(&session);
    eprintln!(
        "browser checks took {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// Without a token the page says so and asks for it; a wrong one shows the server's 401
/// detail; the right one loads the presets.
fn token_flow(page: &Page) {
    page.goto("#/new");
    let alert: String = page.session.wait_for(
        "the 401 message",
        SHORT,
        "const a = document.getElementById('alert'); return a.hidden ? null : a.textContent;",
    );
    assert!(
        alert.contains("this server needs `Authorization: Bearer <token>`"),
        "{alert}"
    );
    let focused: String = page
        .session
        .script("return document.activeElement.id;", &[]);
    assert_eq!(
        focused, "token",
        "the page puts the focus on the token field"
    );

    let token = page.session.find("#token", SHORT);
    page.session.type_into(&token, "wrong\n");
    let alert: String = page.session.wait_for(
        "the wrong token's 401 message",
        SHORT,
        "const a = document.getElementById('alert'); \
         return !a.hidden && a.textContent.includes('not the server') ? a.textContent : null;",
    );
    assert!(
        alert.contains("the bearer token is not the server's token"),
        "{alert}"
    );

    page.session.type_into(&token, &format!("{TOKEN}\n"));
    let presets: usize = page.session.wait_for(
        "the presets",
        SHORT,
        "const n = document.querySelectorAll('#preset option').length; return n > 1 ? n : null;",
    );
    let listed = page.api.get("/v1/scenarios").json()["scenarios"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(presets, listed + 1, "every preset and `a blank scenario`");
    let alert_hidden: bool = page
        .session
        .script("return document.getElementById('alert').hidden;", &[]);
    assert!(alert_hidden, "the 401 message is gone once the token works");
    let stored: Option<String> = page
        .session
        .script("return sessionStorage.getItem('agrivib.token');", &[]);
    assert_eq!(stored.as_deref(), Some(TOKEN));
    let url: String = page.session.script("return location.href;", &[]);
    assert!(!url.contains(TOKEN), "the token is never in a URL: {url}");
}

/// The channel table's numbers as shown: the exact value (`<data value>`) and the text.
#[derive(Debug, Deserialize)]
struct Shown {
    channel: String,
    metric: String,
    value: f64,
    text: String,
}

fn preset_with_override_to_result(page: &Page) {
    page.session.select("#preset", RANDOM_ROAD);
    page.session.wait_for::<bool>(
        "the preset in the form",
        SHORT,
        "return document.getElementById('f-duration_s').value === '120';",
    );
    let duration = page.session.find("#f-duration_s", SHORT);
    page.session.type_into(&duration, "20");
    let before = page.api.get("/v1/jobs?limit=1").json()["numberMatched"].clone();
    page.session.click(&page.session.find("#submit", SHORT));
    let id: String = page.session.wait_for(
        "the job's page",
        SHORT,
        "const m = location.hash.match(/^#\\/jobs\\/([0-9a-f-]{36})$/); return m ? m[1] : null;",
    );
    assert_eq!(
        page.job_count(),
        before.as_u64().unwrap() + 1,
        "one job submitted"
    );
    page.session.wait_for::<bool>(
        "the job to succeed on the page",
        RUN,
        "const s = document.getElementById('job-state'); \
         return !!s && s.textContent === 'successful' && !!document.getElementById('channel-table');",
    );
    let results = page.api.get(&format!("/v1/jobs/{id}/results")).json();
    assert_eq!(
        results["scenario"]["duration_s"], 20.0,
        "the override reached the job"
    );
    assert_eq!(results["scenario"]["speed_kmh"], 30.0, "the preset's speed");

    let shown: Vec<Shown> = page.session.script(
        "return [...document.querySelectorAll('#channel-table td[data-metric] data')].map((d) => ({ \
           channel: d.closest('tr').dataset.channel, metric: d.closest('td').dataset.metric, \
           value: Number(d.value), text: d.textContent }));",
        &[],
    );
    let channels = results["channels"].as_object().unwrap();
    assert_eq!(shown.len(), channels.len() * 6, "six metrics a channel");
    let rms_shown = shown.iter().filter(|s| s.metric == "rms").count();
    assert_eq!(rms_shown, channels.len(), "an RMS for every channel");
    for s in &shown {
        let exact = results["channels"][&s.channel][&s.metric].as_f64().unwrap();
        assert_eq!(
            s.value, exact,
            "{} {}: the page's value is the results JSON's",
            s.channel, s.metric
        );
        let text: f64 = s.text.parse().unwrap();
        assert!(
            (text - exact).abs() <= 5e-6 * exact.abs(),
            "{} {}: shown {} for {exact} (6 significant digits)",
            s.channel,
            s.metric,
            s.text
        );
    }

    // The ISO 2631-1 assessment of each acceleration channel: a_w, VDV and A(8) as in the
    // results JSON, the governing method and the verdict as named there.
    let assessed: Vec<Shown> = page.session.script(
        "return [...document.querySelectorAll('#assessment-table td[data-metric]')].map((d) => { \
           const v = d.querySelector('data'); \
           return { channel: d.closest('tr').dataset.channel, metric: d.dataset.metric, \
             value: v ? Number(v.value) : -1, text: d.textContent }; });",
        &[],
    );
    let accelerations: Vec<&String> = channels
        .iter()
        .filter(|(_, c)| c.get("iso2631").is_some())
        .map(|(name, _)| name)
        .collect();
    assert!(!accelerations.is_empty(), "the preset has an acceleration");
    assert_eq!(
        assessed.len(),
        accelerations.len() * 6,
        "six cells a channel"
    );
    for s in &assessed {
        let iso = &results["channels"][&s.channel]["iso2631"];
        let exact = match s.metric.as_str() {
            "a_w" => iso["weighted_rms"].as_f64(),
            "vdv" => iso["vdv"].as_f64(),
            "a8" => iso["health"]["a8"].as_f64(),
            "governing_method" => {
                assert_eq!(
                    s.text.replace(' ', "_"),
                    iso["governing_method"].as_str().unwrap()
                );
                continue;
            }
            "verdict" => {
                assert_eq!(
                    s.text.replace(' ', "_"),
                    iso["health"]["verdict"].as_str().unwrap()
                );
                continue;
            }
            "reaction" => {
                assert_eq!(s.text, iso["comfort"]["reaction"].as_str().unwrap());
                continue;
            }
            other => panic!("unexpected cell {other}"),
        };
        assert_eq!(
            Some(s.value),
            exact,
            "{} {}: the page's value is the results JSON's",
            s.channel,
            s.metric
        );
    }

    let plots: Vec<(String, u32)> = page.session.wait_for(
        "every plot image loaded",
        RUN,
        "const imgs = [...document.querySelectorAll('img[data-plot]')]; \
         return imgs.length && imgs.every((i) => i.complete && i.naturalWidth > 0) \
           ? imgs.map((i) => [i.dataset.plot, i.naturalWidth]) : null;",
    );
    let mut plotted: Vec<&str> = plots.iter().map(|(c, _)| c.as_str()).collect();
    plotted.sort_unstable();
    let mut expected: Vec<&str> = channels.keys().map(String::as_str).collect();
    expected.sort_unstable();
    assert_eq!(plotted, expected, "a plot for every channel");
    assert!(plots.iter().all(|(_, w)| *w > 0));

    // the result page at 1280×800, from the top
    page.session.script::<Value>("window.scrollTo(0, 0);", &[]);
    let shot = target_dir().join("web-result.png");
    page.session.screenshot(&shot);
    eprintln!("screenshot: {}", shot.display());
}

/// Speed −1: the server's message at the speed field, the focus on it, and no job made.
fn bad_speed_is_shown_at_its_field(page: &Page) {
    page.goto("#/new");
    let speed = page.session.find("#f-speed_kmh", SHORT);
    let before = page.job_count();
    page.session.type_into(&speed, "-1");
    page.session.click(&page.session.find("#submit", SHORT));
    let message: String = page.session.wait_for(
        "the message at the speed field",
        SHORT,
        "const e = document.querySelector('[data-field=\"speed_kmh\"] .field-error'); \
         return e ? e.textContent : null;",
    );
    let request = json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 20, "speed_kmh": -1}});
    let problem = page.api.post_json("/v1/jobs", &request).problem(422);
    assert_eq!(problem["field"], "speed_kmh");
    assert_eq!(
        message,
        problem["detail"].as_str().unwrap(),
        "the server's own message"
    );
    let state: (String, Option<String>) = page.session.script(
        "const s = document.getElementById('f-speed_kmh'); \
         return [document.activeElement.id, s.getAttribute('aria-invalid')];",
        &[],
    );
    assert_eq!(state, ("f-speed_kmh".to_string(), Some("true".to_string())));
    assert_eq!(page.job_count(), before, "nothing was submitted");
    // back to the preset's speed for what follows
    page.session.type_into(&speed, "30");
}

#[derive(Debug, Deserialize)]
struct SweepRow {
    speed: f64,
    status: String,
}

fn sweep_of_three_speeds(page: &Page) {
    page.session
        .click(&page.session.find("input[name=mode][value=sweep]", SHORT));
    page.session
        .type_into(&page.session.find("#sweep-field", SHORT), "speed_kmh");
    page.session
        .type_into(&page.session.find("#sweep-values", SHORT), "10, 20, 30");
    page.session.click(&page.session.find("#submit", SHORT));
    let batch: String = page.session.wait_for(
        "the batch's page",
        SHORT,
        "const m = location.hash.match(/^#\\/batches\\/([0-9a-f-]{36})$/); return m ? m[1] : null;",
    );
    let circles: usize = page.session.wait_for(
        "three successful rows and the metric plot",
        RUN,
        "const rows = [...document.querySelectorAll('#batch-table tbody tr')]; \
         const plot = document.getElementById('metric-plot'); \
         return rows.length === 3 && rows.every((r) => r.textContent.includes('successful')) && plot \
           ? plot.querySelectorAll('circle').length : null;",
    );
    assert_eq!(circles, 3, "one point a job");
    let headers: Vec<String> = page.session.script(
        "return [...document.querySelectorAll('#batch-table thead th')].map((t) => t.textContent);",
        &[],
    );
    assert_eq!(
        headers[1], "speed_kmh",
        "the swept field is the second column"
    );
    let rows: Vec<SweepRow> = page.session.script(
        "return [...document.querySelectorAll('#batch-table tbody tr')].map((r) => ({ \
           speed: Number(r.children[1].querySelector('data').value), status: r.children[2].textContent }));",
        &[],
    );
    let mut speeds: Vec<f64> = rows.iter().map(|r| r.speed).collect();
    speeds.sort_by(f64::total_cmp);
    assert_eq!(speeds, [10.0, 20.0, 30.0]);
    assert!(rows.iter().all(|r| r.status == "successful"), "{rows:?}");
    let listed = page.api.get(&format!("/v1/jobs?batch={batch}")).json();
    assert_eq!(listed["numberMatched"], 3);
    // back to one job for what follows
    page.goto("#/new");
    page.session
        .click(&page.session.find("input[name=mode][value=one]", SHORT));
}

/// With the one worker busy, a second job waits in the queue; its Cancel button dismisses it.
fn cancel_a_queued_job(page: &Page) {
    let blocker = page.api.submit(
        &json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 1200, "time_series": null}}),
    );
    page.api
        .wait_until(&blocker, SHORT, |s| s["status"] == "running");
    let queued = page
        .api
        .submit(&json!({"preset": RANDOM_ROAD, "overrides": {"duration_s": 20}}));
    assert_eq!(page.api.status(&queued)["status"], "accepted");
    page.goto("#/jobs?status=accepted");
    let button = page
        .session
        .find(&format!("tr[data-job=\"{queued}\"] button"), SHORT);
    let label: String = page.session.script(
        "return arguments[0].textContent;",
        &[Session::element_json(&button)],
    );
    assert_eq!(label, "Cancel");
    page.session.click(&button);
    page.api
        .wait_until(&queued, SHORT, |s| s["status"] == "dismissed");
    page.goto("#/jobs?status=running");
    let progress: String = page.session.wait_for(
        "the running job's progress on the page",
        SHORT,
        &format!(
            "const r = document.querySelector('tr[data-job=\"{blocker}\"] .pct'); \
             return r ? r.textContent : null;"
        ),
    );
    assert!(progress.ends_with('%'), "{progress}");
    assert_eq!(page.api.delete(&format!("/v1/jobs/{blocker}")).status, 200);
    page.api.wait_finished(&blocker, SHORT);
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
struct PageState {
    ids: Vec<String>,
    count: String,
    info: String,
    next_disabled: bool,
}

/// 150 more jobs; the pager walks every page, and the rows are the API's list in order.
fn paginate_150_jobs(page: &Page) {
    let cheap = json!({"kind": "random_road", "duration_s": 2, "sample_rate_hz": 64,
                       "settle_s": 0.5, "outputs": ["a_cab"]});
    for n in [100, 50] {
        let answer = page
            .api
            .post_json("/v1/batches", &json!({"scenarios": vec![cheap.clone(); n]}));
        assert_eq!(answer.status, 202, "{}", answer.body);
    }
    let all = page.api.get("/v1/jobs?limit=1000").json();
    let total = all["numberMatched"].as_u64().unwrap() as usize;
    assert!(total >= 150, "{total}");
    let expected: Vec<String> = all["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["jobID"].as_str().unwrap().to_string())
        .collect();
    let pages = total.div_ceil(PAGE_SIZE);

    page.goto("#/jobs");
    let mut seen = Vec::new();
    for n in 1..=pages {
        let state: PageState = page.session.wait_for(
            &format!("page {n} of the jobs"),
            SHORT,
            &format!(
                "const info = document.getElementById('page-info').textContent; \
                 if (info !== 'page {n} of {pages}') return null; \
                 return {{ ids: [...document.querySelectorAll('#jobs-table tbody tr[data-job]')].map((r) => r.dataset.job), \
                   count: document.getElementById('jobs-count').textContent, info, \
                   nextDisabled: document.getElementById('page-next').disabled }};"
            ),
        );
        let first = (n - 1) * PAGE_SIZE;
        let last = (first + PAGE_SIZE).min(total);
        assert_eq!(state.ids.len(), last - first, "page {n}: {state:?}");
        assert_eq!(
            state.count,
            format!("Jobs {}–{last} of {total}", first + 1),
            "page {n}"
        );
        assert_eq!(state.next_disabled, n == pages, "page {n}: {}", state.info);
        seen.extend(state.ids);
        if n < pages {
            // the keyboard: focus the button and press Enter
            let next = page.session.find("#page-next", SHORT);
            page.session.send_keys(&next, "\u{E007}");
        }
    }
    assert_eq!(seen, expected, "every job once, in the API's order");
}

#[derive(Debug, Deserialize)]
struct DevtoolsMessage {
    message: DevtoolsEvent,
}

#[derive(Debug, Deserialize)]
struct DevtoolsEvent {
    method: String,
    #[serde(default)]
    params: DevtoolsParams,
}

#[derive(Debug, Default, Deserialize)]
struct DevtoolsParams {
    #[serde(default)]
    request: Option<DevtoolsRequest>,
}

#[derive(Debug, Deserialize)]
struct DevtoolsRequest {
    url: String,
}

/// Every request the browser made (Chromium's network events) went to the server on
/// 127.0.0.1, or was a `blob:` of its own origin (the plots) or the page's empty `data:` icon.
fn requests_stay_on_loopback(session: &Session, base: &str) {
    let urls: Vec<String> = session
        .log("performance")
        .iter()
        .filter_map(|e| serde_json::from_str::<DevtoolsMessage>(&e.message).ok())
        .filter(|m| m.message.method == "Network.requestWillBeSent")
        .filter_map(|m| m.message.params.request.map(|r| r.url))
        .collect();
    assert!(
        urls.iter()
            .any(|u| u.starts_with(&format!("{base}/v1/jobs"))),
        "the network log holds the page's requests: {urls:?}"
    );
    assert!(base.starts_with("http://127.0.0.1:"), "{base}");
    let own = |u: &str| {
        u == format!("{base}/")
            || u.starts_with(&format!("{base}/"))
            || u.starts_with(&format!("blob:{base}/"))
            || u.starts_with("data:")
    };
    let foreign: Vec<&String> = urls.iter().filter(|u| !own(u)).collect();
    eprintln!("the browser made {} requests", urls.len());
    assert!(foreign.is_empty(), "requests off the server: {foreign:?}");
}

/// The console holds no error but the HTTP errors the checks provoked: the 401s of the token
/// flow and the 422 of the bad speed (Chromium logs every failed fetch).
fn no_console_errors(session: &Session) {
    let entries: Vec<LogEntry> = session.log("browser");
    let unexpected: Vec<&LogEntry> = entries
        .iter()
        .filter(|e| e.level == "SEVERE" || e.level == "WARNING")
        .filter(|e| {
            let provoked = e.source.as_deref() == Some("network")
                && (e.message.contains("status of 401") || e.message.contains("status of 422"));
            !provoked
        })
        .collect();
    eprintln!(
        "console: {} entries, {} of them the provoked HTTP errors",
        entries.len(),
        entries.len() - unexpected.len()
    );
    assert!(unexpected.is_empty(), "console errors: {unexpected:#?}");
}
