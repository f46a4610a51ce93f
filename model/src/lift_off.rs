//! Lift-off: where the linear model's tyres pull on the road (`docs/model.md`, "Validity").
//!
//! A wheel is in lift-off at a sample where its total load `F_tyre_total_i = F_static_i +
//! F_tyre_i` is below zero. [`LiftOffTally`] counts, per wheel, the samples in lift-off, the
//! first of them and the smallest total load, and keeps the intervals in which any wheel is
//! off the ground (for the plots' shaded bands), in one pass over the samples as the stepper
//! makes them: nothing is stored a sample.

use crate::vehicle::WHEEL_COUNT;

/// Intervals kept at most (the first ones); more are counted in [`LiftOffTally::intervals_left_off`].
pub const MAX_LIFT_OFF_INTERVALS: usize = 1000;

/// Per-wheel lift-off counts over a record of total tyre loads, one sample at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct LiftOffTally {
    /// samples seen
    pub samples: usize,
    /// samples in lift-off, per wheel
    pub below: [usize; WHEEL_COUNT],
    /// index (in the record) of the first sample in lift-off, per wheel
    pub first: [Option<usize>; WHEEL_COUNT],
    /// smallest total load, N, per wheel (+∞ before the first sample)
    pub min_load: [f64; WHEEL_COUNT],
    /// `[first, last]` sample indices of each run of samples with at least one wheel in
    /// lift-off, in order, at most [`MAX_LIFT_OFF_INTERVALS`]
    pub intervals: Vec<[usize; 2]>,
    /// runs after the first [`MAX_LIFT_OFF_INTERVALS`], not kept
    pub intervals_left_off: usize,
    /// the sample index of the run under way
    open: Option<usize>,
}

impl Default for LiftOffTally {
    fn default() -> Self {
        LiftOffTally {
            samples: 0,
            below: [0; WHEEL_COUNT],
            first: [None; WHEEL_COUNT],
            min_load: [f64::INFINITY; WHEEL_COUNT],
            intervals: Vec::new(),
            intervals_left_off: 0,
            open: None,
        }
    }
}

impl LiftOffTally {
    /// Counts the next sample's total tyre loads, N (wheels 1..6).
    #[inline]
    pub fn push(&mut self, total_loads: &[f64]) {
        self.push_with(total_loads, |_, load| load < 0.0);
    }

    /// Counts the next sample's total tyre loads, N, with the wheels off the road given
    /// (`off[i]`): with unilateral tyres a wheel in flight has a total load of 0, not below.
    #[inline]
    pub fn push_flagged(&mut self, total_loads: &[f64], off: &[bool; WHEEL_COUNT]) {
        self.push_with(total_loads, |i, _| off[i]);
    }

    #[inline]
    fn push_with(&mut self, total_loads: &[f64], lifted: impl Fn(usize, f64) -> bool) {
        let k = self.samples;
        let mut any = false;
        for (i, &load) in total_loads.iter().take(WHEEL_COUNT).enumerate() {
            if load < self.min_load[i] {
                self.min_load[i] = load;
            }
            if lifted(i, load) {
                any = true;
                self.below[i] += 1;
                if self.first[i].is_none() {
                    self.first[i] = Some(k);
                }
            }
        }
        match (any, self.open) {
            (true, None) => self.open = Some(k),
            (false, Some(start)) => self.close(start, k - 1),
            _ => {}
        }
        self.samples += 1;
    }

    fn close(&mut self, start: usize, end: usize) {
        self.open = None;
        if self.intervals.len() < MAX_LIFT_OFF_INTERVALS {
            self.intervals.push([start, end]);
        } else {
            self.intervals_left_off += 1;
        }
    }

    /// Ends the record: closes a run still under way at its last sample.
    pub fn finish(&mut self) {
        if let Some(start) = self.open {
            self.close(start, self.samples - 1);
        }
    }

    /// Share of the samples in lift-off, per wheel (0 for an empty record).
    pub fn shares(&self) -> [f64; WHEEL_COUNT] {
        std::array::from_fn(|i| {
            if self.samples == 0 {
                0.0
            } else {
                self.below[i] as f64 / self.samples as f64
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_shares_first_samples_minima_and_runs() {
        let mut t = LiftOffTally::default();
        // wheel 1 goes below zero at samples 2-3, wheel 6 at 3 and at 6 (the last)
        let records: [[f64; 6]; 7] = [
            [5.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [-2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [-1.0, 1.0, 1.0, 1.0, 1.0, -0.5],
            [0.0, 1.0, 1.0, 1.0, 1.0, 3.0],
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, 1.0, 1.0, -4.0],
        ];
        for r in &records {
            t.push(r);
        }
        t.finish();
        assert_eq!(t.samples, 7);
        assert_eq!(t.below, [2, 0, 0, 0, 0, 2]);
        assert_eq!(t.first, [Some(2), None, None, None, None, Some(3)]);
        assert_eq!(t.min_load, [-2.0, 1.0, 1.0, 1.0, 1.0, -4.0]);
        // zero is on the ground (not below zero)
        assert_eq!(t.intervals, vec![[2, 3], [6, 6]]);
        assert_eq!(t.shares()[0], 2.0 / 7.0);
        assert_eq!(t.shares()[1], 0.0);
    }

    #[test]
    fn keeps_the_first_intervals_and_counts_the_rest() {
        let mut t = LiftOffTally::default();
        for k in 0..2 * (MAX_LIFT_OFF_INTERVALS + 5) {
            let load = if k % 2 == 0 { -1.0 } else { 1.0 };
            t.push(&[load; 6]);
        }
        t.finish();
        assert_eq!(t.intervals.len(), MAX_LIFT_OFF_INTERVALS);
        assert_eq!(t.intervals_left_off, 5);
        assert_eq!(t.intervals[1], [2, 2]);
    }
}
