//! The run: a validated [`Scenario`] in, a typed [`ScenarioResult`] out. The time method is the
//! model crate's stepper ([`agrivib_model::simulation::run`], one exact step per sample from
//! rest — the FMU's too) followed by the analysis of each channel after the settle time; the
//! spectral method is the exact response PSD from the frequency response, without simulating.
//!
//! - PSD, time method: Welch (periodic Hann, segments of the largest power of two of samples
//!   not above `psd.segment_s` nor the analysed record, half overlap). The bins up to
//!   `psd.max_frequency_hz` are reported; the peaks come from the whole estimate (a tone's
//!   `power` is its A²/2). Welch leaves out the samples after the last whole segment
//!   (`covered_samples`): nothing for a stationary record, but a block test's PSD sees only
//!   the covered part.
//! - Spectral method: the density is the exact road-response PSD on the bins
//!   `k · sample_rate_hz / segment_length` (the grid of the Welch estimate of the same
//!   scenario, so the two compare bin by bin); the engine and motor tones are listed in
//!   `tones` (steady state from the frequency response); `rms` is `sqrt(Σ density · Δf + Σ
//!   tone power)` and `weighted_rms` the same with `|Wk(f)|²`; `max_abs`, `crest_factor`,
//!   `vdv` and `mtvv` need a time history and are null.
//! - `ride_band` is computed on the whole PSD (the rectangle rule of `band_power`; spectral
//!   tones inside the band are added to its `rms`).
//!
//! Everything but `timings` is a deterministic function of the scenario. The random road's
//! profile comes from the process's bounded cache ([`crate::cache`]): built once per grade,
//! seed and band, the same grids bit for bit.

use crate::cache::road_profile;
use crate::document::{Kind, Method, Scenario, TyreContact};
use crate::error::{failed, RunError};
use crate::limits::{PEAK_COUNT, RIDE_BAND_HZ};
use crate::result::*;
use crate::seat::{seat_result, SeatResult, FLOOR_CHANNEL, SEAT_CHANNEL};
use crate::series::time_series;
use agrivib_model::analysis::{
    assess, band_power, comfort_many_until, comfort_reaction, crest_factor, max_abs, psd_peaks,
    rms, third_octave_of_lines, third_octave_spectra, welch_psd_many_until, wk_weighting, Psd,
    ThirdOctaveSpectrum, WeightedMeasures, WelchSettings,
};
use agrivib_model::lift_off::LiftOffTally;
use agrivib_model::response::{natural_frequencies, road_response_psd_of, FrequencyResponse};
use agrivib_model::road::{grade_gq_n0, patch_factor, road_psd};
use agrivib_model::state_space::ENGINE_FORCE;
use agrivib_model::{output_index, output_table, Model, Parameters, StateSpace};
use num_complex::Complex64;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

/// Share of the progress fraction that the simulation takes (the analysis takes the rest).
const SIMULATE_SHARE: f64 = 0.9;

