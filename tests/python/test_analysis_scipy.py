"""Cross-checks of `agrivib_model::analysis` against scipy and numpy.

The Rust side runs through two example binaries of the model crate, which read a signal on
stdin and print JSON:

* `welch_cli <segment_length> <overlap> <sample_rate_hz>`: `welch_psd`, compared with
  `scipy.signal.welch` (periodic Hann, detrend='constant', one-sided density, mean) to 1e-10.
* `comfort_cli <sample_rate_hz>`: `wk_weighted` and `comfort`, compared with the ISO 2631-1 Wk
  transfer function built here independently as polynomials and evaluated by
  `scipy.signal.freqs`.

Run from the repository root: `python -m pytest tests/python/test_analysis_scipy.py -q`
(cargo from the environment variable CARGO, else `cargo` on the PATH).
"""

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

REPO_ROOT = Path(__file__).resolve().parents[2]
CARGO = os.environ.get("CARGO", "cargo")


def run_example(name, args, x):
    """Runs a model example with the signal `x` on stdin; returns (exit status, stdout, stderr)."""
    # repr() writes the shortest text that reads back as the same double, and Rust's parser
    # rounds correctly, so both sides see the same samples bit for bit.
    text = " ".join(repr(float(v)) for v in x)
    done = subprocess.run(
        [CARGO, "run", "--quiet", "--release", "-p", "agrivib-model", "--example", name, "--"]
        + [str(a) for a in args],
        input=text,
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        timeout=1800,
    )
    return done.returncode, done.stdout, done.stderr


def rust_welch(x, segment_length, overlap, sample_rate_hz):
    status, out, err = run_example("welch_cli", [segment_length, overlap, sample_rate_hz], x)
    assert status == 0, err
    result = json.loads(out)
    return np.array(result["frequency_hz"]), np.array(result["density"])


def rust_comfort(x, sample_rate_hz):
    status, out, err = run_example("comfort_cli", [sample_rate_hz], x)
    assert status == 0, err
    result = json.loads(out)
    return np.array(result["weighted"]), result["comfort"]


def signals():
    """The test signals by name: noise with a seed, sine plus noise of odd length, an offset."""
    rng = np.random.default_rng(20240607)
    t = np.arange(4099) / 50.0
    return {
        "noise": rng.standard_normal(10000),
        "sine_noise_odd": (
            1.5 * np.sin(2 * np.pi * 3.7 * t + 0.3) + 0.2 * rng.standard_normal(t.size)
        ),
        "offset_noise": 50.0 + rng.standard_normal(3000),
        "short": rng.standard_normal(17),
        "one_segment": rng.standard_normal(64),
    }


# (signal, segment_length, overlap, sample_rate_hz): half overlap, no overlap, odd segment
# length, the largest overlap, segments that leave a remainder, a single segment, the shortest
# segment, and an offset that only the per-segment detrend removes. (The offset is 50 standard
# deviations, not 1e5: removing the mean cancels digits in proportion, and at 1e5 the two
# sides' different summation orders of the mean alone move the DC bin by 1e-9.)
WELCH_CASES = [
    ("noise", 256, 128, 100.0),
    ("noise", 256, 0, 100.0),
    ("noise", 1000, 333, 1.0),
    ("sine_noise_odd", 255, 100, 50.0),
    ("sine_noise_odd", 1024, 1023, 50.0),
    ("sine_noise_odd", 4099, 0, 50.0),
    ("offset_noise", 512, 256, 1000.0),
    ("offset_noise", 301, 150, 2560.0),
    ("short", 2, 1, 1.0),
    ("short", 5, 0, 3.0),
    ("one_segment", 64, 32, 10.0),
]


@pytest.mark.parametrize("name,segment_length,overlap,sample_rate_hz", WELCH_CASES)
def test_welch_matches_scipy(name, segment_length, overlap, sample_rate_hz):
    x = signals()[name]
    f_rust, s_rust = rust_welch(x, segment_length, overlap, sample_rate_hz)
    f_scipy, s_scipy = signal.welch(
        x,
        fs=sample_rate_hz,
        window="hann",
        nperseg=segment_length,
        noverlap=overlap,
        nfft=None,
        detrend="constant",
        return_onesided=True,
        scaling="density",
        average="mean",
    )
    assert f_rust.shape == f_scipy.shape
    assert_allclose(f_rust, f_scipy, rtol=1e-10, atol=1e-14 * np.max(np.abs(f_scipy)))
    assert_allclose(s_rust, s_scipy, rtol=1e-10, atol=1e-14 * np.max(s_scipy))


