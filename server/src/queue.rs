//! The bounded job queue and its pool of worker threads.
//!
//! Scenario runs are CPU-bound, so they run on plain `std` threads, one per core by default,
//! never on the async runtime. The queue holds at most `capacity` jobs waiting; a submission
//! first reserves its slots ([`Queue::try_reserve`]), then stores its jobs, then hands them
//! over ([`Reservation::commit`]), so that a full queue is refused before anything is stored
//! and a stored job always has a place. The store stays the truth: a worker starts a job only
//! if the store moves it from accepted to running, and a cancelled job's late result is
//! refused by the store.
//!
//! Stopping a running job does not wait for the engine: the engine polls its progress callback
//! (which reads the job's stop flag) every so often of work, so a worker stops at its next
//! check, but the job's record moves at once. A watchdog thread fails a job whose time limit
//! has passed the moment it passes (within [`WATCHDOG_TICK`]); DELETE dismisses it in the store
//! at once; a shutdown waits at most its budget for the workers and hands every job still
//! running back to accepted. A worker that finishes after that finds its job no longer
//! running, and the store refuses its result.
//!
//! On a shared store (PostgreSQL) the queue is the store's table: there is no list in memory,
//! each worker thread takes the oldest accepted job with a lease ([`Store::claim`]), renews it
//! with every progress write, and stops when a write finds the lease gone (the job was
//! dismissed, failed, or passed to another worker). Idle workers wait for the store's `NOTIFY`
//! of a new job, or [`SHARED_POLL_INTERVAL`] at most; a reaper thread hands the jobs of dead
//! workers back ([`Store::reap_expired`]). The queue's bound counts the cluster's accepted jobs.

//!
//! By concern: [`run`] (running one job: its progress, its result), [`shared`] (the shared
//! store's claims, its listener and its reaper), [`events`] (waking the status requests that
//! wait for a job to end).

mod events;
mod run;
mod shared;

pub use events::{JobEvents, JobWatch};

pub use run::{plot_part, CSV_PART, SUMMARY_PART};
pub use shared::SHARED_POLL_INTERVAL;

use crate::store::{Status, Store};
use agrivib_scenarios::Scenario;
use shared::worker_id;
use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Jobs waiting to run, at most, by default.
pub const DEFAULT_QUEUE_CAPACITY: usize = 128;
/// The longest a job may run by default, s (queueing time not counted).
pub const DEFAULT_JOB_TIME_LIMIT_S: u64 = 300;
/// How many times a job may be interrupted by the process dying before it is marked failed
/// rather than run again (a job that kills the server must not kill it forever).
pub const MAX_RUN_ATTEMPTS: u32 = 2;
/// Shortest time between two progress writes of one job to the store.
pub const PROGRESS_WRITE_INTERVAL: Duration = Duration::from_millis(250);
/// How often the watchdog looks for jobs past their time limit.
pub const WATCHDOG_TICK: Duration = Duration::from_millis(20);
/// Bounds of the `Retry-After` a full queue answers, s.
const RETRY_AFTER_RANGE_S: (u64, u64) = (1, 60);
/// The run time assumed before any job has finished, ms.
const INITIAL_MEAN_RUN_MS: u64 = 1000;

/// How the queue is sized.
#[derive(Debug, Clone)]
pub struct QueueSettings {
    /// Worker threads.
    pub workers: usize,
    /// Jobs waiting, at most (running ones not counted).
    pub capacity: usize,
    pub job_time_limit: Duration,
}

