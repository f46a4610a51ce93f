//! The console sessions of README.md and server/README.md run as written and print what they
//! show. Each ```console block is a session: `$ ` starts a command (continued by lines that
//! end in `\`), the lines up to the next command are its expected output.
//!
//! - `… agrivib -- serve &` / `agrivib serve … &` starts the release binary (`$AGRIVIB_BIN`)
//!   as a server on a free loopback port with a fresh data dir (the token from an
//!   `AGRIVIB_TOKEN=` prefix); `localhost:8080` in later commands is that server. Its
//!   expected output (`listening on …`) is checked up to the port.
//! - `cargo run --release -p agrivib --` is the release binary; commands run with bash in a
//!   scratch directory where `scenarios/` is the repository's.
//! - In expected output, a job or batch id (a UUID) stands for the one the server made: it is
//!   bound on first sight and replaced in the commands that follow; an RFC 3339 timestamp
//!   matches any timestamp; a line `...` matches any lines. Everything else, numbers
//!   included, must be equal.
//! - A command that only sets a shell variable (`H='…'`) is kept and run before each later
//!   command of the session (each runs in its own bash).
//! - A command that only reads (no `-d`, no `-X`) is retried until it prints what is shown,
//!   for at most [`SETTLE_TIMEOUT`]: a reader of the README waits for a job the same way.

mod server_support;

use server_support::{binary, Server, TempDir};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const SETTLE_TIMEOUT: Duration = Duration::from_secs(120);

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

struct Step {
    command: String,
    expected: Vec<String>,
}

/// The sessions (```console blocks) of a markdown file.
fn sessions(markdown: &str) -> Vec<Vec<Step>> {
    let mut sessions = Vec::new();
    let mut lines = markdown.lines();
    while let Some(line) = lines.next() {
        if line.trim() != "```console" {
            continue;
        }
        let mut steps: Vec<Step> = Vec::new();
        let mut continued = false;
        for line in lines.by_ref() {
            if line.trim() == "```" {
                break;
            }
            if continued {
                let step = steps.last_mut().expect("a command");
                step.command.push('\n');
                step.command.push_str(line);
                continued = line.ends_with('\\') || open_quote(&step.command);
            } else if let Some(command) = line.strip_prefix("$ ") {
                steps.push(Step {
                    command: command.to_string(),
                    expected: Vec::new(),
                });
                continued = command.ends_with('\\') || open_quote(command);
            } else {
                let step = steps.last_mut().expect("a block starts with a command");
                step.expected.push(line.to_string());
            }
        }
        sessions.push(steps);
    }
    sessions
}

/// Whether a single-quoted string is still open (it runs on to the next line).
fn open_quote(command: &str) -> bool {
    command.matches('\'').count() % 2 == 1
}

