"""The ch5_sim reconfiguration (thesis §5.3, ``reconfiguration.ch5_sim_problem``) solved by ``plan``."""

from __future__ import annotations

import numpy as np

from controllers.cptd import sample_along
from controllers.pso import PSOParams
from controllers.reconfiguration import ReconfigurationWeights, ch5_sim_problem, plan

V_MAX_M_S = 0.5
"""Upper bound on v of ``cptd.design_bounds`` (Table 5.1)."""
FINE_SAMPLES = 200
"""Samples per interval of the independent check: 20× the objective's 10, so a dip between two of
them is at most v_max·Δt/200 ≈ 1.5 cm for Δt ≈ 6 s (``cptd.sample_along``)."""
T_FACTOR = 1.3
"""T may exceed the straight-line lower bound by at most 30 %: the robots start heading +x and must
turn (|ω| ≤ 0.5 rad/s), bend around F2 and each other, and use only n = 2 constant-input arcs."""


def test_ch5_sim_problem_is_the_thesis_set_up() -> None:
    pose0, targets, obstacles, n, D = ch5_sim_problem()
    np.testing.assert_array_equal(pose0[:, :2], [[0, 0], [-2, -2], [-4, -4], [-4, 4]])
    np.testing.assert_array_equal(targets, [[3, 0], [1, -2], [-1, 0], [1, 2]])
    np.testing.assert_array_equal(obstacles, [[-2, 2]])
    assert n == 2 and D == 0.5


def test_ch5_sim_plan_is_feasible_along_the_whole_trajectory() -> None:
    """Seed 1 (about 150 iterations, < 2 s; the default seed 0 needs ~1100 and is what ``twin bench``
    times): every pair and F2 stay ≥ D apart at 200 samples per interval, every robot ends within
    1 cm of its slot, and T is within T_FACTOR of max_i ‖s_i − p_i‖ / v_max."""
    pose0, targets, obstacles, n, D = ch5_sim_problem()
    result = plan(pose0, targets, n, D, pso_params=PSOParams(seed=1), obstacles=obstacles)
    assert result.feasible
    pos = sample_along(pose0, result.v, result.w, np.full(len(pose0), result.dt_s), FINE_SAMPLES)  # (m, K, 2)
    i, j = np.triu_indices(len(pose0), 1)
    pair_gap = np.linalg.norm(pos[i] - pos[j], axis=-1).min()
    obstacle_gap = np.linalg.norm(pos[:, :, None] - obstacles, axis=-1).min()
    assert pair_gap >= D and obstacle_gap >= D, (pair_gap, obstacle_gap)
    miss = np.linalg.norm(pos[:, -1] - targets, axis=-1)
    assert np.all(miss <= ReconfigurationWeights().position_tol_m + 1e-9), miss
    lower_bound = np.linalg.norm(targets - pose0[:, :2], axis=-1).max() / V_MAX_M_S
    total = n * result.dt_s
    assert lower_bound - 0.02 / V_MAX_M_S <= total <= T_FACTOR * lower_bound, (total, lower_bound)


def test_objective_sampler_matches_sample_along() -> None:
    """The objective's recurrence sampler gives ``cptd.sample_along``'s points to 1e-12 m."""
    from controllers.cptd import design_bounds, unpack
    from controllers.reconfiguration import _sampled_xy

    pose0, _, _, n, _ = ch5_sim_problem()
    lo, hi = design_bounds(len(pose0), n)
    x = lo + np.random.default_rng(4).random((50, lo.size)) * (hi - lo)
    x[:5, 1:-1:2] = 0.0  # straight lines (ω = 0)
    v, w, dt = unpack(x, len(pose0), n)
    for s in (1, 4, 10):
        ref = sample_along(pose0, v, w, dt[:, None], s)
        px, py = _sampled_xy(pose0, v, w, dt, s)
        np.testing.assert_allclose(px, ref[..., 0], atol=1e-12)
        np.testing.assert_allclose(py, ref[..., 1], atol=1e-12)
