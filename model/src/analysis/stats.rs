//! Simple statistics of a signal and the ISO 2631-1 time-domain measures (VDV, MTVV) of a
//! weighted one.

/// Root mean square of `x` (same unit as `x`); 0 for an empty slice.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Largest absolute value of `x` (same unit as `x`); 0 for an empty slice.
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Crest factor `max_abs / rms` (dimensionless); 0 when the RMS is 0.
pub fn crest_factor(x: &[f64]) -> f64 {
    let r = rms(x);
    if r == 0.0 {
        0.0
    } else {
        max_abs(x) / r
    }
}

/// Vibration dose value `(∫ a⁴ dt)^(1/4)` of a (weighted) acceleration, m/s^1.75 for a in
/// m/s², by the rectangle rule `dt = 1 / sample_rate_hz` (ISO 2631-1:1997 6.3.2).
pub fn vdv(a: &[f64], sample_rate_hz: f64) -> f64 {
    (a.iter().map(|v| (v * v) * (v * v)).sum::<f64>() / sample_rate_hz).powf(0.25)
}

/// Integration time of the running RMS behind MTVV, s (ISO 2631-1:1997 6.3.1 recommends 1 s).
pub const MTVV_INTEGRATION_S: f64 = 1.0;

/// Maximum transient vibration value (same unit as `a`): the largest running RMS with linear
/// integration over `MTVV_INTEGRATION_S` (ISO 2631-1:1997 6.3.1). At each sample the
/// running mean square is the sum of `a²` over the last `m = round(sample_rate_hz * 1 s)`
/// samples (at least 1) divided by `m`, with the signal taken as zero before its start, so
/// the first second counts as a second that begins at rest.
pub fn mtvv(a: &[f64], sample_rate_hz: f64) -> f64 {
    let mut running = RunningMeanSquare::new(sample_rate_hz);
    for &v in a {
        running.push(v);
    }
    running.mtvv()
}

/// The running mean square behind [`mtvv`], fed a sample at a time (so that other measures
/// can be summed in the same pass): prefix sums of `a²`, each window a difference of two of
/// them (O(n) whatever m is), the last m + 1 prefix sums held in a ring.
pub(super) struct RunningMeanSquare {
    m: usize,
    ring: Vec<f64>,
    /// where the current prefix sum goes in the ring (`end % (m + 1)`, kept by wrapping
    /// rather than an integer division a sample)
    slot: usize,
    /// samples pushed so far (`end`)
    end: usize,
    total: f64,
    largest: f64,
}

impl RunningMeanSquare {
    pub(super) fn new(sample_rate_hz: f64) -> Self {
        let m = ((sample_rate_hz * MTVV_INTEGRATION_S).round() as usize).max(1);
        RunningMeanSquare {
            m,
            ring: vec![0.0; m + 1],
            slot: 0,
            end: 0,
            total: 0.0,
            largest: 0.0,
        }
    }

    #[inline(always)]
    pub(super) fn push(&mut self, v: f64) {
        let m = self.m;
        self.end += 1;
        self.slot = if self.slot == m { 0 } else { self.slot + 1 };
        self.total += v * v;
        self.ring[self.slot] = self.total;
        // prefix[end - m], or prefix[0] = 0 in the first second; (end - m) % (m + 1) is the
        // slot after this one, (end + 1) % (m + 1)
        let start = if self.end >= m {
            self.ring[if self.slot == m { 0 } else { self.slot + 1 }]
        } else {
            0.0
        };
        // Rounding in the differences may leave a tiny negative value on a quiet stretch.
        self.largest = self.largest.max(((self.total - start) / m as f64).max(0.0));
    }

    /// The largest running RMS so far.
    pub(super) fn mtvv(&self) -> f64 {
        self.largest.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running mean square as it was written before the ring's slot was kept by
    /// wrapping: `end % (m + 1)` a sample.
    fn mtvv_by_modulo(a: &[f64], sample_rate_hz: f64) -> f64 {
        let m = ((sample_rate_hz * MTVV_INTEGRATION_S).round() as usize).max(1);
        let mut ring = vec![0.0; m + 1];
        let (mut total, mut largest) = (0.0, 0.0f64);
        for (index, v) in a.iter().enumerate() {
            let end = index + 1;
            total += v * v;
            ring[end % (m + 1)] = total;
            let start = if end >= m {
                ring[(end - m) % (m + 1)]
            } else {
                0.0
            };
            largest = largest.max(((total - start) / m as f64).max(0.0));
        }
        largest.sqrt()
    }

    #[test]
    fn the_wrapped_ring_gives_the_mtvv_of_the_modulo_bit_for_bit() {
        // a burst late in the record, rates giving m = 1, 2, 7 and 2560; records shorter
        // and longer than a window
        let a: Vec<f64> = (0..9000)
            .map(|i| {
                let t = i as f64;
                (0.37 * t).sin() + if (6000..6400).contains(&i) { 3.0 } else { 0.0 }
            })
            .collect();
        for fs in [0.4, 1.0, 2.0, 7.0, 2560.0] {
            for len in [0, 1, 2, 5, 3000, 9000] {
                let x = &a[..len];
                assert_eq!(
                    mtvv(x, fs).to_bits(),
                    mtvv_by_modulo(x, fs).to_bits(),
                    "fs {fs}, {len} samples"
                );
            }
        }
    }
}
