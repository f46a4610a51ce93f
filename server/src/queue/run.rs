//! Running one job: its scenario (as submitted, or as stored), its progress writes (which on a
//! shared store renew its lease and find out when the job left this worker), and its result
//! with the parts a plot or a batch summary reads.

use super::{
    lock, Queue, Waiting, KEEP_RUNNING, PROGRESS_WRITE_INTERVAL, SHARED_POLL_INTERVAL,
    STOP_CANCELLED, STOP_SHUTDOWN, STOP_TIMED_OUT,
};
use crate::store::space::Stored;
use agrivib_scenarios::{channel_extract, run, RunError, Scenario, ScenarioResult};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long a result write to a shared store that cannot be reached is retried, at most, before
/// the job is left to its lease (another worker runs it again).
const RESULT_WRITE_RETRY: Duration = Duration::from_secs(120);

impl Queue {
    pub(super) fn execute(
        &self,
        job: &Waiting,
        flag: &AtomicU8,
    ) -> Result<(), crate::store::StoreError> {
        let id = job.id.as_str();
        let lease = job.claimed.as_ref().map(|(lease, _)| lease.as_str());
        // A claimed job is running already; a local one starts unless dismissed meanwhile.
        if lease.is_none() && !self.store.start(id)? {
            return Ok(());
        }
        let parsed = match (&job.scenario, &job.claimed) {
            (Some(scenario), _) => Ok(Arc::clone(scenario)),
            (None, Some((_, text))) => parse_stored_scenario(text).map(Arc::new),
            (None, None) => self.stored_scenario(id).map(Arc::new),
        };
        let scenario = match parsed {
            Ok(scenario) => scenario,
            Err(reason) => {
                self.store.fail_held(id, lease, &reason)?;
                return Ok(());
            }
        };
        let started = Instant::now();
        if let Some(job) = lock(&self.running).get_mut(id) {
            job.deadline = Some(started + self.settings.job_time_limit);
        }
        let mut last_write = started;
        let mut last_progress = 0u8;
        let store = &self.store;
        // On a shared store every write renews the lease, so one is made every interval even
        // when the progress has not moved.
        let shared = lease.is_some();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            run(&scenario, &mut |fraction: f64| {
                if flag.load(Ordering::Relaxed) != KEEP_RUNNING {
                    return false;
                }
                let now = Instant::now();
                let progress = (fraction * 100.0).clamp(0.0, 100.0) as u8;
                if (progress > last_progress || shared)
                    && now.duration_since(last_write) >= PROGRESS_WRITE_INTERVAL
                {
                    // A lost progress write is not worth failing the job for.
                    match store.heartbeat(id, lease, progress) {
                        Ok(true) => {
                            last_write = now;
                            last_progress = progress;
                        }
                        Ok(false) => {
                            crate::note!(
                                "agrivib: job {id}: no longer this worker's (dismissed, failed, or \
                                 its lease passed to another worker); stopped"
                            );
                            // Whoever moved the job recorded its outcome.
                            flag.compare_exchange(
                                KEEP_RUNNING,
                                STOP_CANCELLED,
                                Ordering::SeqCst,
                                Ordering::SeqCst,
                            )
                            .ok();
                            return false;
                        }
                        // The shared store is out of reach: try again next interval.
                        Err(_) if shared => last_write = now,
                        Err(_) => {}
                    }
                }
                true
            })
        }));
        self.record_run_time(started.elapsed());
        match outcome {
            Ok(Ok(result)) => match serde_json::to_string(&result)
                .and_then(|body| Ok((body, result_parts(&result)?)))
            {
                Ok((body, parts)) => self.store_result(id, lease, &body, &parts),
                Err(e) => {
                    self.store.fail_held(
                        id,
                        lease,
                        &format!("internal error: the result does not serialise: {e}"),
                    )?;
                }
            },
            // Dismissed or failed in the store already by whoever set the flag.
            Ok(Err(RunError::Cancelled)) => match flag.load(Ordering::SeqCst) {
                STOP_CANCELLED | STOP_TIMED_OUT => {}
                STOP_SHUTDOWN => self.store.release(id, lease)?,
                _ => {
                    self.store
                        .fail_held(id, lease, "the run stopped without finishing")?;
                }
            },
            Ok(Err(RunError::Failed(reason))) => {
                self.store.fail_held(id, lease, &reason)?;
            }
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                self.store.fail_held(
                    id,
                    lease,
                    &format!("internal error: the run panicked: {what}"),
                )?;
            }
        }
        Ok(())
    }

    /// Stores a result; one that cannot be stored (over a limit, the quota, the disk's room,
    /// or the write fails) fails its job with the reason: never a job left running.
    /// On a shared store the write is retried while the database is out of reach (for
    /// [`RESULT_WRITE_RETRY`] at most), and a result that comes after the job left this
    /// worker's lease is discarded, with a line on stderr.
    fn store_result(&self, id: &str, lease: Option<&str>, body: &str, parts: &[(String, String)]) {
        let first_try = Instant::now();
        let reason = loop {
            match self.store.succeed_held(id, lease, body, parts) {
                Ok(Stored::Stored) => return,
                Ok(Stored::Dismissed) => {
                    if lease.is_some() {
                        crate::note!(
                            "agrivib: job {id}: the job left this worker before its result came \
                             (dismissed, failed, or its lease expired and another worker took \
                             it): the late result is discarded"
                        );
                    }
                    return;
                }
                Ok(Stored::Refused(reason)) => {
                    break format!("the result was not stored: {reason}")
                }
                Err(e)
                    if lease.is_some()
                        && e.is_disk_trouble()
                        && first_try.elapsed() < RESULT_WRITE_RETRY =>
                {
                    std::thread::sleep(SHARED_POLL_INTERVAL);
                }
                Err(e) => break format!("the result could not be stored: {e}"),
            }
        };
        crate::note!("agrivib: job {id}: {reason}");
        if let Err(e) = self.store.fail_held(id, lease, &reason) {
            // The disk refused that too: the job reads as failed, and the store's probe writes
            // it when the disk takes writes again (or the next start runs it again).
            crate::note!("agrivib: job {id}: recording its failure: {e}");
            self.store.defer_failure(id, &reason);
        }
    }

    /// The scenario of a recovered job, parsed again from the store.
    fn stored_scenario(&self, id: &str) -> Result<Scenario, String> {
        let text = self
            .store
            .scenario(id)
            .map_err(|e| e.to_string())?
            .ok_or("the job's scenario is missing from the store")?;
        parse_stored_scenario(&text)
    }
}

