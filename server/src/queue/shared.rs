//! The queue over a shared store (PostgreSQL): the store's table is the queue. Each worker
//! thread takes the oldest accepted job with a lease; idle ones sleep until the listener
//! thread hears the store's `NOTIFY` of a new job (or [`SHARED_POLL_INTERVAL`] passes, should a
//! `NOTIFY` be lost); the reaper thread hands the jobs of workers that stopped reporting back.

use super::{lock, Queue, Waiting, MAX_RUN_ATTEMPTS};
use crate::store::postgres::JOBS_CHANNEL;
use std::sync::Arc;
use std::time::Duration;

/// The longest an idle worker on a shared store waits before looking for a job again, should
/// a `NOTIFY` be lost (its connection was down when the job came).
pub const SHARED_POLL_INTERVAL: Duration = Duration::from_millis(1000);

/// `host:pid`, naming this process in the leases it holds.
pub(super) fn worker_id() -> String {
    let mut name = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname NUL-terminates within it or
    // truncates, and the last byte stays 0.
    let status = unsafe { libc::gethostname(name.as_mut_ptr().cast(), name.len() - 1) };
    let host = if status == 0 {
        let end = name.iter().position(|&b| b == 0).unwrap_or(0);
        String::from_utf8_lossy(&name[..end]).into_owned()
    } else {
        "unknown-host".to_string()
    };
    format!("{host}:{}", std::process::id())
}

impl Queue {
    /// Takes a job from the shared store, waiting for a `NOTIFY` (or the poll interval) while
    /// there is none.
    pub(super) fn next_claim(&self) -> Option<Waiting> {
        loop {
            let seen = {
                let state = lock(&self.state);
                if state.stopping {
                    return None;
                }
                state.wakes
            };
            match self.store.claim(&self.worker_id) {
                Ok(Some(claim)) => {
                    return Some(Waiting {
                        id: claim.id,
                        scenario: None,
                        claimed: Some((claim.lease_id, claim.scenario)),
                    })
                }
                Ok(None) => {}
                Err(e) => crate::note!("agrivib: taking a job from the store: {e}"),
            }
            let state = lock(&self.state);
            // A wake-up that came while claiming is not waited for.
            if !state.stopping && state.wakes == seen {
                drop(
                    self.wake
                        .wait_timeout(state, SHARED_POLL_INTERVAL)
                        .unwrap_or_else(|poisoned| poisoned.into_inner()),
                );
            }
        }
    }

    /// Wakes the idle workers to look for a job (a `NOTIFY` came, or jobs were handed back).
    pub(super) fn wake_workers(&self) {
        lock(&self.state).wakes += 1;
        self.wake.notify_all();
    }

    /// On a shared store: the reaper thread, and (with workers) the `LISTEN` thread.
    pub(super) fn start_shared_threads(self: &Arc<Self>) {
        let queue = Arc::clone(self);
        std::thread::Builder::new()
            .name("agrivib-reaper".into())
            .spawn(move || queue.reap_until_stopped())
            .expect("spawn the reaper thread");
        if self.settings.workers > 0 {
            let queue = Arc::clone(self);
            std::thread::Builder::new()
                .name("agrivib-listener".into())
                .spawn(move || queue.listen_until_stopped())
                .expect("spawn the listener thread");
        }
    }

    /// Hands back the jobs whose lease has passed (their worker died, or was cut off), every
    /// quarter of a lease.
    fn reap_until_stopped(&self) {
        let lease = self
            .store
            .postgres()
            .map_or(Duration::from_secs(30), |pg| pg.lease());
        let interval = (lease / 4).clamp(Duration::from_millis(100), Duration::from_secs(5));
        while !lock(&self.state).stopping {
            match self.store.reap_expired(MAX_RUN_ATTEMPTS) {
                Ok(reaped) if reaped.requeued + reaped.failed > 0 => {
                    crate::note!(
                        "agrivib: {} jobs whose worker stopped reporting are queued again, {} \
                         failed (interrupted {MAX_RUN_ATTEMPTS} times)",
                        reaped.requeued,
                        reaped.failed
                    );
                    self.wake_workers();
                }
                Ok(_) => {}
                Err(e) => crate::note!("agrivib: looking for expired leases: {e}"),
            }
            std::thread::sleep(interval);
        }
    }

    /// Listens for new jobs on the store's channel and wakes the workers; reconnects when the
    /// connection breaks (the workers poll meanwhile).
    fn listen_until_stopped(&self) {
        use postgres::fallible_iterator::FallibleIterator;
        let Some(pg) = self.store.postgres() else {
            return;
        };
        while !lock(&self.state).stopping {
            let mut client = match pg.dedicated_connection() {
                Ok(client) => client,
                Err(_) => {
                    std::thread::sleep(SHARED_POLL_INTERVAL);
                    continue;
                }
            };
            if client
                .batch_execute(&format!("LISTEN {JOBS_CHANNEL}"))
                .is_err()
            {
                std::thread::sleep(SHARED_POLL_INTERVAL);
                continue;
            }
            // Jobs may have come while nobody here listened.
            self.wake_workers();
            while !lock(&self.state).stopping && !client.is_closed() {
                let next = client
                    .notifications()
                    .timeout_iter(Duration::from_millis(250))
                    .next()
                    .map(|n| n.is_some());
                match next {
                    Ok(true) => self.wake_workers(),
                    Ok(false) => {}
                    Err(_) => break,
                }
            }
        }
    }
}
