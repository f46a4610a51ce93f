//! Connection hygiene over raw TCP: idle and half-sent-header sockets are closed after the
//! header timeout while `/healthz` stays answerable under a 256-descriptor limit (the server
//! is started under `prlimit --nofile=256:256`), and the heads the HTTP stack refuses (431,
//! 414, a NUL in a header, 408) are answered as `application/problem+json`.

mod server_support;

use serde_json::Value;
use server_support::{binary, TempDir};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The header timeout the servers here run with, s.
const HEADER_TIMEOUT_S: u64 = 1;

/// `agrivib serve` under `prlimit --nofile=N:N`, killed on drop.
struct LimitedServer {
    child: Child,
    addr: SocketAddr,
}

impl LimitedServer {
    fn start(dir: &TempDir, descriptors: u32) -> LimitedServer {
        let log = std::fs::File::create(dir.0.join("server.log")).unwrap();
        let mut child = Command::new("prlimit")
            .arg(format!("--nofile={descriptors}:{descriptors}"))
            .arg(binary())
            .args(["serve", "--addr", "127.0.0.1:0", "--data-dir"])
            .arg(&dir.0)
            .args(["--header-timeout-s", &HEADER_TIMEOUT_S.to_string()])
            .env_remove("AGRIVIB_TOKEN")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log)
            .spawn()
            .expect("run prlimit (util-linux) and the server");
        let stdout = child.stdout.take().unwrap();
        let (sender, receiver) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if let Some(addr) = line.strip_prefix("listening on http://") {
                    sender.send(addr.to_string()).ok();
                }
            }
        });
        let addr = receiver
            .recv_timeout(Duration::from_secs(30))
            .unwrap_or_else(|_| {
                child.kill().ok();
                panic!(
                    "no `listening on`; log:\n{}",
                    std::fs::read_to_string(dir.0.join("server.log")).unwrap_or_default()
                )
            });
        LimitedServer {
            child,
            addr: addr.parse().unwrap(),
        }
    }

    fn connect(&self) -> TcpStream {
        let stream = TcpStream::connect(self.addr).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        stream
    }
}

impl Drop for LimitedServer {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

/// Everything the server sends until it closes (or the read timeout).
fn read_to_close(stream: &mut TcpStream) -> Vec<u8> {
    let mut answer = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        match stream.read(&mut chunk) {
            Ok(0) => return answer,
            Ok(n) => answer.extend_from_slice(&chunk[..n]),
            Err(e) => panic!(
                "not closed: {e}; read so far {:?}",
                String::from_utf8_lossy(&answer)
            ),
        }
    }
}

/// Sends `request`, reads the answer to the close, and checks it is a problem+json of
/// `status`; returns the problem.
fn problem_for(server: &LimitedServer, request: &[u8], status: u16) -> Value {
    let mut stream = server.connect();
    stream.write_all(request).unwrap();
    let answer = read_to_close(&mut stream);
    let text = String::from_utf8_lossy(&answer);
    let (head, body) = text
        .split_once("\r\n\r\n")
        .unwrap_or_else(|| panic!("{text:?}"));
    assert!(
        head.starts_with(&format!("HTTP/1.1 {status} ")),
        "expected {status}: {head}"
    );
    assert!(
        head.to_ascii_lowercase()
            .contains("content-type: application/problem+json"),
        "{head}"
    );
    let problem: Value = serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body:?}"));
    assert_eq!(problem["status"], status, "{problem}");
    for key in ["type", "title", "detail"] {
        assert!(problem[key].is_string(), "no {key}: {problem}");
    }
    problem
}

fn healthz(server: &LimitedServer) -> (u16, Duration) {
    let asked = Instant::now();
    let mut stream = server.connect();
    stream
        .write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n")
        .unwrap();
    let answer = read_to_close(&mut stream);
    let text = String::from_utf8_lossy(&answer);
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{text:?}"));
    (status, asked.elapsed())
}

#[test]
fn idle_and_half_sent_sockets_are_closed_and_healthz_answers() {
    let dir = TempDir::new("connections-idle");
    let server = LimitedServer::start(&dir, 256);
    let opened = Instant::now();
    // 300 sockets, more than the 256 descriptors: half of them send nothing, half stop in
    // the middle of their head.
    let mut sockets: Vec<(TcpStream, bool)> = (0..300)
        .map(|i| {
            let mut stream = server.connect();
            let half_sent = i % 2 == 1;
            if half_sent {
                stream
                    .write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\n")
                    .unwrap();
            }
            (stream, half_sent)
        })
        .collect();
    let (status, took) = healthz(&server);
    assert_eq!(status, 200);
    eprintln!("with 300 stalled sockets open, /healthz answered in {took:?}");
    // Those accepted first are closed a header timeout after their accept, the rest (waiting
    // in the backlog for a connection slot) one after theirs.
    let bound = Duration::from_secs(3 * HEADER_TIMEOUT_S + 2);
    assert!(took < bound, "/healthz took {took:?}");
    let mut timed_out = 0;
    for (stream, half_sent) in &mut sockets {
        let answer = read_to_close(stream);
        if *half_sent && !answer.is_empty() {
            let text = String::from_utf8_lossy(&answer);
            assert!(text.starts_with("HTTP/1.1 408 "), "{text}");
            assert!(text.contains("application/problem+json"), "{text}");
            timed_out += 1;
        } else {
            assert!(answer.is_empty(), "{:?}", String::from_utf8_lossy(&answer));
        }
    }
    let all_closed = opened.elapsed();
    eprintln!("all 300 closed after {all_closed:?}; {timed_out} half-sent heads answered 408");
    assert_eq!(timed_out, 150);
    assert!(
        all_closed < bound + Duration::from_secs(2),
        "{all_closed:?}"
    );
    assert_eq!(healthz(&server).0, 200);
}

