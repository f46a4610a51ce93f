//! Connections: the accept loop, its limits and timeouts, and the request heads the service
//! reads itself before hyper sees them.
//!
//! - **Connection limit**: at most [`ConnectionSettings::max_connections`] connections are
//!   open at once (a semaphore held by each); beyond it the kernel's backlog holds new ones
//!   until one closes. The limit is also kept [`RESERVED_DESCRIPTORS`] below the process's
//!   descriptor limit (`RLIMIT_NOFILE`), so that the store and the workers always have
//!   descriptors and an accept never fails for lack of one.
//! - **Header timeout**: a request head (request line and headers) must arrive whole within
//!   [`ConnectionSettings::header_timeout`] of its first byte (of the accept, for a
//!   connection's first request). A head cut short is answered 408; a connection that never
//!   sent a byte is closed.
//! - **Idle timeout**: a kept-alive connection with no request in flight is closed after
//!   [`ConnectionSettings::idle_timeout`]; so is a request body that stalls that long.
//! - **Heads are read here** ([`GuardedIo`]), every head of the connection, not only the
//!   first: a head over [`MAX_HEAD_BYTES`] is a 431, over [`MAX_HEADERS`] headers a 431, a
//!   request line over [`MAX_REQUEST_LINE_BYTES`] a 414, and a head that does not parse (a
//!   NUL or another control byte in a header, a bad header name, a bad request line,
//!   conflicting body lengths) a 400. Each is an `application/problem+json` answer, written
//!   after hyper has written the answers before it, then the connection is closed. A valid
//!   head is handed to hyper unchanged, and the body after it is counted through (by its
//!   `Content-Length` or its chunks) so that the next head is found. hyper's own limits are
//!   above these, so hyper never answers with its empty-bodied errors for a head.

use super::limits::PROBLEM_JSON;
use super::problem::ProblemDocument;
use axum::http::StatusCode;
use axum::Router;
use hyper::body::Incoming;
use hyper::service::Service;
use hyper_util::rt::TokioIo;
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Semaphore};
use tokio::time::{Instant, Sleep};

/// How long a request head may take to arrive whole, by default, s.
pub const DEFAULT_HEADER_TIMEOUT_S: u64 = 10;
/// How long a kept-alive connection may wait for its next request, by default, s.
pub const DEFAULT_IDLE_TIMEOUT_S: u64 = 60;
/// Open connections at most, by default.
pub const DEFAULT_MAX_CONNECTIONS: u32 = 1024;
/// The largest request head (request line and headers), bytes.
pub const MAX_HEAD_BYTES: usize = 16 * 1024;
/// The longest request line (method, target, version), bytes.
pub const MAX_REQUEST_LINE_BYTES: usize = 8 * 1024;
/// Most headers in one request (hyper's own default).
pub const MAX_HEADERS: usize = 100;
/// Descriptors kept free of connections: the store's files, the workers, stdio.
pub const RESERVED_DESCRIPTORS: u64 = 64;
/// How long open connections may take to finish at a shutdown before they are dropped.
pub const DRAIN_BUDGET: Duration = Duration::from_millis(1000);
/// After an error answer, how long the client's remaining bytes are read (so that closing
/// does not reset the connection before the answer is read).
const LINGER: Duration = Duration::from_millis(500);
/// While a request is in flight, how often the reader looks whether it has finished.
const IN_FLIGHT_RECHECK: Duration = Duration::from_millis(500);
/// Pause after a failed accept (descriptors exhausted, …) before the next.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);

/// The connection limits and timeouts.
#[derive(Debug, Clone)]
pub struct ConnectionSettings {
    pub header_timeout: Duration,
    pub idle_timeout: Duration,
    pub max_connections: usize,
}

impl Default for ConnectionSettings {
    fn default() -> Self {
        ConnectionSettings {
            header_timeout: Duration::from_secs(DEFAULT_HEADER_TIMEOUT_S),
            idle_timeout: Duration::from_secs(DEFAULT_IDLE_TIMEOUT_S),
            max_connections: DEFAULT_MAX_CONNECTIONS as usize,
        }
    }
}

