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
