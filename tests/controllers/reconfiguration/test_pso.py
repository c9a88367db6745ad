"""Global-best PSO (thesis §5.2.4) and the time-optimal reconfiguration it solves."""

from __future__ import annotations

import numpy as np

from controllers.reconfiguration.plan import ReconfigurationWeights, design_min_distance, make_objective, plan
from controllers.reconfiguration.pso import PSOParams, minimise


def _bowl(x: np.ndarray) -> np.ndarray:
    """Quadratic bowl with minimum 0 at (1, −2, 0.5, 3, −0.7)."""
    return ((x - np.array([1.0, -2.0, 0.5, 3.0, -0.7])) ** 2 * np.arange(1, 6)).sum(-1)


def test_converges_on_quadratic_bowl() -> None:
    """The stall rule (Remark 5.2) stops the run before k_max, at the minimum."""
    lo, hi = np.full(5, -5.0), np.full(5, 5.0)
    res = minimise(_bowl, lo, hi, PSOParams(n_particles=60, seed=1, ftol_abs=1e-12))
    assert res.converged and res.iterations < PSOParams().max_iterations
    np.testing.assert_allclose(res.x, [1.0, -2.0, 0.5, 3.0, -0.7], atol=1e-3)
    assert res.cost < 1e-5
    assert len(res.history) == res.iterations + 1 and np.all(np.diff(res.history) <= 0.0)


def test_reproducible_with_seed() -> None:
    """Same seed: bit-identical result; another seed: a different path."""
    lo, hi = np.full(5, -5.0), np.full(5, 5.0)
    a = minimise(_bowl, lo, hi, PSOParams(n_particles=30, seed=7))
    b = minimise(_bowl, lo, hi, PSOParams(n_particles=30, seed=7))
    c = minimise(_bowl, lo, hi, PSOParams(n_particles=30, seed=8))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert not np.array_equal(a.history, c.history)


def test_bounds_hold_for_every_evaluation() -> None:
    """Absorbing walls: no evaluated particle leaves the box, and a minimum on the bound is found."""
    lo, hi = np.zeros(3), np.ones(3)
    seen: list[np.ndarray] = []

    def cost(x: np.ndarray) -> np.ndarray:
        seen.append(x.copy())
        return -x.sum(-1)

    res = minimise(cost, lo, hi, PSOParams(n_particles=20, seed=0))
    allx = np.concatenate(seen)
    assert np.all(allx >= lo) and np.all(allx <= hi)
    np.testing.assert_array_equal(res.x, hi)


def test_initial_particles_seed_the_swarm() -> None:
    """A particle given in ``initial`` is evaluated first: seeded at the minimum, the best cost is 0
    from the start and the result is that point."""
    lo, hi = np.full(5, -5.0), np.full(5, 5.0)
    optimum = np.array([[1.0, -2.0, 0.5, 3.0, -0.7]])
    res = minimise(_bowl, lo, hi, PSOParams(n_particles=30, seed=2), initial=optimum)
    assert res.history[0] == 0.0 and res.cost == 0.0
    np.testing.assert_array_equal(res.x, optimum[0])


def test_straight_line_minimum_time() -> None:
    """One robot, free space, slot L = 2 m straight ahead, heading aligned.

    Analytic minimum under v ≤ v_max = 0.5 m/s and the terminal tolerance: T* = (L − tol_p)/v_max
    = 3.98 s (v = v_max, ω = 0 on every interval); with the slots solved for (the default) the plan ends on
    the slot, L/v_max = 4 s. PSO must reach a feasible plan within 0.5 % of that (seeds 0–4: 4.000 s).
    """
    weights = ReconfigurationWeights()
    length = 2.0
    t_star = (length - weights.position_tol_m) / 0.5
    result = plan(np.zeros((1, 3)), np.array([[length, 0.0]]), 2, 0.5, weights, PSOParams(seed=0))
    assert result.feasible
    total = 2 * result.dt_s
    assert t_star - 1e-9 <= total <= 1.005 * length / 0.5


def test_design_min_distance_is_the_plans_own() -> None:
    """Two robots abreast 1 m apart drive to slots 2 m ahead with a fixed robot beyond them; D between body
    centres 0.14 m behind q. ``design_min_distance`` of the PSO's own design (what ``twin bench`` applies to
    its peers' designs) is the plan's ``min_distance_m``; the start is one of its samples, so it is ≤ 1 m."""
    pose0 = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    targets = np.array([[2.0, 0.0], [2.0, 1.0]])
    fixed, apart = np.array([[4.0, 0.5]]), np.array([0.7])
    problem = {"obstacles": fixed, "body_offset_m": 0.14, "obstacle_distance_m": apart}
    result = plan(pose0, targets, 2, 0.5, None, PSOParams(seed=0), **problem)
    d = design_min_distance(result.pso.x, make_objective(pose0, targets, 2, 0.5, **problem))
    assert result.feasible and d == result.min_distance_m and 0.5 <= d <= 1.0 + 1e-12
