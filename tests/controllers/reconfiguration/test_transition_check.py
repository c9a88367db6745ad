"""The forecast clearance check of a transition: headings from motion, ramping slots, the tightest pair."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.formation.leader_follower import FormationSlot, FormationTrajectory, SlotTransition
from controllers.reconfiguration.transition_check import (
    forecast_times,
    headings,
    margins,
    slot_xy,
    tightest,
    trajectory_xy,
)
from controllers.station.moving_reconfiguration import ramp_speed_m_s
from controllers.tracking.trajectory import Polyline


def test_headings_follow_the_motion_and_hold_at_rest():
    xy = np.array([[0, 0], [1, 0], [1, 1], [1, 1], [1, 1]], dtype=float)
    yaw = headings(xy, 0.3)[:, 2]
    np.testing.assert_allclose(yaw, [0.3, 0.0, math.pi / 2, math.pi / 2, math.pi / 2])
    assert headings(np.zeros((3, 2)), 0.3)[:, 2].tolist() == [0.3, 0.3, 0.3]


def test_a_ramp_moves_the_offset_at_its_speed_through_its_waypoints():
    end = FormationSlot.from_offset((0.0, -1.0))
    ramp = SlotTransition((-1.0, 1.0), 10.0, 0.5, via_m=((-1.0, -1.0),))
    assert ramp.end_s(end) == pytest.approx(10.0 + (2.0 + 1.0) / 0.5)
    offset, rate = ramp.offset(end, 12.0)  # 1 m along the first leg
    assert offset == pytest.approx(complex(-1.0, 0.0)) and rate == pytest.approx(complex(0.0, -0.5))
    offset, rate = ramp.offset(end, 15.0)  # 0.5 m along the second
    assert offset == pytest.approx(complex(-0.5, -1.0)) and rate == pytest.approx(complex(0.5, 0.0))
    offset, rate = ramp.offset(end, 30.0)
    assert offset == pytest.approx(complex(0.0, -1.0)) and rate == 0j
    assert ramp.offset(end, 5.0)[1] == 0j  # before it starts


def test_a_ramping_follower_reference_is_consistent():
    """FormationTrajectory with a ramp: ṗ_fr is the derivative of p_fr and p̈_fr that of ṗ_fr (numerically),
    the leader turning at 0.25 rad/s."""
    f = FormationTrajectory(FormationSlot.from_offset((0.0, -0.75)), (0.0, 0.0))
    f.update(0.0, 1.0, 2.0, 0.3, 0.25 * math.cos(0.3), 0.25 * math.sin(0.3), 0.25)
    f.transition = SlotTransition((-0.53, 0.53), 0.0, 0.2)
    h = 1e-5
    for t in (0.5, 2.0, 4.0):
        p0, v0, a0 = f.eval(t - h)
        p1, v1, a1 = f.eval(t + h)
        p, v, a = f.eval(t)
        np.testing.assert_allclose((p1 - p0) / (2 * h), v, atol=1e-6)
        np.testing.assert_allclose((v1 - v0) / (2 * h), a, atol=1e-5)


def test_the_tightest_pair_of_a_crossing_is_found():
    """Two robots swapping ends of a 2 m line head-on touch when their fronts (0.10 m ahead of q) meet:
    2 − 0.4·t = 0.2 m at t = 4.5 s; side by side, 0.75 m apart, they keep the gap between their wheels."""
    times = forecast_times(0.0, 10.0)
    a = headings(trajectory_xy(Polyline(((0.0, 0.0), (2.0, 0.0)), 0.2, closed=False), times), 0.0)
    b = headings(trajectory_xy(Polyline(((2.0, 0.0), (0.0, 0.0)), 0.2, closed=False), times), math.pi)
    crossing = tightest({"a": a, "b": b}, times, {("a", "b"): 0.05})
    assert not crossing.ok and crossing.clearance_m == 0.0 and crossing.t_s == pytest.approx(4.5)
    c = a + np.array([0.0, 0.75, 0.0])
    abreast = tightest({"a": a, "c": c}, times, {("a", "c"): 0.05})
    assert abreast.ok and abreast.clearance_m == pytest.approx(0.75 - 0.415)


def test_margins_never_ask_more_than_the_start_has():
    times = forecast_times(0.0, 1.0)
    a = np.zeros((len(times), 3))
    b = a + np.array([0.0, 0.45, 0.0])  # 3.5 cm between the wheels
    need = margins({"a": a, "b": b}, [("a", "b")], 0.05)
    assert need[("a", "b")] == pytest.approx(0.45 - 0.415 - 0.01)
    assert tightest({"a": a, "b": b}, times, need).ok
    touching = a + np.array([0.0, 0.415, 0.0])
    assert not tightest({"a": a, "t": touching}, times, margins({"a": a, "t": touching}, [("a", "t")], 0.05)).ok


def test_slot_xy_puts_the_offset_in_the_leaders_frame():
    leader = np.array([[1.0, 1.0, math.pi / 2]])
    xy = slot_xy(leader, FormationSlot.from_offset((-1.0, 0.0)), None, np.array([0.0]))
    np.testing.assert_allclose(xy, [[1.0, 0.0]], atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, math.pi / 2, math.pi, 2.5])
def test_ramp_speed_keeps_the_follower_at_its_limit(angle):
    v = np.array([0.43, 0.0])
    d = np.array([math.cos(angle), math.sin(angle)])
    s = ramp_speed_m_s(v, d, 0.48)
    assert np.linalg.norm(v + s * d) == pytest.approx(0.48)
    assert ramp_speed_m_s(np.array([0.6, 0.0]), np.array([1.0, 0.0]), 0.48) == pytest.approx(0.05)  # no room
