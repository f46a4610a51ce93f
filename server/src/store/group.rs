//! The SQLite store's one writer, with group commit.
//!
//! Every commit of the store is on disk when it returns (`synchronous = FULL`): one `fdatasync`
//! of the WAL, a few ms on an ordinary disk, paid by whoever waits for it. Writes that come at
//! the same moment share one: callers hand their write to the writer thread, which takes every
//! write queued at that moment, runs each in a `SAVEPOINT` of its own inside one transaction (so
//! that one's failure undoes only its own changes), commits once, and only then answers each
//! caller with its own result. A caller waits until its group is committed, so a write is as
//! durable when its call returns as with a commit of its own.
//!
//! Work that cannot run inside a transaction (a WAL checkpoint, incremental VACUUM) is handed
//! over the same way and runs alone, between groups; work that no caller waits for (the
//! checkpoint after a large result) runs once no write is waiting, so that it does not hold
//! up the writes queued behind it.

use rusqlite::{ffi, Connection};
use std::any::Any;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;

/// The most writes one transaction takes; the rest go in the next one. Bounds how long a
/// group holds its first caller (a group of small writes takes well under a millisecond
/// beside its commit).
const MAX_GROUP: usize = 512;

/// What a write gave: its own result, or the payload of its panic (raised again in the caller).
type Outcome<R> = Result<rusqlite::Result<R>, Box<dyn Any + Send>>;

/// A write queued for the writer, of any result type.
trait Write: Send {
    /// Runs the write on the group's transaction, in its savepoint.
    fn run(&mut self, connection: &Connection);
    /// Answers the caller: its write's result if `committed` is `Ok`, else the commit's error.
    fn answer(self: Box<Self>, committed: Result<(), &rusqlite::Error>);
}

struct Pending<F, R> {
    work: Option<F>,
    outcome: Option<Outcome<R>>,
    reply: mpsc::SyncSender<Outcome<R>>,
}

impl<F, R> Write for Pending<F, R>
where
    F: FnOnce(&Connection) -> rusqlite::Result<R> + Send,
    R: Send,
{
    fn run(&mut self, connection: &Connection) {
        let Some(work) = self.work.take() else {
            return;
        };
        self.outcome = Some(in_savepoint(connection, work));
    }

    fn answer(self: Box<Self>, committed: Result<(), &rusqlite::Error>) {
        let outcome = match (self.outcome, committed) {
            // A panic is raised in the caller whatever became of the group.
            (Some(Err(panic)), _) => Err(panic),
            (Some(Ok(Err(own))), _) => Ok(Err(own)),
            (Some(Ok(Ok(value))), Ok(())) => Ok(Ok(value)),
            (Some(Ok(Ok(_))), Err(e)) => Ok(Err(copy_error(e))),
            (None, Err(e)) => Ok(Err(copy_error(e))),
            (None, Ok(())) => Ok(Err(writer_error("the write was never run"))),
        };
        // The caller may be gone (its thread panicked); nothing to tell then.
        self.reply.send(outcome).ok();
    }
}

/// Runs `work` in a savepoint: kept when it succeeds, undone when it fails or panics.
fn in_savepoint<F, R>(connection: &Connection, work: F) -> Outcome<R>
where
    F: FnOnce(&Connection) -> rusqlite::Result<R>,
{
    if let Err(e) = connection.execute_batch("SAVEPOINT write") {
        return Ok(Err(e));
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| work(connection)));
    let kept = matches!(outcome, Ok(Ok(_)));
    // When a failure has already rolled the whole transaction back (SQLite does for a full
    // disk or an I/O error) there is no savepoint left to end: the group sees that.
    if !connection.is_autocommit() {
        let end = if kept {
            "RELEASE write"
        } else {
            "ROLLBACK TO write; RELEASE write"
        };
        if let Err(e) = connection.execute_batch(end) {
            return match outcome {
                Ok(_) => Ok(Err(e)),
                panic => panic,
            };
        }
    }
    outcome
}

/// The same SQLite error again, for each caller of a group whose commit failed (the codes kept:
/// they tell disk trouble from the rest).
fn copy_error(e: &rusqlite::Error) -> rusqlite::Error {
    match e {
        rusqlite::Error::SqliteFailure(code, message) => {
            rusqlite::Error::SqliteFailure(*code, message.clone())
        }
        other => rusqlite::Error::SqliteFailure(
            ffi::Error::new(ffi::SQLITE_ERROR),
            Some(other.to_string()),
        ),
    }
}

