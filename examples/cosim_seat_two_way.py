"""Two-way co-simulation of a suspended seat with its operator on the AgriVehicle11Dof FMU.

The seat is a Python model: a base of mass `m_base` bolted to the cab floor (it moves with
the cab point), a suspended seat of mass `m_seat` on the seat suspension (spring `k_seat`,
damper `c_seat`: about 1.5 Hz and 30 % of critical damping with the operator on it, as
ISO 7096 earth-moving seats are tuned), and the operator's mass `m_operator` on the cushion
(`k_cushion`, `c_cushion`: about 5 Hz). It is coupled to the vehicle both ways through the
FMU's coupling ports:

    vehicle -> seat:  z_cab, v_cab (and their time derivatives, fmi2GetRealOutputDerivatives)
    seat -> vehicle:  F_cab = k_seat (z_seat - z_cab) + c_seat (v_seat - v_cab) - m_base a_cab

The base's inertial force depends on `a_cab`, and `a_cab` depends directly on `F_cab` (direct
feedthrough, declared in the ModelStructure): an algebraic loop. It is linear, so one solve
with the FMU's exact Jacobian `J = d a_cab / d F_cab` (fmi2GetDirectionalDerivative) closes it
at every communication point:

    a_cab(F) = a_cab(F_held) + J (F - F_held)      (F_held: the force the FMU holds now)
    F = (F_spring - m_base (a_cab(F_held) - J F_held)) / (1 + m_base J)

Over a step the master ramps `F_cab` with the slope of its last two values
(fmi2SetRealInputDerivatives) and drives the seat with the cab motion extrapolated from the
FMU's output derivatives (z_cab and v_cab to second order), so the coupling error falls with
the square of the step.

The excitation is the FMU's built-in engine force, run at 80 rpm (2 Hz: a low-frequency test
tone near the vehicle's pitch and bounce modes that both this scheme and an exact monolithic
solution represent exactly); any other source (a road through z_road_*/v_road_*) works the same.

Run from the repository root after `cargo xtask fmu`:

    .venv/bin/python examples/cosim_seat_two_way.py

`tests/python/test_fmu_coupling.py` checks this scheme against the monolithic numpy solution
of vehicle + seat.
"""

from __future__ import annotations

import os
import sys

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

FMU = os.environ.get("AGRIVIB_FMU", "target/fmu/AgriVehicle11Dof.fmu")

# The seat (kg, N/m, N s/m).
SEAT = {
    "m_base": 20.0,
    "m_seat": 25.0,
    "m_operator": 60.0,
    # 1.5 Hz with seat and operator (85 kg): k = (2 pi 1.5)^2 85; 30 % of critical damping
    "k_seat": (2 * np.pi * 1.5) ** 2 * 85.0,
    "c_seat": 2 * 0.3 * np.sqrt((2 * np.pi * 1.5) ** 2 * 85.0 * 85.0),
    # 5 Hz with the operator (60 kg); 25 % of critical damping
    "k_cushion": (2 * np.pi * 5.0) ** 2 * 60.0,
    "c_cushion": 2 * 0.25 * np.sqrt((2 * np.pi * 5.0) ** 2 * 60.0 * 60.0),
}

# The FMU's parameters for the run: the engine source as a 2 Hz tone.
VEHICLE = {"engine_excitation": True, "engine_speed": 80.0}


def seat_rhs(s, z_cab, v_cab, p=SEAT):
    """Time derivative of the seat state s = [z_seat, z_operator, v_seat, v_operator]."""
    z_s, z_o, v_s, v_o = s
    f_suspension = p["k_seat"] * (z_s - z_cab) + p["c_seat"] * (v_s - v_cab)  # tension
    f_cushion = p["k_cushion"] * (z_o - z_s) + p["c_cushion"] * (v_o - v_s)
    return np.array([
        v_s,
        v_o,
        (-f_suspension + f_cushion) / p["m_seat"],
        -f_cushion / p["m_operator"],
    ])


def spring_force_on_cab(s, z_cab, v_cab, p=SEAT):
    """The seat suspension's force on the cab floor, N, positive up."""
    return p["k_seat"] * (s[0] - z_cab) + p["c_seat"] * (s[2] - v_cab)


