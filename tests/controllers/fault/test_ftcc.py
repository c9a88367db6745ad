"""The FTCC supervisor (Algorithm 4.1): diagnosis window, decision, graph and Hungarian re-assignment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.fault.decision import GAMMA_BAR, StateScaledTrajectory, recoordinated
from controllers.fault.ftcc import FTCCParams, FTCCSupervisor, ParkingPath, parking_goal
from controllers.formation.leader_follower import FormationSlot, follower_reference
from controllers.tracking.trajectory import Circle, Translated

NAMES = ["leader", "f1", "f2", "f3", "f4"]
SQ2 = math.sqrt(2.0)
V_SLOTS = {
    "f1": FormationSlot.from_degrees(2 * SQ2, 225),
    "f2": FormationSlot.from_degrees(2 * SQ2, 135),
    "f3": FormationSlot.from_degrees(4 * SQ2, 225),
    "f4": FormationSlot.from_degrees(4 * SQ2, 135),
}
DIAMOND = ((-2.0, -2.0), (-2.0, 2.0), (-4.0, 0.0))  # §4.3.2's S1, S2, S3


def _poses_at_slots(slots: dict[str, FormationSlot], leader=(10.0, 3.0, 0.4)) -> dict[str, tuple[float, float, float]]:
    poses = {"leader": leader}
    for name, slot in slots.items():
        p, _ = follower_reference(leader[:2], (0.0, 0.0), leader[2], 0.0, slot)
        poses[name] = (float(p[0]), float(p[1]), leader[2])
    return poses


def _diagnose(sup: FTCCSupervisor, robot: str, wheel: int, gamma: float, t0: float = 45.0):
    """Detection at t0, then γ̂ = gamma for the whole window; returns the plans at its end."""
    window = sup.params.diagnosis_window_s
    for k in range(int(round(window / 0.05)) + 1):
        g = np.zeros(2)
        g[wheel] = gamma
        sup.observe(robot, t0 + 0.05 * k, g, [wheel] if k == 0 else [])
    return sup.decide(t0 + window, _poses_at_slots(V_SLOTS))


def test_hungarian_reassignment_reproduces_section_4_3_2():
    """F2's right motor at 85 %: the thesis's cost matrix and F1→S1, F3→S3, F4→S2."""
    sup = FTCCSupervisor(NAMES, V_SLOTS, FTCCParams(method="hungarian", new_slots_m=DIAMOND))
    (plan,) = _diagnose(sup, "f2", 1, 0.85)
    assert plan.decision == "reassign" and plan.wheel == "right" and plan.gamma_hat == pytest.approx(0.85)
    assert plan.slot_labels == {"f1": "S1", "f3": "S3", "f4": "S2"}
    expected = np.array([[0, 4, 2 * SQ2], [2 * SQ2, 2 * math.sqrt(10), 4], [2 * math.sqrt(10), 2 * SQ2, 4]])
    assert plan.cost_rows == ("f1", "f3", "f4")
    np.testing.assert_allclose(plan.cost, expected, atol=1e-9)
    assert plan.slots["f3"].distance_m == pytest.approx(4.0) and math.degrees(
        plan.slots["f3"].angle_rad
    ) == pytest.approx(180)
    T = plan.T
    assert T[0, 2] == -1 and T.sum() == -1  # only the leader → F2 edge is broken
    assert sup.out == ["f2"] and set(sup.slots) == {"f1", "f3", "f4"}


def test_graph_reassignment_of_a_faulty_leader_reproduces_section_4_3_1():
    slots = {
        "f1": FormationSlot.from_degrees(5 * SQ2, 225),
        "f2": FormationSlot.from_degrees(5 * SQ2, 135),
        "f3": FormationSlot.from_degrees(5, 180),
    }
    sup = FTCCSupervisor(NAMES[:4], slots, FTCCParams(method="graph"))
    (plan,) = _diagnose(sup, "leader", 0, 0.9)
    assert plan.decision == "reassign" and plan.leader == "f1"
    np.testing.assert_array_equal(plan.G, [[0, 1, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(plan.H, [[0, 0, 0, 0], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(plan.T, [[0, -1, -1, -1], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0]])
    assert plan.slot_labels == {"f2": "f2", "f3": "f1"}  # F3 takes F1's place, F2 keeps its own
    assert plan.slots["f3"] == slots["f1"]


@pytest.mark.parametrize(
    ("gamma", "decision"),
    [(0.35, "recoordinate"), (GAMMA_BAR - 0.01, "recoordinate"), (GAMMA_BAR, "reassign"), (0.05, "none")],
)
def test_decision_from_the_windows_median(gamma, decision):
    sup = FTCCSupervisor(NAMES, V_SLOTS, FTCCParams(new_slots_m=DIAMOND))
    (plan,) = _diagnose(sup, "f2", 1, gamma)
    assert plan.decision == decision
    if decision == "recoordinate":
        assert plan.speed_factor == pytest.approx(1 - gamma)


def test_no_decision_before_the_window_closes_and_one_per_robot():
    sup = FTCCSupervisor(NAMES, V_SLOTS, FTCCParams(new_slots_m=DIAMOND, diagnosis_window_s=0.5))
    sup.observe("f2", 45.0, np.array([0.0, 0.35]), [1])
    assert sup.decide(45.45, _poses_at_slots(V_SLOTS)) == []
    sup.observe("f2", 45.5, np.array([0.0, 0.35]), [])
    assert [p.decision for p in sup.decide(45.5, _poses_at_slots(V_SLOTS))] == ["recoordinate"]
    sup.observe("f2", 50.0, np.array([0.9, 0.35]), [0])  # the other wheel later: not a new team fault
    assert sup.decide(51.0, _poses_at_slots(V_SLOTS)) == []


def test_a_dismissed_alarm_leaves_the_robot_eligible():
    sup = FTCCSupervisor(NAMES, V_SLOTS, FTCCParams(new_slots_m=DIAMOND))
    assert [p.decision for p in _diagnose(sup, "f2", 1, 0.02, t0=1.0)] == ["none"]
    assert [p.decision for p in _diagnose(sup, "f2", 1, 0.85, t0=45.0)] == ["reassign"]


def test_parking_goal_leaves_away_from_the_team_and_forward():
    pose = (0.0, 0.0, 0.0)  # heading east; the team on the right (y < 0)
    goal = parking_goal(pose, np.array([[1.0, -2.0], [-1.0, -2.0]]), 2.0)
    np.testing.assert_allclose(goal, [SQ2, SQ2])
    goal = parking_goal(pose, np.array([[0.0, 3.0]]), 2.0)
    np.testing.assert_allclose(goal, [SQ2, -SQ2])


def test_parking_path_moves_at_its_speed_then_holds():
    path = ParkingPath((0.0, 0.0), (3.0, 4.0), 0.5, t0=10.0)
    assert path.arrival_s == pytest.approx(20.0)
    p, v, _ = path.eval(14.0)
    np.testing.assert_allclose(p, [1.2, 1.6])
    np.testing.assert_allclose(v, [0.3, 0.4])
    p, v, _ = path.eval(25.0)
    np.testing.assert_allclose(p, [3.0, 4.0])
    np.testing.assert_array_equal(v, [0.0, 0.0])


def test_recoordination_variants():
    """Time-scaling keeps the position continuous; eq. 4.38 as printed jumps it by (factor − 1)·p."""
    base = Circle(center_m=(5.0, 0.0), radius_m=1.0, angular_rate_rad_s=0.25)
    ts = recoordinated(base, 20.0, 0.35, "time_scaling")
    ss = recoordinated(base, 20.0, 0.35, "state_scaling")
    assert isinstance(ss, StateScaledTrajectory)
    p0 = base.eval(20.0)[0]
    np.testing.assert_allclose(ts.eval(20.0)[0], p0)
    np.testing.assert_allclose(ss.eval(20.0)[0], 0.65 * p0)
    for traj in (ts, ss):
        assert np.linalg.norm(traj.eval(30.0)[1]) == pytest.approx(0.65 * 0.25)


def test_translated_trajectory_is_a_parallel_copy():
    base = Circle(radius_m=1.0, angular_rate_rad_s=0.25)
    moved = Translated(base, (2.0, -1.0))
    for t in (0.0, 3.3):
        (p, dp, ddp), (q, dq, ddq) = base.eval(t), moved.eval(t)
        np.testing.assert_allclose(q - p, [2.0, -1.0])
        np.testing.assert_allclose(dq, dp)
        np.testing.assert_allclose(ddq, ddp)


def test_the_mirror_image_is_an_option_and_the_chooser_picks():
    """Lab triangle, F1 fails: the line shape puts F2 abreast right (across the leader); with ``mirror``
    the mirrored line (abreast left, F2's own side) is the cheaper option and taken by default, while a
    chooser may take either; a withdrawn window decides nothing."""
    slots = {"f1": FormationSlot.from_degrees(0.75, 225), "f2": FormationSlot.from_degrees(0.75, 135)}
    line = ((0.0, -0.75),)
    poses = _poses_at_slots(slots)

    def decide(mirror: bool, choose=None):
        sup = FTCCSupervisor(["leader", "f1", "f2"], slots, FTCCParams(new_slots_m=line, mirror=mirror))
        for k in range(11):
            sup.observe("f1", 20.0 + 0.05 * k, np.array([0.75, 0.0]), [0] if k == 0 else [])
        return sup.decide(20.5, poses, choose)

    (plain,) = decide(False)
    assert math.degrees(plain.slots["f2"].angle_rad) == pytest.approx(270) and not plain.mirrored
    (default,) = decide(True)
    assert math.degrees(default.slots["f2"].angle_rad) == pytest.approx(90) and default.mirrored
    behind_left = 0.75 * math.sqrt(0.5)  # F2 at (−0.53, 0.53) m → the slot (0, 0.75) m
    assert default.total_cost_m == pytest.approx(math.hypot(behind_left, 0.75 - behind_left))
    seen = []
    (chosen,) = decide(True, lambda options: seen.append(options) or 0)
    assert len(seen[0]) == 2 and not chosen.mirrored
    sup = FTCCSupervisor(["leader", "f1", "f2"], slots, FTCCParams(new_slots_m=line))
    sup.observe("f1", 20.0, np.array([0.75, 0.0]), [0])
    assert sup.withdraw("f1") == 0 and sup.withdraw("f1") is None and sup.decide(21.0, poses) == []