def test_scipy_hann_is_periodic():
    """The window the comparison relies on: scipy's 'hann' for spectra is the periodic one."""
    n = 8
    expected = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
    assert_allclose(signal.get_window("hann", n), expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "args,length,field",
    [
        ([1, 0, 1.0], 10, "`segment_length` = 1"),
        ([8, 8, 1.0], 10, "`overlap` = 8"),
        ([8, 4, "nan"], 10, "`sample_rate_hz` = NaN"),
        ([8, 4, -2.0], 10, "`sample_rate_hz` = -2"),
        ([16, 4, 1.0], 10, "signal of 10 samples is shorter than `segment_length` = 16"),
    ],
)
def test_welch_refusals_name_field_and_value(args, length, field):
    status, out, err = run_example("welch_cli", args, np.zeros(length))
    assert status != 0
    assert out == ""
    assert field in err


def wk_polynomials():
    """ISO 2631-1 / ISO 8041-1 Wk as numerator and denominator polynomials in s (rad/s)."""
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * f for f in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    q1 = q2 = 1 / math.sqrt(2)
    q4, q5, q6 = 0.63, 0.91, 0.91
    stages = [
        ([1.0, 0.0, 0.0], [1.0, w1 / q1, w1 * w1]),  # high pass
        ([w2 * w2], [1.0, w2 / q2, w2 * w2]),  # low pass
        ([1 / w3, 1.0], [1 / w4**2, 1 / (q4 * w4), 1.0]),  # a-v transition
        (
            list(np.array([1 / w5**2, 1 / (q5 * w5), 1.0]) * (w5 / w6) ** 2),
            [1 / w6**2, 1 / (q6 * w6), 1.0],
        ),  # upward step
    ]
    b, a = np.array([1.0]), np.array([1.0])
    for num, den in stages:
        b, a = np.polymul(b, num), np.polymul(a, den)
    return b, a


def wk(f_hz):
    b, a = wk_polynomials()
    _, h = signal.freqs(b, a, worN=2 * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float)))
    return h


def test_weighted_sine_rms():
    """A 4 Hz sine, once the weighting's start-up transient has gone, is weighted by |Wk(4)|."""
    amplitude, f, fs = 1.3, 4.0, 1000.0
    t = np.arange(30000) / fs
    x = amplitude * np.sin(2 * np.pi * f * t)
    weighted, comfort = rust_comfort(x, fs)
    assert weighted.shape == x.shape
    # 10 s in, the slowest transient (0.4 Hz high pass, decaying as e^(-1.78 t/s)) is down by
    # 2e-8 of its start; 8 s is 32 whole periods.
    steady = weighted[10000:18000]
    expected = amplitude / math.sqrt(2) * abs(wk(f)[0])
    assert_allclose(np.sqrt(np.mean(steady**2)), expected, rtol=1e-8)
    # The comfort measures are those of the weighted signal.
    assert_allclose(comfort["weighted_rms"], np.sqrt(np.mean(weighted**2)), rtol=1e-12)
    assert_allclose(comfort["vdv"], (np.sum(weighted**4) / fs) ** 0.25, rtol=1e-12)
    assert comfort["reaction"] == "uncomfortable"  # 1.3 * 0.967 / sqrt(2) = 0.89 m/s²


def test_weighted_signal_matches_numpy_fft():
    """wk_weighted is the frequency-domain product with Wk on a zero-padded FFT, as documented:
    numpy's irfft(rfft(x, L) * Wk(f), L)[:n] with L the smallest 2^a 3^b 5^c that is at least
    2n and n + 20 s of samples (wk_padded_length)."""
    rng = np.random.default_rng(5)
    fs = 500.0
    x = rng.standard_normal(3001) + 0.5 * np.sin(2 * np.pi * 6.3 * np.arange(3001) / fs)
    weighted, comfort = rust_comfort(x, fs)
    least = x.size + max(x.size, math.ceil(20.0 * fs))
    length = min(
        n
        for n in (2**a * 3**b * 5**c for a in range(40) for b in range(26) for c in range(18))
        if n >= least
    )
    h = wk(np.fft.rfftfreq(length, 1 / fs))
    reference = np.fft.irfft(np.fft.rfft(x, length) * h, length)[: x.size]
    assert_allclose(weighted, reference, rtol=1e-10, atol=1e-12 * np.max(np.abs(reference)))
    # MTVV: largest 1 s running RMS, the signal taken as zero before its start.
    squares = np.concatenate([np.zeros(500), weighted**2])
    running = np.convolve(squares, np.ones(500), mode="valid")[1:] / 500
    assert_allclose(comfort["mtvv"], np.sqrt(running.max()), rtol=1e-10)


