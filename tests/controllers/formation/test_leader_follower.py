"""Leader–follower formation references (thesis §3.3, eqs. 3.32–3.40)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.formation.leader_follower import (
    FormationSlot,
    FormationTrajectory,
    follower_reference,
    relative_position,
)
from controllers.tracking.feedforward import feedforward
from controllers.tracking.trajectory import Circle, Lissajous

LEADER_POS = np.array([2.0, -1.0])
LEADER_YAW = math.radians(100.0)  # the triangle scenarios' initial heading (§3.6.2, §3.7.2)


def _leader_axes(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The leader's forward and left unit vectors in the world frame."""
    return np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])


@pytest.mark.parametrize(
    ("angle_deg", "forward_m", "left_m"),
    [
        (180.0, -1.0, 0.0),  # straight behind
        (135.0, -math.sqrt(0.5), math.sqrt(0.5)),  # behind-left
        (225.0, -math.sqrt(0.5), -math.sqrt(0.5)),  # behind-right
        (270.0, 0.0, -1.0),  # abreast on the right
    ],
)
def test_slot_lands_where_spec_says_for_a_rotated_leader(angle_deg, forward_m, left_m) -> None:
    """p_fr = p_l + l_d(forward·fwd + left·left) in world coordinates for a leader heading 100°."""
    slot = FormationSlot.from_degrees(0.75, angle_deg)
    p, _ = follower_reference(LEADER_POS, np.zeros(2), LEADER_YAW, 0.0, slot)
    fwd, left = _leader_axes(LEADER_YAW)
    np.testing.assert_allclose(p, LEADER_POS + 0.75 * (forward_m * fwd + left_m * left), atol=1e-12)


def test_behind_left_slot_in_world_coordinates() -> None:
    """Leader at the origin heading +y (90°): behind is −y, left is −x, so 135° at 1 m is (−0.707, −0.707)."""
    p, _ = follower_reference(np.zeros(2), np.zeros(2), math.pi / 2, 0.0, FormationSlot.from_degrees(1.0, 135.0))
    np.testing.assert_allclose(p, [-math.sqrt(0.5), -math.sqrt(0.5)], atol=1e-12)


def test_eqs_3_32_3_33_invert_eqs_3_36_3_37() -> None:
    """The follower's position in the leader's frame (eqs. 3.32–3.33) is the slot's (l_dx, l_dy) (3.34–3.35)."""
    slot = FormationSlot.from_degrees(6.5, 140.0)
    p, _ = follower_reference(LEADER_POS, np.zeros(2), LEADER_YAW, 0.0, slot)
    rel = relative_position(LEADER_POS, LEADER_YAW, p)
    np.testing.assert_allclose(rel, slot.offset_m, atol=1e-12)
    assert np.hypot(*rel) == pytest.approx(6.5) and math.degrees(math.atan2(rel[1], rel[0])) == pytest.approx(140.0)


def _leader_on(trajectory, t: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """A unicycle leader exactly on ``trajectory``: position, velocity, yaw φ_r, yaw rate ω_r (3.18–3.20)."""
    p, dp, ddp = trajectory.eval(t)
    _, w, phi = feedforward(dp, ddp)
    return p, dp, phi, w


def test_reference_velocity_is_the_derivative_of_the_reference() -> None:
    """Eqs. 3.38–3.39 against a central difference of eqs. 3.36–3.37 along the ∞ path."""
    path = Lissajous()
    slot = FormationSlot.from_degrees(0.5, 225.0)
    h = 1e-5
    for t in np.linspace(0.0, 30.0, 13):
        _, dp = follower_reference(*_leader_on(path, t), slot)
        ahead, behind = (follower_reference(*_leader_on(path, t + dt), slot)[0] for dt in (h, -h))
        fd = (ahead - behind) / (2 * h)
        np.testing.assert_allclose(dp, fd, atol=1e-8)


def _circle_leader(t: float) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The leader of §3.6.2 on x = cos 0.25t, y = sin 0.25t: (t, x, y, yaw, vx, vy, ω, ax, ay)."""
    p, dp, ddp = Circle(radius_m=1.0, angular_rate_rad_s=0.25).eval(t)
    return (t, p[0], p[1], math.atan2(dp[1], dp[0]), dp[0], dp[1], 0.25, ddp[0], ddp[1])


@pytest.mark.parametrize("send_acceleration", [True, False])
def test_extrapolation_is_exact_on_a_circle(send_acceleration) -> None:
    """Constant v, ω: the reference 0.4 s after the last message equals the one from the true leader state."""
    slot = FormationSlot.from_degrees(0.5, 135.0)
    traj = FormationTrajectory(slot, (0.8, -0.1))
    msg = _circle_leader(3.0)
    traj.update(*(msg if send_acceleration else msg[:7]))
    for t in (3.0, 3.05, 3.4):
        _, x, y, yaw, vx, vy, w, ax, ay = _circle_leader(t)
        p, dp, ddp = traj.eval(t)
        p_true, dp_true = follower_reference(np.array([x, y]), np.array([vx, vy]), yaw, w, slot)
        np.testing.assert_allclose(p, p_true, atol=1e-12)
        np.testing.assert_allclose(dp, dp_true, atol=1e-12)
        # the slot turns rigidly with the leader: p̈_fr = p̈_l − ω² (p_fr − p_l)
        np.testing.assert_allclose(ddp, np.array([ax, ay]) - w**2 * (p_true - [x, y]), atol=1e-12)


def test_extrapolation_with_tangential_acceleration_is_exact_on_a_straight_line() -> None:
    """A leader speeding up along a line (ω = 0, v̇ = 0.2 m/s²) is extrapolated exactly; the slot follows rigidly."""
    slot = FormationSlot.from_degrees(1.0, 180.0)
    traj = FormationTrajectory(slot, (0.0, 0.0))
    yaw = 0.3
    u = np.array([math.cos(yaw), math.sin(yaw)])
    traj.update(1.0, 0.0, 0.0, yaw, *(0.1 * u), 0.0, *(0.2 * u))
    p, dp, ddp = traj.eval(1.5)
    tau = 0.5
    np.testing.assert_allclose(p, (0.1 * tau + 0.1 * tau**2) * u - u, atol=1e-12)
    np.testing.assert_allclose(dp, (0.1 + 0.2 * tau) * u, atol=1e-12)
    np.testing.assert_allclose(ddp, 0.2 * u, atol=1e-12)


def test_reference_holds_the_start_until_the_first_message_and_ignores_old_ones() -> None:
    traj = FormationTrajectory(FormationSlot.from_degrees(0.5, 225.0), (1.35, -0.1))
    p, dp, ddp = traj.eval(0.0)
    np.testing.assert_array_equal(p, [1.35, -0.1])
    assert not dp.any() and not ddp.any()
    with pytest.raises(RuntimeError):
        traj.leader_at(0.0)
    traj.update(*_circle_leader(2.0))
    traj.update(*_circle_leader(1.0))  # late delivery of an older message
    assert traj.last_message is not None and traj.last_message.t_s == 2.0
