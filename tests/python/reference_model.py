"""An independent numpy/scipy implementation of the model of `docs/model.md`.

Written from the spec's tables alone (not from the Rust code), so that the Rust model, its CLI
and the FMU can be checked against a second reading of the same contract:

- the points of the geometry table as rows that map Y (11) to a vertical displacement,
- M, K, C, Kt, Ct, Ad, Ae assembled from the element list (masses, spring-damper pairs),
- the state space `x' = A x + B u` (x = [Y; Y'] 22, u = [q 6; q' 6; Fd 6; Fe; F_cab; F_hitch] 21) and the
  outputs of the spec's output table as `y = Cy x + Dy u`,
- exact solutions: zero- and first-order hold by the augmented-matrix exponential
  (scipy.linalg.expm), sinusoidal forces by the particular solution plus the homogeneous part
  `e^{At}` (expm again, a different method from the Rust crate's harmonic generator states),
- the frequency response and the spectral-method response PSD of the spec.

Conventions shared with the project (spec, "Equation"): the run starts at rest, Y = Y' = 0; an
output at a communication point uses the state there and the input at the end of the step just
finished (the held value for a zero-order hold, `u0 + slope h` for a ramp).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

DOF_NAMES = (
    "z_a", "alpha", "theta_1", "theta_2", "z_w1", "z_w2",
    "beta_1", "beta_2", "z_e", "alpha_e", "theta_e",
)
DOF_COUNT = len(DOF_NAMES)
WHEEL_COUNT = 6
STATE_COUNT = 2 * DOF_COUNT
INPUT_COUNT = 3 * WHEEL_COUNT + 1 + 2
# Offsets of the input groups in u; the coupling ports F_cab, F_hitch (MODEL.md, "Coupling
# ports") come after the paper's 19 inputs.
ROAD_DISPLACEMENT, ROAD_VELOCITY, MOTOR_FORCE, ENGINE_FORCE = 0, 6, 12, 18
CAB_FORCE, HITCH_FORCE = 19, 20

INPUT_NAMES = (
    [f"z_road_{i}" for i in range(1, 7)]
    + [f"v_road_{i}" for i in range(1, 7)]
    + [f"F_motor_{i}" for i in range(1, 7)]
    + ["F_engine"]
    + ["F_cab", "F_hitch"]
)

# MODEL.md, "Parameters and defaults".
DEFAULTS = {
    "M0": 11000.0, "I1": 40000.0, "I2": 3500.0, "I3": 6000.0,
    **{f"M{i}": 550.0 for i in range(1, 7)},
    "I_beam": 50.0, "Me": 800.0, "Ie1": 120.0, "Ie2": 50.0,
    "K1": 400e3, "K2": 400e3, "C1": 30e3, "C2": 30e3,
    **{f"K{6 + i}": 1.0e6 for i in range(1, 7)},
    **{f"C{6 + i}": 8e3 for i in range(1, 7)},
    "Ke": 500e3, "Ce": 1.2e3,
    "L1": 2.0, "L2": 1.5, "L3": 1.5, "L4": 2.0, "L5": 2.0, "L6": 1.2,
    "L8": 0.4, "L9": 1.0, "Lf": 0.7, "Lr": 0.8, "L_hitch": 0.8,
    # "Validity": they change no dynamics of the linear point-contact model at these values.
    "gravity": 9.81, "tyre_contact_length": 0.0, "tyre_contact": 0,
    "speed": 30.0 / 3.6,
    "road_grade": 0, "road_seed": 1, "road_n_min": 0.011, "road_n_max": 2.83,
    "block_1_height": 0.0, "block_2_height": 0.0,
    "block_1_position": 12.5, "block_2_position": 22.5,
    "block_1_length": 0.3, "block_2_length": 0.3, "block_edge": 0.05,
    "engine_excitation": 0, "motor_excitation": 0,
    "engine_speed": 1500.0, "engine_order": 1.0, "engine_cylinders": 6, "engine_strokes": 4,
    "engine_force": 25.3e3, "engine_phase": 0.0,
    "motor_speed": 1200.0, "motor_pole_pairs": 3, "motor_force": 15.6e3,
    **{f"motor_phase_{i}": 0.0 for i in range(1, 7)},
}

# Gq(n0) by grade code (1 = A ... 8 = H), m^3; n0 = 0.1 1/m.
GRADE_GQ_N0 = {1: 16e-6, 2: 64e-6, 3: 256e-6, 4: 1024e-6,
               5: 4096e-6, 6: 16384e-6, 7: 65536e-6, 8: 262144e-6}
ROAD_N0 = 0.1

# The spec's undamped natural frequencies with the defaults, Hz, as printed.
SPEC_NATURAL_FREQUENCIES_HZ = (
    1.519, 1.992, 3.515, 3.856, 6.528, 6.528, 8.022, 8.136, 8.665, 10.29, 12.05,
)


def output_names() -> list[str]:
    """The spec's output table, in its order."""
    names = ["a_cab", "a_susp_fl", "a_rear_frame", "a_motor_fl"]
    names += [f"F_tyre_{i}" for i in range(1, 7)]
    names += ["d_susp_1", "d_susp_2"]
    names += list(DOF_NAMES)
    names += [f"{d}_dot" for d in DOF_NAMES]
    names += [f"{d}_ddot" for d in DOF_NAMES]
    names += ["z_cab", "v_cab", "z_hitch", "v_hitch", "a_hitch"]
    # "Validity": the static plus the dynamic tyre load.
    names += [f"F_tyre_total_{i}" for i in range(1, 7)]
    return names


