"""Obstacle avoidance by mechanical impedance (thesis §3.4, eqs. 3.41–3.43, Table 3.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from controllers.formation.avoidance import ImpedanceAvoidance, ImpedanceParams, repulsive_force

INF = math.inf
TS = 0.05


def _settle(avoid: ImpedanceAvoidance, reading: tuple[float, ...], steps: int = 600) -> tuple[float, float]:
    """The correction after 30 s of a constant reading (the slowest mode, −1.05 rad/s, has decayed to 2e-14)."""
    out = (0.0, 0.0)
    for _ in range(steps):
        out = avoid.step(*reading)
    return out


def test_force_is_f_max_at_d_min_and_zero_beyond_d_max() -> None:
    p = ImpedanceParams()
    assert p.gain_c == pytest.approx(1.5)  # eq. 3.42 with Table 3.1
    assert repulsive_force(p.d_min_m, p) == pytest.approx(p.force_max)
    assert repulsive_force(p.d_max_m, p) == 0.0 and repulsive_force(INF, p) == 0.0
    assert repulsive_force(0.1, p) == p.force_max  # saturated below d_min
    d = np.array([0.6, 1.0, 1.4])
    np.testing.assert_allclose(repulsive_force(d, p), 1.5 * (1.5 - d) ** 3)


def test_obstacle_on_the_right_turns_left_and_vice_versa() -> None:
    right = _settle(ImpedanceAvoidance(), (INF, 0.0, 1.0, math.radians(-60)))
    left = _settle(ImpedanceAvoidance(), (1.0, math.radians(60), INF, 0.0))
    assert right[1] > 0.0 and left[1] < 0.0
    assert right[1] == pytest.approx(-left[1]) == pytest.approx(repulsive_force(1.0, ImpedanceParams()) / 1.2)


def test_obstacle_ahead_slows_the_robot_and_a_lateral_one_does_not() -> None:
    """v_c = Z⁻¹(−F_R cos α_R − F_L cos α_L): DC gain 1/K, frontal force fully, lateral not at all."""
    f = repulsive_force(1.0, ImpedanceParams())
    v_ahead, _ = _settle(ImpedanceAvoidance(), (1.0, math.radians(0.5), 1.0, math.radians(-0.5)))
    assert v_ahead == pytest.approx(-2 * f * math.cos(math.radians(0.5)) / 1.2)
    v_side, _ = _settle(ImpedanceAvoidance(), (INF, 0.0, 1.0, -math.pi / 2))
    assert abs(v_side) < 1e-12


def test_a_frontal_tie_turns_left_and_holds_its_side() -> None:
    """d_L = d_R straight ahead: eq. 3.43's F_R − F_L = 0, the frontal part 2·min(F cos α) turns the robot
    to ``tie_turn`` (left), and that side is held while the obstacle stays frontal, even when the
    reading tips slightly toward the other side; a clear imbalance picks the side away from it."""
    f = repulsive_force(1.0, ImpedanceParams())
    frontal = 2 * f * math.cos(math.radians(0.5))
    avoid = ImpedanceAvoidance()
    _, w_tie = _settle(avoid, (1.0, math.radians(0.5), 1.0, math.radians(-0.5)))
    assert w_tie == pytest.approx(frontal / 1.2)
    _, w_held = _settle(avoid, (0.99, math.radians(0.5), 1.0, math.radians(-0.5)))  # left a bit nearer
    assert w_held > 0.0
    right = ImpedanceParams(tie_turn=-1.0)
    assert _settle(ImpedanceAvoidance(right), (1.0, 0.1, 1.0, -0.1))[1] < 0.0
    _, w_left_nearer = _settle(ImpedanceAvoidance(), (0.8, math.radians(10), 1.2, math.radians(-10)))
    assert w_left_nearer < 0.0  # turns right, away from the nearer left side
    corridor = _settle(ImpedanceAvoidance(), (1.0, math.pi / 2, 1.0, -math.pi / 2))
    assert abs(corridor[1]) < 1e-12  # lateral pair: no frontal part, eq. 3.43 unchanged


def test_authority_ramps_from_d_max_to_d_min() -> None:
    """λ = (d_max − d)/(d_max − d_min) of the nearest side, clipped to [0, 1]."""
    avoid = ImpedanceAvoidance()
    for d, expected in ((2.0, 0.0), (1.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.2, 1.0)):
        avoid.step(INF, 0.0, d, -1.0)
        assert avoid.authority == pytest.approx(expected)
    v_side, _ = _settle(ImpedanceAvoidance(), (INF, 0.0, 1.0, -math.pi / 2))
    assert abs(v_side) < 1e-12


def test_no_obstacle_gives_exactly_zero() -> None:
    avoid = ImpedanceAvoidance()
    assert all(avoid.step(INF, 0.0, 2.0, -0.3) == (0.0, 0.0) for _ in range(10))  # from rest: exact
    _settle(avoid, (INF, 0.0, 0.6, -0.3), steps=40)  # an obstacle comes and goes
    outputs = [avoid.step(INF, 0.0, INF, 0.0) for _ in range(400)]  # 20 s
    assert outputs[0] != (0.0, 0.0)
    assert outputs[-1] == (0.0, 0.0)  # decayed state set to exactly zero


def test_discrete_filter_matches_the_continuous_impedance_at_the_samples() -> None:
    """Step and a random held force through 1/(I s² + B s + K), ZOH: equal to lsim at t = k·Ts."""
    p = ImpedanceParams()
    system = ([1.0], [p.inertia_n_s2_rad, p.damping_n_s_rad, p.stiffness_n_m])
    t = np.arange(120) * TS
    avoid = ImpedanceAvoidance(p, TS)
    force = repulsive_force(0.5, p)
    w_steps = [avoid.step(INF, 0.0, 0.5, -math.pi / 2)[1] for _ in t]
    _, y_step = scipy.signal.step(system, T=t)
    np.testing.assert_allclose(w_steps, force * y_step, atol=1e-9)

    rng = np.random.default_rng(0)
    d = rng.uniform(0.4, 1.6, len(t))
    avoid.reset()
    w_random = [avoid.step(INF, 0.0, dk, -1.0)[1] for dk in d]
    _, y_random, _ = scipy.signal.lsim(system, repulsive_force(d, p), t, interp=False)
    np.testing.assert_allclose(w_random, y_random, atol=1e-9)


def _wall_reading(pose: np.ndarray, wall_x: float, angles: np.ndarray) -> tuple[float, float, float, float]:
    """A fan of rays from q against the wall x = wall_x: closest hit on the left and on the right."""
    cos = np.cos(pose[2] + angles)
    hit = np.full_like(angles, INF)
    ahead = cos > 1e-12
    hit[ahead] = (wall_x - pose[0]) / cos[ahead]
    out: list[float] = []
    for side in (angles > 0.0, angles < 0.0):
        i = int(np.argmin(np.where(side, hit, INF)))
        out += [float(hit[i]), float(angles[i])]
    return out[0], out[1], out[2], out[3]


def test_robot_driving_at_a_wall_slows_turns_away_and_keeps_d_min(unicycle) -> None:
    """Ideal unicycle at 0.3 m/s toward the wall x = 3 m, 20° off its normal: v = 0.3 + v_c, ω = ω_c."""
    angles = np.radians(np.arange(-99.5, 100.0, 1.0))  # 200 rays over ±100°
    avoid = ImpedanceAvoidance()
    pose = np.array([0.0, 0.0, math.radians(20.0)])
    closest, speeds, turns = INF, [], []
    for _ in range(400):  # 20 s
        v_c, w_c = avoid.step(*_wall_reading(pose, 3.0, angles))
        v, w = min(max(0.3 + v_c, -0.5), 0.5), min(max(w_c, -2.0), 2.0)
        speeds.append(v)
        turns.append(w)
        for _ in range(5):  # 10 ms sub-steps to find the closest approach
            pose = unicycle(pose, v, w, TS / 5)
            closest = min(closest, 3.0 - pose[0])
    assert closest > ImpedanceParams().d_min_m
    assert min(speeds) < 0.0  # slowed down (even backed off)
    assert min(turns) >= 0.0 and max(turns) > 0.1  # the wall is on the right: turns left only
    assert math.cos(pose[2]) < 0.0  # and ends heading away from the wall
