//! A small W3C WebDriver client over the tests' own blocking HTTP client (ureq), for Debian's
//! `chromedriver` driving headless Chromium: sessions, navigation, elements, typing and clicks
//! (real key and mouse events), scripts, screenshots and Chromium's logs (the browser console
//! and the network events, `goog:loggingPrefs`).
//!
//! No WebDriver crate: the dozen commands used here are plain JSON over HTTP, and ureq is
//! already a dependency of the suites. Every wait is bounded; the driver process is killed and
//! the session closed on drop.

#![allow(dead_code)]

use serde::Deserialize;
use serde_json::{json, Value};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long chromedriver may take to answer `/status`.
const DRIVER_START_TIMEOUT: Duration = Duration::from_secs(20);
/// One WebDriver command's time limit.
const COMMAND_TIMEOUT: Duration = Duration::from_secs(60);
/// Between two looks of a wait.
const POLL: Duration = Duration::from_millis(50);
/// The W3C key of an element reference.
const ELEMENT_KEY: &str = "element-6066-11e4-a52e-4f735466cecf";

/// A program on PATH (or at one of Debian's paths), or a message saying how to get it.
pub fn program(names: &[&str]) -> PathBuf {
    for name in names {
        for dir in std::env::var("PATH").unwrap_or_default().split(':') {
            let path = Path::new(dir).join(name);
            if path.is_file() {
                return path;
            }
        }
    }
    panic!(
        "none of {names:?} is installed: `cargo xtask test` installs Debian's chromium and \
         chromium-driver (apt-get install chromium chromium-driver)"
    );
}

/// A running chromedriver on a free loopback port.
pub struct Driver {
    child: Child,
    endpoint: Endpoint,
}

/// Where WebDriver commands go: the driver's root or one session's.
struct Endpoint {
    base: String,
    agent: ureq::Agent,
}

impl Endpoint {
    fn command<T: for<'de> Deserialize<'de>>(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
    ) -> T {
        self.try_command(method, path, body)
            .unwrap_or_else(|e| panic!("{method} {path}: {e}"))
    }

    fn try_command<T: for<'de> Deserialize<'de>>(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
    ) -> Result<T, String> {
        send(&self.agent, method, &format!("{}{path}", self.base), body)
    }
}

impl Driver {
    pub fn start() -> Driver {
        let driver = program(&["chromedriver"]);
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let child = Command::new(driver)
            .arg(format!("--port={port}"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(COMMAND_TIMEOUT))
            .build()
            .new_agent();
        let driver = Driver {
            child,
            endpoint: Endpoint {
                base: format!("http://127.0.0.1:{port}"),
                agent,
            },
        };
        let deadline = Instant::now() + DRIVER_START_TIMEOUT;
        loop {
            let status = driver
                .endpoint
                .try_command::<DriverStatus>("GET", "/status", None);
            if status.is_ok_and(|s| s.ready) {
                return driver;
            }
            assert!(Instant::now() < deadline, "chromedriver did not start");
            std::thread::sleep(POLL);
        }
    }

    /// A headless Chromium session (root needs `--no-sandbox`) with the console and network
    /// logs on.
    pub fn session(&self, width: u32, height: u32) -> Session {
        let chromium = program(&["chromium", "chromium-browser"]);
        let capabilities = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                "args": ["--headless=new", "--no-sandbox", "--disable-gpu",
                         "--disable-dev-shm-usage", "--no-first-run",
                         "--disable-background-networking", "--disable-component-update",
                         "--disable-sync", "--disable-default-apps",
                         format!("--window-size={width},{height}")],
            },
            "goog:loggingPrefs": {"browser": "ALL", "performance": "ALL"},
        }}});
        let created: NewSession = self
            .endpoint
            .command("POST", "/session", Some(&capabilities));
        let session = Session {
            endpoint: Endpoint {
                base: format!("{}/session/{}", self.endpoint.base, created.session_id),
                agent: self.endpoint.agent.clone(),
            },
        };
        session.set_viewport(width, height);
        session
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

#[derive(Deserialize)]
struct Reply<T> {
    value: T,
}

#[derive(Deserialize)]
struct DriverStatus {
    ready: bool,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct NewSession {
    session_id: String,
}

#[derive(Deserialize)]
struct DriverError {
    error: String,
    message: String,
}

/// One WebDriver command: its `value`, or the driver's error.
fn send<T: for<'de> Deserialize<'de>>(
    agent: &ureq::Agent,
    method: &str,
    url: &str,
    body: Option<&Value>,
) -> Result<T, String> {
    let request = ureq::http::Request::builder()
        .method(method)
        .uri(url)
        .header("content-type", "application/json")
        .body(body.map(Value::to_string).unwrap_or_default().into_bytes())
        .expect("a valid request");
    let mut response = agent.run(request).map_err(|e| e.to_string())?;
    let status = response.status().as_u16();
    let text = response
        .body_mut()
        .with_config()
        .limit(1 << 28)
        .read_to_string()
        .map_err(|e| e.to_string())?;
    if status != 200 {
        let error: Reply<DriverError> =
            serde_json::from_str(&text).map_err(|e| format!("HTTP {status}: {e}: {text}"))?;
        return Err(format!("{}: {}", error.value.error, error.value.message));
    }
    let reply: Reply<T> = serde_json::from_str(&text).map_err(|e| format!("{e}: {text}"))?;
    Ok(reply.value)
}

/// An element reference.
#[derive(Debug, Clone)]
pub struct Element(String);

#[derive(Deserialize)]
struct ElementReply {
    #[serde(rename = "element-6066-11e4-a52e-4f735466cecf")]
    id: String,
}

/// One entry of a Chromium log.
#[derive(Debug, Clone, Deserialize)]
pub struct LogEntry {
    pub level: String,
    pub message: String,
    #[serde(default)]
    pub source: Option<String>,
}

/// A browser session; closed on drop.
pub struct Session {
    endpoint: Endpoint,
}

impl Session {
    pub fn set_window(&self, width: u32, height: u32) {
        let _: Value = self.endpoint.command(
            "POST",
            "/window/rect",
            Some(&json!({"width": width, "height": height})),
        );
    }