#[test]
fn heads_the_stack_refuses_are_problem_json() {
    let dir = TempDir::new("connections-heads");
    let server = LimitedServer::start(&dir, 1024);
    let big_header = format!(
        "GET /healthz HTTP/1.1\r\nhost: x\r\nx-big: {}\r\n\r\n",
        "a".repeat(20_000)
    );
    let p = problem_for(&server, big_header.as_bytes(), 431);
    assert!(
        p["type"].as_str().unwrap().ends_with("headers-too-large"),
        "{p}"
    );
    let long_uri = format!("GET /{} HTTP/1.1\r\nhost: x\r\n\r\n", "a".repeat(9000));
    let p = problem_for(&server, long_uri.as_bytes(), 414);
    assert!(p["type"].as_str().unwrap().ends_with("uri-too-long"), "{p}");
    let p = problem_for(
        &server,
        b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-nul: a\0b\r\n\r\n",
        400,
    );
    assert!(p["detail"].as_str().unwrap().contains("NUL"), "{p}");
    assert_eq!(p["instance"], "/healthz");
    let p = problem_for(&server, b"GET /healthz HTTP/1.1\r\nhost: x\r\n", 408);
    assert!(
        p["type"].as_str().unwrap().ends_with("header-timeout"),
        "{p}"
    );
    // A refused head after a good one on the same connection: the first is answered, then
    // the problem.
    let mut stream = server.connect();
    stream
        .write_all(
            b"GET /healthz HTTP/1.1\r\nhost: x\r\n\r\nGET /healthz HTTP/1.1\r\nx: \0\r\n\r\n",
        )
        .unwrap();
    let text = String::from_utf8_lossy(&read_to_close(&mut stream)).into_owned();
    assert!(text.starts_with("HTTP/1.1 200 "), "{text}");
    assert!(text.contains("HTTP/1.1 400 "), "{text}");
    assert!(text.contains("application/problem+json"), "{text}");
    // Kept-alive requests with bodies pass through: a chunked POST, then another request.
    let mut stream = server.connect();
    stream
        .write_all(
            b"POST /v1/jobs HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\ntransfer-encoding: chunked\r\n\r\n\
              2\r\n[]\r\n0\r\n\r\nGET /healthz HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n",
        )
        .unwrap();
    let text = String::from_utf8_lossy(&read_to_close(&mut stream)).into_owned();
    assert!(text.starts_with("HTTP/1.1 422 "), "{text}");
    assert!(text.contains("HTTP/1.1 200 "), "{text}");
}

/// Writes `bytes` a few at a time, each write its own segment (no Nagle), so that the server
/// reads the head in many small pieces.
fn dribble(stream: &mut TcpStream, bytes: &[u8], piece: usize) {
    stream.set_nodelay(true).unwrap();
    for chunk in bytes.chunks(piece) {
        stream.write_all(chunk).unwrap();
        stream.flush().unwrap();
    }
}

#[test]
fn a_head_dribbled_in_small_pieces_is_read_and_judged_as_a_whole_one() {
    let dir = TempDir::new("connections-dribble");
    let server = LimitedServer::start(&dir, 1024);
    // The head is only parsed again when a line end comes or a limit is crossed: the verdicts
    // are those of the head sent at once.
    let padding = "a".repeat(4000);
    let request = format!(
        "GET /healthz HTTP/1.1\r\nhost: x\r\nx-pad: {padding}\r\nconnection: close\r\n\r\n"
    );
    let mut stream = server.connect();
    dribble(&mut stream, request.as_bytes(), 3);
    let text = String::from_utf8_lossy(&read_to_close(&mut stream)).into_owned();
    assert!(text.starts_with("HTTP/1.1 200 "), "{text}");
    // A request line with no line end past its limit, and a header past the head's.
    let mut stream = server.connect();
    dribble(
        &mut stream,
        format!("GET /{}", "a".repeat(9000)).as_bytes(),
        7,
    );
    let text = String::from_utf8_lossy(&read_to_close(&mut stream)).into_owned();
    assert!(text.starts_with("HTTP/1.1 414 "), "{text}");
    let mut stream = server.connect();
    let big = format!(
        "GET /healthz HTTP/1.1\r\nhost: x\r\nx-big: {}",
        "a".repeat(20_000)
    );
    // The server stops reading at the limit and answers: the writes may then fail.
    stream.set_nodelay(true).unwrap();
    for chunk in big.as_bytes().chunks(11) {
        if stream.write_all(chunk).is_err() {
            break;
        }
    }
    let text = String::from_utf8_lossy(&read_to_close(&mut stream)).into_owned();
    assert!(text.starts_with("HTTP/1.1 431 "), "{text}");
}
