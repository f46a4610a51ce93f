//! agrivib's report crate: deterministic SVG charts ([`chart`]), the plots of a result's
//! channels ([`plot`]) and the paper report ([`paper`]), all read from the typed results of
//! `agrivib-scenarios`.

pub mod chart;
mod error;
pub mod paper;
pub mod plot;
pub mod plot_batch;
pub mod plot_frf;
mod plot_octave;

pub use error::ReportError;
