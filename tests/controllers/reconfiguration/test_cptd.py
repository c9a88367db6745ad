"""CPTD (thesis §5.2.3) and the penalised reconfiguration objective (eqs. 5.45–5.51)."""

from __future__ import annotations

import numpy as np

from controllers.reconfiguration.cptd import (
    PiecewiseArcs,
    design_bounds,
    integrate,
    pack,
    reaching,
    sample_along,
    time_scaled,
    unpack,
)
from controllers.reconfiguration.plan import ReconfigurationWeights, make_objective


def _rk4(pose: np.ndarray, v: float, w: float, dt: float, steps: int) -> np.ndarray:
    """Classical RK4 on eq. 2.4 with constant (v, ω)."""

    def f(q: np.ndarray) -> np.ndarray:
        return np.array([v * np.cos(q[2]), v * np.sin(q[2]), w])

    h = dt / steps
    q = pose.copy()
    for _ in range(steps):
        k1 = f(q)
        k2 = f(q + h / 2 * k1)
        k3 = f(q + h / 2 * k2)
        k4 = f(q + h * k3)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


def test_exact_integration_matches_rk4() -> None:
    """Arc formulas vs RK4 (1000 steps per interval, error O(h⁴) ≈ 1e-12), ω from 0 to 0.5 rad/s."""
    rng = np.random.default_rng(3)
    pose0 = np.array([0.3, -1.2, 2.0])
    v = rng.uniform(0.0, 0.5, 5)
    w = np.array([0.0, 1e-9, -0.5, 0.37, 0.5])
    dt = 2.75
    poses = integrate(pose0, v, w, dt)
    q = pose0.copy()
    for j in range(5):
        q = _rk4(q, v[j], w[j], dt, 1000)
        np.testing.assert_allclose(poses[j + 1], q, atol=1e-10)


def test_integration_is_vectorised_and_samples_contain_interval_ends() -> None:
    """(P, m, n) inputs give the same poses as robot-by-robot calls; ``sample_along`` hits the ends."""
    rng = np.random.default_rng(4)
    pose0 = rng.normal(size=(3, 2, 3))
    v, w = rng.uniform(0, 0.5, (3, 2, 4)), rng.uniform(-0.5, 0.5, (3, 2, 4))
    dt = rng.uniform(0.5, 3.0, (3, 2))
    batch = integrate(pose0, v, w, dt)
    samples = sample_along(pose0, v, w, dt, 5)
    assert batch.shape == (3, 2, 5, 3) and samples.shape == (3, 2, 21, 2)
    for p in range(3):
        for i in range(2):
            np.testing.assert_allclose(batch[p, i], integrate(pose0[p, i], v[p, i], w[p, i], dt[p, i]), atol=1e-14)
    np.testing.assert_allclose(samples[..., ::5, :], batch[..., :2], atol=1e-12)


def test_pack_unpack_round_trip_and_bounds() -> None:
    """Layout of §5.2.4: [v_1 ω_1 … v_n ω_n] per robot, robots in order, Δt last; length m·n·2 + 1."""
    v = np.arange(6.0).reshape(2, 3)
    w = -np.arange(6.0).reshape(2, 3)
    x = pack(v, w, 1.5)
    assert x.shape == (13,)
    np.testing.assert_array_equal(x[:6], [0, 0, 1, -1, 2, -2])
    v2, w2, dt2 = unpack(np.stack([x, x]), 2, 3)
    np.testing.assert_array_equal(v2[1], v)
    np.testing.assert_array_equal(w2[0], w)
    np.testing.assert_array_equal(dt2, [1.5, 1.5])
    lo, hi = design_bounds(2, 3)
    v_lo, w_lo, _ = unpack(lo, 2, 3)
    v_hi, w_hi, _ = unpack(hi, 2, 3)
    assert np.all(v_lo == 0.0) and np.all(v_hi == 0.5) and np.all(w_lo == -0.5) and np.all(w_hi == 0.5)