    /// The page's viewport (what a screenshot shows) at exactly this size, through Chromium's
    /// DevTools (`--window-size` sets the outer window, which headless keeps a bar taller).
    pub fn set_viewport(&self, width: u32, height: u32) {
        let _: Value = self.endpoint.command(
            "POST",
            "/goog/cdp/execute",
            Some(
                &json!({"cmd": "Emulation.setDeviceMetricsOverride", "params": {
                "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false}}),
            ),
        );
    }

    pub fn goto(&self, url: &str) {
        let _: Value = self
            .endpoint
            .command("POST", "/url", Some(&json!({ "url": url })));
    }

    /// Runs a script (its `return` value, deserialised).
    pub fn script<T: for<'de> Deserialize<'de>>(&self, script: &str, args: &[Value]) -> T {
        self.endpoint.command(
            "POST",
            "/execute/sync",
            Some(&json!({"script": script, "args": args})),
        )
    }

    /// Waits until the script returns something other than null or false; returns it.
    pub fn wait_for<T: for<'de> Deserialize<'de>>(
        &self,
        what: &str,
        timeout: Duration,
        script: &str,
    ) -> T {
        let deadline = Instant::now() + timeout;
        loop {
            let value: Value = self.script(script, &[]);
            if !value.is_null() && value != Value::Bool(false) {
                return serde_json::from_value(value.clone())
                    .unwrap_or_else(|e| panic!("{what}: {e}: {value}"));
            }
            if Instant::now() >= deadline {
                // the console says why, more often than not
                panic!(
                    "{what}: not within {timeout:?}; the console: {:#?}",
                    self.log("browser")
                );
            }
            std::thread::sleep(POLL);
        }
    }

    /// The element a CSS selector finds, waiting up to `timeout` for it.
    pub fn find(&self, selector: &str, timeout: Duration) -> Element {
        let deadline = Instant::now() + timeout;
        loop {
            match self.endpoint.try_command::<ElementReply>(
                "POST",
                "/element",
                Some(&json!({"using": "css selector", "value": selector})),
            ) {
                Ok(found) => return Element(found.id),
                Err(e) if e.starts_with("no such element") && Instant::now() < deadline => {
                    std::thread::sleep(POLL)
                }
                Err(e) => panic!("{selector}: {e}"),
            }
        }
    }

    pub fn click(&self, element: &Element) {
        let _: Value = self.endpoint.command(
            "POST",
            &format!("/element/{}/click", element.0),
            Some(&json!({})),
        );
    }

    /// Clears a text field and types into it (key events, as a person would).
    pub fn type_into(&self, element: &Element, text: &str) {
        let _: Value = self.endpoint.command(
            "POST",
            &format!("/element/{}/clear", element.0),
            Some(&json!({})),
        );
        let _: Value = self.endpoint.command(
            "POST",
            &format!("/element/{}/value", element.0),
            Some(&json!({ "text": text })),
        );
    }

    /// Sends keys to an element (focusing it first), e.g. `\u{E007}` for Enter.
    pub fn send_keys(&self, element: &Element, text: &str) {
        let _: Value = self.endpoint.command(
            "POST",
            &format!("/element/{}/value", element.0),
            Some(&json!({ "text": text })),
        );
    }

    /// Picks an option of a `<select>` by its value, as a user would (then `change` fires).
    pub fn select(&self, selector: &str, value: &str) {
        let option = self.find(
            &format!("{selector} option[value=\"{value}\"]"),
            Duration::from_secs(10),
        );
        self.click(&option);
    }

    /// The page as a PNG.
    pub fn screenshot(&self, path: &Path) {
        let encoded: String = self.endpoint.command("GET", "/screenshot", None);
        std::fs::write(path, base64_decode(&encoded)).expect("the screenshot is written");
    }

    /// The entries of a Chromium log (`browser`: the console; `performance`: DevTools
    /// events) since the last call.
    pub fn log(&self, kind: &str) -> Vec<LogEntry> {
        self.endpoint
            .command("POST", "/se/log", Some(&json!({ "type": kind })))
    }

    pub fn element_json(element: &Element) -> Value {
        json!({ ELEMENT_KEY: element.0 })
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let _ = self.endpoint.try_command::<Value>("DELETE", "", None);
    }
}

/// Standard base64 (RFC 4648, with padding), as WebDriver sends screenshots.
fn base64_decode(text: &str) -> Vec<u8> {
    let value = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        }
    };
    let bytes: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3);
    for chunk in bytes.chunks(4) {
        let data: Vec<u8> = chunk.iter().copied().filter(|&c| c != b'=').collect();
        let mut n = 0u32;
        for (i, &c) in data.iter().enumerate() {
            n |= value(c) << (18 - 6 * i);
        }
        let decoded = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&decoded[..data.len().saturating_sub(1)]);
    }
    out
}

#[test]
fn base64_decodes_padding() {
    assert_eq!(base64_decode("aGVsbG8="), b"hello");
    assert_eq!(base64_decode("aGk="), b"hi");
    assert_eq!(base64_decode("YWJj"), b"abc");
}