/// `NAME=value` alone on its line.
fn is_assignment(command: &str) -> bool {
    let Some((name, _)) = command.split_once('=') else {
        return false;
    };
    !command.contains('\n')
        && !name.is_empty()
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn is_uuid(s: &[u8]) -> bool {
    s.len() >= 36
        && s[..36].iter().enumerate().all(|(i, c)| match i {
            8 | 13 | 18 | 23 => *c == b'-',
            _ => c.is_ascii_hexdigit(),
        })
}

/// `2026-12-12T11:29:34.041Z`
fn is_timestamp(s: &[u8]) -> bool {
    const LAYOUT: &[u8] = b"dddd-dd-ddTdd:dd:dd.dddZ";
    s.len() >= LAYOUT.len()
        && LAYOUT.iter().zip(s).all(|(l, c)| match l {
            b'd' => c.is_ascii_digit(),
            _ => l == c,
        })
}

/// Whether `actual` is `expected` with its ids and timestamps filled in; new id bindings go
/// into `ids`.
fn line_matches(expected: &str, actual: &str, ids: &mut HashMap<String, String>) -> bool {
    let (e, a) = (expected.as_bytes(), actual.as_bytes());
    let (mut i, mut j) = (0, 0);
    let mut bound = Vec::new();
    while i < e.len() {
        if is_uuid(&e[i..]) {
            if !is_uuid(&a[j..]) {
                return false;
            }
            let (doc, real) = (&expected[i..i + 36], &actual[j..j + 36]);
            match ids.get(doc) {
                Some(r) if r != real => return false,
                Some(_) => {}
                None => bound.push((doc.to_string(), real.to_string())),
            }
            i += 36;
            j += 36;
        } else if is_timestamp(&e[i..]) {
            if !is_timestamp(&a[j..]) {
                return false;
            }
            i += 24;
            j += 24;
        } else if j < a.len() && e[i] == a[j] {
            i += 1;
            j += 1;
        } else {
            return false;
        }
    }
    if j != a.len() {
        return false;
    }
    ids.extend(bound);
    true
}

/// Whether the output lines match the expected ones (`...` matches any lines).
fn output_matches(expected: &[String], actual: &[&str], ids: &mut HashMap<String, String>) -> bool {
    match expected.split_first() {
        None => actual.is_empty(),
        Some((first, rest)) if first == "..." => (0..=actual.len()).any(|skip| {
            let mut trial = ids.clone();
            let ok = output_matches(rest, &actual[skip..], &mut trial);
            if ok {
                *ids = trial;
            }
            ok
        }),
        Some((first, rest)) => {
            let Some((line, more)) = actual.split_first() else {
                return false;
            };
            let mut trial = ids.clone();
            let ok =
                line_matches(first, line, &mut trial) && output_matches(rest, more, &mut trial);
            if ok {
                *ids = trial;
            }
            ok
        }
    }
}

/// Runs every session of `file` (relative to the repository root).
fn run_sessions(file: &str) {
    let markdown = std::fs::read_to_string(root().join(file)).unwrap();
    let all = sessions(&markdown);
    assert!(!all.is_empty(), "{file} has no console session");
    for (n, steps) in all.iter().enumerate() {
        run_session(&format!("{file}, session {}", n + 1), steps);
    }
}

fn run_session(name: &str, steps: &[Step]) {
    let scratch = TempDir::new("readme");
    std::os::unix::fs::symlink(root().join("scenarios"), scratch.0.join("scenarios")).unwrap();
    let bin = binary();
    let mut server: Option<Server> = None;
    let mut ids: HashMap<String, String> = HashMap::new();
    let mut prelude = String::new();
    for step in steps {
        if is_assignment(&step.command) && step.expected.is_empty() {
            prelude.push_str(&step.command);
            prelude.push('\n');
            continue;
        }
        let mut command = step.command.clone();
        if command.contains(" serve") && command.trim_end().ends_with('&') {
            let token = command
                .split_whitespace()
                .find_map(|w| w.strip_prefix("AGRIVIB_TOKEN="))
                .map(str::to_string);
            let data = scratch.0.join("data");
            std::fs::create_dir_all(&data).unwrap();
            let env: Vec<(&str, &str)> = token
                .as_deref()
                .map(|t| vec![("AGRIVIB_TOKEN", t)])
                .unwrap_or_default();
            server = Some(Server::start_with_env(&data, &[], &env));
            let shown = step.expected.first().map(String::as_str).unwrap_or("");
            assert!(
                shown.is_empty() || shown.starts_with("listening on http://127.0.0.1:"),
                "{name}: `{}` shows {shown:?}",
                step.command
            );
            continue;
        }
        for (doc, real) in &ids {
            command = command.replace(doc, real);
        }
        if let Some(s) = &server {
            command = command.replace("localhost:8080", s.base.trim_start_matches("http://"));
        }
        command = command.replace(
            "cargo run --release -p agrivib --",
            &bin.display().to_string(),
        );
        let reads_only = !command.contains(" -d ") && !command.contains(" -X ");
        let command = format!("{prelude}{command}");
        let deadline = Instant::now() + SETTLE_TIMEOUT;
        loop {
            let out = Command::new("bash")
                .args(["-c", &command])
                .current_dir(&scratch.0)
                .output()
                .expect("bash");
            let stdout = String::from_utf8_lossy(&out.stdout).replace('\r', "");
            let lines: Vec<&str> = stdout.lines().collect();
            if out.status.success() && output_matches(&step.expected, &lines, &mut ids) {
                break;
            }
            if !reads_only || Instant::now() > deadline {
                panic!(
                    "{name}: `{}` printed (exit {:?}):\n{stdout}\n{}\nbut the document shows:\n{}",
                    step.command,
                    out.status.code(),
                    String::from_utf8_lossy(&out.stderr),
                    step.expected.join("\n")
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

#[test]
fn the_readme_sessions_print_what_they_show() {
    run_sessions("README.md");
}

#[test]
fn the_server_readme_sessions_print_what_they_show() {
    run_sessions("server/README.md");
}

#[test]
fn the_matcher_can_fail() {
    let mut ids = HashMap::new();
    let id = "1b8a3327-f419-4bdd-8696-2b0178613156";
    let real = "00000000-1111-4222-8333-444444444444";
    assert!(line_matches(
        &format!("job {id} at 2026-12-12T11:29:34.041Z"),
        &format!("job {real} at 2027-01-01T00:00:00.000Z"),
        &mut ids
    ));
    assert_eq!(ids[id], real);
    assert!(!line_matches(
        &format!("job {id}"),
        "job 00000000-1111-4222-8333-555555555555",
        &mut ids
    ));
    assert!(!line_matches("rms 1.4254", "rms 1.4255", &mut ids));
    let lines = ["a", "b", "c"];
    assert!(output_matches(
        &["a".into(), "...".into(), "c".into()],
        &lines,
        &mut ids
    ));
    assert!(!output_matches(&["a".into(), "c".into()], &lines, &mut ids));
}
