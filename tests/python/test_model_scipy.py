"""The Rust model against the independent scipy model of `reference_model.py`.

The Rust side runs through `model/examples/simulate_cli.rs` (the stepper that the FMU, the
server and the CLI share). Compared: the natural frequencies of the spec, the static solution and
the accelerations (what M, K, C, Kt, Ct, Ad, Ae imply), trajectories with held inputs (zero-order
hold), with ramps (first-order hold), one long step, and the built-in engine and motor tones.

Tolerances. Both sides are exact solutions of the same linear equations (matrix exponentials of
the augmented systems, 22 to 64 rows, norms ||A h|| ~ 1e3-1e4 for the long steps, scaling and
squaring), so what differs is rounding: ~eps * ||A h|| * (number of squarings) ~ 1e-11 of a
channel's scale. 1e-9 of the channel's scale (its largest magnitude over the run) leaves two
orders of margin for that and is six orders below any modelling difference (a wrong element,
sign or arm changes channels by O(1)).

Run from the repository root: `python -m pytest -q tests/python/test_model_scipy.py`.
"""

from __future__ import annotations


import numpy as np
import pytest

import reference_model as ref

# Both solutions exact: the difference is rounding in expm (see the module doc).
TRAJECTORY_TOLERANCE = 1e-9
# One evaluation of y = C x + D u: rounding of M^-1 (cond(M) ~ 1e3) times eps times 11 terms
# is ~2e-12 of the terms' magnitude; 1e-10 of it keeps a margin and is far below a wrong entry.
EVALUATION_TOLERANCE = 1e-10


def random_input(rng, scale_road=0.02, scale_velocity=0.1, scale_force=2e3):
    """A 21-input vector with every group non-zero and no symmetry between the sides (the
    coupling ports F_cab, F_hitch included)."""
    return np.concatenate([
        rng.uniform(-1, 1, 6) * scale_road,
        rng.uniform(-1, 1, 6) * scale_velocity,
        rng.uniform(-1, 1, 6) * scale_force,
        rng.uniform(-1, 1, 1) * 5 * scale_force,
        rng.uniform(-1, 1, 2) * scale_force,
    ])


