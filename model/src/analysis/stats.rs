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
    mtvv_of(a.iter().copied(), sample_rate_hz)
}

/// `mtvv` of the samples an iterator yields, the same arithmetic: prefix sums of `a²`, each
/// window a difference of two of them (O(n) whatever m is), the last m + 1 prefix sums held
/// in a ring.
pub(super) fn mtvv_of(a: impl Iterator<Item = f64>, sample_rate_hz: f64) -> f64 {
    let m = ((sample_rate_hz * MTVV_INTEGRATION_S).round() as usize).max(1);
    let mut ring = vec![0.0; m + 1];
    let (mut total, mut largest) = (0.0, 0.0f64);
    for (index, v) in a.enumerate() {
        let end = index + 1;
        total += v * v;
        ring[end % (m + 1)] = total;
        // prefix[end - m], or prefix[0] = 0 in the first second
        let start = if end >= m {
            ring[(end - m) % (m + 1)]
        } else {
            0.0
        };
        // Rounding in the differences may leave a tiny negative value on a quiet stretch.
        largest = largest.max(((total - start) / m as f64).max(0.0));
    }
    largest.sqrt()
}