impl QueueSettings {
    /// One worker per core.
    pub fn default_workers() -> usize {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

impl Default for QueueSettings {
    fn default() -> Self {
        QueueSettings {
            workers: QueueSettings::default_workers(),
            capacity: DEFAULT_QUEUE_CAPACITY,
            job_time_limit: Duration::from_secs(DEFAULT_JOB_TIME_LIMIT_S),
        }
    }
}

/// Why a running job is asked to stop (held in an `AtomicU8` its progress callback reads).
const KEEP_RUNNING: u8 = 0;
const STOP_CANCELLED: u8 = 1;
const STOP_SHUTDOWN: u8 = 2;
const STOP_TIMED_OUT: u8 = 3;

/// A job a worker is running: its stop flag and when its time is up.
struct Running {
    flag: Arc<AtomicU8>,
    /// The job's lease on a shared store.
    lease: Option<String>,
    /// `None` until the store has moved the job to running.
    deadline: Option<Instant>,
}

struct Waiting {
    id: String,
    /// The parsed scenario of a job submitted to this process; `None` for a job recovered from
    /// the store, whose stored scenario is parsed when it runs.
    scenario: Option<Arc<Scenario>>,
    /// A job claimed from a shared store: its lease and its stored scenario (JSON).
    claimed: Option<(String, String)>,
}

#[derive(Default)]
struct State {
    waiting: VecDeque<Waiting>,
    reserved: usize,
    stopping: bool,
    /// Counts the wake-ups of idle workers on a shared store, so that one that came while a
    /// worker was looking is not slept through.
    wakes: u64,
}

/// The queue is full; try again after this many seconds.
#[derive(Debug, Clone, Copy)]
pub struct QueueFull {
    pub retry_after_s: u64,
}

/// Counts for `/healthz`.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
pub struct QueueSnapshot {
    pub waiting: usize,
    pub running: usize,
    pub capacity: usize,
    pub workers: usize,
}

pub struct Queue {
    store: Arc<Store>,
    settings: QueueSettings,
    state: Mutex<State>,
    wake: Condvar,
    running: Mutex<HashMap<String, Running>>,
    mean_run_ms: AtomicU64,
    workers: Mutex<Vec<JoinHandle<()>>>,
    watchdog: Mutex<Option<JoinHandle<()>>>,
    /// This process's name in a shared store's leases: host and pid.
    worker_id: String,
    /// The status requests waiting for a job to end (`Prefer: wait`).
    events: Arc<JobEvents>,
}

/// Runs blocking store work from wherever this is called: on the async runtime it leaves
/// the runtime's thread for the call (the handlers call [`Queue::snapshot`] there).
fn off_runtime<T>(work: impl FnOnce() -> T) -> T {
    match tokio::runtime::Handle::try_current() {
        Ok(handle) if handle.runtime_flavor() == tokio::runtime::RuntimeFlavor::MultiThread => {
            tokio::task::block_in_place(work)
        }
        _ => work(),
    }
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Slots held in the queue for jobs being stored; released on drop unless committed.
pub struct Reservation<'a> {
    queue: &'a Queue,
    slots: usize,
}

impl Reservation<'_> {
    /// Hands the stored jobs to the workers (at most the reserved number).
    pub fn commit(mut self, jobs: Vec<(String, Arc<Scenario>)>) {
        let mut state = lock(&self.queue.state);
        let count = jobs.len().min(self.slots);
        state.reserved -= self.slots;
        self.slots = 0;
        // On a shared store the workers take the jobs from the store (the insert announced
        // them); the list is the SQLite store's queue.
        if !self.queue.store.is_shared() {
            state
                .waiting
                .extend(jobs.into_iter().take(count).map(|(id, scenario)| Waiting {
                    id,
                    scenario: Some(scenario),
                    claimed: None,
                }));
        }
        drop(state);
        self.queue.wake.notify_all();
    }
}

impl Drop for Reservation<'_> {
    fn drop(&mut self) {
        if self.slots > 0 {
            lock(&self.queue.state).reserved -= self.slots;
        }
    }
}

impl Queue {
    /// Recovers the jobs of the last run from the store, queues them, and starts the workers.
    pub fn start(
        store: Arc<Store>,
        settings: QueueSettings,
    ) -> Result<Arc<Queue>, crate::store::StoreError> {
        let recovery = store.recover(MAX_RUN_ATTEMPTS)?;
        if recovery.restarted + recovery.failed + recovery.queued.len() > 0 {
            crate::note!(
                "agrivib: recovered {} queued jobs ({} interrupted while running, run again; \
                 {} marked failed)",
                recovery.queued.len(),
                recovery.restarted,
                recovery.failed
            );
        }
        let state = State {
            // Recovered jobs were accepted before: they are queued even beyond the capacity.
            waiting: recovery
                .queued
                .into_iter()
                .map(|id| Waiting {
                    id,
                    scenario: None,
                    claimed: None,
                })
                .collect(),
            ..State::default()
        };
        // A shared store's server may run no worker (API only); an SQLite one runs its jobs.
        let workers = if store.is_shared() {
            settings.workers
        } else {
            settings.workers.max(1)
        };
        let queue = Arc::new(Queue {
            store,
            settings: QueueSettings {
                workers,
                ..settings
            },
            state: Mutex::new(state),
            wake: Condvar::new(),
            running: Mutex::new(HashMap::new()),
            mean_run_ms: AtomicU64::new(INITIAL_MEAN_RUN_MS),
            workers: Mutex::new(Vec::new()),
            watchdog: Mutex::new(None),
            worker_id: worker_id(),
            events: Arc::default(),
        });
        let handles = (0..queue.settings.workers)
            .map(|i| {
                let queue = Arc::clone(&queue);
                std::thread::Builder::new()
                    .name(format!("agrivib-worker-{i}"))
                    .spawn(move || queue.work())
                    .expect("spawn a worker thread")
            })
            .collect();
        *lock(&queue.workers) = handles;
        let watchdog = {
            let queue = Arc::clone(&queue);
            std::thread::Builder::new()
                .name("agrivib-watchdog".into())
                .spawn(move || queue.watch_time_limits())
                .expect("spawn the watchdog thread")
        };
        *lock(&queue.watchdog) = Some(watchdog);
        if queue.store.is_shared() {
            queue.start_shared_threads();
        }
        Ok(queue)
    }

