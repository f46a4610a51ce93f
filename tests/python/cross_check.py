"""Writes the FMI cross-check package of the FMU (run by `cargo xtask cross-check`):

    <out>/fmus/2.0/cs/linux64/agrivib/<version>/AgriVehicle11Dof/
        AgriVehicle11Dof.fmu
        AgriVehicle11Dof_in.csv    road, motor and engine inputs of a 10 s run
        AgriVehicle11Dof_ref.csv   the reference: 8 key outputs
        AgriVehicle11Dof_ref.opt   StartTime, StopTime, StepSize, RelTol
        ReadMe.txt

following the cross-check rules (fmi-cross-check's "rules"; fmpy.cross_check.validate_vendor_repo
checks them): quoted header names equal to the variables, time first and strictly increasing,
each file at most 1 MB.

The run: 10 s at 30 km/h over a road the importer feeds through z_road_i and v_road_i (a
0.04 m raised-cosine bump 0.8 m long on the left track, met by each axle after its delay, and a
gentle ramp on the right track), drive motor forces that rise from 1 s to 3 s at 8 Hz (a
traction-torque ripple, slow enough for a 100 Hz input table), and an engine force at 4 Hz.
The input table is sampled every 10 ms; an importer interpolates it linearly and steps at
StepSize = 1 ms with the inputs held over each step (what fmpy and fmusim do). The reference
is computed in the same way, exactly, by the independent numpy model (reference_model.py):
the zero-order hold of the table's linear interpolation at the start of each 1 ms step.

Usage: python tests/python/cross_check.py AgriVehicle11Dof.fmu <out dir> <version>
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference_model as ref  # noqa: E402

MODEL = "AgriVehicle11Dof"
START, STOP = 0.0, 10.0
STEP = 1e-3  # s, the importer's communication step (StepSize)
INPUT_INTERVAL = 0.01  # s, rows of the input table
REFERENCE_INTERVAL = 0.01  # s, rows of the reference
REL_TOL = 1e-4  # informational: the FMU is integrated exactly
OUTPUTS = ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl", "F_tyre_1", "F_tyre_5",
           "z_a", "alpha"]
INPUTS = [f"z_road_{i}" for i in range(1, 7)] + [f"v_road_{i}" for i in range(1, 7)] \
    + [f"F_motor_{i}" for i in range(1, 7)] + ["F_engine"]


def road(s):
    """(left height, left slope, right height, right slope) at road coordinates s [m]."""
    xi = (s - 20.0) / 0.8
    on = (xi > 0) & (xi < 1)
    left = np.where(on, 0.02 * (1 - np.cos(2 * np.pi * xi)), 0.0)
    left_slope = np.where(on, 0.02 * 2 * np.pi / 0.8 * np.sin(2 * np.pi * xi), 0.0)
    ramp_on = (s > 30.0) & (s < 40.0)
    right = np.where(ramp_on, 0.003 * (s - 30.0), np.where(s >= 40.0, 0.03, 0.0))
    right_slope = np.where(ramp_on, 0.003, 0.0)
    return left, left_slope, right, right_slope


def inputs_at(m, t):
    """The input table's columns at times t (the model's speed and axle delays)."""
    u = m.p["speed"]
    columns = {}
    for i in range(1, 7):
        left, left_slope, right, right_slope = road(u * t - m.axle_distance(i))
        left_track = i % 2 == 1
        columns[f"z_road_{i}"] = left if left_track else right
        columns[f"v_road_{i}"] = u * (left_slope if left_track else right_slope)
        rise = np.clip((t - 1.0) / 2.0, 0.0, 1.0)
        columns[f"F_motor_{i}"] = 2e3 * rise * np.sin(2 * np.pi * 8.0 * t + 0.7 * i)
    columns["F_engine"] = 8e3 * np.sin(2 * np.pi * 4.0 * t)
    return columns


def write_csv(path: Path, t, columns: dict, names: list[str]):
    with open(path, "w", newline="\n") as f:
        f.write(",".join(f'"{n}"' for n in ["time"] + names) + "\n")
        for k in range(t.size):
            f.write(",".join([repr(float(t[k]))] + [f"{columns[n][k]:.12g}" for n in names]))
            f.write("\n")


def reference(m, t_in, table):
    """The outputs at the reference times: inputs held at the table's linear interpolation at
    the start of each STEP, integrated exactly (zero-order hold)."""
    steps = int(round((STOP - START) / STEP))
    t_steps = START + STEP * np.arange(steps)
    held = np.column_stack([np.interp(t_steps, t_in, table[n]) if n in table else np.zeros(steps)
                            for n in ref.INPUT_NAMES])
    _, _, y = m.simulate(STEP, held)
    every = int(round(REFERENCE_INTERVAL / STEP))
    t_ref = START + STEP * np.arange(0, steps + 1, every)
    return t_ref, {n: y[::every, m.output_index(n)] for n in OUTPUTS}


def main(fmu: str, out: str, version: str):
    m = ref.ReferenceModel()
    folder = Path(out) / "fmus" / "2.0" / "cs" / "linux64" / "agrivib" / version / MODEL
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    shutil.copy(fmu, folder / f"{MODEL}.fmu")
    t_in = START + INPUT_INTERVAL * np.arange(int(round((STOP - START) / INPUT_INTERVAL)) + 1)
    table = inputs_at(m, t_in)
    write_csv(folder / f"{MODEL}_in.csv", t_in, table, INPUTS)
    t_ref, outputs = reference(m, t_in, table)
    write_csv(folder / f"{MODEL}_ref.csv", t_ref, outputs, OUTPUTS)
    (folder / f"{MODEL}_ref.opt").write_text(
        f"StartTime,{START}\nStopTime,{STOP}\nStepSize,{STEP}\nRelTol,{REL_TOL}\n")
    (folder / "ReadMe.txt").write_text(
        "AgriVehicle11Dof: the 11-DOF ride-vibration model of a six-wheel agricultural vehicle "
        "(agrivib " + version + ").\n\n"
        "10 s at 30 km/h: a 0.04 m bump on the left track and a 0.03 m ramp on the right track "
        "fed through z_road_i and v_road_i with each axle's delay, motor forces (8 Hz) and an "
        "engine force (4 Hz) from AgriVehicle11Dof_in.csv (linear interpolation), "
        "communication step 1 ms with the inputs held over each step. The reference is the "
        "exact solution of the same held inputs by an independent numpy model of the "
        "project's specification.\n\n"
        "Simulated with: fmpy 0.3.32 (simulate_fmu with the input table, output interval "
        "1 ms).\n")
    return folder


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    print(main(*sys.argv[1:]))
