//! The one-third-octave panel of a channel plot ([`crate::plot`]): each side's band r.m.s.
//! as a staircase over the IEC 61260-1 band edges (solid unweighted, dashed Wk-weighted for
//! an acceleration), and the Wk curve itself (dotted), drawn on the same log axis as
//! `|Wk(f)|` times the largest band r.m.s. so that its shape reads against the bands: the
//! dotted curve has no unit, its legend says how it is scaled.

use crate::chart::{self, Axis, Chart, Dash, Series};
use agrivib_model::analysis::{wk_weighting, ThirdOctaveSpectrum};

/// Points of the Wk curve across the bands.
const WK_POINTS: usize = 200;

/// The staircase of band values: flat across each band, from its lower to its upper edge.
fn stairs(s: &ThirdOctaveSpectrum, values: &[f64]) -> Vec<(f64, f64)> {
    s.lower_hz
        .iter()
        .zip(&s.upper_hz)
        .zip(values)
        .flat_map(|((&lo, &hi), &v)| [(lo, v), (hi, v)])
        .collect()
}

/// A unit as printed: `m/s2` → `m/s²`.
pub(crate) fn pretty_unit(unit: &str) -> String {
    match unit.strip_suffix('2') {
        Some(base) if base.ends_with("/s") => format!("{base}²"),
        _ => unit.to_string(),
    }
}

/// The panel, `None` when no side has a spectrum. `sides`: (legend prefix, colour,
/// spectrum); `unit` the channel's.
pub(crate) fn octave_panel(
    sides: &[(String, &'static str, Option<&ThirdOctaveSpectrum>)],
    unit: &str,
    width: f64,
    height: f64,
) -> Option<Chart> {
    let first = sides.iter().find_map(|(_, _, s)| *s)?;
    let unit = pretty_unit(unit);
    let unit = unit.as_str();
    let rms = |p: &[f64]| p.iter().map(|v| v.max(0.0).sqrt()).collect::<Vec<f64>>();
    let largest = sides
        .iter()
        .filter_map(|(_, _, s)| *s)
        .flat_map(|s| rms(&s.power))
        .fold(0.0_f64, f64::max)
        .max(1e-300);
    let top = chart::decade_above(largest);
    let (f_lo, f_hi) = (first.lower_hz[0], *first.upper_hz.last()?);
    let mut panel = Chart::new(
        "1/3-octave band r.m.s. (IEC 61260-1 base 10)",
        Axis::log("frequency, Hz (log; bands 0.5 … 80 Hz or to Nyquist)").range(f_lo, f_hi),
        Axis::log(format!("band r.m.s., {unit}"))
            // two decades of room above the data for the legend
            .range(chart::decade(top - 4), chart::decade(top + 2)),
    )
    .size(width, height);
    for (prefix, colour, spectrum) in sides {
        let colour = *colour;
        let Some(s) = spectrum else { continue };
        panel = panel.series(
            Series::new(
                format!("{prefix}unweighted, {unit}"),
                stairs(s, &rms(&s.power)),
            )
            .colour(colour),
        );
        if let Some(w) = &s.weighted_power {
            panel = panel.series(
                Series::new(format!("{prefix}Wk-weighted, {unit}"), stairs(s, &rms(w)))
                    .colour(colour)
                    .dash(Dash::Dashed),
            );
        }
    }
    // The Wk curve, log-spaced across the bands.
    let ratio = (f_hi / f_lo).powf(1.0 / (WK_POINTS - 1) as f64);
    let curve = (0..WK_POINTS)
        .map(|k| {
            let f = f_lo * ratio.powi(k as i32);
            (f, wk_weighting(f).norm() * largest)
        })
        .collect();
    Some(
        panel.series(
            Series::new(
                format!("Wk: |Wk(f)| (dimensionless) × largest band r.m.s. {largest:.3} {unit}"),
                curve,
            )
            .colour(chart::PALETTE[2])
            .dash(Dash::Dotted),
        ),
    )
}