def test_comfort_refuses_bad_sample_rate():
    status, out, err = run_example("comfort_cli", [0.0], np.zeros(10))
    assert status != 0
    assert "`sample_rate_hz` = 0" in err


# ISO 2631-1 assessment (model/src/analysis/iso2631.rs), recomputed here from the weighted
# signal that numpy gives (the FFT reference of test_weighted_signal_matches_numpy_fft).

ANNEX_C = [  # (lower bound, label): the most severe band the value reaches
    (2.0, "extremely uncomfortable"),
    (1.25, "very uncomfortable"),
    (0.8, "uncomfortable"),
    (0.5, "fairly uncomfortable"),
    (0.315, "a little uncomfortable"),
]


def annex_c(a):
    if a > 2.0:
        return "extremely uncomfortable"
    for low, label in ANNEX_C[1:]:
        if a >= low:
            return label
    return "not uncomfortable"


def numpy_weighted(x, fs):
    least = x.size + max(x.size, math.ceil(20.0 * fs))
    length = min(
        n
        for n in (2**a * 3**b * 5**c for a in range(40) for b in range(26) for c in range(18))
        if n >= least
    )
    h = wk(np.fft.rfftfreq(length, 1 / fs))
    return np.fft.irfft(np.fft.rfft(x, length) * h, length)[: x.size]


def reference_assessment(x, fs, exposure_h):
    """The assessment as iso2631.rs documents it, from numpy's weighted signal."""
    w = numpy_weighted(x, fs)
    t = x.size / fs
    a_w = np.sqrt(np.mean(w**2))
    peak = np.max(np.abs(w))
    m = int(round(fs))
    running = np.convolve(np.concatenate([np.zeros(m), w**2]), np.ones(m), mode="valid")[1:] / m
    mtvv = np.sqrt(running.max())
    vdv = (np.sum(w**4) / fs) ** 0.25
    crest, r_mtvv, r_vdv = peak / a_w, mtvv / a_w, vdv / (a_w * t**0.25)
    sufficient = crest <= 9 and r_mtvv <= 1.5 and r_vdv <= 1.75
    if sufficient:
        method, value = "basic", a_w
    elif r_mtvv / 1.5 >= r_vdv / 1.75:
        method, value = "running_rms", mtvv
    else:
        method, value = "vibration_dose", vdv / (1.4 * t**0.25)
    a8 = a_w * math.sqrt(exposure_h / 8)
    vdv_exp = vdv * (exposure_h * 3600 / t) ** 0.25
    zone = [0.45 * math.sqrt(8 / exposure_h), 0.9 * math.sqrt(8 / exposure_h)]

    def verdict(v, action, limit):
        return (
            "above_limit_value"
            if v > limit
            else "above_action_value" if v > action else "below_action_value"
        )

    def position(v, low, high):
        return "below" if v < low else "within" if v <= high else "above"

    order = ["below_action_value", "above_action_value", "above_limit_value"]
    v_a8, v_vdv = verdict(a8, 0.5, 1.15), verdict(vdv_exp, 9.1, 21.0)
    return {
        "numbers": {
            "weighted_rms": a_w,
            "weighted_peak": peak,
            "crest_factor": crest,
            "mtvv": mtvv,
            "vdv": vdv,
            "duration_s": t,
            "mtvv_ratio": r_mtvv,
            "vdv_ratio": r_vdv,
            "rms_value": value,
            "a8": a8,
            "vdv_exposure": vdv_exp,
            "zone_low": zone[0],
            "zone_high": zone[1],
        },
        "basic_method_sufficient": bool(sufficient),
        "governing_method": method,
        "reaction": annex_c(value),
        "basic_reaction": annex_c(a_w),
        "caution_zone_position": position(a_w, *zone),
        "vdv_caution_zone_position": position(vdv_exp, 8.5, 17.0),
        "a8_verdict": v_a8,
        "vdv_verdict": v_vdv,
        "verdict": max(v_a8, v_vdv, key=order.index),
    }


