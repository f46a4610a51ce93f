//! Work buffers of complex points kept by each thread between analyses (the transforms'
//! buffers and rustfft's scratch), so that the next job's transforms reuse memory that is
//! already mapped. A job's buffers are megabytes (a 60 s job at 2560 Hz: 2 × 259 200 points
//! for the Wk weighting, 16 B a point); allocated afresh, every page of them is faulted in
//! and zeroed by the kernel again, since the allocator hands such blocks back to it when they
//! are freed: about a tenth of the job's time before this pool.
//!
//! Only memory is shared, never contents: a buffer taken is empty (length 0) and the caller
//! writes every point it reads, so no result depends on what a buffer held before.

use num_complex::Complex64;
use std::cell::RefCell;

/// Points of all the buffers a thread keeps at most (16 B a point: 32 MiB), the buffers and
/// scratch of the Wk weighting of a 200 s record at 2560 Hz; what passes it is freed, the
/// least recently returned first.
pub const POOL_POINTS: usize = 1 << 21;

thread_local! {
    /// The buffers kept, the most recently returned last.
    static POOL: RefCell<Vec<Vec<Complex64>>> = const { RefCell::new(Vec::new()) };
}

/// An empty buffer with room for at least `points`: the smallest kept one that is large
/// enough, else a new one.
pub fn take(points: usize) -> Vec<Complex64> {
    let kept = POOL.with_borrow_mut(|pool| {
        let best = pool
            .iter()
            .enumerate()
            .filter(|(_, b)| b.capacity() >= points)
            .min_by_key(|(_, b)| b.capacity())
            .map(|(i, _)| i);
        best.map(|i| pool.remove(i))
    });
    match kept {
        Some(mut buffer) => {
            buffer.clear();
            buffer
        }
        None => Vec::with_capacity(points),
    }
}

/// A buffer of `points` zeros (rustfft's scratch): [`take`], zeroed.
pub fn zeros(points: usize) -> Vec<Complex64> {
    let mut buffer = take(points);
    buffer.resize(points, Complex64::new(0.0, 0.0));
    buffer
}

/// Gives `buffer` back to the thread's pool, freeing the least recently returned buffers
/// while the pool holds more than [`POOL_POINTS`] (a buffer larger than that is freed).
pub fn give(buffer: Vec<Complex64>) {
    if buffer.capacity() == 0 || buffer.capacity() > POOL_POINTS {
        return;
    }
    // try_with: a buffer dropped while the thread's locals are torn down is simply freed
    let _ = POOL.try_with(|pool| {
        let mut pool = pool.borrow_mut();
        pool.push(buffer);
        let mut total: usize = pool.iter().map(Vec::capacity).sum();
        while total > POOL_POINTS {
            total -= pool.remove(0).capacity();
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_buffer_given_back_is_taken_again_empty_and_the_pool_stays_in_budget() {
        let mut b = take(1000);
        b.resize(1000, Complex64::new(1.0, 2.0));
        let at = b.as_ptr();
        give(b);
        let again = take(900);
        assert_eq!(again.as_ptr(), at, "the kept buffer is reused");
        assert!(again.is_empty() && again.capacity() >= 1000);
        give(again);
        assert!(zeros(1000).iter().all(|z| *z == Complex64::new(0.0, 0.0)));
        // past the budget: the oldest go first, and nothing larger than it is kept
        give(Vec::with_capacity(POOL_POINTS / 2 + 1));
        give(Vec::with_capacity(POOL_POINTS / 2 + 1));
        give(Vec::with_capacity(POOL_POINTS + 1));
        POOL.with_borrow(|pool| {
            let total: usize = pool.iter().map(Vec::capacity).sum();
            assert!(total <= POOL_POINTS, "{total} points kept");
            assert!(pool.iter().all(|b| b.capacity() <= POOL_POINTS));
        });
    }
}