    pub fn settings(&self) -> &QueueSettings {
        &self.settings
    }

    /// The status requests waiting for a job to end; woken when a job ends in this process
    /// (on a shared store, a job another process ends wakes nobody here).
    pub fn events(&self) -> &Arc<JobEvents> {
        &self.events
    }

    /// Holds `slots` places in the queue, or says when to try again.
    pub fn try_reserve(&self, slots: usize) -> Result<Reservation<'_>, QueueFull> {
        // The cluster's accepted jobs on a shared store (when it cannot be read, the insert
        // that follows says why).
        let shared_waiting = if self.store.is_shared() {
            self.store.waiting().unwrap_or(0) as usize
        } else {
            0
        };
        let mut state = lock(&self.state);
        let taken = state.waiting.len() + state.reserved + shared_waiting;
        if state.stopping || taken + slots > self.settings.capacity {
            return Err(QueueFull {
                retry_after_s: self.retry_after_s(taken),
            });
        }
        state.reserved += slots;
        Ok(Reservation { queue: self, slots })
    }

    /// The time for the workers to get through `waiting` jobs, from the mean run time.
    fn retry_after_s(&self, waiting: usize) -> u64 {
        let mean_ms = self.mean_run_ms.load(Ordering::Relaxed);
        let workers = self.settings.workers.max(1) as u64;
        let estimate = (waiting as u64 * mean_ms).div_ceil(workers * 1000);
        estimate.clamp(RETRY_AFTER_RANGE_S.0, RETRY_AFTER_RANGE_S.1)
    }

    /// After the store dismissed a job that was `before`: takes it off the queue, or asks its
    /// worker to stop.
    pub fn cancel(&self, id: &str, before: Status) {
        match before {
            Status::Accepted => lock(&self.state).waiting.retain(|w| w.id != id),
            Status::Running => {
                if let Some(job) = lock(&self.running).get(id) {
                    job.flag.store(STOP_CANCELLED, Ordering::SeqCst);
                }
            }
            _ => {}
        }
        // The store has it dismissed already.
        self.events.ended(id);
    }

    pub fn snapshot(&self) -> QueueSnapshot {
        let waiting = if self.store.is_shared() {
            off_runtime(|| self.store.waiting()).unwrap_or(0) as usize
        } else {
            lock(&self.state).waiting.len()
        };
        QueueSnapshot {
            waiting,
            running: lock(&self.running).len(),
            capacity: self.settings.capacity,
            workers: self.settings.workers,
        }
    }

    /// Stops the workers within `budget`: running jobs are asked to stop and put back to
    /// accepted; waiting jobs stay accepted in the store for the next start. A worker still
    /// computing when the budget is spent is left behind (the process is about to exit): its
    /// job is handed back here, and its late result is refused by the store.
    pub fn shutdown(&self, budget: Duration) {
        let deadline = Instant::now() + budget;
        lock(&self.state).stopping = true;
        self.wake.notify_all();
        for job in lock(&self.running).values() {
            // A job already cancelled or timed out keeps that outcome.
            let _ = job.flag.compare_exchange(
                KEEP_RUNNING,
                STOP_SHUTDOWN,
                Ordering::SeqCst,
                Ordering::SeqCst,
            );
        }
        let mut handles = std::mem::take(&mut *lock(&self.workers));
        handles.extend(lock(&self.watchdog).take());
        while Instant::now() < deadline && handles.iter().any(|h| !h.is_finished()) {
            std::thread::sleep(Duration::from_millis(5));
        }
        let (finished, left): (Vec<_>, Vec<_>) = handles.into_iter().partition(|h| h.is_finished());
        for handle in finished {
            handle.join().ok();
        }
        if !left.is_empty() {
            let ids: Vec<(String, Option<String>)> = lock(&self.running)
                .iter()
                .map(|(id, job)| (id.clone(), job.lease.clone()))
                .collect();
            for (id, lease) in &ids {
                if let Err(e) = self.store.release(id, lease.as_deref()) {
                    eprintln!("agrivib: job {id}: could not hand it back: {e}");
                }
            }
            eprintln!(
                "agrivib: {} jobs still computing after {} ms; handed back to accepted",
                ids.len(),
                budget.as_millis()
            );
        }
    }

    /// Fails every running job whose time limit has passed, until the queue stops.
    fn watch_time_limits(&self) {
        while !lock(&self.state).stopping {
            std::thread::sleep(WATCHDOG_TICK);
            let now = Instant::now();
            let late: Vec<(String, Option<String>)> = lock(&self.running)
                .iter()
                .filter(|(_, job)| job.deadline.is_some_and(|d| now >= d))
                .filter(|(_, job)| {
                    job.flag
                        .compare_exchange(
                            KEEP_RUNNING,
                            STOP_TIMED_OUT,
                            Ordering::SeqCst,
                            Ordering::SeqCst,
                        )
                        .is_ok()
                })
                .map(|(id, job)| (id.clone(), job.lease.clone()))
                .collect();
            for (id, lease) in late {
                let reason = self.time_limit_reason();
                if let Err(e) = self.store.fail_held(&id, lease.as_deref(), &reason) {
                    eprintln!("agrivib: job {id}: {e}");
                }
                self.events.ended(&id);
            }
        }
    }

    fn time_limit_reason(&self) -> String {
        format!(
            "the job exceeded its time limit of {} s",
            self.settings.job_time_limit.as_secs_f64()
        )
    }

    fn work(&self) {
        loop {
            let Some(next) = self.next_job() else {
                return;
            };
            let lease = next.claimed.as_ref().map(|(lease, _)| lease.clone());
            let flag = Arc::new(AtomicU8::new(KEEP_RUNNING));
            // Registered before the store moves the job to running, so that a cancel that sees
            // it running always finds the flag.
            lock(&self.running).insert(
                next.id.clone(),
                Running {
                    flag: Arc::clone(&flag),
                    lease: lease.clone(),
                    deadline: None,
                },
            );
            if lock(&self.state).stopping {
                // Shutting down: the job stays (or goes back to) accepted in the store.
                lock(&self.running).remove(&next.id);
                if let Some(lease) = &lease {
                    if let Err(e) = self.store.release(&next.id, Some(lease)) {
                        crate::note!("agrivib: job {}: could not hand it back: {e}", next.id);
                    }
                }
                return;
            }
            if let Err(e) = self.execute(&next, &flag) {
                if lease.is_some() {
                    // The shared store is out of reach: the job's lease passes and it runs
                    // again, here or on another worker.
                    crate::note!("agrivib: job {}: {e}; left to its lease", next.id);
                } else {
                    // The store refused a step of the job's life (the disk): the job must not
                    // stay accepted or running with no worker on it.
                    crate::note!("agrivib: job {}: {e}", next.id);
                    let reason = format!("the store could not record this job's progress: {e}");
                    if self.store.fail(&next.id, &reason).is_err() {
                        self.store.defer_failure(&next.id, &reason);
                    }
                }
            }
            lock(&self.running).remove(&next.id);
            // Whatever its end (a result, a failure, handed back at a shutdown), it is in the
            // store now.
            self.events.ended(&next.id);
        }
    }

    /// The next job to run; `None` once the queue stops.
    fn next_job(&self) -> Option<Waiting> {
        if self.store.is_shared() {
            return self.next_claim();
        }
        let mut state = lock(&self.state);
        loop {
            if state.stopping {
                return None;
            }
            if let Some(next) = state.waiting.pop_front() {
                return Some(next);
            }
            state = self
                .wake
                .wait(state)
                .unwrap_or_else(|poisoned| poisoned.into_inner());
        }
    }

    /// Keeps a moving mean of run times for the `Retry-After` estimate.
    fn record_run_time(&self, elapsed: Duration) {
        let sample = elapsed.as_millis().min(u64::MAX as u128) as u64;
        let _ = self
            .mean_run_ms
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |mean| {
                Some((mean * 4 + sample) / 5)
            });
    }
}