def channel_errors(got, want):
    """max |got - want| / max |want| per channel (columns)."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, (got.shape, want.shape)
    scale = np.max(np.abs(want), axis=0)
    assert np.all(scale > 0), "a channel is identically zero: the check would be vacuous"
    return np.max(np.abs(got - want), axis=0) / scale


def assert_channels_close(got, want, names, tolerance, what):
    errors = channel_errors(got, want)
    worst = int(np.argmax(errors))
    bad = [f"{names[i]}: {errors[i]:.2e}" for i in np.flatnonzero(errors > tolerance)]
    assert not bad, f"{what}: channels off by more than {tolerance:g} of their scale: {bad}"
    return names[worst], errors[worst]


def cli_arrays(result, model):
    """(time, states, outputs in the reference's output order) from a simulate_cli result."""
    names = result["output_names"]
    assert sorted(names) == sorted(model.output_names), "the output tables differ"
    order = [names.index(n) for n in model.output_names]
    outputs = np.array(result["outputs"])[:, order]
    return np.array(result["time"]), np.array(result["states"]), outputs


# ---- the reference on its own ----------------------------------------------------------------


def test_natural_frequencies_equal_the_spec():
    f = ref.ReferenceModel().natural_frequencies()
    for got, want in zip(f, ref.SPEC_NATURAL_FREQUENCIES_HZ, strict=True):
        # The spec prints 4 significant digits: half a unit in the last one printed.
        half_unit = 0.0005 if want < 10 else 0.005
        assert abs(got - want) <= half_unit, f"{np.round(f, 4)}"


def test_reference_assembly_is_symmetric_and_definite():
    m = ref.ReferenceModel()
    for name in ("M", "K", "C"):
        matrix = getattr(m, name)
        assert np.array_equal(matrix, matrix.T), name
    assert np.linalg.eigvalsh(m.M).min() > 0
    assert np.linalg.eigvalsh(m.K).min() > 0
    assert np.linalg.eigvalsh(m.C).min() > -1e-9 * np.abs(m.C).max()
    # Total mass: a heave of the whole vehicle moves every mass by the same amount.
    heave = np.zeros(ref.DOF_COUNT)
    heave[[0, 4, 5, 8]] = 1.0
    total = 11000 + 6 * 550 + 800
    assert heave @ m.M @ heave == pytest.approx(total, rel=1e-14)


def test_uniform_road_lift_is_a_rigid_translation():
    # Every tyre lifted by the same q: statics must lift every body by q with no rotation
    # (K Y = Kt q has the heave as its solution), whatever the arms.
    m = ref.ReferenceModel()
    u = np.zeros(ref.INPUT_COUNT)
    u[:6] = 0.01
    y = m.static_displacement(u)
    want = np.zeros(ref.DOF_COUNT)
    want[[0, 4, 5, 8]] = 0.01
    np.testing.assert_allclose(y, want, atol=1e-15)


# ---- the Rust stepper against the reference --------------------------------------------------


def test_outputs_and_accelerations_for_an_arbitrary_state(simulate_cli):
    rng = np.random.default_rng(11)
    m = ref.ReferenceModel()
    x = np.concatenate([rng.uniform(-1, 1, 11) * 1e-2, rng.uniform(-1, 1, 11) * 1e-1])
    u = random_input(rng)
    result = simulate_cli({"h": 1e-3, "steps": 0, "input": u.tolist(), "initial_state": x.tolist()})
    _, states, outputs = cli_arrays(result, m)
    # The state goes through JSON both ways exactly (float_roundtrip, conftest.py).
    assert np.array_equal(states[0], x)
    want = m.outputs(x, u)
    # Accelerations as eq. 19 reads, solved directly (not through A): the reference's own C, D.
    acc = m.accelerations(x, u)
    first = m.output_index("z_a_ddot")
    np.testing.assert_allclose(want[first:first + 11], acc, rtol=1e-12, atol=1e-12 * np.abs(acc).max())
    # Scale: the magnitude of the terms summed into each output (rounding is relative to it).
    terms = np.abs(m.Cy) @ np.abs(x) + np.abs(m.Dy) @ np.abs(u) + np.abs(m.y0)
    error = np.abs(outputs[0] - want) / terms
    worst = int(np.argmax(error))
    assert error[worst] < EVALUATION_TOLERANCE, f"{m.output_names[worst]}: {error[worst]:.2e}"


def test_static_solution(simulate_cli):
    # Held forces and road displacements (velocities zero) for 400 s in 40 exact steps of 10 s:
    # the slowest mode decays at 1.95 1/s (the largest real part of A's eigenvalues), so the
    # transient is below e^-700.
    rng = np.random.default_rng(12)
    m = ref.ReferenceModel()
    u = random_input(rng)
    u[6:12] = 0.0
    result = simulate_cli({"h": 10.0, "steps": 40, "input": u.tolist()})
    _, states, outputs = cli_arrays(result, m)
    y_static = m.static_displacement(u)
    scale = np.abs(y_static)
    error = np.abs(states[-1, :11] - y_static) / scale
    assert error.max() < TRAJECTORY_TOLERANCE, error
    assert np.abs(states[-1, 11:]).max() < 1e-12
    # At rest the tyre loads carry the applied forces: sum F_tyre = sum Fd + Fe.
    tyres = outputs[-1, [m.output_index(f"F_tyre_{i}") for i in range(1, 7)]]
    forces = u[12:].sum()
    assert abs(tyres.sum() + forces) < 1e-9 * np.abs(tyres).max()


def test_held_inputs_follow_the_zero_order_hold(simulate_cli):
    rng = np.random.default_rng(13)
    m = ref.ReferenceModel()
    h, steps = 1e-3, 600
    # A new random input every 50 steps, held: steps of input as well as steady parts.
    blocks = [random_input(rng) for _ in range(steps // 50)]
    inputs = np.repeat(np.array(blocks), 50, axis=0)
    result = simulate_cli({"h": h, "steps": steps, "inputs": inputs.tolist()})
    time, states, outputs = cli_arrays(result, m)
    t_ref, x_ref, y_ref = m.simulate(h, inputs)
    np.testing.assert_allclose(time, t_ref, rtol=1e-12)
    state_names = m.output_names[12:34]
    assert_channels_close(states, x_ref, state_names, TRAJECTORY_TOLERANCE, "states")
    assert_channels_close(outputs, y_ref, m.output_names, TRAJECTORY_TOLERANCE, "outputs")


def test_ramps_follow_the_first_order_hold(simulate_cli):
    rng = np.random.default_rng(14)
    m = ref.ReferenceModel()
    h, steps = 2e-3, 400
    # A continuous piecewise-linear input: a new slope every 40 steps.
    slope_blocks = [random_input(rng) * 20 for _ in range(steps // 40)]
    slopes = np.repeat(np.array(slope_blocks), 40, axis=0)
    u0 = random_input(rng)
    result = simulate_cli({"h": h, "steps": steps, "input": u0.tolist(), "slopes": slopes.tolist()})
    _, states, outputs = cli_arrays(result, m)
    starts = u0 + np.vstack([np.zeros(ref.INPUT_COUNT), np.cumsum(slopes * h, axis=0)[:-1]])
    _, x_ref, y_ref = m.simulate(h, starts, slopes)
    assert_channels_close(states, x_ref, m.output_names[12:34], TRAJECTORY_TOLERANCE, "states")
    assert_channels_close(outputs, y_ref, m.output_names, TRAJECTORY_TOLERANCE, "outputs")


@pytest.mark.parametrize("with_slope", [False, True])
def test_one_step_of_two_seconds(simulate_cli, with_slope):
    rng = np.random.default_rng(15)
    m = ref.ReferenceModel()
    u0 = random_input(rng)
    slope = random_input(rng) * 0.5 if with_slope else np.zeros(ref.INPUT_COUNT)
    document = {"h": 2.0, "steps": 1, "input": u0.tolist()}
    if with_slope:
        document["slopes"] = slope.tolist()
    _, states, _ = cli_arrays(simulate_cli(document), m)
    # The reference over the same interval: one expm of 2 s (the value compared), and a fine
    # trajectory (0.01 s) for each state's scale over the step.
    if with_slope:
        phi, g0, g1 = m.first_order_hold(2.0)
        x_end = g0 @ u0 + g1 @ slope
        fine = m.simulate(0.01, u0 + 0.01 * np.arange(200)[:, None] * slope, np.tile(slope, (200, 1)))[1]
    else:
        phi, g0 = m.zero_order_hold(2.0)
        x_end = g0 @ u0
        fine = m.simulate(0.01, np.tile(u0, (200, 1)))[1]
    # The fine run ends where the single step does (to rounding): the hold is exact at any h.
    scale = np.abs(fine).max(axis=0)
    assert np.max(np.abs(fine[-1] - x_end) / scale) < TRAJECTORY_TOLERANCE
    error = np.abs(states[1] - x_end) / scale
    worst = int(np.argmax(error))
    assert error[worst] < TRAJECTORY_TOLERANCE, f"{m.output_names[12 + worst]}: {error[worst]:.2e}"


TONE_PARAMETERS = {
    "engine_excitation": 1, "motor_excitation": 1, "engine_phase": 0.3,
    # Independent motors: distinct phases exercise every motor column and the roll modes.
    **{f"motor_phase_{i}": 0.7 * i for i in range(1, 7)},
}


@pytest.mark.parametrize("h,steps", [(1 / 2560, 2560), (1e-4, 3000), (0.0537, 40)])
def test_builtin_tones_equal_the_exact_sinusoidal_solution(simulate_cli, h, steps):
    # Reference: particular solution Im(X e^{jwt}) plus e^{At}(x0 - x_p(0)) by expm at each
    # time, for the 37.5 Hz engine and 120 Hz motor tones, superposed with a held external
    # input (linearity) so that the addition of built-in and external sources is checked too.
    # Both exact; sin(w t) at w t <= 2e3 rad rounds to ~5e-13, far inside 1e-9.
    rng = np.random.default_rng(16)
    m = ref.ReferenceModel(TONE_PARAMETERS)
    assert m.engine_frequency() == 37.5 and m.motor_frequency() == 120.0
    u = random_input(rng)
    result = simulate_cli({"parameters": TONE_PARAMETERS, "h": h, "steps": steps, "input": u.tolist()})
    time, states, outputs = cli_arrays(result, m)
    t = h * np.arange(steps + 1)
    np.testing.assert_allclose(time, t, rtol=1e-9)
    x_tone, y_tone = m.harmonic_run(t, m.builtin_tones())
    _, x_held, y_held = m.simulate(h, np.tile(u, (steps, 1)))
    assert_channels_close(states, x_tone + x_held, m.output_names[12:34], TRAJECTORY_TOLERANCE, "states")
    # Superposed: the constant part of the outputs (the static tyre loads) counted once.
    assert_channels_close(outputs, y_tone + y_held - m.y0, m.output_names, TRAJECTORY_TOLERANCE, "outputs")


def test_tone_steady_amplitude_equals_the_frequency_response():
    # The reference's two frequency-domain paths agree: the particular solution's amplitude of
    # the cab at 120 Hz equals |H(f)| F from frequency_response (same linear solve; a check that
    # harmonic_run's bookkeeping of Im and phases is right).
    m = ref.ReferenceModel({"motor_excitation": 1})
    (w, U), = m.builtin_tones()
    t = np.linspace(100.0, 100.0 + 1 / 120, 4001)
    _, y = m.harmonic_run(t, [(w, U)])
    cab = m.output_index("a_cab")
    amplitude = np.abs(m.frequency_response(120.0, U)[cab])
    assert np.max(np.abs(y[:, cab])) == pytest.approx(amplitude, rel=1e-6)  # 4001 samples: peak within 1 - cos(pi/4000)


def test_refused_parameters_name_themselves(simulate_cli):
    with pytest.raises(RuntimeError, match="K1"):
        simulate_cli({"parameters": {"K1": 0.0}, "h": 1e-3, "steps": 1})
    with pytest.raises(RuntimeError, match="speed"):
        simulate_cli({"parameters": {"road_grade": 4, "speed": 0.0}, "h": 1e-3, "steps": 1})