def check_assessment(got, want, rtol):
    n = want["numbers"]
    h = got["health"]
    flat = {
        **{k: got[k] for k in n if k in got},
        "rms_value": got["comfort"]["rms_value"],
        "a8": h["a8"],
        "vdv_exposure": h["vdv_exposure"],
        "zone_low": h["caution_zone"][0],
        "zone_high": h["caution_zone"][1],
    }
    for k, v in n.items():
        assert_allclose(flat[k], v, rtol=rtol, err_msg=k)
    for k in ["basic_method_sufficient", "governing_method"]:
        assert got[k] == want[k], k
    assert got["comfort"]["reaction"] == want["reaction"]
    assert got["comfort"]["basic_reaction"] == want["basic_reaction"]
    for k in [
        "caution_zone_position",
        "vdv_caution_zone_position",
        "a8_verdict",
        "vdv_verdict",
        "verdict",
    ]:
        assert h[k] == want[k], k
    assert (h["a8_action_value"], h["a8_limit_value"]) == (0.5, 1.15)
    assert (h["vdv_action_value"], h["vdv_limit_value"]) == (9.1, 21.0)


def shocks(fs, seconds, seed):
    """Gaussian ride noise (0.25 m/s²) with three 5 Hz half-sine shocks of 6 m/s²."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * fs)) / fs
    x = 0.25 * rng.standard_normal(t.size)
    for start in (7.0, 23.5, 41.0):
        inside = (t >= start) & (t < start + 0.1)
        x[inside] += 6.0 * np.sin(2 * np.pi * 5.0 * (t[inside] - start))
    return x


@pytest.mark.parametrize(
    "name, exposure_h, governing",
    [("shocks", 2.5, "running_rms"), ("noise", 8.0, "basic"), ("shocks_long", 6.0, None)],
)
def test_iso2631_assessment_matches_numpy(name, exposure_h, governing):
    """A synthetic signal: every number of the assessment against numpy's, every verdict."""
    fs = 400.0
    x = {
        "shocks": lambda: shocks(fs, 60.0, 3),
        "noise": lambda: 0.6 * np.random.default_rng(4).standard_normal(int(60 * fs)),
        "shocks_long": lambda: shocks(fs, 120.0, 9) * 1.8,
    }[name]()
    status, out, err = run_example("comfort_cli", [fs, exposure_h], x)
    assert status == 0, err
    got = json.loads(out)["assessment"]
    want = reference_assessment(x, fs, exposure_h)
    check_assessment(got, want, rtol=1e-9)
    if governing is not None:
        assert got["governing_method"] == governing
    if name == "shocks":
        assert got["crest_factor"] > 9 and got["basic_method_sufficient"] is False