/// Runs a validated scenario (CPU-bound, synchronous). `progress(fraction 0..1)` is called now
/// and then; returning false cancels (→ `Err(RunError::Cancelled)`).
pub fn run(
    s: &Scenario,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<ScenarioResult, RunError> {
    if s.kind == Kind::FrequencyResponse {
        return crate::frf::run_frf(s, progress);
    }
    if s.kind != Kind::Compare {
        return Ok(ScenarioResult::Run(Box::new(run_one(s, progress)?)));
    }
    let started = Instant::now();
    // each run an equal share of the progress (halves without variants)
    let share = 1.0 / (2 + s.variants.len()) as f64;
    let coupled = run_one(&s.compare_side(true), &mut |f| progress(share * f))?;
    let road_only = run_one(&s.compare_side(false), &mut |f| progress(share * (1.0 + f)))?;
    let variant_runs = crate::compare::run_variants(s, &run_one, &mut |f| {
        progress(share * (2.0 + f * s.variants.len() as f64))
    })?;
    let ratio = s
        .outputs
        .iter()
        .map(|name| {
            let (c, r) = (&coupled.channels[name], &road_only.channels[name]);
            (name.clone(), ratio(c, r))
        })
        .collect();
    Ok(ScenarioResult::Compare(Box::new(CompareResult {
        version: env!("CARGO_PKG_VERSION").to_string(),
        kind: Kind::Compare,
        method: s.method,
        scenario: s.clone(),
        natural_frequencies_hz: coupled.natural_frequencies_hz.clone(),
        timings: CompareTimings {
            total_s: started.elapsed().as_secs_f64(),
        },
        ratio,
        coupled,
        road_only,
        variants: crate::compare::variant_results(s, variant_runs, self::ratio),
    })))
}

fn ratio(c: &ChannelResult, r: &ChannelResult) -> Ratio {
    let q = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b != 0.0 => Some(a / b),
        _ => None,
    };
    let top = |ch: &ChannelResult| ch.peaks.first().map(|p| p.density);
    Ratio {
        rms: q(Some(c.rms), Some(r.rms)),
        max_abs: q(c.max_abs, r.max_abs),
        crest_factor: q(c.crest_factor, r.crest_factor),
        weighted_rms: q(c.weighted_rms, r.weighted_rms),
        vdv: q(c.vdv, r.vdv),
        mtvv: q(c.mtvv, r.mtvv),
        max_density: q(top(c), top(r)),
        ride_band_rms: q(c.ride_band.rms, r.ride_band.rms),
        ride_band_max_density: q(Some(c.ride_band.max_density), Some(r.ride_band.max_density)),
    }
}

/// The reported part of a PSD: bins up to `max_frequency_hz`.
fn reported_psd(psd: &Psd, max_frequency_hz: f64, settings: PsdSettings) -> PsdResult {
    let n = psd.frequency_hz.partition_point(|&f| f <= max_frequency_hz);
    PsdResult {
        frequency_hz: psd.frequency_hz[..n].to_vec(),
        density: psd.density[..n].to_vec(),
        settings,
    }
}

/// RMS and PSD maximum of the ride band ([`RIDE_BAND_HZ`]); `tone_power` adds the power of
/// spectral tones inside it (a Welch estimate holds them in its bins). The RMS is given only
/// for a stationary record (`stationary`).
fn ride_band(psd: &Psd, tone_power: f64, stationary: bool) -> RideBand {
    let (lo, hi) = RIDE_BAND_HZ;
    let (mut max_density, mut at) = (0.0, None);
    for (&f, &d) in psd.frequency_hz.iter().zip(&psd.density) {
        if f >= lo && f <= hi && d > max_density {
            (max_density, at) = (d, Some(f));
        }
    }
    RideBand {
        low_hz: lo,
        high_hz: hi,
        rms: stationary.then(|| (band_power(psd, lo, hi) + tone_power).sqrt()),
        max_density,
        max_density_frequency_hz: at,
    }
}

fn peaks(psd: &Psd) -> Vec<Peak> {
    psd_peaks(psd, PEAK_COUNT)
        .into_iter()
        .map(|p| Peak {
            frequency_hz: p.frequency_hz,
            density: p.density,
            power: p.power,
        })
        .collect()
}

fn is_acceleration(unit: &str) -> bool {
    unit == "m/s2"
}