def test_penalty_zero_exactly_when_constraints_hold() -> None:
    """Two robots 2 m apart drive 1 m straight ahead to their slots: cost = n·Δt exactly.

    At half speed they stop 0.5 m short: evaluated at its time scaling (v = 0.5 m/s, Δt/2, same
    0.5 m short paths) the cost is n·Δt/2 plus the terminal penalty ρ_p(0.5 − tol_p) per robot;
    D above the 2 m gap: ρ_c (D − 2) is added. The penalty alone (slots not solved for, so the short
    design stays short).
    """
    weights = ReconfigurationWeights(solve_terminal_v=False)
    pose0 = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    targets = np.array([[1.0, 0.0], [1.0, 2.0]])
    n, dt = 2, 1.0
    x_ok = pack(np.full((2, n), 0.5), np.zeros((2, n)), dt)
    x_short = pack(np.full((2, n), 0.25), np.zeros((2, n)), dt)  # stops 0.5 m short
    cost = make_objective(pose0, targets, n, 0.5, weights)(np.stack([x_ok, x_short]))
    assert cost[0] == n * dt
    np.testing.assert_allclose(cost[1], n * dt / 2 + 2 * weights.terminal_s_per_m * (0.5 - weights.position_tol_m))
    too_close = make_objective(pose0, targets, n, 2.5, weights)(x_ok[None])
    np.testing.assert_allclose(too_close, n * dt + weights.collision_s_per_m * 0.5)


def test_collision_between_interval_ends_is_penalised() -> None:
    """Two robots swap places head-on in one interval: 2 m apart at both ends, coincident mid-way.

    Checking interval ends only would see no violation; the segment check sees d = 0 < D even with
    a single sub-step per interval.
    """
    pose0 = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, np.pi]])
    targets = np.array([[1.0, 0.0], [-1.0, 0.0]])
    x = pack(np.full((2, 1), 0.5), np.zeros((2, 1)), 4.0)  # 2 m each in 4 s
    ends = integrate(pose0, np.full((2, 1), 0.5), np.zeros((2, 1)), 4.0)
    assert np.min(np.linalg.norm(ends[0, :, :2] - ends[1, :, :2], axis=-1)) == 2.0
    weights = ReconfigurationWeights(samples_per_interval=1)
    cost = make_objective(pose0, targets, 1, 0.5, weights)(x[None])
    np.testing.assert_allclose(cost, 4.0 + weights.collision_s_per_m * 0.5, atol=1e-9)


def test_fixed_obstacle_is_kept_at_distance() -> None:
    """A stopped robot on the straight path is an obstacle: passing through it costs ρ_c·D."""
    pose0 = np.array([[0.0, 0.0, 0.0]])
    x = pack(np.full((1, 1), 0.5), np.zeros((1, 1)), 4.0)
    weights = ReconfigurationWeights()
    cost = make_objective(pose0, np.array([[2.0, 0.0]]), 1, 0.5, weights, obstacles=np.array([[1.0, 0.0]]))(x[None])
    np.testing.assert_allclose(cost, 4.0 + weights.collision_s_per_m * 0.5, atol=1e-9)


def test_time_scaling_keeps_paths_and_puts_an_input_on_its_bound() -> None:
    """``time_scaled``: same interval-end positions and headings, T not larger, the largest
    |σ|/bound equal to 1 (or Δt at its minimum), and a scaled design is its own scaling."""
    m, n = 3, 2
    lo, hi = design_bounds(m, n)
    x = lo + np.random.default_rng(5).random((40, lo.size)) * (hi - lo)
    y = time_scaled(x, lo, hi)
    pose0 = np.random.default_rng(6).normal(size=(m, 3))
    for a, b in ((x, y),):
        va, wa, da = unpack(a, m, n)
        vb, wb, db = unpack(b, m, n)
        ends_a = integrate(pose0, va, wa, np.repeat(da[:, None], m, 1))
        ends_b = integrate(pose0, vb, wb, np.repeat(db[:, None], m, 1))
        np.testing.assert_allclose(ends_a, ends_b, atol=1e-12)
        assert np.all(db <= da)
        ratio = np.maximum(np.abs(b[:, :-1:2]).max(1) / 0.5, np.abs(b[:, 1:-1:2]).max(1) / 0.5)
        assert np.all(np.isclose(ratio, 1.0) | np.isclose(db, lo[-1]))
    np.testing.assert_allclose(time_scaled(y, lo, hi), y, rtol=1e-12)