/// A scenario as stored with its job (JSON), parsed and checked again.
fn parse_stored_scenario(text: &str) -> Result<Scenario, String> {
    let document: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("the stored scenario is not JSON: {e}"))?;
    Scenario::from_value(&document)
        .map_err(|e| format!("the stored scenario is no longer valid: {e}"))
}

/// Name of the stored part a channel's plot reads ([`result_parts`]).
pub fn plot_part(channel: &str) -> String {
    format!("plot/{channel}")
}

/// Name of the part the time series CSV was, in results stored before the CSV was written from
/// the result itself when asked for: still served when a stored result has it.
pub const CSV_PART: &str = "timeseries.csv";

/// Name of the stored part a batch summary reads: the key metrics of each channel
/// (`agrivib_scenarios::summary::channel_summaries`), so a summary of many jobs parses no
/// whole result.
pub const SUMMARY_PART: &str = "summary";

/// What is stored beside a result so that a plot or a batch summary reads only what it needs:
/// each channel's extract (its statistics, PSD and time series), so that plots of a large
/// result take a bounded memory (`tests/tests/store_storage.rs`), and the channels' key metrics.
/// The CSV is not stored: it is as large as the result's time series, its read parses the
/// whole result either way, and stored it was 1.34 of the 4.3 MB the 60 s preset job wrote.
fn result_parts(result: &ScenarioResult) -> serde_json::Result<Vec<(String, String)>> {
    let mut parts = Vec::new();
    for channel in &result.scenario().outputs {
        if let Some(extract) = channel_extract(result, channel) {
            parts.push((plot_part(channel), serde_json::to_string(&extract)?));
        }
    }
    parts.push((
        SUMMARY_PART.to_string(),
        serde_json::to_string(&agrivib_scenarios::summary::channel_summaries(result))?,
    ));
    Ok(parts)
}