/// The process's soft descriptor limit, if it has one.
fn descriptor_limit() -> Option<u64> {
    #[cfg(unix)]
    {
        let mut limit = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes the struct it is given and nothing else.
        let ok = unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) } == 0;
        (ok && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur)
    }
    #[cfg(not(unix))]
    None
}

impl ConnectionSettings {
    /// The connection limit, lowered to fit the descriptor limit (with a warning).
    pub fn effective_max_connections(&self) -> usize {
        match descriptor_limit() {
            Some(fds) => {
                let fit = fds.saturating_sub(RESERVED_DESCRIPTORS).max(1) as usize;
                if fit < self.max_connections {
                    eprintln!(
                        "agrivib: at most {fit} connections (the descriptor limit is {fds}, \
                         {RESERVED_DESCRIPTORS} kept for the store and workers)"
                    );
                }
                fit.min(self.max_connections)
            }
            None => self.max_connections,
        }
    }
}

/// Accepts and serves connections until `shutdown` resolves; then stops accepting, asks every
/// connection to finish its request in flight and close, and returns once they have or
/// [`DRAIN_BUDGET`] has passed (the rest are dropped with the runtime).
pub async fn serve_connections(
    listener: TcpListener,
    router: Router,
    settings: ConnectionSettings,
    shutdown: impl Future<Output = ()>,
) {
    let max = settings.effective_max_connections();
    let permits = Arc::new(Semaphore::new(max));
    let settings = Arc::new(settings);
    let (stop, stopped) = watch::channel(false);
    tokio::pin!(shutdown);
    let mut accept_failures = 0u64;
    loop {
        let permit = tokio::select! {
            _ = &mut shutdown => break,
            permit = Arc::clone(&permits).acquire_owned() => match permit {
                Ok(permit) => permit,
                Err(_) => break,
            },
        };
        let stream = tokio::select! {
            _ = &mut shutdown => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                Err(e) => {
                    // Out of descriptors or a connection reset before its accept: not the
                    // listener's end. Logged once in a while, not per attempt.
                    if accept_failures.is_multiple_of(100) {
                        eprintln!("agrivib: accept: {e}");
                    }
                    accept_failures += 1;
                    tokio::time::sleep(ACCEPT_BACKOFF).await;
                    continue;
                }
            },
        };
        stream.set_nodelay(true).ok();
        let (router, settings, stopped) = (router.clone(), Arc::clone(&settings), stopped.clone());
        tokio::spawn(async move {
            serve_one(stream, router, settings, stopped).await;
            drop(permit);
        });
    }
    drop(listener);
    stop.send(true).ok();
    // Every permit back means every connection has closed.
    let _ = tokio::time::timeout(DRAIN_BUDGET, permits.acquire_many(max as u32)).await;
}

/// Counts a connection's requests in flight (their answer not yet produced).
struct InFlight(Arc<AtomicUsize>);

