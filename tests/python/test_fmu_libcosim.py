"""A second importer end to end: libcosim (the Open Simulation Platform's co-simulation library,
PyPI `libcosimpy`, a manylinux wheel). It unzips the .fmu, parses modelDescription.xml and
loads and drives the binary with its own FMI code (Modelon's FMI Library inside libcosimc.so),
not with fmpy's or the project's:

- the cross-check run (`cross_check.py`: road through z_road_i/v_road_i with each axle's delay,
  motor and engine forces from `_in.csv`, 1 ms steps with the inputs held over each step, set
  through libcosim's override manipulator) agrees with `_ref.csv`, the independent numpy
  model's exact solution, to 1e-6 of each channel's range (the bound of fmpy's run in
  test_fmu_cross_check.py: far above rounding, far below one step of input delay, ~1e-2);
- a standalone run of a built-in scenario from start values alone (30 km/h over the two
  road blocks, engine and motor tones on) agrees with fmpy's run of the same FMU to 1e-9 of each
  channel's range: the same binary stepped with the same steps; the communication points
  differ by rounding only (libcosim counts integer nanoseconds, fmpy sums floats).

libcosim ignores Enumeration variables (it warns and leaves them out of the slave's variables):
the random road's `road_grade` cannot be set through it, so the standalone run uses the blocks.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv, read_ref_opt_file

import cross_check
from conftest import require_fmu

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

CROSS_CHECK_AGREEMENT = 1e-6  # of each channel's range, against the numpy reference
FMPY_AGREEMENT = 1e-9  # of each channel's range, against fmpy's run of the same FMU
NS = 1_000_000_000  # libcosim's time unit: integer nanoseconds per second


class LibcosimRun:
    """One FMU instance in a libcosim execution of fixed step `step` [s]."""

    def __init__(self, fmu: str, step: float):
        log_output_level(CosimLogLevel.WARNING)
        self.execution = CosimExecution.from_step_size(step_size=int(round(step * NS)))
        self.index = self.execution.add_local_slave(
            local_slave=CosimLocalSlave(fmu_path=fmu, instance_name="vehicle"))
        assert self.index >= 0, "libcosim did not load the FMU"
        self.variables = {v.name.decode(): v for v in self.execution.slave_variables(self.index)}
        self.observer = CosimObserver.create_last_value()
        self.execution.add_observer(observer=self.observer)
        self.manipulator = CosimManipulator.create_override()
        self.execution.add_manipulator(manipulator=self.manipulator)

    def vr(self, name: str) -> int:
        return self.variables[name].reference

    def start_value(self, name: str, value):
        """A parameter's start value, through the setter of its FMI type."""
        kind = CosimVariableType(self.variables[name].type)  # a plain int in the struct
        if kind == CosimVariableType.REAL:
            ok = self.execution.real_initial_value(self.index, self.vr(name), float(value))
        elif kind == CosimVariableType.BOOLEAN:
            ok = self.execution.boolean_initial_value(self.index, self.vr(name), bool(value))
        else:  # Integer and Enumeration
            ok = self.execution.integer_initial_value(self.index, self.vr(name), int(value))
        assert ok, f"libcosim refused the start value {name} = {value}"

    def set_inputs(self, names: list[str], values):
        assert self.manipulator.slave_real_values(
            self.index, [self.vr(n) for n in names], [float(v) for v in values])

    def step(self):
        assert self.execution.step(), "libcosim's step failed"

    def outputs(self, names: list[str]) -> list[float]:
        return self.observer.last_real_values(self.index, [self.vr(n) for n in names])


def test_libcosim_reproduces_the_cross_check_reference(tmp_path):
    folder = cross_check.main(str(require_fmu()), str(tmp_path), "0.1.0")
    model = cross_check.MODEL
    opts = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    table = read_csv(str(folder / f"{model}_in.csv"))
    reference = read_csv(str(folder / f"{model}_ref.csv"))
    names = list(reference.dtype.names[1:])
    inputs = list(table.dtype.names[1:])
    step = opts["StepSize"]
    steps = int(round((opts["StopTime"] - opts["StartTime"]) / step))
    run = LibcosimRun(str(folder / f"{model}.fmu"), step)
    times, rows = [], []
    for k in range(steps):
        t = opts["StartTime"] + k * step
        # the table's linear interpolation at the start of the step, held over it
        run.set_inputs(inputs, [np.interp(t, table["time"], table[n]) for n in inputs])
        run.step()
        times.append(t + step)
        rows.append(run.outputs(names))
    times, rows = np.array(times), np.array(rows)
    checked = 0
    for j, name in enumerate(names):
        at = np.searchsorted(times, reference["time"] - 0.5 * step)
        on = (reference["time"] > 0) & (at < times.size)
        assert np.allclose(times[at[on]], reference["time"][on], atol=1e-9)
        span = np.ptp(reference[name])
        assert span > 0, name
        error = np.abs(rows[at[on], j] - reference[name][on]).max() / span
        print(f"\nlibcosim vs reference, {name}: {error:.1e} of its range")
        assert error < CROSS_CHECK_AGREEMENT, f"{name}: {error:.2e} of its range"
        checked += int(on.sum())
    assert checked == len(names) * (reference["time"].size - 1)


def test_libcosim_and_fmpy_agree_on_a_built_in_scenario_from_start_values_alone():
    fmu = str(require_fmu())
    # libcosim ignores Enumeration variables (it logs "FMI 2.0 Enumeration variable type not
    # supported"), so road_grade cannot be set through it: the road here is the two blocks.
    start_values = {"speed": 30 / 3.6, "block_1_height": 0.05, "block_1_position": 1.0,
                    "block_1_length": 0.4, "block_2_height": 0.03, "block_2_position": 4.0,
                    "block_2_length": 0.6, "engine_excitation": True, "motor_excitation": True}
    names = ["a_cab", "F_tyre_1", "z_e", "a_motor_fl"]
    step, stop = 1e-3, 2.0
    steps = int(round(stop / step))
    run = LibcosimRun(fmu, step)
    for name, value in start_values.items():
        run.start_value(name, value)
    rows = []
    for _ in range(steps):
        run.step()
        rows.append(run.outputs(names))
    rows = np.array(rows)
    fmpy = simulate_fmu(fmu, stop_time=stop, step_size=step, output_interval=step,
                        output=names, start_values=start_values)
    assert np.allclose(fmpy["time"][1:steps + 1], step * np.arange(1, steps + 1), atol=1e-9)
    for j, name in enumerate(names):
        theirs = fmpy[name][1:steps + 1]
        span = np.ptp(theirs)
        assert span > 0, f"{name} does not move: the scenario's sources are not on"
        error = np.abs(rows[:, j] - theirs).max() / span
        print(f"\nlibcosim vs fmpy, {name}: {error:.1e} of its range")
        assert error < FMPY_AGREEMENT, f"{name}: {error:.2e} of its range"
