"""Linear MPC on the double integrator (eqs. 3.21–3.27) solved with OSQP."""

from __future__ import annotations

import numpy as np
import osqp
import pytest

from controllers.tracking.feedback_linearisation import discrete_double_integrator
from controllers.tracking.lmpc import LinearMPC

A, B = discrete_double_integrator(0.05)
Q, R = np.diag([1.0, 1.0, 0.8, 0.8]), 0.1 * np.eye(2)  # §3.6
TIGHT = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000}
Z_ERR = np.array([-0.1, -0.2, 0.05, -0.02])


def make(terminal_cost=False, bound=10.0, n_pred=5, n_ctrl=2, settings=None) -> LinearMPC:
    return LinearMPC(A, B, Q, R, n_pred, n_ctrl, -bound * np.ones(2), bound * np.ones(2), terminal_cost, settings)


def simulated_cost(mpc: LinearMPC, z0: np.ndarray, moves: np.ndarray, n_pred: int) -> float:
    """J of eq. 3.22/3.27 by rolling out eq. 3.21 with the last move held (move blocking)."""
    z, cost = z0.copy(), 0.0
    for i in range(n_pred):
        du = moves[min(i, len(moves) - 1)]
        cost += du @ R @ du
        z = A @ z + B @ du
        cost += z @ (mpc.terminal_weight if i == n_pred - 1 else Q) @ z
    return cost


@pytest.mark.parametrize("terminal_cost", [False, True])
@pytest.mark.parametrize("n_pred, n_ctrl", [(5, 2), (5, 5), (8, 1)])
def test_condensed_cost_equals_the_rolled_out_cost(terminal_cost, n_pred, n_ctrl):
    """½UᵀHU + fᵀU + c (eq. 3.26 + constant) is the cost of the predicted trajectory."""
    mpc = make(terminal_cost, n_pred=n_pred, n_ctrl=n_ctrl)
    rng = np.random.default_rng(0)
    c = simulated_cost(mpc, Z_ERR, np.zeros((n_ctrl, 2)), n_pred)
    for _ in range(5):
        U = rng.normal(size=2 * n_ctrl)
        quadratic = 0.5 * U @ mpc.hessian @ U + mpc.linear_term(Z_ERR) @ U + c
        assert quadratic == pytest.approx(simulated_cost(mpc, Z_ERR, U.reshape(n_ctrl, 2), n_pred), rel=1e-12)
    assert np.all(np.linalg.eigvalsh(mpc.hessian) > 0)


@pytest.mark.parametrize("terminal_cost", [False, True])
def test_unbounded_solution_is_minus_h_inverse_f(terminal_cost):
    mpc = make(terminal_cost, settings=TIGHT)
    sol = mpc.solve(Z_ERR)
    unconstrained = -np.linalg.solve(mpc.hessian, mpc.linear_term(Z_ERR))
    assert sol.status == "solved" and not sol.fallback
    np.testing.assert_allclose(sol.u, unconstrained[:2], rtol=1e-6)
    c = simulated_cost(mpc, Z_ERR, np.zeros((2, 2)), 5)
    assert sol.cost == pytest.approx(c + 0.5 * unconstrained @ mpc.linear_term(Z_ERR), rel=1e-9)


def test_default_settings_are_accurate_to_a_micro_g():
    sol = make().solve(Z_ERR)
    reference = make(settings=TIGHT).solve(Z_ERR)
    np.testing.assert_allclose(sol.u, reference.u, atol=1e-5)