impl InFlight {
    fn enter(count: &Arc<AtomicUsize>) -> InFlight {
        count.fetch_add(1, Ordering::SeqCst);
        InFlight(Arc::clone(count))
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

async fn serve_one(
    stream: TcpStream,
    router: Router,
    settings: Arc<ConnectionSettings>,
    mut stopped: watch::Receiver<bool>,
) {
    let in_flight = Arc::new(AtomicUsize::new(0));
    let mut io = GuardedIo::new(stream, settings, Arc::clone(&in_flight));
    let tower = TowerToHyperService::new(router);
    let service = hyper::service::service_fn(move |request: hyper::Request<Incoming>| {
        let guard = InFlight::enter(&in_flight);
        let answer = tower.call(request);
        async move {
            let answer = answer.await;
            drop(guard);
            answer
        }
    });
    {
        let mut builder = hyper::server::conn::http1::Builder::new();
        // Above this module's limits, so that hyper never rejects a head itself.
        builder
            .max_buf_size(4 * MAX_HEAD_BYTES)
            .max_headers(2 * MAX_HEADERS);
        let connection = builder.serve_connection(TokioIo::new(&mut io), service);
        tokio::pin!(connection);
        let stopping = *stopped.borrow();
        if stopping {
            connection.as_mut().graceful_shutdown();
        }
        tokio::select! {
            _ = connection.as_mut() => {}
            _ = stopped.changed(), if !stopping => {
                connection.as_mut().graceful_shutdown();
                connection.as_mut().await.ok();
            }
        }
    }
    if let Some(rejection) = io.rejection.take() {
        io.answer(&rejection).await;
    }
}

/// A request head refused before hyper saw it.
#[derive(Debug)]
pub struct Rejection {
    status: StatusCode,
    kind: &'static str,
    title: &'static str,
    detail: String,
    /// The request target, when the request line was read.
    instance: Option<String>,
}

impl Rejection {
    fn new(status: StatusCode, kind: &'static str, title: &'static str, detail: String) -> Self {
        Rejection {
            status,
            kind,
            title,
            detail,
            instance: None,
        }
    }

    /// The whole HTTP answer: status line, headers, problem document.
    pub fn response_bytes(&self) -> Vec<u8> {
        let document = ProblemDocument {
            kind: format!("urn:agrivib:problem:{}", self.kind),
            title: self.title.to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            instance: self.instance.clone(),
            field: None,
            value: None,
        };
        let body = serde_json::to_string(&document).unwrap_or_default();
        let mut bytes = format!(
            "HTTP/1.1 {} {}\r\ncontent-type: {PROBLEM_JSON}\r\ncontent-length: {}\r\nconnection: close\r\n\r\n",
            self.status.as_u16(),
            self.status.canonical_reason().unwrap_or(""),
            body.len()
        )
        .into_bytes();
        bytes.extend_from_slice(body.as_bytes());
        bytes
    }
}

/// Where the reader is in the byte stream of requests.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Framing {
    /// Reading a head (held back until it is whole and valid).
    Head,
    /// A body of this many bytes still to pass.
    Length(u64),
    Chunked(Chunk),
}

/// Where the reader is in a chunked body (its bytes pass as they come; hyper checks them,
/// this only finds the end).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Chunk {
    /// The size line, its hex digits so far; `extension` after a `;`.
    Size { size: u64, extension: bool },
    /// Chunk data still to pass.
    Data(u64),
    /// The line end after a chunk's data.
    DataEnd,
    /// The trailer section after the last chunk; `line_start` at the start of a line.
    Trailer { line_start: bool },
}

/// The service's view of a connection's bytes: heads held back until whole and valid, then
/// handed to hyper with the body after them; the timeouts of the module docs. Writes pass
/// through.
pub struct GuardedIo {
    inner: TcpStream,
    settings: Arc<ConnectionSettings>,
    in_flight: Arc<AtomicUsize>,
    /// Bytes read from the socket, not yet framed.
    raw: Vec<u8>,
    /// The head being read.
    head: Vec<u8>,
    /// When the head's time is up (from its first byte, or the accept).
    head_deadline: Option<Instant>,
    /// Framed bytes ready for hyper, from `ready_start`.
    ready: Vec<u8>,
    ready_start: usize,
    framing: Framing,
    /// The last byte read or written (for the idle timeout).
    last_activity: Instant,
    timer: Pin<Box<Sleep>>,
    timer_at: Option<Instant>,
    /// A head refused: hyper is told the connection ended, and this is answered after.
    pub rejection: Option<Rejection>,
    /// The client closed, or a timeout closed the connection: hyper reads the end.
    closed: bool,
}