def spatial_road_psd(n, grade: int, n_min: float = 0.011, n_max: float = 2.83):
    """One-sided spatial PSD Sq(n) = Gq(n0) (n/n0)^-2 on [n_min, n_max], zero outside, m^3."""
    n = np.asarray(n, dtype=float)
    gq = GRADE_GQ_N0.get(int(grade), 0.0)
    inside = (n >= n_min) & (n <= n_max)
    with np.errstate(divide="ignore"):
        s = gq * (ROAD_N0 / np.where(n > 0, n, 1.0)) ** 2
    return np.where(inside, s, 0.0)


# The random road's layout as `model/src/road.rs` documents it (MODEL.md asks the project to
# document the generator, the band layout and the order of draws): harmonics at n_k = k / 16384
# 1/m, phases from SplitMix64 seeded with road_seed, left track then right, k ascending.
ROAD_PERIOD = 16384.0  # m
ROAD_GRID_STEP = 1.0 / 32.0  # m: harmonics at or above its Nyquist frequency are left out
_SPLITMIX_GAMMA = 0x9E3779B97F4A7C15


def splitmix64(seed: int, count: int) -> np.ndarray:
    """Draws 1..count of SplitMix64 (Steele, Lea, Flood 2014): draw i mixes seed + i * gamma."""
    with np.errstate(over="ignore"):
        z = np.uint64(seed) + np.arange(1, count + 1, dtype=np.uint64) * np.uint64(_SPLITMIX_GAMMA)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def road_harmonics(grade: int, seed: int, n_min: float = 0.011, n_max: float = 2.83):
    """(n [1/m], amplitude [m], phase_left, phase_right [rad]) of the random road: each track is
    q(s) = sum_k A_k sin(2 pi n_k s + theta_k), A_k = sqrt(2 Sq(n_k) dn)."""
    k = np.arange(int(math.ceil(n_min * ROAD_PERIOD)), int(math.floor(n_max * ROAD_PERIOD)) + 1)
    k = k[(k >= 1) & (k < ROAD_PERIOD / ROAD_GRID_STEP / 2)]
    n = k / ROAD_PERIOD
    amplitude = np.sqrt(2.0 * spatial_road_psd(n, grade, n_min, n_max) / ROAD_PERIOD)
    uniform = (splitmix64(seed, 2 * k.size) >> np.uint64(11)).astype(np.float64) * 2.0**-53
    phase = 2.0 * math.pi * uniform
    return n, amplitude, phase[:k.size], phase[k.size:]


def _unit(j: int) -> np.ndarray:
    row = np.zeros(DOF_COUNT)
    row[j] = 1.0
    return row