fn writer_error(what: &str) -> rusqlite::Error {
    rusqlite::Error::SqliteFailure(
        ffi::Error::new(ffi::SQLITE_ERROR),
        Some(format!("the store's writer: {what}")),
    )
}

enum Request {
    /// A write, run with the others queued at that moment in one transaction.
    Grouped(Box<dyn Write>),
    /// Work that runs outside any transaction, alone.
    Alone(Box<dyn FnOnce(&mut Connection) + Send>),
    /// Work that runs outside any transaction once no request is waiting; the same work
    /// asked for again before it ran runs once.
    WhenIdle(IdleWork),
}

/// Work for the writer's idle moments, and what it is (to run it once).
pub struct IdleWork {
    pub name: &'static str,
    pub work: Box<dyn FnOnce(&mut Connection) + Send>,
}

/// The one connection that writes the store, on a thread of its own.
pub struct GroupWriter {
    requests: Option<mpsc::Sender<Request>>,
    thread: Option<JoinHandle<()>>,
    counts: Arc<Counts>,
}

/// What the writer has been given and done, for the tests to see the groups.
#[derive(Default)]
struct Counts {
    /// Requests handed to the writer.
    sent: AtomicU64,
    /// Transactions committed.
    commits: AtomicU64,
}

impl GroupWriter {
    /// Starts the writer on `connection` (which must not be in a transaction).
    pub fn start(connection: Connection) -> std::io::Result<GroupWriter> {
        let (requests, queued) = mpsc::channel();
        let counts = Arc::new(Counts::default());
        let writer_counts = Arc::clone(&counts);
        let thread = std::thread::Builder::new()
            .name("agrivib-store-writer".to_string())
            .spawn(move || serve(connection, queued, &writer_counts))?;
        Ok(GroupWriter {
            requests: Some(requests),
            thread: Some(thread),
            counts,
        })
    }

    /// Runs `work` in the next group's transaction and returns its result once the group is
    /// committed (on disk). An `Err` from `work` undoes its own changes only; a failed commit
    /// is every write's error. A panic in `work` is raised here, its changes undone.
    pub fn write<R, F>(&self, work: F) -> rusqlite::Result<R>
    where
        F: FnOnce(&Connection) -> rusqlite::Result<R> + Send + 'static,
        R: Send + 'static,
    {
        let (reply, answer) = mpsc::sync_channel(1);
        let pending = Pending {
            work: Some(work),
            outcome: None,
            reply,
        };
        self.send(Request::Grouped(Box::new(pending)))?;
        match answer.recv() {
            Ok(Ok(result)) => result,
            Ok(Err(panic)) => resume_unwind(panic),
            Err(_) => Err(writer_error("stopped before answering")),
        }
    }

    /// Runs `work` on the connection outside any transaction, between groups.
    pub fn alone<R, F>(&self, work: F) -> rusqlite::Result<R>
    where
        F: FnOnce(&mut Connection) -> R + Send + 'static,
        R: Send + 'static,
    {
        let (reply, answer) = mpsc::sync_channel(1);
        self.send(Request::Alone(Box::new(move |connection| {
            let outcome = catch_unwind(AssertUnwindSafe(|| work(connection)));
            reply.send(outcome).ok();
        })))?;
        match answer.recv() {
            Ok(Ok(result)) => Ok(result),
            Ok(Err(panic)) => resume_unwind(panic),
            Err(_) => Err(writer_error("stopped before answering")),
        }
    }

    /// Runs `work` outside any transaction once no write is waiting (nobody waits for it).
    pub fn when_idle(&self, work: IdleWork) {
        // A writer that stopped has nothing left to tidy.
        self.send(Request::WhenIdle(work)).ok();
    }

    fn send(&self, request: Request) -> rusqlite::Result<()> {
        self.requests
            .as_ref()
            .and_then(|requests| requests.send(request).ok())
            .ok_or_else(|| writer_error("stopped"))?;
        self.counts.sent.fetch_add(1, Ordering::SeqCst);
        Ok(())
    }
}

impl Drop for GroupWriter {
    /// Waits for the writer to answer what is queued and close the connection (which
    /// checkpoints the WAL), so that the store's directory lock outlives it.
    fn drop(&mut self) {
        drop(self.requests.take());
        if let Some(thread) = self.thread.take() {
            thread.join().ok();
        }
    }
}