impl GuardedIo {
    pub fn new(
        inner: TcpStream,
        settings: Arc<ConnectionSettings>,
        in_flight: Arc<AtomicUsize>,
    ) -> GuardedIo {
        let now = Instant::now();
        GuardedIo {
            inner,
            head_deadline: Some(now + settings.header_timeout),
            settings,
            in_flight,
            raw: Vec::new(),
            head: Vec::new(),
            ready: Vec::new(),
            ready_start: 0,
            framing: Framing::Head,
            last_activity: now,
            timer: Box::pin(tokio::time::sleep_until(now)),
            timer_at: None,
            rejection: None,
            closed: false,
        }
    }

    /// Writes a rejection's answer, closes the write side, and reads what the client still
    /// sends for a short while.
    async fn answer(&mut self, rejection: &Rejection) {
        let bytes = rejection.response_bytes();
        if self.inner.write_all(&bytes).await.is_err() {
            return;
        }
        self.inner.flush().await.ok();
        self.inner.shutdown().await.ok();
        let mut sink = [0u8; 4096];
        let linger = async { while matches!(self.inner.read(&mut sink).await, Ok(n) if n > 0) {} };
        let _ = tokio::time::timeout(LINGER, linger).await;
    }

    fn reject(&mut self, rejection: Rejection) {
        self.rejection = Some(rejection);
        self.raw.clear();
        self.head.clear();
    }

    /// Moves bytes from `raw` to `ready` as the framing allows; may refuse a head.
    fn frame(&mut self) {
        while !self.raw.is_empty() && self.rejection.is_none() {
            match self.framing {
                Framing::Head => {
                    let room = MAX_HEAD_BYTES + 1 - self.head.len().min(MAX_HEAD_BYTES);
                    let take = room.min(self.raw.len());
                    if self.head_deadline.is_none() {
                        // A head after the first: its time runs from its first byte.
                        self.head_deadline = Some(Instant::now() + self.settings.header_timeout);
                    }
                    // The head is parsed again only when it may have changed its verdict (a
                    // line end came, or a limit was crossed): a head dribbled a byte at a time
                    // would otherwise be parsed once a byte, quadratic in its length.
                    let before = self.head.len();
                    let line_end = self.raw[..take].contains(&b'\n');
                    self.head.extend(self.raw.drain(..take));
                    let crossed = |limit: usize| before <= limit && self.head.len() > limit;
                    if !line_end && !crossed(MAX_REQUEST_LINE_BYTES) && !crossed(MAX_HEAD_BYTES) {
                        return;
                    }
                    match check_head(&self.head) {
                        Ok(None) => {
                            if !self.raw.is_empty() {
                                // Only when the head is over its limit, which check_head refuses.
                                self.reject(too_large(self.head.len()));
                            }
                            return;
                        }
                        Ok(Some((length, framing))) => {
                            let rest = self.head.split_off(length);
                            self.ready.append(&mut self.head);
                            self.raw.splice(..0, rest);
                            self.framing = framing;
                            self.head_deadline = None;
                        }
                        Err(rejection) => self.reject(rejection),
                    }
                }
                Framing::Length(left) => {
                    let take = (left.min(self.raw.len() as u64)) as usize;
                    self.ready.extend(self.raw.drain(..take));
                    self.framing = match left - take as u64 {
                        0 => Framing::Head,
                        left => Framing::Length(left),
                    };
                }
                Framing::Chunked(Chunk::Data(left)) => {
                    let take = (left.min(self.raw.len() as u64)) as usize;
                    self.ready.extend(self.raw.drain(..take));
                    self.framing = Framing::Chunked(match left - take as u64 {
                        0 => Chunk::DataEnd,
                        left => Chunk::Data(left),
                    });
                }
                Framing::Chunked(chunk) => {
                    // Size lines, line ends and trailers byte by byte, up to the next data.
                    let mut state = Framing::Chunked(chunk);
                    let mut used = 0;
                    for &byte in &self.raw {
                        let Framing::Chunked(chunk) = state else {
                            break;
                        };
                        if matches!(chunk, Chunk::Data(_)) {
                            break;
                        }
                        state = next_chunk_state(chunk, byte);
                        used += 1;
                    }
                    self.ready.extend(self.raw.drain(..used));
                    self.framing = state;
                }
            }
        }
    }