class ReferenceModel:
    """The model of MODEL.md for one parameter set (defaults overridden by `parameters`)."""

    def __init__(self, parameters: dict | None = None):
        p = dict(DEFAULTS)
        for name, value in (parameters or {}).items():
            if name not in p:
                raise KeyError(f"unknown parameter {name!r}")
            p[name] = value
        self.p = p
        self._points()
        self._assemble()
        self._state_space()
        self._outputs()

    # ---- geometry -------------------------------------------------------------------------

    def _points(self):
        p = self.p
        z_a, alpha, th1, th2, zw1, zw2, b1, b2, z_e, alpha_e, th_e = range(DOF_COUNT)

        def front_frame(x, y):
            # z_a - x alpha + y theta_1
            row = np.zeros(DOF_COUNT)
            row[z_a], row[alpha], row[th1] = 1.0, -x, y
            return row

        def rear_frame(x, y):
            row = np.zeros(DOF_COUNT)
            row[z_a], row[alpha], row[th2] = 1.0, -x, y
            return row

        self.x_engine = p["L6"] + p["L8"] + p["L9"] / 2

        def engine(x, y):
            # z_e - (x - x_eng) alpha_e + y theta_e
            row = np.zeros(DOF_COUNT)
            row[z_e], row[alpha_e], row[th_e] = 1.0, -(x - self.x_engine), y
            return row

        half_l3 = p["L3"] / 2
        x_pivot = -(p["L2"] + half_l3)
        pivot_left = rear_frame(x_pivot, p["L5"] / 2)
        pivot_right = rear_frame(x_pivot, -p["L5"] / 2)
        self.suspension_top = [front_frame(p["L1"], p["L4"] / 2),
                               front_frame(p["L1"], -p["L4"] / 2)]
        self.pivot = [pivot_left, pivot_right]
        # Wheel centres 1..6: front on their own DOFs, middle at the beams' front ends
        # (p - L3/2 beta), rear at their rear ends (p + L3/2 beta).
        self.wheel = [
            _unit(zw1),
            _unit(zw2),
            pivot_left - half_l3 * _unit(b1),
            pivot_right - half_l3 * _unit(b2),
            pivot_left + half_l3 * _unit(b1),
            pivot_right + half_l3 * _unit(b2),
        ]
        self.cab = front_frame(p["L6"], 0.0)
        # The hitch: on the rear frame's centre line, L_hitch behind the rear axle.
        self.hitch = rear_frame(-(p["L2"] + p["L3"] + p["L_hitch"]), 0.0)
        # Engine mounts 5 (front left), 6 (front right), 7 (rear left), 8 (rear right) as
        # (x, y); each joins the engine point and the front-frame point at the same place.
        x_rear = p["L6"] + p["L8"]
        x_front = x_rear + p["L9"]
        self.mount_places = [(x_front, p["Lf"] / 2), (x_front, -p["Lf"] / 2),
                             (x_rear, p["Lr"] / 2), (x_rear, -p["Lr"] / 2)]
        self.mount = [engine(x, y) - front_frame(x, y) for x, y in self.mount_places]

    # ---- assembly -------------------------------------------------------------------------

    def tyre_stiffness(self, i: int) -> float:
        return float(self.p[f"K{6 + i}"])

    def tyre_damping(self, i: int) -> float:
        return float(self.p[f"C{6 + i}"])

    def _assemble(self):
        p = self.p
        n = DOF_COUNT
        self.M = np.diag([p["M0"], p["I1"], p["I2"], p["I3"], 0.0, 0.0,
                          p["I_beam"], p["I_beam"], p["Me"], p["Ie1"], p["Ie2"]]).astype(float)
        for i in range(1, 7):
            a = self.wheel[i - 1]
            self.M += p[f"M{i}"] * np.outer(a, a)
        self.K = np.zeros((n, n))
        self.C = np.zeros((n, n))

        def pair(a, k, c):
            self.K += k * np.outer(a, a)
            self.C += c * np.outer(a, a)

        for side in range(2):
            pair(self.suspension_top[side] - self.wheel[side], p[f"K{side + 1}"], p[f"C{side + 1}"])
        for i in range(1, 7):
            pair(self.wheel[i - 1], self.tyre_stiffness(i), self.tyre_damping(i))
        for a in self.mount:
            pair(a, p["Ke"], p["Ce"])
        self.Kt = np.column_stack([self.tyre_stiffness(i) * self.wheel[i - 1] for i in range(1, 7)])
        self.Ct = np.column_stack([self.tyre_damping(i) * self.wheel[i - 1] for i in range(1, 7)])
        self.Ad = np.column_stack(self.wheel)
        self.Ae = _unit(8)[:, None]
        # A vertical force at a point does work through the point's row: F_cab, F_hitch.
        self.Ap = np.column_stack([self.cab, self.hitch])
        self.forcing = np.hstack([self.Kt, self.Ct, self.Ad, self.Ae, self.Ap])  # 11 x 21

    def _state_space(self):
        n = DOF_COUNT
        m_inv = np.linalg.inv(self.M)
        self.M_inv = m_inv
        self.A = np.zeros((2 * n, 2 * n))
        self.A[:n, n:] = np.eye(n)
        self.A[n:, :n] = -m_inv @ self.K
        self.A[n:, n:] = -m_inv @ self.C
        self.B = np.zeros((2 * n, INPUT_COUNT))
        self.B[n:, :] = m_inv @ self.forcing

    def _outputs(self):
        n = DOF_COUNT
        acc_x, acc_u = self.A[n:, :], self.B[n:, :]  # Y'' = acc_x x + acc_u u
        rows_c, rows_d = [], []

        def acceleration(point):
            rows_c.append(point @ acc_x)
            rows_d.append(point @ acc_u)

        for point in (self.cab, self.suspension_top[0], self.pivot[0], self.wheel[0]):
            acceleration(point)
        for i in range(1, 7):
            # K(q - a.Y) + C(q' - a.Y'), positive in compression
            a, kt, ct = self.wheel[i - 1], self.tyre_stiffness(i), self.tyre_damping(i)
            c = np.concatenate([-kt * a, -ct * a])
            d = np.zeros(INPUT_COUNT)
            d[ROAD_DISPLACEMENT + i - 1] = kt
            d[ROAD_VELOCITY + i - 1] = ct
            rows_c.append(c)
            rows_d.append(d)
        for side in range(2):
            rows_c.append(np.concatenate([self.suspension_top[side] - self.wheel[side], np.zeros(n)]))
            rows_d.append(np.zeros(INPUT_COUNT))
        for j in range(2 * n):
            row = np.zeros(2 * n)
            row[j] = 1.0
            rows_c.append(row)
            rows_d.append(np.zeros(INPUT_COUNT))
        for j in range(n):
            acceleration(_unit(j))
        zeros_u = np.zeros(INPUT_COUNT)
        for point, with_acceleration in ((self.cab, False), (self.hitch, True)):
            rows_c.append(np.concatenate([point, np.zeros(n)]))
            rows_d.append(zeros_u)
            rows_c.append(np.concatenate([np.zeros(n), point]))
            rows_d.append(zeros_u)
            if with_acceleration:
                acceleration(point)
        # "Validity": F_tyre_total_i = F_static_i + F_tyre_i, the dynamic rows plus a constant.
        tyre_rows = range(4, 10)
        for row in tyre_rows:
            rows_c.append(rows_c[row])
            rows_d.append(rows_d[row])
        self.Cy = np.array(rows_c)
        self.Dy = np.array(rows_d)
        self.y0 = np.zeros(len(rows_c))
        self.y0[-6:] = self.static_tyre_loads()
        self.output_names = output_names()
        assert self.Cy.shape[0] == len(self.output_names)

    def static_tyre_loads(self) -> np.ndarray:
        """F_static_i = -K(6+i) a_i.Y_s, positive in compression, with K Y_s = -g M r and r the
        rigid unit vertical translation (z_a, z_w1, z_w2, z_e = 1), N."""
        r = np.zeros(DOF_COUNT)
        r[[DOF_NAMES.index(d) for d in ("z_a", "z_w1", "z_w2", "z_e")]] = 1.0
        y_s = np.linalg.solve(self.K, -self.p["gravity"] * self.M @ r)
        return np.array([-self.tyre_stiffness(i) * self.wheel[i - 1] @ y_s for i in range(1, 7)])

    def output_index(self, name: str) -> int:
        return self.output_names.index(name)

    # ---- statics and modes ---------------------------------------------------------------

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies, ascending, Hz (K v = w^2 M v)."""
        w2 = scipy.linalg.eigh(self.K, self.M, eigvals_only=True)
        return np.sort(np.sqrt(np.maximum(w2, 0.0))) / (2 * math.pi)

    def static_displacement(self, u) -> np.ndarray:
        """Y at rest under a constant input: K Y = [Kt Ct Ad Ae] u."""
        return np.linalg.solve(self.K, self.forcing @ np.asarray(u, float))

    def accelerations(self, x, u) -> np.ndarray:
        """Y'' = M^-1 (Kt q + Ct q' + Ad Fd + Ae Fe - C Y' - K Y), straight from eq. 19."""
        x = np.asarray(x, float)
        y, yd = x[:DOF_COUNT], x[DOF_COUNT:]
        return np.linalg.solve(self.M, self.forcing @ np.asarray(u, float) - self.C @ yd - self.K @ y)

    def outputs(self, x, u) -> np.ndarray:
        """All outputs for states x (..., 22) and inputs u (..., 21)."""
        return np.asarray(x) @ self.Cy.T + np.asarray(u) @ self.Dy.T + self.y0

    # ---- exact discretisation -------------------------------------------------------------

    def zero_order_hold(self, h: float):
        """(Phi, Gamma0): x(h) = Phi x0 + Gamma0 u for u held, from expm([[A, B], [0, 0]] h)."""
        ns, ni = STATE_COUNT, INPUT_COUNT
        big = np.zeros((ns + ni, ns + ni))
        big[:ns, :ns] = self.A
        big[:ns, ns:] = self.B
        e = scipy.linalg.expm(big * h)
        return e[:ns, :ns], e[:ns, ns:]

    def first_order_hold(self, h: float):
        """(Phi, Gamma0, Gamma1): x(h) = Phi x0 + Gamma0 u0 + Gamma1 s for u(t) = u0 + s t, from
        expm of [[A, B, 0], [0, 0, I], [0, 0, 0]] h (states x, u, s)."""
        ns, ni = STATE_COUNT, INPUT_COUNT
        big = np.zeros((ns + 2 * ni, ns + 2 * ni))
        big[:ns, :ns] = self.A
        big[:ns, ns:ns + ni] = self.B
        big[ns:ns + ni, ns + ni:] = np.eye(ni)
        e = scipy.linalg.expm(big * h)
        return e[:ns, :ns], e[:ns, ns:ns + ni], e[:ns, ns + ni:]

    def simulate(self, h: float, inputs, slopes=None, x0=None):
        """Steps of length h from x0 (rest by default). `inputs` (steps, 21): the input at the
        start of each step; `slopes` (steps, 21) or None: its rate over the step.

        Returns (time (steps+1), states (steps+1, 22), outputs (steps+1, n_out)); output 0 uses
        inputs[0], output k+1 the input at the end of step k."""
        inputs = np.atleast_2d(np.asarray(inputs, float))
        steps = inputs.shape[0]
        x = np.zeros(STATE_COUNT) if x0 is None else np.asarray(x0, float).copy()
        states = np.empty((steps + 1, STATE_COUNT))
        u_out = np.empty((steps + 1, INPUT_COUNT))
        states[0], u_out[0] = x, inputs[0]
        if slopes is None:
            phi, g0 = self.zero_order_hold(h)
            for k in range(steps):
                x = phi @ x + g0 @ inputs[k]
                states[k + 1], u_out[k + 1] = x, inputs[k]
        else:
            slopes = np.broadcast_to(np.asarray(slopes, float), inputs.shape)
            phi, g0, g1 = self.first_order_hold(h)
            for k in range(steps):
                x = phi @ x + g0 @ inputs[k] + g1 @ slopes[k]
                states[k + 1], u_out[k + 1] = x, inputs[k] + slopes[k] * h
        time = h * np.arange(steps + 1)
        return time, states, self.outputs(states, u_out)

    # ---- sinusoidal forcing ---------------------------------------------------------------

    def harmonic_run(self, times, tones, x0=None):
        """Exact response from x0 (rest) to inputs u(t) = sum Im(U e^{j w t}) over `tones`, a list
        of (w [rad/s], U complex (21,)): the particular solution Im(X e^{jwt}),
        (jw I - A) X = B U, plus the homogeneous part e^{At} (x0 - x_p(0)), e^{At} by expm at
        each time. Returns (states (len(times), 22), outputs)."""
        times = np.asarray(times, float)
        x0 = np.zeros(STATE_COUNT) if x0 is None else np.asarray(x0, float)
        xp = np.zeros((times.size, STATE_COUNT))
        u = np.zeros((times.size, INPUT_COUNT))
        xp0 = np.zeros(STATE_COUNT)
        for w, amplitude in tones:
            amplitude = np.asarray(amplitude, complex)
            X = np.linalg.solve(1j * w * np.eye(STATE_COUNT) - self.A, self.B @ amplitude)
            phase = np.exp(1j * w * times)[:, None]
            xp += np.imag(phase * X[None, :])
            u += np.imag(phase * amplitude[None, :])
            xp0 += np.imag(X)
        states = np.empty_like(xp)
        for k, t in enumerate(times):
            states[k] = xp[k] + scipy.linalg.expm(self.A * t) @ (x0 - xp0)
        return states, self.outputs(states, u)

    def builtin_tones(self):
        """The engine and motor sources of the spec as (w, U) tones for `harmonic_run`:
        F sin(w t + phi) = Im(F e^{j phi} e^{j w t})."""
        p = self.p
        tones = []
        if p["engine_excitation"]:
            f_e = p["engine_speed"] * p["engine_order"] * p["engine_cylinders"] / (60 * p["engine_strokes"])
            U = np.zeros(INPUT_COUNT, complex)
            U[ENGINE_FORCE] = p["engine_force"] * np.exp(1j * p["engine_phase"])
            tones.append((2 * math.pi * f_e, U))
        if p["motor_excitation"]:
            f_d = 2 * p["motor_speed"] * p["motor_pole_pairs"] / 60
            U = np.zeros(INPUT_COUNT, complex)
            for i in range(1, 7):
                U[MOTOR_FORCE + i - 1] = p["motor_force"] * np.exp(1j * p[f"motor_phase_{i}"])
            tones.append((2 * math.pi * f_d, U))
        return tones

    def engine_frequency(self) -> float:
        p = self.p
        return p["engine_speed"] * p["engine_order"] * p["engine_cylinders"] / (60 * p["engine_strokes"])

    def motor_frequency(self) -> float:
        p = self.p
        return 2 * p["motor_speed"] * p["motor_pole_pairs"] / 60

    # ---- frequency domain -----------------------------------------------------------------

    def frequency_response(self, f_hz: float, U) -> np.ndarray:
        """Complex amplitudes of all outputs for the complex input amplitude U (21,) at f."""
        w = 2 * math.pi * f_hz
        X = np.linalg.solve(1j * w * np.eye(STATE_COUNT) - self.A, self.B @ np.asarray(U, complex))
        return self.Cy @ X + self.Dy @ np.asarray(U, complex)

    def road_frequency_response(self, f_hz: float, wheel: int) -> np.ndarray:
        """Response to a unit road displacement under `wheel` (1..6), its velocity j2pi f
        included."""
        U = np.zeros(INPUT_COUNT, complex)
        U[ROAD_DISPLACEMENT + wheel - 1] = 1.0
        U[ROAD_VELOCITY + wheel - 1] = 2j * math.pi * f_hz
        return self.frequency_response(f_hz, U)

    def axle_distance(self, wheel: int) -> float:
        p = self.p
        return {1: 0.0, 2: 0.0, 3: p["L1"] + p["L2"], 4: p["L1"] + p["L2"],
                5: p["L1"] + p["L2"] + p["L3"], 6: p["L1"] + p["L2"] + p["L3"]}[wheel]

    def track_frequency_response(self, f_hz, outputs):
        """Responses of the named outputs to a unit harmonic of each track,
        sum_{i in track} H_i(f) e^{-j 2 pi f d_i}, at the frequencies f (array): complex array
        (len(outputs), 2 tracks (left, right), len(f))."""
        u = self.p["speed"]
        rows = [self.output_index(name) for name in outputs]
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        tracks = np.zeros((len(rows), 2, f_hz.size), complex)
        distance = np.array([self.axle_distance(i) for i in range(1, 7)])
        b_q = self.B[:, ROAD_DISPLACEMENT:ROAD_DISPLACEMENT + 6]
        b_v = self.B[:, ROAD_VELOCITY:ROAD_VELOCITY + 6]
        c = self.Cy[rows]
        d_q = self.Dy[rows, ROAD_DISPLACEMENT:ROAD_DISPLACEMENT + 6]
        d_v = self.Dy[rows, ROAD_VELOCITY:ROAD_VELOCITY + 6]
        batch = 2048  # frequencies per batched solve (memory: 2048 x 22 x 22 complex)
        for a in range(0, f_hz.size, batch):
            w = 2 * math.pi * f_hz[a:a + batch]
            jw = 1j * w[:, None, None]
            # (jw I - A) X = B U for a unit road displacement under each wheel, velocity jw.
            X = np.linalg.solve(jw * np.eye(STATE_COUNT) - self.A, b_q + jw * b_v)
            H = np.einsum("oj,fjw->ofw", c, X) + d_q[:, None, :] + jw[None, :, :, 0] * d_v[:, None, :]
            H = H * np.exp(-1j * w[None, :, None] * distance / u)
            tracks[:, 0, a:a + batch] = H[:, :, 0::2].sum(axis=2)
            tracks[:, 1, a:a + batch] = H[:, :, 1::2].sum(axis=2)
        return tracks

    def steady_road_response(self, times, outputs, grade: int, seed: int, chunk: int = 256):
        """The named outputs' steady-state response to the harmonic road of (grade, seed) at
        `times` (the start-up transient from rest excluded): the sum over tracks and harmonics
        of A_k Im(H_track(f_k) e^{j (2 pi f_k t + theta_k)}), f_k = u n_k. Array
        (len(times), len(outputs))."""
        p = self.p
        n, amplitude, phase_left, phase_right = road_harmonics(grade, seed, p["road_n_min"], p["road_n_max"])
        f = p["speed"] * n
        tracks = self.track_frequency_response(f, outputs)
        coefficients = (amplitude * tracks[:, 0] * np.exp(1j * phase_left)
                        + amplitude * tracks[:, 1] * np.exp(1j * phase_right))  # (outputs, k)
        times = np.asarray(times, float)
        out = np.zeros((times.size, len(outputs)))
        for a in range(0, times.size, chunk):
            t = times[a:a + chunk]
            out[a:a + chunk] = np.imag(np.exp(2j * math.pi * np.outer(t, f)) @ coefficients.T)
        return out

    def road_response_psd(self, f_hz, grade=None, speed=None) -> np.ndarray:
        """Spectral-method PSD of every output (rows) at frequencies f (columns):
        S_y(f) = sum_tracks |sum_i H_i(f) e^{-j 2 pi f d_i}|^2 Gq(f), Gq(f) = Sq(f/u)/u."""
        p = self.p
        grade = p["road_grade"] if grade is None else grade
        u = p["speed"] if speed is None else speed
        f_hz = np.atleast_1d(np.asarray(f_hz, float))
        out = np.zeros((len(self.output_names), f_hz.size))
        for col, f in enumerate(f_hz):
            if f <= 0:
                continue
            gq = float(spatial_road_psd(f / u, grade, p["road_n_min"], p["road_n_max"])) / u
            if gq == 0.0:
                continue
            for track in ((1, 3, 5), (2, 4, 6)):
                s = sum(self.road_frequency_response(f, i) * np.exp(-2j * math.pi * f * self.axle_distance(i) / u)
                        for i in track)
                out[:, col] += np.abs(s) ** 2 * gq
        return out
