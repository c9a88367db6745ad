"""The ch5_sim and ch5_exp reconfigurations (thesis §5.3, §5.4, ``reconfiguration``) solved by ``plan``."""

from __future__ import annotations

import numpy as np

from controllers.cptd import design_bounds, integrate, sample_along, time_scaled, unpack
from controllers.pso import PSOParams
from controllers.reconfiguration import (
    ReconfigurationPlan,
    ReconfigurationWeights,
    arc_particles,
    ch5_exp_problem,
    ch5_sim_problem,
    make_objective,
    plan,
)

V_MAX_M_S = 0.5
"""Upper bound on v of ``cptd.design_bounds`` (Table 5.1)."""
FINE_SAMPLES = 200
"""Samples per interval of the independent check: 20× the objective's 10, so a dip between two of
them is at most v_max·Δt/200 ≈ 1.5 cm for Δt ≈ 6 s (``cptd.sample_along``); the objective's own
bound is guaranteed in continuous time, so no margin is needed."""
T_FACTOR = 1.3
"""T may exceed the straight-line lower bound by at most 30 %: the robots start heading +x and must
turn (|ω| ≤ 0.5 rad/s), bend around F2 and each other, and use only n = 2 constant-input arcs."""


def test_ch5_sim_problem_is_the_thesis_set_up() -> None:
    pose0, targets, obstacles, n, D = ch5_sim_problem()
    np.testing.assert_array_equal(pose0[:, :2], [[0, 0], [-2, -2], [-4, -4], [-4, 4]])
    np.testing.assert_array_equal(targets, [[3, 0], [1, -2], [-1, 0], [1, 2]])
    np.testing.assert_array_equal(obstacles, [[-2, 2]])
    assert n == 2 and D == 0.5


def _check_plan(result: ReconfigurationPlan, pose0: np.ndarray, targets: np.ndarray, obstacles: np.ndarray,
                D: float) -> float:
    """Independent checks of a feasible plan; returns T [s].

    Every pair and obstacle ≥ D apart at FINE_SAMPLES per interval, every robot within tol_p of its
    slot, the plan's sampled trajectory equal to ``cptd.integrate`` at the interval ends and its
    ``min_distance_m`` ≥ D, inputs inside Table 5.1's box, the cost history non-increasing."""
    assert result.feasible
    m, n = result.v.shape
    pos = sample_along(pose0, result.v, result.w, np.full(m, result.dt_s), FINE_SAMPLES)  # (m, K, 2)
    i, j = np.triu_indices(m, 1)
    pair_gap = np.linalg.norm(pos[i] - pos[j], axis=-1).min()
    obstacle_gap = np.linalg.norm(pos[:, :, None] - obstacles, axis=-1).min()
    assert pair_gap >= D and obstacle_gap >= D, (pair_gap, obstacle_gap)
    miss = np.linalg.norm(pos[:, -1] - targets, axis=-1)
    assert np.all(miss <= ReconfigurationWeights().position_tol_m + 1e-9), miss
    assert np.all((result.v >= 0) & (result.v <= V_MAX_M_S + 1e-12) & (np.abs(result.w) <= 0.5 + 1e-12))
    ends = np.searchsorted(result.t_s, np.arange(n + 1) * result.dt_s - 1e-9)
    np.testing.assert_allclose(result.trajectory[:, ends], result.poses, atol=1e-9)
    np.testing.assert_allclose(result.poses, integrate(pose0, result.v, result.w, np.full(m, result.dt_s)))
    assert result.min_distance_m >= D and result.t_s[-1] == result.duration_s
    assert np.all(np.diff(result.pso.history) <= 0.0) and result.pso.history[-1] == result.pso.cost
    return result.duration_s


def test_ch5_sim_plan_is_feasible_along_the_whole_trajectory() -> None:
    """Seed 1 (about 130 iterations): ``_check_plan``, and T is within T_FACTOR of
    max_i ‖s_i − p_i‖ / v_max."""
    pose0, targets, obstacles, n, D = ch5_sim_problem()
    result = plan(pose0, targets, n, D, pso_params=PSOParams(seed=1), obstacles=obstacles)
    total = _check_plan(result, pose0, targets, obstacles, D)
    lower_bound = np.linalg.norm(targets - pose0[:, :2], axis=-1).max() / V_MAX_M_S
    assert lower_bound - 0.02 / V_MAX_M_S <= total <= T_FACTOR * lower_bound, (total, lower_bound)


def test_ch5_exp_problem_is_the_thesis_set_up() -> None:
    """§5.4: slots S1 [0.65, −0.65], S2 [−0.65, −0.65] in the leader's frame; the assignment keeps F2
    in S2 (its target is its start moved with the leader) and sends F3 to S1."""
    pose0, targets, obstacles, _, D = ch5_exp_problem()
    shift = targets[0] - pose0[0, :2]
    np.testing.assert_allclose(targets[1] - shift, [-0.65, -0.65])
    np.testing.assert_allclose(targets[1] - shift, pose0[1, :2])
    np.testing.assert_allclose(targets[2] - shift, [0.65, -0.65])
    assert len(pose0) == 3 and len(obstacles) == 1 and D == 0.5
    assert np.linalg.norm(targets - pose0[:, :2], axis=-1).max() <= 2.5


def test_ch5_exp_plan_is_feasible_with_the_collision_constraint_active() -> None:
    """F3's straight route crosses the leader's, so the one-arc seed is infeasible; the plan is
    feasible (``_check_plan``) and passes closer than 0.6 m: the distance constraint shaped it."""
    pose0, targets, obstacles, n, D = ch5_exp_problem()
    seed_cost = make_objective(pose0, targets, n, D, obstacles=obstacles)
    lo, hi = design_bounds(len(pose0), n)
    arc = arc_particles(pose0, targets, n, lo, hi)
    assert seed_cost(arc)[0] > n * float(unpack(time_scaled(arc, lo, hi), len(pose0), n)[2][0])
    result = plan(pose0, targets, n, D, pso_params=PSOParams(seed=0), obstacles=obstacles)
    _check_plan(result, pose0, targets, obstacles, D)
    assert result.min_distance_m < 0.6


def test_objective_terminal_position_matches_integrate() -> None:
    """The objective's recurrence reaches ``cptd.integrate``'s end points: with the slots set to
    those end points the cost is n·Δt exactly; 0.5 m off in x it adds ρ_p(0.5 − tol_p) per robot."""
    pose0 = np.array([[0.3, -1.0, 0.4], [-2.0, 1.0, -2.9]])
    n = 3
    lo, hi = design_bounds(2, n)
    x = time_scaled(lo + np.random.default_rng(4).random((1, lo.size)) * (hi - lo), lo, hi)
    x[0, 1:-1:2][:2] = 0.0  # a straight interval (ω = 0)
    x = time_scaled(x, lo, hi)
    v, w, dt = unpack(x[0], 2, n)
    end = integrate(pose0, v, w, np.full(2, dt))[:, -1, :2]
    weights = ReconfigurationWeights()
    far = np.array([[50.0, 50.0]])  # an obstacle that never matters
    at_slot = make_objective(pose0, end, n, 0.5, weights, obstacles=far)(x)
    np.testing.assert_allclose(at_slot, n * dt, rtol=1e-12)
    off = make_objective(pose0, end + [0.5, 0.0], n, 0.5, weights, obstacles=far)(x)
    np.testing.assert_allclose(off, n * dt + 2 * weights.terminal_s_per_m * (0.5 - weights.position_tol_m), atol=1e-9)