    /// When the reader's time is up, and what then: `Some(true)` a head's 408, `Some(false)`
    /// a quiet close, `None` a recheck.
    fn deadline(&self) -> (Instant, Option<bool>) {
        match self.framing {
            Framing::Head if !self.head.is_empty() => {
                (self.head_deadline.unwrap_or(self.last_activity), Some(true))
            }
            Framing::Head if self.in_flight.load(Ordering::SeqCst) > 0 => {
                (Instant::now() + IN_FLIGHT_RECHECK, None)
            }
            Framing::Head => match self.head_deadline {
                // The first request: the header timeout from the accept.
                Some(deadline) => (deadline, Some(false)),
                None => (self.last_activity + self.settings.idle_timeout, Some(false)),
            },
            _ => (self.last_activity + self.settings.idle_timeout, Some(false)),
        }
    }
}

fn too_large(bytes: usize) -> Rejection {
    Rejection::new(
        StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
        "headers-too-large",
        "Request headers too large",
        format!("the request head is over {bytes} bytes; at most {MAX_HEAD_BYTES} are read (request line and headers)"),
    )
}

fn next_chunk_state(chunk: Chunk, byte: u8) -> Framing {
    let chunk = match (chunk, byte) {
        (Chunk::Size { size: 0, .. }, b'\n') => Chunk::Trailer { line_start: true },
        (Chunk::Size { size, .. }, b'\n') => Chunk::Data(size),
        (Chunk::Size { size, extension }, b) if !extension && b.is_ascii_hexdigit() => {
            let digit = (b as char).to_digit(16).unwrap_or(0) as u64;
            Chunk::Size {
                size: size.saturating_mul(16).saturating_add(digit),
                extension,
            }
        }
        (Chunk::Size { size, .. }, b';') => Chunk::Size {
            size,
            extension: true,
        },
        (size @ Chunk::Size { .. }, _) => size,
        (Chunk::DataEnd, b'\n') => Chunk::Size {
            size: 0,
            extension: false,
        },
        (Chunk::Trailer { line_start: true }, b'\n') => return Framing::Head,
        (Chunk::Trailer { .. }, b'\n') => Chunk::Trailer { line_start: true },
        (Chunk::Trailer { line_start }, b'\r') => Chunk::Trailer { line_start },
        (Chunk::Trailer { .. }, _) => Chunk::Trailer { line_start: false },
        (other, _) => other,
    };
    Framing::Chunked(chunk)
}