/// The writer's loop: a group of every write queued at the moment, or one piece of work alone;
/// the idle work once nothing is queued.
fn serve(mut connection: Connection, queued: mpsc::Receiver<Request>, counts: &Counts) {
    let mut next = None;
    let mut idle: Vec<IdleWork> = Vec::new();
    loop {
        let first = match next.take() {
            Some(request) => request,
            None => match queued.try_recv() {
                Ok(request) => request,
                Err(mpsc::TryRecvError::Empty) if !idle.is_empty() => {
                    idle.drain(..).for_each(|w| (w.work)(&mut connection));
                    continue;
                }
                Err(_) => match queued.recv() {
                    Ok(request) => request,
                    Err(mpsc::RecvError) => break,
                },
            },
        };
        let mut group = match first {
            Request::Alone(work) => {
                work(&mut connection);
                continue;
            }
            Request::WhenIdle(work) => {
                if idle.iter().all(|w| w.name != work.name) {
                    idle.push(work);
                }
                continue;
            }
            Request::Grouped(write) => vec![write],
        };
        while group.len() < MAX_GROUP {
            match queued.try_recv() {
                Ok(Request::Grouped(write)) => group.push(write),
                Ok(other) => {
                    next = Some(other);
                    break;
                }
                Err(_) => break,
            }
        }
        commit_group(&connection, group, &counts.commits);
    }
    // The store is closing: what was left for an idle moment is done now.
    idle.drain(..).for_each(|w| (w.work)(&mut connection));
}

