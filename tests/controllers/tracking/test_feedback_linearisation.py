"""Dynamic feedback linearisation (eqs. 3.11–3.14) and the discrete double integrator (eq. 3.21)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.tracking.feedback_linearisation import DynamicCompensator, discrete_double_integrator, linearised_state


def test_zoh_discretisation_is_the_exact_solution_for_constant_input():
    Ts = 0.05
    A, B = discrete_double_integrator(Ts)
    rng = np.random.default_rng(1)
    for _ in range(20):
        z0, u = rng.normal(size=4), rng.normal(size=2)
        exact = np.concatenate([z0[:2] + z0[2:] * Ts + 0.5 * u * Ts**2, z0[2:] + u * Ts])
        np.testing.assert_allclose(A @ z0 + B @ u, exact, rtol=1e-13, atol=1e-15)


def test_euler_discretisation_is_the_thesis_form_and_misses_the_half_ts_squared_term():
    Ts = 0.05
    A_e, B_e = discrete_double_integrator(Ts, "euler")
    A_z, B_z = discrete_double_integrator(Ts, "zoh")
    np.testing.assert_allclose(A_e, A_z)
    np.testing.assert_allclose(B_e, np.vstack([np.zeros((2, 2)), Ts * np.eye(2)]))
    np.testing.assert_allclose(B_z - B_e, np.vstack([0.5 * Ts**2 * np.eye(2), np.zeros((2, 2))]), atol=1e-15)
    with pytest.raises(ValueError):
        discrete_double_integrator(Ts, "tustin")


def test_zero_input_keeps_speed_and_heading(unicycle):
    comp, pose = DynamicCompensator(0.3), np.array([0.0, 0.0, 0.7])
    for _ in range(100):
        v, w = comp.step(np.zeros(2), pose[2], 0.05)
        pose = unicycle(pose, v, w, 0.05)
        assert (v, w, comp.xi) == (0.3, 0.0, 0.3)
    assert pose[2] == 0.7
    np.testing.assert_allclose(pose[:2], 0.3 * 5.0 * np.array([math.cos(0.7), math.sin(0.7)]))


@pytest.mark.parametrize("u", [np.array([0.4, -0.2]), np.array([-0.3, 0.5]), np.array([0.0, 1.0])])
def test_compensator_makes_the_unicycle_a_double_integrator(u, unicycle):
    """Eq. 3.13: with the compensator in the loop at a small period, ẍ = u1 and ÿ = u2."""
    dt, pose = 1e-4, np.array([0.2, -0.1, 0.4])
    comp = DynamicCompensator(0.25)
    positions = []
    for _ in range(3):
        positions.append(pose[:2].copy())
        v, w = comp.step(u, pose[2], dt)
        pose = unicycle(pose, v, w, dt)
    positions.append(pose[:2].copy())
    # acceleration between the midpoints of the first and second, second and third intervals
    velocity = np.diff(np.array(positions), axis=0) / dt
    np.testing.assert_allclose(np.diff(velocity, axis=0) / dt, [u, u], rtol=2e-3, atol=2e-3)


def test_linearised_state_velocity_is_xi_along_the_heading():
    z = linearised_state(1.0, 2.0, 0.3, math.pi / 3)
    np.testing.assert_allclose(z, [1.0, 2.0, 0.15, 0.3 * math.sqrt(3) / 2])


def test_singularity_guard_bounds_the_turn_rate():
    """Near ξ = 0 (Theorem 3.2) |ω| ≤ |u_⊥|/ξ_min instead of diverging."""
    comp = DynamicCompensator(0.0, xi_min_m_s=0.05)
    v, w = comp.step(np.array([0.0, 0.1]), 0.0, 0.05)  # purely normal input at rest
    assert v == 0.0 and w == pytest.approx(0.1 / 0.05)
    comp.reset(-1e-4)
    _, w_rev = comp.step(np.array([0.0, 0.1]), 0.0, 0.05)
    assert w_rev == pytest.approx(-0.1 / 0.05)  # reversing: the sign of ξ is kept


def test_one_held_period_moves_the_unicycle_as_the_zoh_double_integrator_predicts(unicycle):
    """v = mean of ξ over the period: the position after Ts matches eq. 3.21 (ZOH) to third order."""
    Ts = 0.05
    A, B = discrete_double_integrator(Ts)
    rng = np.random.default_rng(2)
    for _ in range(20):
        xi, phi, u = rng.uniform(0.1, 0.4), rng.uniform(-math.pi, math.pi), rng.uniform(-1.0, 1.0, 2)
        comp = DynamicCompensator(xi)
        z0 = linearised_state(0.0, 0.0, xi, phi)
        v, w = comp.step(u, phi, Ts)
        pose = unicycle(np.array([0.0, 0.0, phi]), v, w, Ts)
        predicted = (A @ z0 + B @ u)[:2]
        assert np.linalg.norm(pose[:2] - predicted) < abs(w) ** 2 * abs(v) * Ts**3  # ≪ u·Ts²/2 ≈ 1 mm
        assert comp.xi == pytest.approx(np.hypot(*(A @ z0 + B @ u)[2:]), abs=abs(w) * np.linalg.norm(u) * Ts**2)
