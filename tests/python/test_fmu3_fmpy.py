"""fmpy end to end on the packaged FMI 3.0 FMU `AgriVehicle11Dof-fmi3.fmu`.

- `fmpy validate` finds no problems (the CLI and `validate_fmu`).
- `simulate_fmu` with input arrays (the FMI 2.0 suite's table: road ramp and bump, motor and
  engine forces, the coupling ports) matches the independent numpy/scipy solution of
  `reference_model.py` to the FMI 2.0 suite's tolerance (1e-6 of each output channel's scale),
  and the FMI 2.0 FMU run by fmpy on the same table to 1e-12 of each channel's scale.
- The built-in grade-D road with the engine and motor sources (sub-stepped inside the FMU)
  gives the FMI 2.0 FMU's outputs to 1e-12 of each channel's scale.

The FMI 3.0 FMU is `AGRIVIB_FMU3`, else `<repo>/target/fmu/AgriVehicle11Dof-fmi3.fmu`; a missing
FMU fails the test with the command that builds it.

Run from the repository root: `python -m pytest -q tests/python/test_fmu3_fmpy.py`.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.simulation import Input
from fmpy.validation import validate_fmu

import reference_model as ref
from conftest import require_fmu, root_dir
from test_fmu_fmpy import FMPY_TOLERANCE, input_table

# Both FMUs are the same core integrating the same equations exactly; only the last bits of
# the sub-step times differ.
SAME_RUN = 1e-12


def require_fmu3() -> Path:
    env = os.environ.get("AGRIVIB_FMU3")
    path = Path(env) if env else root_dir() / "target" / "fmu" / "AgriVehicle11Dof-fmi3.fmu"
    if not path.is_file():
        pytest.fail(f"the FMI 3.0 FMU {path} does not exist: build it with `cargo xtask fmu` "
                    f"or point AGRIVIB_FMU3 at it", pytrace=False)
    return path


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory):
    """Both FMUs extracted once: {"fmi2": (dir, description), "fmi3": (dir, description)}."""
    out = {}
    for key, path in (("fmi2", require_fmu()), ("fmi3", require_fmu3())):
        directory = tmp_path_factory.mktemp(key)
        extract(str(path), unzipdir=str(directory))
        out[key] = (str(directory), read_model_description(str(path)))
    return out


def run(unzipped, key, **kwargs):
    directory, description = unzipped[key]
    return simulate_fmu(directory, model_description=description, **kwargs)


def channel_errors(got, want, names):
    got = np.column_stack([got[n] for n in names])
    want = np.column_stack([want[n] for n in names]) if want.dtype.names else want
    scale = np.max(np.abs(want), axis=0)
    assert np.all(scale > 0)
    return np.max(np.abs(got - want), axis=0) / scale


def test_fmpy_validate_finds_no_problems():
    path = require_fmu3()
    done = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout, done.stdout
    assert validate_fmu(str(path)) == []
    description = read_model_description(str(path))
    assert description.fmiVersion == "3.0"
    cs = description.coSimulation
    assert cs.providesIntermediateUpdate and cs.mightReturnEarlyFromDoStep
    # fmpy 0.3.32 keeps its FMI 2.0 attribute names (canGetAndSetFMUstate), and does not read
    # FMI 3.0's providesDirectionalDerivatives (its schema, which validated the file, has it)
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.providesAdjointDerivatives
    assert cs.canHandleVariableCommunicationStepSize and cs.maxOutputDerivativeOrder == 2
    with zipfile.ZipFile(path) as archive:
        xml = archive.read("modelDescription.xml").decode()
    assert 'providesDirectionalDerivatives="true"' in xml


def test_input_arrays_match_the_numpy_solution_and_the_fmi2_fmu(unzipped):
    m = ref.ReferenceModel()
    h = 1.0 / 2560.0
    steps = 8 * 2560  # 8 s: the ramp and the bump under all three axles
    t = np.array([k * h for k in range(steps + 1)])
    table = input_table(m, t)
    kwargs = dict(stop_time=steps * h, output_interval=h, input=table, output=m.output_names)
    three = run(unzipped, "fmi3", **kwargs)
    assert three.size == steps + 1
    np.testing.assert_allclose(three["time"], t, rtol=0, atol=1e-12)
    values = np.stack([table[n] for n in ref.INPUT_NAMES])
    held = np.array([Input.interpolate(time=tk, t=t, table=values)[0] for tk in t[:-1]])
    _, _, y_ref = m.simulate(h, held)
    errors = channel_errors(three, y_ref, m.output_names)
    worst = int(np.argmax(errors))
    print(f"\nFMI 3.0 vs numpy: worst channel {m.output_names[worst]}, {errors[worst]:.1e}")
    bad = {m.output_names[i]: f"{errors[i]:.2e}" for i in np.flatnonzero(errors > FMPY_TOLERANCE)}
    assert not bad, f"channels off by more than {FMPY_TOLERANCE:g} of their scale: {bad}"
    two = run(unzipped, "fmi2", **kwargs)
    errors = channel_errors(three, two, m.output_names)
    print(f"FMI 3.0 vs FMI 2.0: worst {errors.max():.1e} of a channel's scale")
    assert errors.max() <= SAME_RUN, errors.max()


def test_builtin_road_and_sources_match_the_fmi2_fmu(unzipped):
    names = ref.ReferenceModel().output_names
    start = {"road_grade": 4, "engine_excitation": True, "motor_excitation": True}
    # 1/64 s steps: the road is sub-stepped inside each (8.3 m/s, 1/32 m per sub-step)
    kwargs = dict(stop_time=3.0, output_interval=1.0 / 64.0, start_values=start, output=names)
    three = run(unzipped, "fmi3", **kwargs)
    two = run(unzipped, "fmi2", **kwargs)
    assert three.size == two.size == 3 * 64 + 1
    errors = channel_errors(three, two, names)
    print(f"\nbuilt-in road, FMI 3.0 vs FMI 2.0: worst {errors.max():.1e} of a channel's scale")
    assert errors.max() <= SAME_RUN, errors.max()
