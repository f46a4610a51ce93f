//! The paper's numbers, from its text (its figures are images: only what the text states is
//! compared).

/// Fig. 4(a): largest cab acceleration of the start-up, m/s².
pub const STARTUP_MAX: f64 = 2.5;
/// Fig. 4: "after 1 s" the vibration is steady, s.
pub const STARTUP_END_S: f64 = 1.0;
/// Fig. 4(a), (b): steady maximum with and without the engine and motors, m/s².
pub const STEADY_MAX_COUPLED: f64 = 0.5;
pub const STEADY_MAX_ROAD_ONLY: f64 = 0.4;
/// Fig. 5(a), (b): PSD maximum with and without the engine and motors, (m/s²)²/Hz.
pub const PSD_MAX_COUPLED: f64 = 0.85;
pub const PSD_MAX_ROAD_ONLY: f64 = 0.6;
/// Fig. 8: measured peak "at 2 Hz", Hz and (m/s²)²/Hz.
pub const MEASURED_PEAK: (f64, f64) = (2.0, 0.85);
/// Fig. 9: measured spikes near the engine and the motor frequencies, Hz and (m/s²)²/Hz.
pub const MEASURED_ENGINE_SPIKE: (f64, f64) = (37.0, 0.09);
pub const MEASURED_MOTOR_SPIKE: (f64, f64) = (120.0, 0.06);
/// Fig. 8: the measured power lies "mainly" in this band, Hz.
pub const MEASURED_BAND_HZ: (f64, f64) = (1.0, 20.0);
/// Table 1: (point, our output, test RMS, simulated RMS), m/s².
pub const TABLE_1: [(&str, &str, f64, f64); 4] = [
    ("cab", "a_cab", 0.2801, 0.2967),
    (
        "upper fulcrum of the left suspension",
        "a_susp_fl",
        0.3124,
        0.3019,
    ),
    ("rear frame", "a_rear_frame", 0.4933, 0.5123),
    (
        "upper fulcrum of the left motor",
        "a_motor_fl",
        0.7123,
        0.7506,
    ),
];
/// Fig. 10, 11: times of the two fluctuations, s (English text; the Chinese says 4.3, 11).
pub const FLUCTUATION_S: (f64, f64) = (4.5, 12.0);
pub const FLUCTUATION_S_CHINESE: (f64, f64) = (4.3, 11.0);
/// Fig. 10 (simulation) and Fig. 11 (test): the fluctuations' peaks, m/s².
pub const FLUCTUATION_PEAKS_SIMULATED: (f64, f64) = (1.29, 2.06);
pub const FLUCTUATION_PEAKS_TEST: (f64, f64) = (0.93, 1.41);
/// Fig. 12: cab PSD peak, (Hz, dB), test and simulation.
pub const FIG12_TEST: (f64, f64) = (1.75, 40.26);
pub const FIG12_SIMULATED: (f64, f64) = (1.98, 46.1);
/// Fig. 12: "both power spectra are concentrated" in this band, Hz.
pub const FIG12_BAND_HZ: (f64, f64) = (1.0, 5.0);