/// One random-road or block-test run.
fn run_one(s: &Scenario, progress: &mut dyn FnMut(f64) -> bool) -> Result<RunResult, RunError> {
    let started = Instant::now();
    let p = s.model_parameters();
    let channels: Vec<usize> = s
        .outputs
        .iter()
        .map(|o| output_index(o).ok_or_else(|| failed(format!("unknown output {o}"))))
        .collect::<Result<_, _>>()?;
    let (channel_results, natural, series, mut timings, lift_off, seat) = match s.method {
        Method::Time => {
            let model = Arc::new(Model::with_road_profile(&p, road_profile).map_err(failed)?);
            let natural = natural_frequencies(&model.space.vehicle);
            let build_s = started.elapsed().as_secs_f64();
            let t = Instant::now();
            let static_loads = model.space.vehicle.static_loads;
            // The seat stands on the cab floor: its history is simulated even when it is not
            // an output (after the outputs' columns).
            let mut simulated = channels.clone();
            let floor = s.seat.as_ref().map(|_| floor_column(&mut simulated));
            let (histories, tally) = agrivib_model::simulation::run_observed(
                model,
                s.duration_s,
                s.sample_rate_hz,
                &simulated,
                Some(s.settle_samples()),
                |f| progress(SIMULATE_SHARE * f),
            )
            .map_err(failed)?
            .ok_or(RunError::Cancelled)?;
            let lift_off = tally.map(|t| lift_off(s, &t, &static_loads));
            let simulate_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mut values = histories.values;
            let seat_history = s
                .seat
                .as_ref()
                .zip(floor)
                .map(|(seat, k)| seat.seat().seat_acceleration(&values[k], s.sample_rate_hz));
            let (results, seat) = analyse_time(
                s,
                &channels,
                &values,
                seat_history.as_deref(),
                floor,
                progress,
            )?;
            let series = s.time_series.as_ref().map(|request| {
                let mut names: Vec<&str> = s.outputs.iter().map(String::as_str).collect();
                values.truncate(channels.len());
                if let Some(h) = seat_history {
                    names.push(SEAT_CHANNEL);
                    values.push(h);
                }
                time_series(s, request, &names, &values)
            });
            let timings = Timings {
                build_s,
                simulate_s,
                analyse_s: t.elapsed().as_secs_f64(),
                total_s: 0.0,
            };
            (results, natural, series, timings, lift_off, seat)
        }
        Method::Spectral => {
            let space = StateSpace::new(&p).map_err(failed)?;
            let natural = natural_frequencies(&space.vehicle);
            let build_s = started.elapsed().as_secs_f64();
            let t = Instant::now();
            let (results, seat) = crate::seat::spectral_with_seat(s, &channels, |named| {
                spectral_channels(s, &p, &space, named, progress)
            })?;
            let timings = Timings {
                build_s,
                simulate_s: 0.0,
                analyse_s: t.elapsed().as_secs_f64(),
                total_s: 0.0,
            };
            (results, natural, None, timings, None, seat)
        }
    };
    timings.total_s = started.elapsed().as_secs_f64();
    let mut warnings = block_warnings(s, &p);
    warnings.extend(lift_off.iter().filter_map(|l| l.warning.clone()));
    Ok(RunResult {
        version: env!("CARGO_PKG_VERSION").to_string(),
        kind: s.kind,
        method: s.method,
        scenario: s.clone(),
        natural_frequencies_hz: natural.to_vec(),
        excitation_frequencies_hz: ExcitationFrequencies {
            engine: p.engine_frequency(),
            motor: p.motor_frequency(),
        },
        analysis: Analysis {
            sample_rate_hz: s.sample_rate_hz,
            samples: s.steps() + 1,
            settle_s: s.settle_s(),
            analysed_samples: s.analysed_samples(),
            analysed_duration_s: s.analysed_samples() as f64 / s.sample_rate_hz,
        },
        timings,
        channels: channel_results,
        time_series: series,
        lift_off,
        warnings,
        seat,
    })
}

/// The column of the cab floor's acceleration among the simulated channels, added after the
/// outputs when it is not one of them.
fn floor_column(simulated: &mut Vec<usize>) -> usize {
    let cab = output_index(FLOOR_CHANNEL).expect("the cab's acceleration is an output");
    simulated.iter().position(|&c| c == cab).unwrap_or_else(|| {
        simulated.push(cab);
        simulated.len() - 1
    })
}