def test_distance_bound_is_below_the_continuous_minimum_and_tight() -> None:
    """d̲ of the objective (read through the penalty with D = 10 m, so it is active) never exceeds
    the minimum distance of the continuous trajectories (bounded above by 4000 samples per interval)
    and is below it by at most a·δ²/4, a = v_1|ω_1| + v_2|ω_2| (module docstring of
    ``reconfiguration``); for straight motion (ω = 0) it is exact."""
    pose0 = np.array([[0.0, 0.0, 0.3], [2.0, 0.5, 2.5]])
    targets = np.zeros((2, 2))
    n, s, D = 2, 3, 10.0
    weights = ReconfigurationWeights(
        terminal_s_per_m=0.0, collision_s_per_m=1.0, samples_per_interval=s, solve_terminal_v=False
    )
    cost = make_objective(pose0, targets, n, D, weights)
    lo, hi = design_bounds(2, n)
    x = lo + np.random.default_rng(7).random((200, lo.size)) * (hi - lo)
    x[:20, 1:-1:2] = 0.0  # straight lines
    x = time_scaled(x, lo, hi)  # the objective's own scaling, so n·Δt below is its time term
    v, w, dt = unpack(x, 2, n)
    bound = D - (cost(x) - n * dt)
    pos = sample_along(pose0, v, w, np.repeat(dt[:, None], 2, 1), 4000)
    fine = np.linalg.norm(pos[:, 0] - pos[:, 1], axis=-1).min(-1)
    slack = ((v * np.abs(w)).sum(1).max(-1)) * (dt / s) ** 2 / 4.0
    assert np.all(bound <= fine + 1e-12)
    assert np.all(bound >= fine - slack - dt / 8000)  # `fine` overshoots by ≤ v_rel·Δt/8000
    np.testing.assert_allclose(bound[:20], fine[:20], atol=1e-3)


def test_piecewise_arcs_follow_a_fine_integration_of_eq_2_4():
    """The planned path as a reference: positions inside and at the ends of the intervals match RK4 on
    eq. 2.4 with the piecewise-constant inputs; velocity and acceleration match finite differences."""
    pose0, v, w, dt, t0 = np.array([1.0, -2.0, 0.7]), (0.4, 0.2, 0.0), (0.3, -0.5, 0.5), 2.5, 10.0
    path = PiecewiseArcs(tuple(pose0), v, w, dt, t0=t0)
    for t in (10.0, 11.3, 12.5, 14.2, 17.4, 20.0):
        q, left = pose0.copy(), t - t0
        for vk, wk in zip(v, w):
            span = min(max(left, 0.0), dt)
            q, left = (_rk4(q, vk, wk, span, 400) if span > 0 else q), left - dt
        np.testing.assert_allclose(path.eval(t)[0], q[:2], atol=1e-9)
    np.testing.assert_array_equal(path.eval(25.0)[1], [0.0, 0.0])  # at rest after the last interval
    for t in (10.7, 13.1, 16.0):
        h = 1e-5
        np.testing.assert_allclose((path.eval(t + h)[0] - path.eval(t - h)[0]) / (2 * h), path.eval(t)[1], atol=1e-6)
        np.testing.assert_allclose((path.eval(t + h)[1] - path.eval(t - h)[1]) / (2 * h), path.eval(t)[2], atol=1e-5)