/// Checks a head read so far: `Ok(None)` while it is incomplete and within its limits,
/// `Ok(Some((length, framing)))` once whole and valid.
fn check_head(head: &[u8]) -> Result<Option<(usize, Framing)>, Rejection> {
    let line_end = head.iter().position(|&b| b == b'\n');
    let line_length = line_end.unwrap_or(head.len());
    let target = || {
        let line = &head[..line_length.min(200)];
        String::from_utf8_lossy(line)
            .split(' ')
            .nth(1)
            .map(str::to_string)
    };
    if line_length > MAX_REQUEST_LINE_BYTES {
        return Err(Rejection::new(
            StatusCode::URI_TOO_LONG,
            "uri-too-long",
            "URI too long",
            format!("the request line is over {MAX_REQUEST_LINE_BYTES} bytes, the limit (method, target and version)"),
        ));
    }
    let mut headers = [httparse::EMPTY_HEADER; MAX_HEADERS];
    let mut request = httparse::Request::new(&mut headers);
    let parsed = request.parse(head);
    let bad = |detail: String| {
        let mut rejection = Rejection::new(
            StatusCode::BAD_REQUEST,
            "bad-request",
            "Bad request",
            detail,
        );
        rejection.instance = target();
        rejection
    };
    match parsed {
        Ok(httparse::Status::Partial) if head.len() > MAX_HEAD_BYTES => {
            Err(too_large(MAX_HEAD_BYTES))
        }
        Ok(httparse::Status::Partial) => Ok(None),
        Err(httparse::Error::TooManyHeaders) => {
            let mut rejection = Rejection::new(
                StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
                "headers-too-large",
                "Request headers too large",
                format!("more than {MAX_HEADERS} headers"),
            );
            rejection.instance = target();
            Err(rejection)
        }
        Err(e) => {
            let place = match e {
                httparse::Error::HeaderName | httparse::Error::HeaderValue => {
                    " (a header name is a token; a header value has no control bytes such as NUL)"
                }
                _ => "",
            };
            Err(bad(format!("the request head does not parse: {e}{place}")))
        }
        Ok(httparse::Status::Complete(length)) => {
            let mut content_length: Option<u64> = None;
            let mut chunked = false;
            let mut transfer_encoding = false;
            for h in request.headers.iter() {
                if h.name.eq_ignore_ascii_case("content-length") {
                    let value = std::str::from_utf8(h.value)
                        .ok()
                        .and_then(|v| v.trim().parse::<u64>().ok())
                        .ok_or_else(|| {
                            bad(format!(
                                "Content-Length {:?} is not a number of bytes",
                                String::from_utf8_lossy(h.value)
                            ))
                        })?;
                    if content_length.is_some_and(|c| c != value) {
                        return Err(bad("two different Content-Length headers".into()));
                    }
                    content_length = Some(value);
                } else if h.name.eq_ignore_ascii_case("transfer-encoding") {
                    transfer_encoding = true;
                    let value = String::from_utf8_lossy(h.value).to_ascii_lowercase();
                    chunked = value.rsplit(',').next().map(str::trim) == Some("chunked");
                }
            }
            if transfer_encoding && content_length.is_some() {
                return Err(bad(
                    "both Content-Length and Transfer-Encoding: the body's length is ambiguous"
                        .into(),
                ));
            }
            if transfer_encoding && !chunked {
                return Err(bad(
                    "a Transfer-Encoding that does not end in chunked".into()
                ));
            }
            let framing = match (chunked, content_length) {
                (true, _) => Framing::Chunked(Chunk::Size {
                    size: 0,
                    extension: false,
                }),
                (false, Some(n)) if n > 0 => Framing::Length(n),
                _ => Framing::Head,
            };
            Ok(Some((length, framing)))
        }
    }
}

impl AsyncRead for GuardedIo {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        loop {
            if this.ready_start < this.ready.len() {
                let n = buf.remaining().min(this.ready.len() - this.ready_start);
                buf.put_slice(&this.ready[this.ready_start..this.ready_start + n]);
                this.ready_start += n;
                if this.ready_start == this.ready.len() {
                    this.ready.clear();
                    this.ready_start = 0;
                }
                return Poll::Ready(Ok(()));
            }
            if this.rejection.is_some() && this.in_flight.load(Ordering::SeqCst) > 0 {
                // A refused head pipelined after a request still being answered: hyper sees
                // the end only once that answer is done, or it would drop it.
                let at = Instant::now() + IN_FLIGHT_RECHECK;
                this.timer.as_mut().reset(at);
                this.timer_at = Some(at);
                if this.timer.as_mut().poll(cx).is_pending() {
                    return Poll::Pending;
                }
                continue;
            }
            if this.rejection.is_some() || this.closed {
                return Poll::Ready(Ok(())); // the end, as hyper sees it
            }
            if !this.raw.is_empty() {
                this.frame();
                if !this.ready.is_empty() || this.rejection.is_some() {
                    continue;
                }
            }
            let mut chunk = [0u8; 8192];
            let mut read = ReadBuf::new(&mut chunk);
            match Pin::new(&mut this.inner).poll_read(cx, &mut read) {
                Poll::Ready(Ok(())) if read.filled().is_empty() => {
                    this.closed = true;
                }
                Poll::Ready(Ok(())) => {
                    this.raw.extend_from_slice(read.filled());
                    this.last_activity = Instant::now();
                }
                Poll::Ready(Err(e)) => return Poll::Ready(Err(e)),
                Poll::Pending => {
                    let (at, action) = this.deadline();
                    if this.timer_at != Some(at) {
                        this.timer.as_mut().reset(at);
                        this.timer_at = Some(at);
                    }
                    if this.timer.as_mut().poll(cx).is_pending() {
                        return Poll::Pending;
                    }
                    this.timer_at = None;
                    match action {
                        Some(true) => {
                            let rejection = Rejection::new(
                                StatusCode::REQUEST_TIMEOUT,
                                "header-timeout",
                                "Request timeout",
                                format!(
                                    "the request head did not arrive whole within {} s",
                                    this.settings.header_timeout.as_secs_f64()
                                ),
                            );
                            this.reject(rejection);
                        }
                        Some(false) => this.closed = true,
                        None => {}
                    }
                }
            }
        }
    }
}

