//! The plot of a `frequency_response` result for one output
//! (`GET /v1/jobs/{id}/plots/{output}.svg`): the magnitude of its transfer function to each
//! input, log-log, and the phase, degrees against log frequency, with the vehicle's undamped
//! natural frequencies marked, so that each resonance reads against its mode.

use crate::chart::{self, Axis, Chart, Mark, Series};
use crate::plot_octave::pretty_unit;
use agrivib_scenarios::frf::FrfResult;

const WIDTH: f64 = 900.0;
const PANEL_HEIGHT: f64 = 340.0;
/// Decades of magnitude shown below each curve's peak.
const DECADES: i32 = 6;
/// The most decades the magnitude axis spans.
const MOST_DECADES: i32 = 16;

/// SVG of the transfer functions of `output` in `result`; `None` when it has none.
pub fn frf_svg(result: &FrfResult, output: &str) -> Option<String> {
    let curves: Vec<_> = result
        .transfer_functions
        .iter()
        .filter(|t| t.output == output)
        .collect();
    let first = curves.first()?;
    let f = &result.frequency_hz;
    let (f_lo, f_hi) = (*f.first()?, *f.last()?);
    let (bottom, top) = magnitude_decades(curves.iter().map(|t| t.peak_magnitude));
    let unit = pretty_unit(&first.output_unit);
    let mut magnitude = Chart::new(
        format!("|H| of {output} (log-log)"),
        Axis::log("frequency, Hz (log)").range(f_lo, f_hi),
        Axis::log(format!("|H|, {unit} per input unit"))
            .range(chart::decade(bottom), chart::decade(top + 1)),
    )
    .size(WIDTH, PANEL_HEIGHT);
    let mut phase = Chart::new(
        format!("phase of {output}"),
        Axis::log("frequency, Hz (log)").range(f_lo, f_hi),
        Axis::linear("phase, degrees (output leads > 0)").range(-180.0, 180.0),
    )
    .size(WIDTH, PANEL_HEIGHT);
    let mut legend = Vec::new();
    for (i, t) in curves.iter().enumerate() {
        let colour = chart::PALETTE[i % chart::PALETTE.len()];
        let label = format!(
            "{} → {output}, {unit}/{}",
            t.input,
            pretty_unit(&t.input_unit)
        );
        magnitude = magnitude.series(
            Series::new(
                label.clone(),
                f.iter().copied().zip(t.magnitude.iter().copied()).collect(),
            )
            .colour(colour),
        );
        phase = phase.series(
            Series::new(
                label,
                f.iter().copied().zip(t.phase_deg.iter().copied()).collect(),
            )
            .colour(colour),
        );
        legend.push((
            colour,
            format!(
                "{} → {output}: peak |H| {:.4e} {unit}/{} at {:.3} Hz",
                t.input,
                t.peak_magnitude,
                pretty_unit(&t.input_unit),
                t.peak_frequency_hz
            ),
        ));
    }
    for (k, &f_n) in result.natural_frequencies_hz.iter().enumerate() {
        if (f_lo..=f_hi).contains(&f_n) {
            magnitude = magnitude.mark(Mark::Vertical {
                x: f_n,
                label: if k == 0 {
                    "natural frequencies".into()
                } else {
                    String::new()
                },
            });
        }
    }
    let s = &result.scenario;
    let title = format!(
        "transfer functions of {output} [{unit}] at {} km/h",
        s.speed_kmh
    );
    Some(chart::stack(&[magnitude, phase], &title, &legend))
}

/// The magnitude axis, as decades (bottom, top − 1): from DECADES below the smallest
/// non-zero peak to a decade above the largest, at most MOST_DECADES in all. Inputs of
/// different units share the axis (m/s² per m of road and per N of motor force are 6 decades
/// apart), so every curve's peak is on it; a curve that is zero (by symmetry) sets nothing.
fn magnitude_decades(peaks: impl Iterator<Item = f64> + Clone) -> (i32, i32) {
    let largest = peaks.clone().fold(0.0, f64::max).max(1e-300);
    let smallest = peaks.filter(|&m| m > 0.0).fold(largest, f64::min);
    let top = chart::decade_above(largest);
    let bottom = (chart::decade_above(smallest) - DECADES).max(top + 1 - MOST_DECADES);
    (bottom, top)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_curves_peak_is_on_the_magnitude_axis() {
        // road → a_cab about 230 m/s² per m, motor force → a_cab about 1.7e-4 m/s² per N
        let (bottom, top) = magnitude_decades([229.3, 1.69e-4].into_iter());
        assert_eq!(top, 3);
        assert!(chart::decade(bottom) < 1.69e-4 / 1e5, "bottom 1e{bottom}");
        // one input: the six decades below its peak, as before
        assert_eq!(magnitude_decades([229.3].into_iter()), (3 - DECADES, 3));
        // a zero curve sets nothing; a vanishing one is cut at MOST_DECADES
        assert_eq!(
            magnitude_decades([229.3, 0.0].into_iter()),
            (3 - DECADES, 3)
        );
        assert_eq!(
            magnitude_decades([229.3, 1e-30].into_iter()).0,
            4 - MOST_DECADES
        );
    }
}