/// Runs the group's writes in one transaction, commits it, and answers each caller. A commit
/// is counted in `commits` before any caller is answered, so that a caller who has its answer
/// sees its commit counted.
fn commit_group(connection: &Connection, group: Vec<Box<dyn Write>>, commits: &AtomicU64) {
    let mut ran: Vec<Box<dyn Write>> = Vec::with_capacity(group.len());
    for mut write in group {
        if connection.is_autocommit() {
            if let Err(e) = connection.execute_batch("BEGIN IMMEDIATE") {
                write.answer(Err(&e));
                continue;
            }
        }
        write.run(connection);
        ran.push(write);
        if connection.is_autocommit() {
            // The last write's failure rolled the whole transaction back (a full disk, an I/O
            // error): the writes before it in the group are undone too, and say so. The rest
            // of the group starts a new transaction.
            let undone = writer_error(
                "the transaction was rolled back by another write's failure (the disk?)",
            );
            let last = ran.pop();
            ran.drain(..).for_each(|w| w.answer(Err(&undone)));
            if let Some(last) = last {
                last.answer(Err(&undone));
            }
        }
    }
    if ran.is_empty() {
        return;
    }
    let committed = connection.execute_batch("COMMIT");
    if committed.is_err() && !connection.is_autocommit() {
        connection.execute_batch("ROLLBACK").ok();
    }
    let committed = committed.as_ref().map(|_| ());
    if committed.is_ok() {
        commits.fetch_add(1, Ordering::SeqCst);
    }
    for write in ran {
        write.answer(committed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn memory() -> Connection {
        let connection = Connection::open_in_memory().unwrap();
        connection
            .execute_batch("CREATE TABLE t (name TEXT PRIMARY KEY)")
            .unwrap();
        connection
    }

    /// A write of the group as the writer holds it, and where its answer comes.
    fn queued<R: Send + 'static>(
        work: impl FnOnce(&Connection) -> rusqlite::Result<R> + Send + 'static,
    ) -> (Box<dyn Write>, mpsc::Receiver<Outcome<R>>) {
        let (reply, answer) = mpsc::sync_channel(1);
        let pending = Pending {
            work: Some(work),
            outcome: None,
            reply,
        };
        (Box::new(pending), answer)
    }

    fn insert(name: &'static str) -> impl FnOnce(&Connection) -> rusqlite::Result<usize> + Send {
        move |c| c.execute("INSERT INTO t (name) VALUES (?1)", [name])
    }

    fn names(connection: &Connection) -> Vec<String> {
        let mut statement = connection
            .prepare("SELECT name FROM t ORDER BY name")
            .unwrap();
        let names = statement
            .query_map([], |row| row.get(0))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        names
    }

    #[test]
    fn a_failing_write_in_a_group_undoes_only_its_own_changes() {
        let connection = memory();
        let (a, a_answer) = queued(insert("a"));
        // b writes a row, then fails: its row must go, a's and c's stay.
        let (b, b_answer) = queued(|c: &Connection| {
            c.execute("INSERT INTO t (name) VALUES ('b')", [])?;
            c.execute("INSERT INTO t (name) VALUES ('a')", [])
        });
        let (c, c_answer) = queued(insert("c"));
        commit_group(&connection, vec![a, b, c], &AtomicU64::new(0));
        assert_eq!(a_answer.recv().unwrap().unwrap().unwrap(), 1);
        let b_error = b_answer.recv().unwrap().unwrap().unwrap_err();
        assert_eq!(
            b_error.sqlite_error_code(),
            Some(rusqlite::ErrorCode::ConstraintViolation),
            "{b_error}"
        );
        assert_eq!(c_answer.recv().unwrap().unwrap().unwrap(), 1);
        assert!(connection.is_autocommit(), "the group's transaction ended");
        assert_eq!(names(&connection), ["a", "c"]);
    }

    #[test]
    fn a_failed_commit_is_every_writes_error_and_keeps_none_of_them() {
        let connection = memory();
        // A deferred foreign key is checked at COMMIT: one dangling row fails the commit.
        connection
            .execute_batch(
                "PRAGMA foreign_keys = ON;
                 CREATE TABLE child (parent TEXT REFERENCES t (name) DEFERRABLE INITIALLY DEFERRED)",
            )
            .unwrap();
        let (a, a_answer) = queued(insert("a"));
        let (dangling, dangling_answer) =
            queued(|c: &Connection| c.execute("INSERT INTO child VALUES ('nobody')", []));
        commit_group(&connection, vec![a, dangling], &AtomicU64::new(0));
        for answer in [a_answer, dangling_answer] {
            let error = answer.recv().unwrap().unwrap().unwrap_err();
            assert_eq!(
                error.sqlite_error_code(),
                Some(rusqlite::ErrorCode::ConstraintViolation),
                "{error}"
            );
        }
        assert!(
            connection.is_autocommit(),
            "the failed transaction was rolled back"
        );
        assert!(names(&connection).is_empty());
    }

    #[test]
    fn writes_queued_while_the_writer_is_busy_share_one_commit_and_each_gets_its_own_answer() {
        const WRITES: u64 = 24;
        let writer = GroupWriter::start(memory()).unwrap();
        let (release, released) = mpsc::channel::<()>();
        std::thread::scope(|scope| {
            let writer = &writer;
            // Holds the writer until every write below is queued.
            let busy = scope.spawn(move || writer.alone(move |_| released.recv().ok()));
            while writer.counts.sent.load(Ordering::SeqCst) < 1 {
                std::thread::yield_now();
            }
            let writes: Vec<_> = (0..WRITES)
                .map(|n| {
                    scope.spawn(move || {
                        writer.write(move |c: &Connection| {
                            c.execute("INSERT INTO t (name) VALUES (?1)", [format!("w{n:02}")])?;
                            Ok(n)
                        })
                    })
                })
                .collect();
            while writer.counts.sent.load(Ordering::SeqCst) < 1 + WRITES {
                std::thread::yield_now();
            }
            release.send(()).unwrap();
            busy.join().unwrap().unwrap();
            for (n, write) in writes.into_iter().enumerate() {
                assert_eq!(
                    write.join().unwrap().unwrap(),
                    n as u64,
                    "write {n}'s own answer"
                );
            }
        });
        assert_eq!(
            writer.counts.commits.load(Ordering::SeqCst),
            1,
            "one commit for the group"
        );
        let rows: i64 = writer
            .alone(|c| c.query_row("SELECT COUNT(*) FROM t", [], |r| r.get(0)))
            .unwrap()
            .unwrap();
        assert_eq!(rows, WRITES as i64);
    }

    #[test]
    fn a_panicking_write_is_raised_in_its_caller_and_undone_alone() {
        let dir = std::env::temp_dir().join(format!("agrivib-group-panic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.sqlite3");
        let connection = Connection::open(&path).unwrap();
        connection
            .execute_batch("CREATE TABLE t (name TEXT PRIMARY KEY)")
            .unwrap();
        let writer = GroupWriter::start(connection).unwrap();
        let panicked = catch_unwind(AssertUnwindSafe(|| {
            writer.write(|c: &Connection| -> rusqlite::Result<()> {
                c.execute("INSERT INTO t (name) VALUES ('lost')", [])?;
                panic!("the write's own panic")
            })
        }));
        let payload = panicked.expect_err("the panic reaches the caller");
        assert_eq!(
            payload.downcast_ref::<&str>(),
            Some(&"the write's own panic")
        );
        assert_eq!(
            writer.write(insert("kept")).unwrap(),
            1,
            "the writer goes on"
        );
        drop(writer);
        assert_eq!(names(&Connection::open(&path).unwrap()), ["kept"]);
        std::fs::remove_dir_all(dir).ok();
    }
}
