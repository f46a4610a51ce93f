//! Limits and defaults of scenario documents, with their units. Measured in release on a
//! 2-core machine: 1638 s at 2560 Hz with four outputs ([`MAX_SAMPLES`]) takes 15 s of CPU and
//! peaks at 660 MB (the histories, and the Wk weighting's FFT of 2^23 points); 16.7 M road
//! sub-steps ([`MAX_SUBSTEPS`]) take about 12 s of CPU. So a job at any limit stays within
//! about a minute.

/// Longest simulated duration, s (an hour of driving).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Highest sample rate, Hz: four times the paper's 2560 Hz (steps down to 1e-4 s are within
/// the stepper's tone contract).
pub const MAX_SAMPLE_RATE_HZ: f64 = 10240.0;
/// Lowest sample rate, Hz.
pub const MIN_SAMPLE_RATE_HZ: f64 = 1.0;
/// Most time steps (`duration_s × sample_rate_hz`) of one run: 2²² = 4 194 304, i.e. 1638 s at
/// 2560 Hz, so a 1600 s averaging fits at the paper's rate.
pub const MAX_SAMPLES: usize = 4_194_304;
/// Most exact sub-steps of one run (steps × road sub-steps per step): the road is sub-stepped
/// every 1/32 m of travel (and an eighth of a block edge), so a fast, coarsely sampled run
/// costs more than its step count says.
pub const MAX_SUBSTEPS: usize = 16_777_216;
/// Most output channels of one scenario.
pub const MAX_OUTPUTS: usize = 8;
/// Most samples held over all channels (steps × outputs): 2²⁴ doubles, 128 MiB.
pub const MAX_STORED_VALUES: usize = 16_777_216;
/// Most values of a returned time series over all channels (about 20 MB of JSON).
pub const MAX_TIME_SERIES_VALUES: usize = 1_000_000;
/// Most PSD values reported over all channels (bins up to `psd.max_frequency_hz` × outputs,
/// about 20 MB of JSON); the default 20 s segments at 10240 Hz with 8 outputs fit.
pub const MAX_PSD_VALUES: usize = 1_048_576;
/// Fewest samples after `settle_s` (a shorter record has no meaningful PSD).
pub const MIN_ANALYSED_SAMPLES: usize = 64;
/// Shortest Welch segment (and spectral grid), samples: 16 give 8 frequency bins.
pub const MIN_SEGMENT_LENGTH: usize = 16;
/// Highest vehicle speed, km/h.
pub const MAX_SPEED_KMH: f64 = 100.0;
/// Longest Welch segment, s (0.01 Hz resolution).
pub const MAX_SEGMENT_S: f64 = 100.0;
/// Most blocks of a block test (the model has two).
pub const MAX_BLOCKS: usize = 2;
/// Longest description, characters.
pub const MAX_DESCRIPTION_CHARS: usize = 2000;
/// Most scenarios one batch expands into.
pub const MAX_BATCH: usize = 100;
/// The ride band, Hz: where the body modes and the comfort weighting are; each channel
/// reports its RMS and PSD maximum there (the paper's "maximum power" 0.85 against 0.6 is
/// the maximum near 2 Hz, not a tone's).
pub const RIDE_BAND_HZ: (f64, f64) = (0.5, 20.0);
/// PSD peaks reported per channel.
pub const PEAK_COUNT: usize = 8;

/// Default vehicle speed, km/h (the paper's main scenario).
pub const DEFAULT_SPEED_KMH: f64 = 30.0;
/// Default road seed.
pub const DEFAULT_SEED: u64 = 1;
/// Start-up time left out by default, s: the slowest body mode (ζ ≈ 0.1 at 1.5 Hz) decays by
/// e^-9 within it. A block test's default is 0 (its start is its result).
pub const DEFAULT_SETTLE_S: f64 = 10.0;
/// Default simulated duration, s.
pub const DEFAULT_DURATION_S: f64 = 60.0;
/// Default sample rate, Hz: the paper's sensors' rate.
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 2560.0;
/// Default outputs: the paper's four measurement points (Table 1).
pub const DEFAULT_OUTPUTS: [&str; 4] = ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl"];