def seat_step(s, h, z, v, a, jerk, substeps=8):
    """The seat over one step, driven by the cab motion z + v t + a t^2/2 + jerk t^3/6
    (classical Runge-Kutta, `substeps` per step: its error, O((h/8)^4), is far below the
    coupling's O(h^2))."""
    dt = h / substeps

    def cab(t):
        return z + v * t + a * t * t / 2 + jerk * t ** 3 / 6, v + a * t + jerk * t * t / 2

    t = 0.0
    for _ in range(substeps):
        k1 = seat_rhs(s, *cab(t))
        k2 = seat_rhs(s + dt / 2 * k1, *cab(t + dt / 2))
        k3 = seat_rhs(s + dt / 2 * k2, *cab(t + dt / 2))
        k4 = seat_rhs(s + dt * k3, *cab(t + dt))
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
    return s


def cosimulate(h: float, stop_time: float, two_way: bool = True, fmu_path: str = FMU):
    """Runs the coupled system with communication step h; returns (t, z_cab, z_operator,
    F_cab), sampled at the communication points."""
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    directory = extract(fmu_path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="vehicle")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setBoolean([vr["engine_excitation"]], [VEHICLE["engine_excitation"]])
    fmu.setReal([vr["engine_speed"]], [VEHICLE["engine_speed"]])
    fmu.exitInitializationMode()

    f_cab_vr, a_cab_vr = vr["F_cab"], vr["a_cab"]
    z_cab_vr, v_cab_vr = vr["z_cab"], vr["v_cab"]
    seat = np.zeros(4)
    f_prev = 0.0
    steps = int(round(stop_time / h))
    t_out, z_cab_out, z_op_out, f_out = [], [], [], []
    for k in range(steps + 1):
        t = k * h
        # a_cab with the force the FMU holds now (its ramp carried it to f_held)
        z_cab, v_cab, a_cab, f_held = fmu.getReal([z_cab_vr, v_cab_vr, a_cab_vr, f_cab_vr])
        if two_way:
            # close the loop F = F_spring - m_base a_cab(F) with the exact Jacobian:
            # a_cab(F) = a_cab(f_held) + J (F - f_held), exact since the model is linear
            jac = fmu.getDirectionalDerivative([a_cab_vr], [f_cab_vr], [1.0])[0]
            f_spring = spring_force_on_cab(seat, z_cab, v_cab)
            m_base = SEAT["m_base"]
            f = (f_spring - m_base * (a_cab - jac * f_held)) / (1.0 + m_base * jac)
            fmu.setReal([f_cab_vr], [f])
            slope = (f - f_prev) / h if k > 0 else 0.0
            fmu.setRealInputDerivatives([f_cab_vr], [1], [slope])
            f_prev = f
        t_out.append(t)
        z_cab_out.append(z_cab)
        z_op_out.append(seat[1])
        f_out.append(f_prev)
        if k == steps:
            break
        # the cab's motion over the step, from the FMU's output derivatives (with F set)
        v1, a1 = fmu.getRealOutputDerivatives([z_cab_vr, z_cab_vr], [1, 2])
        _, jerk = fmu.getRealOutputDerivatives([v_cab_vr, v_cab_vr], [1, 2])
        seat = seat_step(seat, h, z_cab, v1, a1, jerk)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    fmu.terminate()
    fmu.freeInstance()
    return np.array(t_out), np.array(z_cab_out), np.array(z_op_out), np.array(f_out)


def main():
    if not os.path.exists(FMU):
        sys.exit(f"{FMU} not found: run `cargo xtask fmu` first")
    t, z_cab, z_op, f_cab = cosimulate(h=1e-3, stop_time=5.0)
    _, z_cab_one_way, z_op_one_way, _ = cosimulate(h=1e-3, stop_time=5.0, two_way=False)
    steady = t >= 2.0
    print("two-way seat on AgriVehicle11Dof, engine tone at 2 Hz, h = 1 ms")
    print(f"  cab displacement amplitude      {np.ptp(z_cab[steady]) / 2 * 1e3:8.3f} mm")
    print(f"  operator displacement amplitude {np.ptp(z_op[steady]) / 2 * 1e3:8.3f} mm")
    print(f"  seat force on the cab amplitude {np.ptp(f_cab[steady]) / 2:8.1f} N")
    print(f"  one-way (no reaction): cab {np.ptp(z_cab_one_way[steady]) / 2 * 1e3:.3f} mm, "
          f"operator {np.ptp(z_op_one_way[steady]) / 2 * 1e3:.3f} mm")


if __name__ == "__main__":
    main()
