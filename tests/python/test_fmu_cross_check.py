"""The FMI cross-check package (`cargo xtask cross-check`, written by cross_check.py).

- fmpy's `validate_vendor_repo.validate_test_fmu` finds no problem in the layout (file sizes,
  modelDescription, `_ref.opt`, the CSVs' names and times).
- The CSVs follow the rules beyond that check: quoted header names, time first and strictly
  increasing, at most 1 MB.
- fmpy re-simulates the FMU from `_in.csv` with `_ref.opt`'s settings and passes the
  cross-check comparison (fmpy.util.validate_result: no sample outside the band around the
  reference), and agrees with the reference to 1e-6 of each channel's range (both are exact
  solutions of the same held inputs; the bound is far above rounding and far below one step
  of input delay, ~1e-2).

The second importer, libcosim, re-simulates the same package in test_fmu_libcosim.py.
"""

from __future__ import annotations

import numpy as np
from fmpy import simulate_fmu
from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
from fmpy.util import read_csv, read_ref_opt_file, validate_result

import cross_check
from conftest import require_fmu

AGREEMENT = 1e-6


def test_the_cross_check_package_is_valid_and_reproduced_by_fmpy(tmp_path):
    folder = cross_check.main(str(require_fmu()), str(tmp_path), "0.1.0")
    assert validate_test_fmu(str(folder)) == []
    model = cross_check.MODEL
    for suffix in ("_in.csv", "_ref.csv"):
        path = folder / f"{model}{suffix}"
        assert path.stat().st_size <= 1_000_000, path
        header = path.read_text().splitlines()[0].split(",")
        assert header[0] == '"time"'
        assert all(h.startswith('"') and h.endswith('"') for h in header)
        t = np.loadtxt(path, delimiter=",", skiprows=1, usecols=0)
        assert np.all(np.diff(t) > 0), suffix
    assert (folder / "ReadMe.txt").read_text().strip()
    opts = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    inputs = read_csv(str(folder / f"{model}_in.csv"))
    reference = read_csv(str(folder / f"{model}_ref.csv"))
    result = simulate_fmu(str(folder / f"{model}.fmu"), start_time=opts["StartTime"],
                          stop_time=opts["StopTime"], output_interval=opts["StepSize"],
                          input=inputs, output=list(reference.dtype.names[1:]))
    assert validate_result(result, reference, stop_time=opts["StopTime"]) == 0
    t_ref = reference["time"]
    for name in reference.dtype.names[1:]:
        got = np.interp(t_ref, result["time"], result[name])
        span = np.ptp(reference[name])
        assert span > 0, name
        error = np.abs(got - reference[name]).max() / span
        assert error < AGREEMENT, f"{name}: {error:.2e} of its range"
