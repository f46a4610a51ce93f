//! Peaks of a power spectral density.

use super::welch::Psd;

/// A local maximum of a PSD.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PsdPeak {
    /// Frequency of the peak's bin (no interpolation: within half a bin of the tone), Hz.
    pub frequency_hz: f64,
    /// Density at the peak's bin, units²/Hz.
    pub density: f64,
    /// Integrated power of the peak, units²: the sum of `density * df` over the peak's lobe
    /// (see `psd_peaks`), so a pure tone of amplitude A gives A²/2 whatever the resolution.
    pub power: f64,
}

/// How far a peak's lobe reaches on each side of its bin, bins. The main lobe of the Hann
/// window is 4 bins wide (±2 bins), so ±2 bins around the strongest bin hold the whole main
/// lobe of a tone wherever the tone falls between bins: at least 99.9 % of its power (the side
/// lobes hold the rest), without reaching into neighbouring peaks.
pub const PEAK_LOBE_HALF_WIDTH: usize = 2;

/// The `count` largest local maxima of the PSD, strongest (highest density) first; fewer when
/// the PSD has fewer. A local maximum is a bin above its left neighbour and above its right
/// one, or the first bin of a flat top that is higher than the bins on either side of it; the
/// last bin counts when it is above its left neighbour, the DC bin never.
///
/// Each peak's lobe runs from the peak outward on each side for as long as the density does
/// not rise, at most `PEAK_LOBE_HALF_WIDTH` bins, and never onto the DC bin; `power` is the
/// rectangle-rule sum of `density * df` over the lobe. A tone's power thus comes out as A²/2
/// to within 0.1 % at any resolution. A broad resonance wider than 5 bins has more power than
/// its lobe: use `band_power` for it.
pub fn psd_peaks(psd: &Psd, count: usize) -> Vec<PsdPeak> {
    let d = &psd.density;
    if d.len() < 2 || count == 0 {
        return Vec::new();
    }
    let last = d.len() - 1;
    let df = psd.resolution_hz();
    // One pass over the runs of equal density: only a run's first bin can rise above its left
    // neighbour, so each run is looked at once, whatever its length (a long run of zeros
    // above the road band is one run). Equality is transitive on floats (NaN equals nothing,
    // so it ends a run), so a run is exactly the flat top the definition walks.
    let mut candidates: Vec<(usize, f64)> = Vec::new();
    let mut k = 1;
    while k <= last {
        let mut end = k;
        while end < last && d[end + 1] == d[k] {
            end += 1;
        }
        if d[k] > d[k - 1] && (end == last || d[end + 1] < d[k]) {
            candidates.push((k, d[k]));
        }
        k = end + 1;
    }
    // The strongest `count`, equal densities in frequency order (what a stable sort by
    // density gives), without sorting all the local maxima.
    let order = |a: &(usize, f64), b: &(usize, f64)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    if candidates.len() > count {
        candidates.select_nth_unstable_by(count - 1, order);
        candidates.truncate(count);
    }
    candidates.sort_unstable_by(order);
    candidates
        .into_iter()
        .map(|(k, density)| {
            let mut lo = k;
            while k - lo < PEAK_LOBE_HALF_WIDTH && lo > 1 && d[lo - 1] <= d[lo] {
                lo -= 1;
            }
            let mut hi = k;
            while hi - k < PEAK_LOBE_HALF_WIDTH && hi < last && d[hi + 1] <= d[hi] {
                hi += 1;
            }
            PsdPeak {
                frequency_hz: psd.frequency_hz[k],
                density,
                power: d[lo..=hi].iter().sum::<f64>() * df,
            }
        })
        .collect()
}