def test_reaching_ends_every_robot_on_its_slot() -> None:
    """``reaching``: for the particles' own ω and Δt, the replaced v end each robot on its slot (checked by
    ``integrate``, the exact unicycle). For n = 2 this v is the one the slots were made from; for n = 3 it
    is the nearest to the particle's own among those that reach (least squares on the end point's linear
    map, built here from ``integrate`` with unit speeds), or, where that one would drive backwards, clipped
    to v ≥ 0 (then it misses, which the objective prices)."""
    rng = np.random.default_rng(11)
    pose0 = np.column_stack([rng.normal(size=(3, 2)), rng.uniform(-np.pi, np.pi, 3)])
    unclipped = 0
    for n in (2, 3):
        lo, hi = design_bounds(3, n)
        made = lo + rng.random((50, lo.size)) * (hi - lo)  # the designs that define the slots
        v_made, w, dt = unpack(made, 3, n)
        ends = integrate(pose0, v_made, w, np.repeat(dt[:, None], 3, 1))[..., -1, :2]  # (50, 3, 2)
        x = made.copy()
        x[:, :-1:2] = rng.random((50, 3 * n)) * 0.5  # other speeds, same turns and Δt
        for k in range(len(x)):  # one slot set per design
            v, w_k, dt_k = unpack(reaching(x[k : k + 1], pose0, ends[k], lo, hi)[0], 3, n)
            np.testing.assert_array_equal(w_k, w[k])
            reached = integrate(pose0, v, w_k, np.full(3, dt_k))[:, -1, :2]
            for i in range(3):
                unit = integrate(pose0[i], np.eye(n), np.tile(w_k[i], (n, 1)), np.full(n, dt_k))[:, -1, :2]
                a = unit.T - pose0[i, :2, None]  # column j: where v_j = 1 alone moves the end
                own = unpack(x[k], 3, n)[0][i]
                nearest = own + np.linalg.lstsq(a, ends[k, i] - pose0[i, :2] - a @ own, rcond=None)[0]
                if np.all(nearest >= 0.0):
                    unclipped += 1
                    np.testing.assert_allclose(reached[i], ends[k, i], atol=1e-9)
                    np.testing.assert_allclose(v[i], v_made[k, i] if n == 2 else nearest, atol=1e-6)
                else:
                    assert np.all(v[i] >= 0.0) and np.any(v[i] == 0.0)
    assert unclipped >= 200, unclipped  # of 300 robot-designs


def test_objective_solves_the_slots_and_prices_what_it_cannot_reach() -> None:
    """With the slots solved for (the default) a design costs what the penalty alone charges its reaching
    design. A slot 1 m straight behind a robot that does not turn (ω = 0) needs v < 0: v is clipped to 0,
    the robot stays, its scaling is Δt_min = 0.05 s, and the cost is n·Δt_min + ρ_p(1 m − tol_p)."""
    pose0 = np.array([[0.0, 0.0, 0.0], [0.0, 3.0, 0.0]])
    targets = np.array([[1.5, 0.8], [-1.0, 3.0]])
    n = 2
    lo, hi = design_bounds(2, n)
    x = lo + np.random.default_rng(12).random((30, lo.size)) * (hi - lo)
    solved = make_objective(pose0, targets, n, 0.5)
    alone = make_objective(pose0, targets, n, 0.5, ReconfigurationWeights(solve_terminal_v=False))
    np.testing.assert_allclose(solved(x), alone(reaching(x, pose0, targets, lo, hi)), rtol=1e-12)
    lo1, hi1 = design_bounds(1, n)
    straight = pack(np.full((1, n), 0.3), np.zeros((1, n)), 2.0)[None]
    behind = np.array([[-1.0, 0.0]])
    np.testing.assert_array_equal(unpack(reaching(straight, pose0[:1], behind, lo1, hi1)[0], 1, n)[0], 0.0)
    w8 = ReconfigurationWeights()
    cost = make_objective(pose0[:1], behind, n, 0.5)(straight)
    np.testing.assert_allclose(cost, n * lo1[-1] + w8.terminal_s_per_m * (1.0 - w8.position_tol_m), rtol=1e-12)
