"""The thesis's idealised ch5_sim and ch5_exp reconfigurations (§5.3, §5.4) solved by ``plan``.

The problems here are the thesis's set-ups as printed (the team at rest exactly on its slots, all heading
+x), test data for the algorithm; ``twin bench`` and ``twin run ch5_sim_pso`` solve the problem the
scenario itself produces (the robots' estimated poses when the plan is made)."""

from __future__ import annotations

import numpy as np

from controllers.fault.assignment import assign_slots
from controllers.reconfiguration.cptd import design_bounds, integrate, sample_along, time_scaled, unpack
from controllers.reconfiguration.plan import (
    ReconfigurationPlan,
    ReconfigurationWeights,
    arc_particles,
    make_objective,
    plan,
)
from controllers.reconfiguration.pso import PSOParams

CH5_SIM_N_INTERVALS = 2
"""n for the ch5_sim problem (the thesis gives none; its Δt ≈ 2.75 s suggests n = 4). Measured with
``plan`` and the default parameters, seeds 0–9, one core (median / max compute, feasible, median T,
worst T): n = 1: infeasible (T ≤ 10 s by Δt ≤ 10 s, the arc needs 11.59 s); n = 2: 0.21 / 0.36 s, 10/10,
11.04 s, 11.13 s; n = 3: 0.34 / 0.46 s, 10/10, 11.02 s, 11.16 s; n = 4: 0.43 / 0.61 s, 10/10, 11.14 s,
11.59 s; n = 6: 0.62 / 0.89 s, 10/10, 11.18 s, 11.59 s. More intervals buy no shorter T from this swarm
and cost time, so n = 2 (17 design variables), which still lets each robot bend its path once."""


