//! The plot of a `frequency_response` result for one output
//! (`GET /v1/jobs/{id}/plots/{output}.svg`): the magnitude of its transfer function to each
//! input, log-log, and the phase, degrees against log frequency, with the vehicle's undamped
//! natural frequencies marked, so that each resonance reads against its mode.

use crate::chart::{self, Axis, Chart, Mark, Series};
use crate::plot_octave::pretty_unit;
use agrivib_scenarios::frf::FrfResult;

const WIDTH: f64 = 900.0;
const PANEL_HEIGHT: f64 = 340.0;
/// Decades of magnitude shown below the largest.
const DECADES: i32 = 6;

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
    let largest = curves
        .iter()
        .map(|t| t.peak_magnitude)
        .fold(0.0, f64::max)
        .max(1e-300);
    let top = chart::decade_above(largest);
    let unit = pretty_unit(&first.output_unit);
    let mut magnitude = Chart::new(
        format!("|H| of {output} (log-log)"),
        Axis::log("frequency, Hz (log)").range(f_lo, f_hi),
        Axis::log(format!("|H|, {unit} per input unit"))
            .range(chart::decade(top - DECADES), chart::decade(top + 1)),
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
