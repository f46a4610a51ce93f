"""The FMU as a subsystem (issue 11): coupling ports, exact Jacobians, output derivatives, and
a two-way seat coupling against a monolithic solution, through fmpy's FMU2Slave.

- fmi2GetDirectionalDerivative of every output with respect to every input equals the
  independent numpy D matrix of `reference_model.py` (with the ports F_cab, F_hitch), and a
  finite difference of the FMU's own outputs.
- fmi2GetRealOutputDerivatives (orders 1 and 2) equals y' = C (A x + B u) + D u' and
  y'' = C (A x' + B u') + D u'' computed in numpy from the FMU's state, its inputs, their set
  derivatives and the built-in tones' exact derivatives.
- examples/cosim_seat_two_way.py (seat + operator on the cab, the algebraic loop through the
  seat base's inertia closed with the FMU's Jacobian) equals the monolithic numpy solution of
  vehicle + seat (one linear system, integrated exactly with expm), with an error that falls
  with the square of the communication step.

Run from the repository root: `python -m pytest -q tests/python/test_fmu_coupling.py`.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import reference_model as ref
from conftest import require_fmu, root_dir

sys.path.insert(0, str(root_dir() / "examples"))
import cosim_seat_two_way as seat_example  # noqa: E402

# Both sides assemble the same linear model independently; they agree to rounding (~1e-13 of
# a column's scale, test_model_scipy.py). 1e-9 is far above rounding and far below any
# modelling difference (a wrong sign or lever arm changes entries by O(1)).
JACOBIAN_TOLERANCE = 1e-9
# Output derivatives: the same, through one more product with A (entries up to ~1e4 1/s).
OUTPUT_DERIVATIVE_TOLERANCE = 1e-8


@pytest.fixture(scope="module")
def fmu_files():
    path = str(require_fmu())
    return path, read_model_description(path), extract(path)


def slave(fmu_files, parameters=None):
    path, md, directory = fmu_files
    vr = {v.name: v.valueReference for v in md.modelVariables}
    kinds = {v.name: v.type for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="coupling")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for name, value in (parameters or {}).items():
        if kinds[name] == "Real":
            fmu.setReal([vr[name]], [value])
        elif kinds[name] == "Boolean":
            fmu.setBoolean([vr[name]], [bool(value)])
        else:
            fmu.setInteger([vr[name]], [int(value)])
    fmu.exitInitializationMode()
    return fmu, vr


def test_the_coupling_ports_are_declared_with_their_dependencies(fmu_files):
    _, md, _ = fmu_files
    names = [v.name for v in md.modelVariables]
    for name in ["F_cab", "F_hitch", "L_hitch", "z_cab", "v_cab", "z_hitch", "v_hitch", "a_hitch"]:
        assert name in names, name
    assert md.coSimulation.providesDirectionalDerivative
    assert md.coSimulation.maxOutputDerivativeOrder == 2
    index = {v.name: k for k, v in enumerate(md.modelVariables)}
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    for output in ["a_cab", "a_hitch"]:
        assert "F_cab" in deps[output] and "F_hitch" in deps[output], output
    for state in ["z_cab", "v_cab", "z_hitch", "v_hitch"]:
        assert deps[state] == [], state
    assert index["F_cab"] < index["F_hitch"]


def test_directional_derivatives_equal_the_numpy_jacobian_and_finite_differences(fmu_files):
    m = ref.ReferenceModel()
    fmu, vr = slave(fmu_files)
    outputs = [vr[n] for n in m.output_names]
    worst = 0.0
    for j, name in enumerate(ref.INPUT_NAMES):
        column = np.array(fmu.getDirectionalDerivative(outputs, [vr[name]], [1.0]))
        expected = m.Dy[:, j]
        scale = max(np.abs(expected).max(), 1e-300)
        error = np.abs(column - expected).max() / scale
        worst = max(worst, error)
        assert error < JACOBIAN_TOLERANCE, f"d outputs / d {name}: {error:.2e}"
        # the FMU's own finite difference: exact for a linear map, to rounding (seed 1e-3 of
        # the input's unit keeps every output far from overflow and far above rounding)
        delta = 1e-3
        fmu.setReal([vr[name]], [0.0])
        y0 = np.array(fmu.getReal(outputs))
        fmu.setReal([vr[name]], [delta])
        y1 = np.array(fmu.getReal(outputs))
        fmu.setReal([vr[name]], [0.0])
        fd = (y1 - y0) / delta
        assert np.abs(fd - column).max() <= 1e-9 * scale, name
    # a seed combination is the same combination of columns
    seeds = [0.3, -2.0]
    combined = np.array(fmu.getDirectionalDerivative(outputs, [vr["F_cab"], vr["z_road_4"]], seeds))
    expected = seeds[0] * m.Dy[:, ref.CAB_FORCE] + seeds[1] * m.Dy[:, 3]
    assert np.abs(combined - expected).max() < JACOBIAN_TOLERANCE * np.abs(expected).max()
    print(f"\ndirectional derivatives: worst column {worst:.1e} of its scale")
    fmu.terminate()
    fmu.freeInstance()


def source_inputs(p, t):
    """The built-in engine and motor forces at t and their first two time derivatives (the
    sources' definitions in MODEL.md, written again here)."""
    u, du, ddu = (np.zeros(ref.INPUT_COUNT) for _ in range(3))
    if p["engine_excitation"]:
        w = 2 * math.pi * p["engine_speed"] * p["engine_order"] * p["engine_cylinders"] / (
            60 * p["engine_strokes"])
        a, phi = p["engine_force"], p["engine_phase"]
        u[ref.ENGINE_FORCE] = a * math.sin(w * t + phi)
        du[ref.ENGINE_FORCE] = a * w * math.cos(w * t + phi)
        ddu[ref.ENGINE_FORCE] = -a * w * w * math.sin(w * t + phi)
    if p["motor_excitation"]:
        w = 2 * math.pi * 2 * p["motor_speed"] * p["motor_pole_pairs"] / 60
        a = p["motor_force"]
        for i in range(6):
            phi = p[f"motor_phase_{i + 1}"]
            u[ref.MOTOR_FORCE + i] = a * math.sin(w * t + phi)
            du[ref.MOTOR_FORCE + i] = a * w * math.cos(w * t + phi)
            ddu[ref.MOTOR_FORCE + i] = -a * w * w * math.sin(w * t + phi)
    return u, du, ddu


def test_output_derivatives_equal_the_independent_solution(fmu_files):
    parameters = {"engine_excitation": 1, "motor_excitation": 1, "engine_phase": 0.4,
                  "motor_phase_2": 1.1, "motor_phase_5": -0.7}
    m = ref.ReferenceModel(parameters)
    fmu, vr = slave(fmu_files, parameters)
    outputs = [vr[n] for n in m.output_names]
    inputs = [vr[n] for n in ref.INPUT_NAMES]
    rng = np.random.default_rng(11)
    scale = np.array([0.02] * 6 + [0.1] * 6 + [2e3] * 6 + [1e4] + [2e3] * 2)
    state_names = m.output_names[12:34]
    h, t = 1e-3, 0.0
    for k in range(5):
        u_ext = rng.uniform(-1, 1, ref.INPUT_COUNT) * scale
        slopes = rng.uniform(-1, 1, ref.INPUT_COUNT) * scale * 10
        fmu.setReal(inputs, list(u_ext))
        fmu.setRealInputDerivatives(inputs, [1] * ref.INPUT_COUNT, list(slopes))
        for _ in range(37):
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
        # the state, the inputs now (moved along their ramps) and their derivatives
        x = np.array(fmu.getReal([vr[n] for n in state_names]))
        u_now = np.array(fmu.getReal(inputs))
        src, dsrc, ddsrc = source_inputs(m.p, t)
        u, du, ddu = u_now + src, slopes + dsrc, ddsrc
        dx = m.A @ x + m.B @ u
        ddx = m.A @ dx + m.B @ du
        dy = m.Cy @ dx + m.Dy @ du
        ddy = m.Cy @ ddx + m.Dy @ ddu
        got1 = np.array(fmu.getRealOutputDerivatives(outputs, [1] * len(outputs)))
        got2 = np.array(fmu.getRealOutputDerivatives(outputs, [2] * len(outputs)))
        for got, expected, order in ((got1, dy, 1), (got2, ddy, 2)):
            # relative to each output's own scale (its largest derivative of the same order
            # over the whole vector would hide a wrong small entry): the error of each entry
            # against max(|entry|, 1e-6 of the vector's largest)
            scale_y = np.maximum(np.abs(expected), 1e-6 * np.abs(expected).max())
            error = (np.abs(got - expected) / scale_y).max()
            assert error < OUTPUT_DERIVATIVE_TOLERANCE, f"order {order} at t = {t}: {error:.2e}"
        # order 1 of a displacement output is its velocity output (the same state)
        names = m.output_names
        assert got1[names.index("z_cab")] == pytest.approx(
            fmu.getReal([vr["v_cab"]])[0], rel=1e-12, abs=1e-15)
    fmu.terminate()
    fmu.freeInstance()


# ---- two-way seat coupling against the monolithic solution --------------------------------

def monolithic(stop_time: float, h: float):
    """Vehicle + seat as one linear system, solved exactly at the points k h: the vehicle's
    M, K, C from reference_model.py, the seat base's mass added at the cab point, the seat
    suspension between the cab point and the seat, the cushion between seat and operator, and
    the engine tone as two generator states. Returns (z_cab, z_operator, F_cab)."""
    p = dict(ref.DEFAULTS)
    p.update({"engine_excitation": 1, "engine_speed": seat_example.VEHICLE["engine_speed"]})
    m = ref.ReferenceModel({k: p[k] for k in ("engine_excitation", "engine_speed")})
    s = seat_example.SEAT
    n = ref.DOF_COUNT
    nq = n + 2  # + z_seat, z_operator
    cab = np.zeros(nq)
    cab[:n] = m.cab
    seat, operator = np.zeros(nq), np.zeros(nq)
    seat[n], operator[n + 1] = 1.0, 1.0
    M = np.zeros((nq, nq))
    M[:n, :n] = m.M + s["m_base"] * np.outer(m.cab, m.cab)
    M[n, n], M[n + 1, n + 1] = s["m_seat"], s["m_operator"]
    K = np.zeros((nq, nq))
    C = np.zeros((nq, nq))
    K[:n, :n], C[:n, :n] = m.K, m.C
    for row, k, c in ((seat - cab, s["k_seat"], s["c_seat"]),
                      (operator - seat, s["k_cushion"], s["c_cushion"])):
        K += k * np.outer(row, row)
        C += c * np.outer(row, row)
    w = 2 * math.pi * p["engine_speed"] * p["engine_order"] * p["engine_cylinders"] / (
        60 * p["engine_strokes"])
    force = np.zeros(nq)
    force[:n] = m.Ae[:, 0] * p["engine_force"]  # F sin(w t), phase 0
    size = 2 * nq + 2
    A = np.zeros((size, size))
    M_inv = np.linalg.inv(M)
    A[:nq, nq:2 * nq] = np.eye(nq)
    A[nq:2 * nq, :nq] = -M_inv @ K
    A[nq:2 * nq, nq:2 * nq] = -M_inv @ C
    A[nq:2 * nq, 2 * nq] = M_inv @ force  # generator state 0 is sin(w t)
    A[2 * nq, 2 * nq + 1] = w  # d sin = w cos
    A[2 * nq + 1, 2 * nq] = -w  # d cos = -w sin
    phi = scipy.linalg.expm(A * h)
    X = np.zeros(size)
    X[2 * nq + 1] = 1.0  # cos(0)
    steps = int(round(stop_time / h))
    out = np.empty((steps + 1, 3))
    for k in range(steps + 1):
        q, qd = X[:nq], X[nq:2 * nq]
        qdd = A[nq:2 * nq] @ X
        z_cab = cab @ q
        f_cab = (s["k_seat"] * ((seat - cab) @ q) + s["c_seat"] * ((seat - cab) @ qd)
                 - s["m_base"] * (cab @ qdd))
        out[k] = (z_cab, operator @ q, f_cab)
        X = phi @ X
    return out[:, 0], out[:, 1], out[:, 2]


STOP_TIME = 3.0
STEPS = (1 / 100, 1 / 200, 1 / 400)
# The scheme is second order (ramped force, cab motion to third order over the step): halving
# h divides the error by about 4. 0.35 leaves room for the pre-asymptotic range.
ORDER_RATIO = 0.35
# At h = 1/400 s the coupled solution is within this of the monolithic one, relative to each
# signal's largest value: measured 8.7e-6 (z_cab), 8.9e-6 (z_operator), 8.1e-6 (F_cab), from
# 1.4e-4 at h = 1/100 s, falling by 4 at each halving; the bound is about twice that.
COUPLED_TOLERANCE = 2e-5


def test_two_way_seat_coupling_converges_to_the_monolithic_solution(fmu_files):
    path = fmu_files[0]
    errors = []
    for h in STEPS:
        t, z_cab, z_op, f_cab = seat_example.cosimulate(h, STOP_TIME, fmu_path=path)
        ref_cab, ref_op, ref_f = monolithic(STOP_TIME, h)
        assert t.size == ref_cab.size
        e = [np.abs(a - b).max() / np.abs(b).max()
             for a, b in ((z_cab, ref_cab), (z_op, ref_op), (f_cab, ref_f))]
        errors.append(e)
    errors = np.array(errors)
    print("\nrelative error (z_cab, z_operator, F_cab) by step:")
    for h, e in zip(STEPS, errors):
        print(f"  h = {h:.5f} s: " + ", ".join(f"{x:.2e}" for x in e))
    for k in range(1, len(STEPS)):
        ratio = errors[k] / errors[k - 1]
        assert np.all(ratio < ORDER_RATIO), f"h {STEPS[k - 1]} -> {STEPS[k]}: ratios {ratio}"
    assert np.all(errors[-1] < COUPLED_TOLERANCE), errors[-1]
    # the reaction matters: one-way coupling (no F_cab) is far from the coupled solution
    _, z_cab_1, z_op_1, _ = seat_example.cosimulate(STEPS[-1], STOP_TIME, two_way=False,
                                                   fmu_path=path)
    ref_cab, ref_op, _ = monolithic(STOP_TIME, STEPS[-1])
    one_way = np.abs(z_cab_1 - ref_cab).max() / np.abs(ref_cab).max()
    print(f"  one-way coupling: z_cab {one_way:.2e}")
    assert one_way > 10 * errors[-1][0]