def test_iso2631_assessment_of_the_block_test_preset():
    """The paper's block test: the cab acceleration after the settle time, returned at the full
    2560 Hz, assessed here; the result's assessment must be the same."""
    overrides = {"outputs": ["a_cab"], "time_series": {"rate_hz": 2560, "format": "json"}}
    done = subprocess.run(
        [CARGO, "run", "--quiet", "--release", "-p", "agrivib", "--", "run"]
        + ["--preset", "paper-two-block-10kmh", "--overrides", json.dumps(overrides)],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    fs = result["analysis"]["sample_rate_hz"]
    skip = round(result["analysis"]["settle_s"] * fs)
    x = np.array(result["time_series"]["channels"]["a_cab"])[skip:]
    assert x.size == result["analysis"]["analysed_samples"]
    exposure_h = result["scenario"]["exposure_h"]
    assert exposure_h == 8.0
    got = result["channels"]["a_cab"]["iso2631"]
    check_assessment(got, reference_assessment(x, fs, exposure_h), rtol=1e-9)
    # a block test: shocks, the basic method not sufficient
    assert got["basic_method_sufficient"] is False


# One-third-octave band spectra (model/src/analysis/octave.rs).


def iec_bands(fs):
    """IEC 61260-1 base-10 bands 0.5 ... 80 Hz (x = -33 ... -11) below the Nyquist frequency."""
    mids = 1000.0 * 10.0 ** (np.arange(-33, -10) / 10.0)
    lower, upper = mids * 10 ** (-1 / 20), mids * 10 ** (1 / 20)
    keep = upper <= fs / 2
    return mids[keep], lower[keep], upper[keep]


def band_limited_mean_square(x, fs, low, high, weight=None):
    """Mean square of x about its mean between low and high Hz, by an unpadded FFT (a brick
    wall filter and Parseval), optionally weighted by |weight(f)|^2."""
    x = x - x.mean()
    spectrum = np.fft.rfft(x)
    f = np.fft.rfftfreq(x.size, 1 / fs)
    power = 2 * np.abs(spectrum) ** 2 / x.size**2
    power[0] /= 2
    if x.size % 2 == 0:
        power[-1] /= 2
    if weight is not None:
        power = power * np.abs(weight(f)) ** 2
    inside = (f >= low) & (f < high)
    return power[inside].sum()


def rust_octave(x, fs):
    status, out, err = run_example("octave_cli", [fs], x)
    assert status == 0, err
    return json.loads(out)


@pytest.mark.parametrize("fs, seconds", [(256.0, 120.0), (2560.0, 30.0), (100.0, 60.0)])
def test_third_octave_bands_sum_to_the_band_limited_mean_square(fs, seconds):
    """Red noise (a ride-like spectrum) plus a tone: the bands are IEC 61260's, and their
    powers sum to the band-limited mean square (numpy, unpadded) within 1 %, weighted too."""
    rng = np.random.default_rng(int(fs))
    n = int(seconds * fs)
    x = np.cumsum(rng.standard_normal(n)) * 0.05
    x = x - np.convolve(x, np.ones(int(fs)) / int(fs), mode="same")  # remove the drift
    x += 0.3 * np.sin(2 * np.pi * 6.3 * np.arange(n) / fs) + 0.2 * rng.standard_normal(n)
    got = rust_octave(x, fs)
    mids, lower, upper = iec_bands(fs)
    assert_allclose(got["mid_hz"], mids, rtol=1e-12)
    assert_allclose(got["lower_hz"], lower, rtol=1e-12)
    assert_allclose(got["upper_hz"], upper, rtol=1e-12)
    assert_allclose(np.sum(got["power"]), got["total_power"], rtol=1e-12)
    want = band_limited_mean_square(x, fs, lower[0], upper[-1])
    assert abs(got["total_power"] / want - 1) < 0.01, (got["total_power"], want)
    want_w = band_limited_mean_square(x, fs, lower[0], upper[-1], weight=wk)
    assert abs(got["weighted_total_power"] / want_w - 1) < 0.01
    # the tone's band holds at least its A^2/2 = 0.045
    band = int(np.argmin(np.abs(mids - 6.3)))
    assert got["power"][band] > 0.045


def test_third_octave_of_the_random_road_preset():
    """The paper's random road: the result's cab spectrum against numpy's band-limited mean
    square of the analysed record (returned at the full rate), within 1 %."""
    overrides = {"outputs": ["a_cab"], "time_series": {"rate_hz": 2560, "format": "json"}}
    done = subprocess.run(
        [CARGO, "run", "--quiet", "--release", "-p", "agrivib", "--", "run"]
        + ["--preset", "paper-random-road-d-30kmh-road-only", "--overrides", json.dumps(overrides)],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    fs = result["analysis"]["sample_rate_hz"]
    skip = round(result["analysis"]["settle_s"] * fs)
    x = np.array(result["time_series"]["channels"]["a_cab"])[skip:]
    got = result["channels"]["a_cab"]["third_octave"]
    assert got["nominal_hz"][0] == 0.5 and got["nominal_hz"][-1] == 80.0
    _, lower, upper = iec_bands(fs)
    want = band_limited_mean_square(x, fs, lower[0], upper[-1])
    assert abs(got["total_power"] / want - 1) < 0.01
    want_w = band_limited_mean_square(x, fs, lower[0], upper[-1], weight=wk)
    assert abs(got["weighted_total_power"] / want_w - 1) < 0.01