/// The time method's analysis of the outputs' histories (the first `channels.len()` of
/// `values`, from rest) after the settle time, and with a seat, of its history and the
/// floor's (column `floor` of `values`): the channels (with `a_seat`) and the seat's result.
fn analyse_time(
    s: &Scenario,
    channels: &[usize],
    values: &[Vec<f64>],
    seat_history: Option<&[f64]>,
    floor: Option<usize>,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<(BTreeMap<String, ChannelResult>, Option<SeatResult>), RunError> {
    let skip = s.settle_samples();
    let table = output_table();
    let mut records: Vec<&[f64]> = values[..channels.len()]
        .iter()
        .map(|h| &h[skip..])
        .collect();
    let mut units: Vec<&str> = channels.iter().map(|&c| table[c].unit).collect();
    if let Some(h) = seat_history {
        records.push(&h[skip..]);
        units.push("m/s2");
    }
    // the floor when it is no output: analysed for its weighted r.m.s., not reported
    let floor_extra = floor.filter(|&k| k >= channels.len());
    if let Some(k) = floor_extra {
        records.push(&values[k][skip..]);
        units.push("m/s2");
    }
    let mut analysed = analyse_records(s, &records, &units, &mut |f| {
        progress(SIMULATE_SHARE + (1.0 - SIMULATE_SHARE) * f)
    })?;
    let floor_result = floor_extra.and_then(|_| analysed.pop());
    let seat_channel = seat_history.and_then(|_| analysed.pop());
    let mut results: BTreeMap<String, ChannelResult> =
        s.outputs.iter().cloned().zip(analysed).collect();
    let seat = match (s.seat.as_ref(), seat_channel) {
        (Some(request), Some(channel)) => {
            let floor = floor_result
                .as_ref()
                .or_else(|| results.get(FLOOR_CHANNEL))
                .ok_or_else(|| failed("the seat's floor was not analysed"))?;
            let seat = seat_result(&request.seat(), floor, &channel);
            results.insert(SEAT_CHANNEL.to_string(), channel);
            Some(seat)
        }
        _ => None,
    };
    Ok((results, seat))
}

/// The axles by name and wheel number (1 … 6, the left wheel of each).
pub(crate) const AXLES: [(&str, usize); 3] = [("front", 1), ("middle", 3), ("rear", 5)];

/// A block test's passages that the statistics do not see: an axle that reaches a block only
/// after the run ends, or inside the settle time.
fn block_warnings(s: &Scenario, p: &Parameters) -> Vec<String> {
    let mut out = Vec::new();
    if s.kind != Kind::BlockTest {
        return out;
    }
    let v = p.speed;
    for (b, block) in s.blocks.iter().enumerate() {
        let position = block.position.unwrap_or(0.0);
        for (axle, wheel) in AXLES {
            let distance = position + p.axle_distance(wheel);
            if distance < 0.0 {
                continue;
            }
            let t = distance / v;
            if t > s.duration_s {
                out.push(format!(
                    "the {axle} axle reaches block {} at {t:.2} s, after the run ends at {} s: \
                     lengthen duration_s to see it",
                    b + 1,
                    s.duration_s
                ));
            } else if t < s.settle_s() {
                out.push(format!(
                    "the {axle} axle reaches block {} at {t:.2} s, inside the settle time of {} s \
                     that the statistics leave out",
                    b + 1,
                    s.settle_s()
                ));
            }
        }
    }
    out
}

/// The lift-off report of a tally over the analysed samples (from `settle_samples()` on).
fn lift_off(s: &Scenario, t: &LiftOffTally, static_loads: &[f64; 6]) -> LiftOff {
    let fs = s.sample_rate_hz;
    let time_of = |k: usize| (s.settle_samples() + k) as f64 / fs;
    let shares = t.shares();
    let wheels = (0..6)
        .map(|i| WheelLiftOff {
            static_load_n: static_loads[i],
            share: shares[i],
            first_s: t.first[i].map(time_of),
            min_total_load_n: t.min_load[i],
        })
        .collect();
    let lifted: Vec<String> = shares
        .iter()
        .enumerate()
        .filter(|(_, &share)| share > 0.0)
        .map(|(i, share)| format!("wheel {} {:.3} %", i + 1, 100.0 * share))
        .collect();
    let warning = (!lifted.is_empty()).then(|| match s.tyre_contact {
        TyreContact::Linear => format!(
            "lift-off: the total tyre load falls below zero ({} of the analysed time); there \
             the linear model has the tyre pull on the road and its results are not physical",
            lifted.join(", ")
        ),
        TyreContact::Unilateral => format!(
            "lift-off: wheels in flight ({} of the analysed time); the unilateral tyres carry \
             no load there (modelled, not an error)",
            lifted.join(", ")
        ),
    });
    LiftOff {
        wheels,
        intervals_s: t
            .intervals
            .iter()
            .map(|&[a, b]| [time_of(a), time_of(b)])
            .collect(),
        intervals_left_off: t.intervals_left_off,
        warning,
    }
}

/// The statistics, comfort measures, PSD and peaks of each history after the settle time
/// (`records`, with their `units`), in their order. The PSDs are estimated two records to a
/// transform (`welch_psd_many`) and the acceleration channels weighted two to a transform
/// (`comfort_many`), the one-third-octave spectra two records to a transform
/// (`third_octave_spectra`), with the plans and Wk weights the process shares. `progress(fraction of
/// the analysis)` is asked after every ~65 536 points of transform and between the channels'
/// statistics; a `false` cancels.
fn analyse_records(
    s: &Scenario,
    records: &[&[f64]],
    units: &[&str],
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Vec<ChannelResult>, RunError> {
    // Shares of the analysis: Welch, the Wk weighting, the statistics.
    const WELCH: f64 = 0.2;
    const WEIGHTING: f64 = 0.7;
    let fs = s.sample_rate_hz;
    let segment_length = s.segment_length();
    let overlap = segment_length / 2;
    let settings = WelchSettings {
        sample_rate_hz: fs,
        segment_length,
        overlap,
    };
    let psds = welch_psd_many_until(records, settings, &mut |f| progress(WELCH * f))
        .map_err(failed)?
        .ok_or(RunError::Cancelled)?;
    let accelerations: Vec<&[f64]> = records
        .iter()
        .zip(units)
        .filter(|(_, unit)| is_acceleration(unit))
        .map(|(x, _)| *x)
        .collect();
    let mut comforts =
        comfort_many_until(&accelerations, fs, &mut |f| progress(WELCH + WEIGHTING * f))
            .ok_or(RunError::Cancelled)?
            .into_iter();
    // two records to a transform, as the PSDs
    let weighted: Vec<bool> = units.iter().map(|unit| is_acceleration(unit)).collect();
    let mut third_octaves = third_octave_spectra(records, fs, &weighted).into_iter();
    let mut results = Vec::with_capacity(records.len());
    for (n, ((x, unit), psd)) in records.iter().zip(units).zip(psds).enumerate() {
        let segments = (x.len() - segment_length) / (segment_length - overlap) + 1;
        let psd_settings = PsdSettings::Welch {
            window: "hann".into(),
            sample_rate_hz: fs,
            segment_length,
            overlap,
            segments,
            covered_samples: (segments - 1) * (segment_length - overlap) + segment_length,
            resolution_hz: psd.resolution_hz(),
            max_frequency_hz: s.max_frequency_hz(),
        };
        let c = if is_acceleration(unit) {
            comforts.next()
        } else {
            None
        };
        let duration_s = x.len() as f64 / fs;
        let iso2631 = c.as_ref().map(|c| {
            let measures = WeightedMeasures {
                weighted_rms: c.weighted_rms,
                weighted_peak: Some(c.peak),
                mtvv: Some(c.mtvv),
                vdv: Some(c.vdv),
                duration_s,
            };
            assess(&measures, s.exposure_h())
        });
        results.push(ChannelResult {
            unit: unit.to_string(),
            rms: rms(x),
            max_abs: finite(max_abs(x)),
            crest_factor: finite(crest_factor(x)),
            weighted_rms: c.as_ref().and_then(|c| finite(c.weighted_rms)),
            vdv: c.as_ref().and_then(|c| finite(c.vdv)),
            mtvv: c.as_ref().and_then(|c| finite(c.mtvv)),
            comfort: c.as_ref().map(|c| c.reaction.to_string()),
            ride_band: ride_band(&psd, 0.0, s.kind != Kind::BlockTest),
            psd: reported_psd(&psd, s.max_frequency_hz(), psd_settings),
            peaks: peaks(&psd),
            tones: None,
            iso2631,
            third_octave: third_octaves.next(),
        });
        let statistics = (n + 1) as f64 / records.len() as f64;
        if !progress(WELCH + WEIGHTING + (1.0 - WELCH - WEIGHTING) * statistics) {
            return Err(RunError::Cancelled);
        }
    }
    Ok(results)
}

/// A channel of the spectral method: its name, the model output it is read from, and a
/// linear filter of that output (the seat's transmissibility `a_seat / a_cab`), if any.
pub(crate) type SpectralChannel<'a> = (&'a str, usize, Option<&'a dyn Fn(f64) -> Complex64>);

/// The spectral method: exact road-response PSD on the Welch grid, plus the tones; a
/// filtered channel's density is its output's times `|H(f)|²` and its tones' phasors its
/// output's times `H(f)`.
fn spectral_channels(
    s: &Scenario,
    p: &Parameters,
    space: &StateSpace,
    named: &[SpectralChannel],
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<BTreeMap<String, ChannelResult>, RunError> {
    let channels: Vec<usize> = named.iter().map(|&(_, c, _)| c).collect();
    let channels = channels.as_slice();
    let fs = s.sample_rate_hz;
    let segment_length = s.segment_length();
    let df = fs / segment_length as f64;
    let frequency_hz: Vec<f64> = (0..=segment_length / 2).map(|k| k as f64 * df).collect();
    let gq = grade_gq_n0(p.road_grade);
    // The response in chunks of frequencies, asking `progress` between them (a chunk is a few
    // ms); only the channels' rows are kept.
    let mut densities = vec![Vec::with_capacity(frequency_hz.len()); channels.len()];
    for (n, chunk) in frequency_hz.chunks(SPECTRAL_CHUNK_BINS).enumerate() {
        // The road as the tyres see it: a contact patch scales each harmonic by its factor,
        // so the PSD by its square (a point contact leaves it as it is, bit for bit).
        let ell = p.tyre_contact_length;
        let seen = |n: f64| {
            let sq = road_psd(gq, n, p.road_n_min, p.road_n_max);
            if ell > 0.0 {
                sq * patch_factor(n, ell).powi(2)
            } else {
                sq
            }
        };
        for (d, chunk_density) in densities
            .iter_mut()
            .zip(road_response_psd_of(space, seen, chunk, channels))
        {
            d.extend(chunk_density);
        }
        let done = ((n + 1) * SPECTRAL_CHUNK_BINS).min(frequency_hz.len());
        if !progress(done as f64 / frequency_hz.len() as f64) {
            return Err(RunError::Cancelled);
        }
    }
    let tones = tone_amplitudes(s, p, space);
    let table = output_table();
    let mut results = BTreeMap::new();
    for (&(name, c, filter), mut density) in named.iter().zip(densities) {
        if let Some(h) = filter {
            for (d, &f) in density.iter_mut().zip(&frequency_hz) {
                *d *= h(f).norm_sqr();
            }
        }
        let psd = Psd {
            frequency_hz: frequency_hz.clone(),
            density,
            settings: WelchSettings {
                sample_rate_hz: fs,
                segment_length,
                overlap: 0,
            },
        };
        let unit = table[c].unit;
        let mut variance: f64 = psd.density.iter().sum::<f64>() * df;
        let mut weighted_variance: f64 = psd
            .frequency_hz
            .iter()
            .zip(&psd.density)
            .map(|(&f, &d)| wk_weighting(f).norm_sqr() * d)
            .sum::<f64>()
            * df;
        let mut tone_list = Vec::new();
        let mut band_tone_power = 0.0;
        for tone in &tones {
            let f = tone.frequency_hz;
            let amplitude = match filter {
                Some(h) => (tone.amplitudes[c] * h(f)).norm(),
                None => tone.amplitudes[c].norm(),
            };
            let power = amplitude * amplitude / 2.0;
            if (RIDE_BAND_HZ.0..=RIDE_BAND_HZ.1).contains(&f) {
                band_tone_power += power;
            }
            variance += power;
            weighted_variance += wk_weighting(f).norm_sqr() * power;
            tone_list.push(Tone {
                source: tone.source.clone(),
                frequency_hz: f,
                amplitude,
                power,
            });
        }
        let weighted_rms = is_acceleration(unit).then(|| weighted_variance.sqrt());
        let settings = PsdSettings::Spectral {
            sample_rate_hz: fs,
            segment_length,
            resolution_hz: df,
            max_frequency_hz: s.max_frequency_hz(),
        };
        results.insert(
            name.to_string(),
            ChannelResult {
                unit: unit.to_string(),
                rms: variance.sqrt(),
                max_abs: None,
                crest_factor: None,
                weighted_rms,
                vdv: None,
                mtvv: None,
                comfort: weighted_rms.map(|w| comfort_reaction(w).to_string()),
                ride_band: ride_band(&psd, band_tone_power, true),
                psd: reported_psd(&psd, s.max_frequency_hz(), settings),
                peaks: peaks(&psd),
                third_octave: Some(spectral_third_octave(&psd, &tone_list, fs, unit)),
                tones: Some(tone_list),
                iso2631: weighted_rms.map(|a_w| {
                    let measures = WeightedMeasures {
                        weighted_rms: a_w,
                        weighted_peak: None,
                        mtvv: None,
                        vdv: None,
                        duration_s: s.analysed_samples() as f64 / fs,
                    };
                    assess(&measures, s.exposure_h())
                }),
            },
        );
    }
    Ok(results)
}

/// The spectral method's one-third-octave spectrum: each PSD bin's `density · Δf` and each
/// tone's power as lines.
fn spectral_third_octave(psd: &Psd, tones: &[Tone], fs: f64, unit: &str) -> ThirdOctaveSpectrum {
    let df = psd.resolution_hz();
    let (mut frequency_hz, mut power): (Vec<f64>, Vec<f64>) = psd
        .frequency_hz
        .iter()
        .zip(&psd.density)
        .map(|(&f, &d)| (f, d * df))
        .unzip();
    for tone in tones {
        frequency_hz.push(tone.frequency_hz);
        power.push(tone.power);
    }
    third_octave_of_lines(&frequency_hz, &power, fs, is_acceleration(unit))
}

/// Frequencies of the spectral method's response computed between two calls of `progress`
/// (one 11 × 11 complex solve each, about a µs).
const SPECTRAL_CHUNK_BINS: usize = 1024;

/// A built-in tone's steady state in every output.
struct ToneAmplitudes {
    /// `engine`, `motors`, or `engine+motors` when they share a frequency
    source: String,
    frequency_hz: f64,
    /// complex amplitude of every output (the phasor of `sin`)
    amplitudes: Vec<Complex64>,
}

/// Steady-state complex amplitudes of every output under the built-in tones that are on.
/// Tones at one frequency add as phasors.
fn tone_amplitudes(s: &Scenario, p: &Parameters, space: &StateSpace) -> Vec<ToneAmplitudes> {
    let mut tones: Vec<ToneAmplitudes> = Vec::new();
    let mut add = |source: &str, frequency_hz: f64, amplitudes: Vec<Complex64>| match tones
        .iter_mut()
        .find(|t| t.frequency_hz == frequency_hz)
    {
        Some(tone) => {
            tone.source.push_str(&format!("+{source}"));
            for (a, b) in tone.amplitudes.iter_mut().zip(amplitudes) {
                *a += b;
            }
        }
        None => tones.push(ToneAmplitudes {
            source: source.to_string(),
            frequency_hz,
            amplitudes,
        }),
    };
    // F sin(ωt + φ) is the phasor F e^{jφ} of sin.
    if s.engine_on() && p.engine_frequency() > 0.0 {
        let f = p.engine_frequency();
        let phasor = Complex64::from_polar(p.engine_force, p.engine_phase);
        let h = FrequencyResponse::new(space, f).force(ENGINE_FORCE);
        add("engine", f, h.iter().map(|x| x * phasor).collect());
    }
    if s.motors_on() && p.motor_frequency() > 0.0 {
        let f = p.motor_frequency();
        let h = FrequencyResponse::new(space, f).motors(s.motors.phases);
        add("motors", f, h.iter().map(|x| x * p.motor_force).collect());
    }
    tones
}