def ch5_sim_problem(
    n_intervals: int = CH5_SIM_N_INTERVALS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The thesis's ch5_sim reconfiguration (§5.3): ``(pose0, targets, obstacles, n_intervals, D)``.

    Four robots, all heading +x (φ = 0): the leader at the origin and the healthy followers F1
    (−2, −2), F3 (−4, −4), F4 (−4, 4). After F2's severe fault the followers take the diamond
    slots {(−2, −2), (−4, 0), (−2, 2)} in the leader's frame (``assignment.assign_slots`` on the
    followers' formation positions: F1 → (−2, −2), F3 → (−4, 0), F4 → (−2, 2)) while the leader
    drives 3 m ahead, so the world targets are those slots shifted by (3, 0): leader (3, 0),
    F1 (1, −2), F3 (−1, 0), F4 (1, 2). The faulty F2 stays at (−2, 2) as a fixed obstacle.
    D = 0.5 m (Table 5.1). Straight-line lower bound on T: max_i ‖s_i − p_i‖ / v_max = √29 / 0.5
    ≈ 10.77 s (F4).
    """
    leader_shift = np.array([3.0, 0.0])
    followers = np.array([[-2.0, -2.0], [-4.0, -4.0], [-4.0, 4.0]])  # F1, F3, F4
    diamond = np.array([[-2.0, -2.0], [-4.0, 0.0], [-2.0, 2.0]])  # leader frame (heading +x)
    slots = diamond[assign_slots(followers, diamond)]
    starts = np.vstack([[0.0, 0.0], followers])
    pose0 = np.column_stack([starts, np.zeros(len(starts))])
    targets = np.vstack([leader_shift, slots + leader_shift])
    obstacles = np.array([[-2.0, 2.0]])  # F2, stopped
    return pose0, targets, obstacles, int(n_intervals), 0.5


CH5_EXP_N_INTERVALS = 2
"""n for the ch5_exp problem, as for ch5_sim (``CH5_SIM_N_INTERVALS``): T ≈ 5 s gives Δt ≈ 2.5 s
against the thesis's "almost 2 s" (§5.4)."""


def ch5_exp_problem(
    n_intervals: int = CH5_EXP_N_INTERVALS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The thesis's lab reconfiguration (§5.4): ``(pose0, targets, obstacles, n_intervals, D)``.

    Three real robots (leader, F2, F3) and a virtual F1. The thesis gives only the new slots,
    S1 [0.65, −0.65] and S2 [−0.65, −0.65] in the leader's frame, and the assignment (F2 keeps its
    place, F3 moves to S1, each robot travels at most ≈ 2 m). Assumptions, chosen to reproduce that:
    the leader at the lab origin heading +x (leader frame = lab frame at the start), the four-robot
    formation before the fault F1 [0.65, −0.65] (= S1), F2 [−0.65, −0.65] (= S2), F3 [−0.65, 0.65],
    all heading +x; F1's severe fault drove it out of the formation to (1.5, −1.5), where it stopped
    (a fixed obstacle, as F2 in §5.3). ``assignment.assign_slots`` of F2, F3 to {S1, S2} gives
    F2 → S2 (cost 0), F3 → S1 (1.84 m). During the reconfiguration the leader drives 0.5 m ahead
    (the lab allows little more), so the targets are the slots shifted by (0.5, 0): leader (0.5, 0),
    F2 (−0.15, −0.65), F3 (1.15, −0.65). F3's straight route crosses the leader's, so the collision
    constraint is active. D = 0.5 m (Table 5.1). Lower bound on T: ‖(1.8, −1.3)‖/v_max ≈ 4.44 s.
    """
    leader_shift = np.array([0.5, 0.0])
    followers = np.array([[-0.65, -0.65], [-0.65, 0.65]])  # F2, F3 (leader frame)
    slots = np.array([[0.65, -0.65], [-0.65, -0.65]])  # S1, S2
    starts = np.vstack([[0.0, 0.0], followers])
    pose0 = np.column_stack([starts, np.zeros(len(starts))])
    targets = np.vstack([leader_shift, slots[assign_slots(followers, slots)] + leader_shift])
    obstacles = np.array([[1.5, -1.5]])  # virtual F1, stopped
    return pose0, targets, obstacles, int(n_intervals), 0.5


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


def _check_plan(
    result: ReconfigurationPlan, pose0: np.ndarray, targets: np.ndarray, obstacles: np.ndarray, D: float
) -> float:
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
    """Seed 1 (about 150 iterations): ``_check_plan``, and T is within T_FACTOR of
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
    those end points the cost is n·Δt exactly; 0.5 m off in x it adds ρ_p(0.5 − tol_p) per robot (the
    penalty alone: with the slots solved for, the design would be changed to reach them)."""
    pose0 = np.array([[0.3, -1.0, 0.4], [-2.0, 1.0, -2.9]])
    n = 3
    lo, hi = design_bounds(2, n)
    x = time_scaled(lo + np.random.default_rng(4).random((1, lo.size)) * (hi - lo), lo, hi)
    x[0, 1:-1:2][:2] = 0.0  # a straight interval (ω = 0)
    x = time_scaled(x, lo, hi)
    v, w, dt = unpack(x[0], 2, n)
    end = integrate(pose0, v, w, np.full(2, dt))[:, -1, :2]
    weights = ReconfigurationWeights(solve_terminal_v=False)
    far = np.array([[50.0, 50.0]])  # an obstacle that never matters
    at_slot = make_objective(pose0, end, n, 0.5, weights, obstacles=far)(x)
    np.testing.assert_allclose(at_slot, n * dt, rtol=1e-12)
    off = make_objective(pose0, end + [0.5, 0.0], n, 0.5, weights, obstacles=far)(x)
    np.testing.assert_allclose(off, n * dt + 2 * weights.terminal_s_per_m * (0.5 - weights.position_tol_m), atol=1e-9)


def test_solving_the_slots_shortens_the_ch5_sim_plan() -> None:
    """Seeds 10–12 (no choice was made on them): with each robot's v solved for its slot (``cptd.reaching``,
    the default) every plan is feasible, ends on its slots to a micrometre instead of within tol_p, and
    is at least 0.3 s shorter than the same swarm's plan with the terminal penalty alone (measured 10.98–11.02
    s against 11.45–11.55 s)."""
    pose0, targets, obstacles, n, D = ch5_sim_problem()
    alone = ReconfigurationWeights(solve_terminal_v=False)
    for seed in (10, 11, 12):
        solved = plan(pose0, targets, n, D, pso_params=PSOParams(seed=seed), obstacles=obstacles)
        _check_plan(solved, pose0, targets, obstacles, D)
        np.testing.assert_allclose(solved.poses[:, -1, :2], targets, atol=1e-6)
        penalised = plan(pose0, targets, n, D, alone, PSOParams(seed=seed), obstacles=obstacles)
        assert penalised.feasible and solved.duration_s <= penalised.duration_s - 0.3, (seed, solved.duration_s)