impl AsyncWrite for GuardedIo {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        this.last_activity = Instant::now();
        Pin::new(&mut this.inner).poll_write(cx, buf)
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        if this.rejection.is_some() {
            // The rejection's answer is written first; the connection closes after it.
            return Poll::Ready(Ok(()));
        }
        Pin::new(&mut this.inner).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn framing(head: &str) -> Result<Option<(usize, Framing)>, StatusCode> {
        check_head(head.as_bytes()).map_err(|r| r.status)
    }

    #[test]
    fn heads_are_framed_or_refused() {
        assert_eq!(framing("GET / HTTP/1.1\r\nhost: x\r\n"), Ok(None));
        assert_eq!(
            framing("GET / HTTP/1.1\r\nhost: x\r\n\r\n"),
            Ok(Some((27, Framing::Head)))
        );
        assert_eq!(
            framing("POST / HTTP/1.1\r\ncontent-length: 5\r\n\r\nhello"),
            Ok(Some((38, Framing::Length(5))))
        );
        assert!(matches!(
            framing("POST / HTTP/1.1\r\ntransfer-encoding: chunked\r\n\r\n"),
            Ok(Some((_, Framing::Chunked(_))))
        ));
        assert_eq!(
            framing("GET / HTTP/1.1\r\nx: a\0b\r\n\r\n"),
            Err(StatusCode::BAD_REQUEST)
        );
        let long = format!("GET /{} HTTP/1.1\r\n", "a".repeat(MAX_REQUEST_LINE_BYTES));
        assert_eq!(framing(&long), Err(StatusCode::URI_TOO_LONG));
        let big = format!("GET / HTTP/1.1\r\nx: {}", "a".repeat(MAX_HEAD_BYTES));
        assert_eq!(
            framing(&big),
            Err(StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE)
        );
        let many: String = (0..=MAX_HEADERS).map(|i| format!("h{i}: v\r\n")).collect();
        assert_eq!(
            framing(&format!("GET / HTTP/1.1\r\n{many}\r\n")),
            Err(StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE)
        );
        assert_eq!(
            framing("POST / HTTP/1.1\r\ncontent-length: 5\r\ntransfer-encoding: chunked\r\n\r\n"),
            Err(StatusCode::BAD_REQUEST)
        );
    }

    #[test]
    fn a_chunked_body_ends_after_its_trailer() {
        let body = b"5;x=y\r\nhello\r\n0\r\nt: v\r\n\r\n";
        let mut state = Framing::Chunked(Chunk::Size {
            size: 0,
            extension: false,
        });
        let mut i = 0;
        while i < body.len() {
            state = match state {
                Framing::Chunked(Chunk::Data(n)) => {
                    i += n as usize;
                    Framing::Chunked(Chunk::DataEnd)
                }
                Framing::Chunked(c) => {
                    let next = next_chunk_state(c, body[i]);
                    i += 1;
                    next
                }
                other => panic!("ended early at {i}: {other:?}"),
            };
        }
        assert_eq!(state, Framing::Head);
    }
}
