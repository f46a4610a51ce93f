"""fmpy end to end on the packaged FMU `AgriVehicle11Dof.fmu`.

- `fmpy validate` finds no problems (the CLI and `validate_fmu`).
- `simulate_fmu` with input arrays (a road ramp, a bump on one track, motor and engine forces)
  matches the independent scipy solution of `reference_model.py` to 1e-6 of each output
  channel's scale.
- fmpy's low-level FMU2Slave with fmi2SetRealInputDerivatives (the path simulate_fmu cannot
  take with 21 inputs) matches the scipy first-order hold to the same 1e-6.
- The built-in grade-D road through fmpy is the documented realisation (road.rs: band layout,
  SplitMix64 phases): the outputs equal the exact steady response to that harmonic sum, at the
  issue's 1/2560 s step and at 1/32 s with the road sub-stepped inside the FMU.
- The built-in grade-D road through fmpy reproduces the spectral-method PSD of MODEL.md within
  the spec's tolerances (band RMS, octave powers, peak frequency), averaged over 1600 s
  (4 seeds x 400 s after 10 s of settling, at 2560 Hz: ~4.1 M steps, about 65-75 s here).
- The paper's two scenarios run with start values alone: grade D at 30 km/h with the engine and
  motor sources (their tones appear in the cab PSD with the frequency-response amplitude), and
  the two-block test (grade B, 10 km/h, blocks of 0.06 m and 0.09 m 10 m apart) with one
  fluctuation per block at the times the blocks reach each axle.

What fmpy 0.3.32 gives the FMU (src/fmpy/simulation.py, `simulateCS` and `Input`): a
co-simulation run steps at `output_interval`, from `time = start + n * output_interval`; before
each `doStep` it sets every input to the table's linear interpolation at the step's start
(`Input.apply(time)`), and it calls `fmi2SetRealInputDerivatives` only when
`set_input_derivatives=True` (a path that is broken for FMUs with other than 9 inputs, FMU.md).
So the FMU receives inputs held over each step: the reference is the zero-order hold of exactly
those values (computed with fmpy's own `Input.interpolate`), which makes this a comparison of the
same equations. Outputs are sampled after each step (state there, inputs of the step just
finished), and once at the start after initialisation with the first inputs.

Run from the repository root: `python -m pytest -q tests/python/test_fmu_fmpy.py`.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.simulation import Input
from fmpy.validation import validate_fmu
from scipy.signal import welch

import reference_model as ref
from conftest import require_fmu

# Both sides are exact solutions of the same held-input equations; the FMU and the reference
# differ by rounding (~1e-11, see test_model_scipy.py). The bound 1e-6 of a channel's
# scale is far above that and far below any modelling or input-handling difference (a step of
# input delay changes channels by ~h/T ~ 1e-2).
FMPY_TOLERANCE = 1e-6

# MODEL.md, numerical contract for a stationary run on a random road.
PSD_AVERAGED_S = 1600.0  # at least this much driving, averaged
BAND = (0.5, 20.0)  # Hz, band RMS
BAND_RMS_TOLERANCE = 0.03
OCTAVES = ((1.0, 2.0), (2.0, 4.0), (4.0, 8.0), (8.0, 16.0))  # Hz
OCTAVE_TOLERANCE = 0.15
PEAK_TOLERANCE_HZ = 0.35

OUTPUT_RATE_HZ = 2560.0  # the output interval for the PSD and the paper scenarios
# The start-up transient from rest, left out of statistics: the slowest mode decays at 1.95 1/s
# (ReferenceModel().A's eigenvalues), so after 10 s it is below e^-19.
SETTLE_S = 10.0


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory):
    """The FMU extracted once (simulate_fmu accepts the directory: no re-extraction per run)."""
    path = require_fmu()
    directory = tmp_path_factory.mktemp("fmu")
    extract(str(path), unzipdir=str(directory))
    return str(directory), read_model_description(str(path))


def run(unzipped, **kwargs):
    directory, description = unzipped
    return simulate_fmu(directory, model_description=description, **kwargs)


# ---- validation ------------------------------------------------------------------------------


def test_fmpy_validate_finds_no_problems():
    path = require_fmu()
    done = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout, done.stdout
    assert validate_fmu(str(path)) == []


def test_variables_are_the_spec_tables(unzipped):
    _, description = unzipped
    by_causality = {}
    for v in description.modelVariables:
        by_causality.setdefault(v.causality, []).append(v.name)
    assert by_causality["input"] == ref.INPUT_NAMES
    assert sorted(by_causality["output"]) == sorted(ref.output_names())
    parameters = set(by_causality.get("parameter", []))
    missing = set(ref.DEFAULTS) - parameters
    assert not missing, f"parameters of MODEL.md missing from the FMU: {sorted(missing)}"
    assert description.coSimulation.canHandleVariableCommunicationStepSize


# ---- input arrays against the scipy solution -------------------------------------------------


def road_profile(s):
    """Both tracks' heights and slopes at road coordinates s (m): a ramp of 0.05 m over 2 m from
    s = 3 m on both, and a raised-cosine bump of 0.04 m over 0.8 m at s = 20 m on the left only
    (so that roll and the beams are excited too)."""
    ramp = np.clip((s - 3.0) / 2.0, 0.0, 1.0) * 0.05
    ramp_slope = np.where((s > 3.0) & (s < 5.0), 0.05 / 2.0, 0.0)
    xi = (s - 20.0) / 0.8
    on = (xi > 0) & (xi < 1)
    bump = np.where(on, 0.02 * (1 - np.cos(2 * np.pi * xi)), 0.0)
    bump_slope = np.where(on, 0.02 * 2 * np.pi / 0.8 * np.sin(2 * np.pi * xi), 0.0)
    return (ramp + bump, ramp_slope + bump_slope), (ramp, ramp_slope)


def input_table(m, t):
    """The structured input array of the 21 FMU inputs at times t (road from the wheels'
    positions u t - D_i, motors 120 Hz with distinct phases, engine 37.5 Hz)."""
    u = m.p["speed"]
    columns = {}
    for i in range(1, 7):
        s = u * t - m.axle_distance(i)
        left, right = road_profile(s)
        height, slope = left if i % 2 == 1 else right
        columns[f"z_road_{i}"] = height
        columns[f"v_road_{i}"] = u * slope
        ramp_on = np.clip((t - 1.0) / 2.0, 0.0, 1.0)  # motor forces ramp in from 1 s to 3 s
        columns[f"F_motor_{i}"] = 4e3 * ramp_on * np.sin(2 * np.pi * 120.0 * t + 0.9 * i)
    columns["F_engine"] = 12e3 * np.sin(2 * np.pi * 37.5 * t + 0.2) * (t > 0.5)
    # the coupling ports: a seat pushing on the cab, an implement on the hitch
    columns["F_cab"] = 1.5e3 * np.sin(2 * np.pi * 2.3 * t)
    columns["F_hitch"] = -2e3 * np.sin(2 * np.pi * 1.1 * t + 0.5) * (t > 1.5)
    table = np.zeros(t.size, dtype=[("time", np.float64)] + [(n, np.float64) for n in ref.INPUT_NAMES])
    table["time"] = t
    for name, values in columns.items():
        table[name] = values
    return table


def test_input_arrays_match_the_scipy_solution(unzipped):
    m = ref.ReferenceModel()
    h = 1.0 / 2560.0
    steps = 8 * 2560  # 8 s: the ramp and the bump under all three axles
    # The table on the communication grid as fmpy computes it (start + n * interval).
    t = np.array([k * h for k in range(steps + 1)])
    table = input_table(m, t)
    result = run(unzipped, stop_time=steps * h, output_interval=h, input=table,
                 output=m.output_names)
    assert result.size == steps + 1
    np.testing.assert_allclose(result["time"], t, rtol=0, atol=1e-12)
    # What fmpy set before the step from t_k: its own interpolation of the table at t_k.
    values = np.stack([table[n] for n in ref.INPUT_NAMES])
    held = np.array([Input.interpolate(time=tk, t=t, table=values)[0] for tk in t[:-1]])
    _, _, y_ref = m.simulate(h, held)
    got = np.column_stack([result[n] for n in m.output_names])
    scale = np.max(np.abs(y_ref), axis=0)
    assert np.all(scale > 0)
    errors = np.max(np.abs(got - y_ref), axis=0) / scale
    worst = int(np.argmax(errors))
    print(f"\ninput arrays: worst channel {m.output_names[worst]}, {errors[worst]:.1e} of its scale")
    bad = {m.output_names[i]: f"{errors[i]:.2e}" for i in np.flatnonzero(errors > FMPY_TOLERANCE)}
    assert not bad, f"channels off by more than {FMPY_TOLERANCE:g} of their scale: {bad}"


def test_input_derivatives_through_fmu2slave_follow_the_first_order_hold(unzipped):
    # simulate_fmu cannot use fmi2SetRealInputDerivatives with 21 inputs (FMU.md), so this
    # drives the FMU with fmpy's low-level FMU2Slave: at each communication point the inputs'
    # values and first derivatives, a continuous piecewise-linear signal (a new slope every
    # 0.1 s). The reference is the exact first-order hold of the same values and slopes.
    directory, description = unzipped
    m = ref.ReferenceModel()
    h, steps = 1e-3, 2000
    rng = np.random.default_rng(21)
    scale = np.array([0.02] * 6 + [0.1] * 6 + [2e3] * 6 + [1e4] + [2e3] * 2)
    slope_blocks = rng.uniform(-1, 1, (steps // 100, ref.INPUT_COUNT)) * scale * 5
    slopes = np.repeat(slope_blocks, 100, axis=0)
    starts = rng.uniform(-1, 1, ref.INPUT_COUNT) * scale + np.vstack([np.zeros(ref.INPUT_COUNT), np.cumsum(slopes * h, axis=0)[:-1]])
    vr = {v.name: v.valueReference for v in description.modelVariables}
    inputs = [vr[n] for n in ref.INPUT_NAMES]
    outputs = [vr[n] for n in m.output_names]
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=directory,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="foh")
    got = np.empty((steps + 1, len(outputs)))
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0, stopTime=steps * h)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in range(steps):
            fmu.setReal(inputs, list(starts[k]))
            fmu.setRealInputDerivatives(inputs, [1] * ref.INPUT_COUNT, list(slopes[k]))
            if k == 0:
                got[0] = fmu.getReal(outputs)
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            got[k + 1] = fmu.getReal(outputs)  # the inputs have followed their ramps to t + h
        fmu.terminate()
    finally:
        fmu.freeInstance()
    _, _, y_ref = m.simulate(h, starts, slopes)
    scale = np.max(np.abs(y_ref), axis=0)
    errors = np.max(np.abs(got - y_ref), axis=0) / scale
    worst = int(np.argmax(errors))
    print(f"\ninput derivatives: worst channel {m.output_names[worst]}, {errors[worst]:.1e} of its scale")
    assert errors[worst] <= FMPY_TOLERANCE, f"{m.output_names[worst]}: {errors[worst]:.2e} of its scale"


# ---- the built-in grade-D road ---------------------------------------------------------------

# The FMU's road against the documented harmonic sum (road.rs: band layout, SplitMix64 phases):
# what differs is the FMU's evaluation of it, a cubic Hermite interpolant on a 1/32 m grid
# (road.rs: within 0.12 % of the RMS height by the triangle-inequality bound; the harmonics'
# errors add with random phases, so the actual error is ~1e-4) and the linear hold of the road
# over each sub-step (gain sinc^2(f dt), 1 - 3e-4 at the band's top, 23.6 Hz, for
# dt = 1/2560 s). 2e-3 of each channel's RMS bounds the largest difference with margin.
REALISATION_TOLERANCE = {1 / 2560: 2e-3,
                         # 1/32 s steps, 9 road sub-steps of 3.5 ms (1/32 m of travel at most):
                         # the hold's gain error reaches (pi f dt)^2 / 3 = 2.6 % at 23.6 Hz,
                         # and its images reach a_cab through the road velocity's direct
                         # feedthrough; 2e-2 of the RMS bounds that.
                         1 / 32: 2e-2}
REALISATION_CHANNELS = ["a_cab", "F_tyre_1", "F_tyre_6", "theta_2_ddot"]


@pytest.fixture(scope="module")
def exact_grade_d_seed_7():
    """Sample times 20..30 s every 1/32 s (on both step grids) and the exact steady response."""
    m = ref.ReferenceModel({"road_grade": 4, "road_seed": 7})
    t = 20.0 + np.arange(320) / 32
    return t, m.steady_road_response(t, REALISATION_CHANNELS, grade=4, seed=7)


@pytest.mark.parametrize("h", sorted(REALISATION_TOLERANCE))
def test_builtin_road_is_the_documented_realisation(unzipped, exact_grade_d_seed_7, h):
    # Grade D, seed 7, 30 km/h from rest: after 20 s (the slowest mode decays at 1.95 1/s, so the
    # start-up transient is below e^-39) the outputs are the steady response to the documented
    # profile under each wheel at u t - D_i. A wrong seed, phase order, track, delay or speed
    # gives differences of the order of the RMS itself.
    t, exact = exact_grade_d_seed_7
    result = run(unzipped, stop_time=30.0, output_interval=h, output=REALISATION_CHANNELS,
                 start_values={"road_grade": 4, "speed": 30 / 3.6, "road_seed": 7})
    index = np.rint(t / h).astype(int)
    np.testing.assert_allclose(result["time"][index], t, rtol=0, atol=1e-9)
    for c, name in enumerate(REALISATION_CHANNELS):
        rms = np.sqrt(np.mean(exact[:, c] ** 2))
        error = np.max(np.abs(result[name][index] - exact[:, c])) / rms
        assert error <= REALISATION_TOLERANCE[h], f"{name}: {error:.2e} of its RMS at h = {h}"



def welch_psd(x, fs):
    # 20 s Hann segments, half overlap: 0.05 Hz resolution (peak frequency to well under 0.35 Hz).
    return welch(x, fs=fs, window="hann", nperseg=int(20 * fs), noverlap=int(10 * fs),
                 detrend="constant", scaling="density")


def band_power(f, s, lo, hi):
    df = f[1] - f[0]
    inside = (f >= lo) & (f < hi)
    return float(np.sum(s[inside]) * df)


def psd_runs():
    """(seeds, run length s) covering PSD_AVERAGED_S after SETTLE_S each."""
    seeds = (1, 2, 3, 4)
    return seeds, PSD_AVERAGED_S / len(seeds) + SETTLE_S


def test_grade_d_road_reproduces_the_spectral_psd(unzipped):
    m = ref.ReferenceModel({"road_grade": 4})
    seeds, length = psd_runs()
    h = 1.0 / OUTPUT_RATE_HZ
    spectra, started = [], time.perf_counter()
    for seed in seeds:
        result = run(unzipped, stop_time=length, output_interval=h, output=["a_cab"],
                     start_values={"road_grade": 4, "speed": 30 / 3.6, "road_seed": seed})
        a_cab = result["a_cab"][int(SETTLE_S * OUTPUT_RATE_HZ):]
        assert np.all(np.isfinite(a_cab))
        f, s = welch_psd(a_cab, OUTPUT_RATE_HZ)
        spectra.append(s)
    elapsed = time.perf_counter() - started
    print(f"\nPSD: {len(seeds)} x {length:g} s at {OUTPUT_RATE_HZ:g} Hz through fmpy in {elapsed:.1f} s")
    s = np.mean(spectra, axis=0)
    cab = m.output_index("a_cab")
    s_ref = m.road_response_psd(f)[cab]
    rms, rms_ref = (math.sqrt(band_power(f, x, *BAND)) for x in (s, s_ref))
    assert abs(rms / rms_ref - 1) <= BAND_RMS_TOLERANCE, f"band RMS {rms:.4f} vs {rms_ref:.4f} m/s2"
    for lo, hi in OCTAVES:
        p, p_ref = band_power(f, s, lo, hi), band_power(f, s_ref, lo, hi)
        assert abs(p / p_ref - 1) <= OCTAVE_TOLERANCE, f"octave {lo}-{hi} Hz: {p:.4g} vs {p_ref:.4g}"
    in_band = (f >= BAND[0]) & (f <= BAND[1])
    fine = np.arange(BAND[0], BAND[1], 0.001)
    peak = f[in_band][np.argmax(s[in_band])]
    peak_ref = fine[np.argmax(m.road_response_psd(fine)[cab])]
    assert abs(peak - peak_ref) <= PEAK_TOLERANCE_HZ, f"peak {peak:.3f} Hz vs {peak_ref:.3f} Hz"


# ---- the paper's scenarios with start values alone -------------------------------------------


def test_coupled_scenario_shows_the_engine_and_motor_tones(unzipped):
    # Fig. 4/5: grade D, 30 km/h, engine and motor sources on.
    start_values = {"road_grade": 4, "speed": 30 / 3.6,
                    "engine_excitation": True, "motor_excitation": True}
    length = SETTLE_S + 40.0
    result = run(unzipped, stop_time=length, output_interval=1 / OUTPUT_RATE_HZ,
                 output=["a_cab", "F_tyre_1", "z_e"], start_values=start_values)
    for name in ("a_cab", "F_tyre_1", "z_e"):
        assert np.all(np.isfinite(result[name])), name
    a_cab = result["a_cab"][int(SETTLE_S * OUTPUT_RATE_HZ):]
    f, s = welch(a_cab, fs=OUTPUT_RATE_HZ, window="hann", nperseg=int(4 * OUTPUT_RATE_HZ),
                 scaling="density")  # 0.25 Hz bins
    m = ref.ReferenceModel({"engine_excitation": 1, "motor_excitation": 1})
    cab = m.output_index("a_cab")
    for w, U in m.builtin_tones():
        f0 = w / (2 * math.pi)
        # The tone's power: the PSD integrated over +-1 Hz (the Hann main lobe is +-0.5 Hz; the
        # leakage outside +-1 Hz is < 1e-3 of the power). The road's input ends at
        # n_max u = 23.6 Hz, so nothing else lies there. Expected: (|H(f0)| F)^2 / 2.
        power = band_power(f, s, f0 - 1.0, f0 + 1.0 + 1e-9)
        expected = abs(m.frequency_response(f0, U)[cab]) ** 2 / 2
        print(f"\n{f0:g} Hz tone: power {power:.4g} (m/s2)^2, frequency response {expected:.4g}")
        # 1 %: leakage (< 1e-3) plus the window's cross terms with the other tone and the
        # road, averaged over 19 segments.
        assert power == pytest.approx(expected, rel=0.01), f"{f0} Hz tone"
        # It stands out of its neighbourhood by orders of magnitude.
        near = (np.abs(f - f0) > 3.0) & (np.abs(f - f0) < 10.0)
        assert s[np.argmin(np.abs(f - f0))] > 1e3 * np.median(s[near]), f"{f0} Hz tone"


def test_two_block_scenario_fluctuates_when_each_axle_meets_each_block(unzipped):
    # The pulse test: grade B, 10 km/h, blocks of 0.06 m and 0.09 m at 12.5 m and 22.5 m.
    speed = 10 / 3.6
    base = {"road_grade": 2, "speed": speed}
    blocks = {**base, "block_1_height": 0.06, "block_2_height": 0.09}
    length, h = 14.0, 1 / OUTPUT_RATE_HZ
    names = ["a_cab"] + [f"F_tyre_{i}" for i in range(1, 7)]
    with_blocks = run(unzipped, stop_time=length, output_interval=h, output=names, start_values=blocks)
    without = run(unzipped, stop_time=length, output_interval=h, output=names, start_values=base)
    t = with_blocks["time"]
    for name in names:
        assert np.all(np.isfinite(with_blocks[name])), name
    m = ref.ReferenceModel(blocks)
    p = m.p
    block_span = (2 * p["block_edge"] + p["block_1_length"]) / speed  # s on a block
    arrivals = {(k, i): (p[f"block_{k}_position"] + m.axle_distance(i)) / speed
                for k in (1, 2) for i in range(1, 7)}
    # The same seed gives the same road, so the difference is the blocks' response alone. Before
    # the front wheels reach block 1 it is zero to rounding (1e-9 of its peak: the two runs may
    # cut their steps into different numbers of road sub-steps).
    cab = with_blocks["a_cab"] - without["a_cab"]
    first = arrivals[(1, 1)]
    assert np.all(np.abs(cab[t <= first]) <= 1e-9 * np.abs(cab).max()), \
        "the cab moves before the front wheels reach block 1"
    onset = t[np.flatnonzero(np.abs(cab) > 1e-6 * np.abs(cab).max())[0]]
    assert first < onset <= first + 2 * h, f"cab response starts at {onset} s, block 1 at {first} s"
    # Each tyre's load change peaks while that wheel is on the block.
    for k in (1, 2):
        window = (t >= arrivals[(k, 1)]) & (t < (arrivals[(2, 1)] if k == 1 else length))
        for i in range(1, 7):
            d = np.abs(with_blocks[f"F_tyre_{i}"] - without[f"F_tyre_{i}"])
            t_peak = t[window][np.argmax(d[window])]
            assert arrivals[(k, i)] <= t_peak <= arrivals[(k, i)] + block_span, \
                f"tyre {i}, block {k}: peak at {t_peak:.3f} s, on the block {arrivals[(k, i)]:.3f} s"
    # Two fluctuations of the cab, each well above the grade-B background before block 1.
    a = with_blocks["a_cab"]
    background = np.sqrt(np.mean(a[(t > 1.0) & (t < first)] ** 2))
    for k in (1, 2):
        near = (t >= arrivals[(k, 1)]) & (t < arrivals[(k, 1)] + 1.0)
        assert np.max(np.abs(a[near])) > 5 * background, f"block {k}"
    print(f"\nblocks: cab peaks {np.max(np.abs(cab[(t > first) & (t < arrivals[(2, 1)])])):.3f}, "
          f"{np.max(np.abs(cab[t >= arrivals[(2, 1)]])):.3f} m/s2 over a background of {background:.3f} m/s2 RMS")
