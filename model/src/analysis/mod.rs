//! Analysis of response signals: simple statistics, the Welch power spectral density with its
//! peaks and band powers, and the ISO 2631-1 ride-comfort measures (the Wk frequency weighting,
//! weighted RMS, VDV, MTVV and the Annex C comfort reaction).
//!
//! Signals are slices of samples taken at a constant rate `sample_rate_hz` (Hz); an acceleration
//! in m/s² gives densities in (m/s²)²/Hz and powers in (m/s²)².
//!
//! One submodule a concern, all re-exported here so that paths stay `analysis::welch_psd`:
//! [`stats`] (RMS, VDV, MTVV), [`welch`] (PSD, band power), [`peaks`], [`weighting`] (Wk and
//! the comfort measures), [`iso2631`] (the assessment: governing method, comfort, health), [`octave`] (1/3-octave
//! band spectra) and
//! [`fft`] (the FFT plans and Wk weights shared by all of them), [`buffers`] (the work
//! buffers each thread keeps between analyses), [`long_transform`] (the real
//! transform of a long record in one buffer, which bounds the memory of the long ones).

pub mod buffers;
pub mod decimate;
pub mod fft;
pub mod iso2631;
pub mod long_transform;
pub mod octave;
pub mod peaks;
pub mod stats;
pub mod weighting;
pub mod welch;

pub use iso2631::{assess, Iso2631Assessment, WeightedMeasures};
pub use octave::{
    third_octave_of_lines, third_octave_spectra, third_octave_spectrum, ThirdOctaveSpectrum,
};
pub use peaks::*;
pub use stats::*;
pub use weighting::*;
pub use welch::*;

/// An analysis input that cannot be used; the message names the field and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A setting outside its range (`sample_rate_hz`, `segment_length`, `overlap`).
    #[error("`{field}` = {value}: {reason}")]
    InvalidSetting {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// The signal holds fewer samples than one Welch segment.
    #[error("signal of {length} samples is shorter than `segment_length` = {segment_length}")]
    SignalTooShort {
        length: usize,
        segment_length: usize,
    },
    /// A sample that is NaN or infinite.
    #[error("sample `x[{index}]` = {value}: not a finite number")]
    NonFiniteSample { index: usize, value: f64 },
}

/// Refuses a sample rate that is not a finite number > 0.
pub fn check_sample_rate(sample_rate_hz: f64) -> Result<(), AnalysisError> {
    if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidSetting {
            field: "sample_rate_hz",
            value: sample_rate_hz,
            reason: "must be a finite number > 0",
        })
    }
}

fn check_finite(x: &[f64]) -> Result<(), AnalysisError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(AnalysisError::NonFiniteSample {
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests;
