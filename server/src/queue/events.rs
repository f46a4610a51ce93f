//! Who waits for a job to end: a status request with `Prefer: wait=N` is woken by the
//! worker, the watchdog or the cancel that ends the job in this process, not by polling the
//! store. One [`tokio::sync::Notify`] a job that someone waits on, dropped with its last
//! waiter.

use super::lock;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use tokio::sync::Notify;

/// The jobs waited on, each with its waiters' count.
#[derive(Default)]
pub struct JobEvents {
    waited: Mutex<HashMap<String, (Arc<Notify>, usize)>>,
}

/// One waiter's hold on a job's [`Notify`]; the entry goes with the job's last waiter.
pub struct JobWatch {
    events: Arc<JobEvents>,
    id: String,
    pub ended: Arc<Notify>,
}

impl JobEvents {
    /// Starts waiting on job `id`. A wake-up reaches every `ended.notified()` made before it,
    /// so a waiter makes (and enables) its future before it reads the job's status.
    pub fn watch(events: &Arc<JobEvents>, id: &str) -> JobWatch {
        let mut waited = lock(&events.waited);
        let (notify, count) = waited
            .entry(id.to_string())
            .or_insert_with(|| (Arc::new(Notify::new()), 0));
        *count += 1;
        JobWatch {
            events: Arc::clone(events),
            id: id.to_string(),
            ended: Arc::clone(notify),
        }
    }

    /// Job `id` may have reached a final state (its store write has returned): wakes its
    /// waiters, who read the store again.
    pub fn ended(&self, id: &str) {
        if let Some((notify, _)) = lock(&self.waited).get(id) {
            notify.notify_waiters();
        }
    }

    /// Jobs someone waits on (for the tests).
    #[cfg(test)]
    fn waited(&self) -> usize {
        lock(&self.waited).len()
    }
}

impl Drop for JobWatch {
    fn drop(&mut self) {
        let mut waited = lock(&self.events.waited);
        if let Some((_, count)) = waited.get_mut(&self.id) {
            *count -= 1;
            if *count == 0 {
                waited.remove(&self.id);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[tokio::test]
    async fn an_end_wakes_the_waiters_of_that_job_only_and_the_last_waiter_takes_the_entry() {
        let events = Arc::new(JobEvents::default());
        let a1 = JobEvents::watch(&events, "a");
        let a2 = JobEvents::watch(&events, "a");
        let b = JobEvents::watch(&events, "b");
        assert_eq!(events.waited(), 2);
        {
            let (wa1, wa2, wb) = (a1.ended.notified(), a2.ended.notified(), b.ended.notified());
            tokio::pin!(wa1, wa2, wb);
            wa1.as_mut().enable();
            wa2.as_mut().enable();
            wb.as_mut().enable();
            events.ended("a");
            let short = Duration::from_millis(50);
            assert!(tokio::time::timeout(short, wa1).await.is_ok());
            assert!(tokio::time::timeout(short, wa2).await.is_ok());
            assert!(
                tokio::time::timeout(short, wb).await.is_err(),
                "b did not end"
            );
        }
        drop(a1);
        assert_eq!(events.waited(), 2);
        drop(a2);
        drop(b);
        assert_eq!(events.waited(), 0);
        // An end nobody waits for is nothing.
        events.ended("a");
        assert_eq!(events.waited(), 0);
    }
}