def test_tight_bounds_are_respected_and_active():
    mpc = make(bound=0.05)
    unconstrained = -np.linalg.solve(mpc.hessian, mpc.linear_term(Z_ERR))[:2]
    assert np.all(np.abs(unconstrained) > 0.05)
    sol = mpc.solve(Z_ERR)
    assert np.all(np.abs(sol.u) <= 0.05) and np.allclose(np.abs(sol.u), 0.05, atol=1e-6)
    shifted = mpc.solve(Z_ERR, u_lo=np.array([0.01, -0.2]), u_hi=np.array([0.3, -0.1]))
    assert 0.01 <= shifted.u[0] <= 0.3 and -0.2 <= shifted.u[1] <= -0.1
    upper_only = make().solve(Z_ERR, u_hi=np.array([-1.0, -1.0]))  # u_lo stays the constructor's −10 m/s²
    np.testing.assert_allclose(upper_only.u, [-1.0, -1.0], atol=1e-6)


def test_terminal_weight_solves_the_discrete_riccati_equation():
    omega = make(terminal_cost=True).terminal_weight
    gain_term = A.T @ omega @ B @ np.linalg.solve(R + B.T @ omega @ B, B.T @ omega @ A)
    np.testing.assert_allclose(A.T @ omega @ A - gain_term + Q, omega, rtol=1e-9, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(omega) > 0)


def test_terminal_cost_speeds_up_the_closed_loop():
    """Eq. 3.22 alone with N_p = 5 is slow on position; Ω (eq. 3.27) makes the loop ~7× faster."""

    def slowest_time_constant(mpc: LinearMPC) -> float:
        K = -np.linalg.solve(mpc.hessian, mpc.linear_term(np.eye(4)))[:2]  # first move = K z
        return -0.05 / np.log(np.max(np.abs(np.linalg.eigvals(A + B @ K))))

    assert slowest_time_constant(make()) == pytest.approx(5.7, abs=0.1)
    assert slowest_time_constant(make(terminal_cost=True)) == pytest.approx(0.81, abs=0.02)


def test_osqp_is_set_up_once_and_only_updated(monkeypatch):
    """One setup; each solve updates q, l, u of the compiled solver, never its matrices."""
    calls = {"setup": 0, "update": 0}
    setup = osqp.OSQP.setup

    def counting_setup(self, *args, **kwargs):
        calls["setup"] += 1
        return setup(self, *args, **kwargs)

    class CountingSolver:  # the compiled object cannot be patched: wrap it
        def __init__(self, inner):
            self._inner = inner

        def update_data_vec(self, **kwargs):
            calls["update"] += 1
            assert set(kwargs) == {"q", "l", "u"}
            return self._inner.update_data_vec(**kwargs)

        def update_data_mat(self, **kwargs):
            raise AssertionError("the matrices are constant")

        def __getattr__(self, name):
            return getattr(self._inner, name)

    monkeypatch.setattr(osqp.OSQP, "setup", counting_setup)
    mpc = make()
    solver = mpc.solver
    mpc._compiled = CountingSolver(mpc._compiled)
    for k in range(50):
        sol = mpc.solve(Z_ERR * (1.0 - k / 50), u_lo=-np.ones(2), u_hi=np.ones(2))
        assert sol.status == "solved"
    assert calls == {"setup": 1, "update": 50}
    assert mpc.solver is solver and mpc.solver._solver is mpc._compiled._inner


def test_cost_vanishes_at_zero_error():
    sol = make().solve(np.zeros(4))
    assert sol.cost == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(sol.u, 0.0, atol=1e-9)


def test_unsolved_problem_falls_back_to_the_clipped_unconstrained_move():
    mpc = make(bound=0.05, settings={"max_iter": 1, "check_termination": 1})
    sol = mpc.solve(Z_ERR)
    assert sol.fallback and sol.status != "solved"
    unconstrained = -np.linalg.solve(mpc.hessian, mpc.linear_term(Z_ERR))[:2]
    np.testing.assert_allclose(sol.u, np.clip(unconstrained, -0.05, 0.05))


def test_inconsistent_bounds_are_rejected():
    with pytest.raises(ValueError):
        make().solve(Z_ERR, u_lo=np.array([1.0, 0.0]), u_hi=np.array([0.0, 1.0]))
