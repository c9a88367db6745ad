"""The team executive: from the stations' steps to orders and a broadcast topology (Algorithm 4.1), with no
station or simulator in reach: synthetic ``ControlStep`` reports in, a ``Rewiring`` out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.fault.ftcc import FTCCParams, ParkingPath
from controllers.formation.leader_follower import FormationSlot, follower_reference
from controllers.station.contract import (
    Accommodate,
    ControlFields,
    ControlStep,
    KeepSlot,
    Lead,
    Park,
    RearmDiagnosis,
    Track,
)
from controllers.station.team import TeamExecutive
from controllers.station.team_settings import ExecutiveParams, Rewiring
from controllers.tracking.trajectory import Circle

SQ2 = math.sqrt(2.0)
NAMES = ["leader", "f1", "f2", "f3", "f4"]
SLOTS = {
    "f1": FormationSlot.from_degrees(2 * SQ2, 225),
    "f2": FormationSlot.from_degrees(2 * SQ2, 135),
    "f3": FormationSlot.from_degrees(4 * SQ2, 225),
    "f4": FormationSlot.from_degrees(4 * SQ2, 135),
}
DIAMOND = ((-2.0, -2.0), (-2.0, 2.0), (-4.0, 0.0))  # §4.3.2's S1, S2, S3
MISSION = Circle(center_m=(0.0, 0.0), radius_m=10.0, angular_rate_rad_s=0.05)
TS = 0.05


def _team_at_slots(t: float) -> dict[str, tuple[float, float, float]]:
    """Every robot exactly on its reference: the leader on the mission, the followers on their slots."""
    p, dp, _ = MISSION.eval(t)
    yaw = math.atan2(dp[1], dp[0])
    poses = {"leader": (float(p[0]), float(p[1]), yaw)}
    for name, slot in SLOTS.items():
        q, _ = follower_reference(p, (0.0, 0.0), yaw, 0.0, slot)
        poses[name] = (float(q[0]), float(q[1]), yaw)
    return poses


def _steps(t: float, gamma: dict[str, float], detect: str | None) -> dict[str, ControlStep]:
    """Every station's report at t: on its reference, γ̂ of its right motor, a detection on ``detect``."""
    out = {}
    for name, (x, y, yaw) in _team_at_slots(t).items():
        g = gamma.get(name, 0.0)
        fields = ControlFields(x_ref=x, y_ref=y, x_est=x, y_est=y, gamma_hat_left=0.0, gamma_hat_right=g)
        events = [("fault_detected", {"wheel": "right", "gamma_hat": g})] if name == detect else []
        out[name] = ControlStep(np.zeros(2), fields, events, estimate=(x, y, yaw))
    return out


def _run(executive: TeamExecutive, faulty: str, gamma: float, t0: float = 45.0) -> tuple[float, Rewiring]:
    """Periods from t0 (detection) until the executive decides; returns (t, its rewiring)."""
    for k in range(40):
        t = round(t0 + k * TS, 9)
        out = executive.after_control(t, _steps(t, {faulty: gamma}, faulty if k == 0 else None))
        if out.events:
            return t, out
    raise AssertionError("no decision")


def _executive() -> TeamExecutive:
    ftcc = FTCCParams(method="hungarian", new_slots_m=DIAMOND)
    return TeamExecutive(NAMES, SLOTS, MISSION, ExecutiveParams(ftcc=ftcc))


def test_severe_follower_fault_parks_it_and_reassigns_the_others() -> None:
    """§4.3.2: F2's right motor at 0.85 → F2 parks (zero duty 2 s after its exit path ends) and listens to
    nobody, F1 → S1, F3 → S3, F4 → S2 (the thesis's assignment) each told its new slot; nothing else moves."""
    t, out = _run(_executive(), "f2", 0.85)
    assert t == pytest.approx(45.5)  # the 0.5 s diagnosis window
    assert [e[0] for e in out.events] == ["decision", "assignment"]
    assert out.events[1][2]["labels"] == {"f1": "S1", "f3": "S3", "f4": "S2"}
    orders = dict(out.commands)
    park = orders["f2"]
    assert isinstance(park, Park) and park.wheel == 1 and park.gamma_hat == pytest.approx(0.85)
    assert isinstance(park.path, ParkingPath) and park.parked_from_s == pytest.approx(park.path.arrival_s + 2.0)
    for name, s in (("f1", 0), ("f3", 2), ("f4", 1)):
        order = orders[name]
        assert isinstance(order, KeepSlot)
        np.testing.assert_allclose(order.slot.offset_m, DIAMOND[s], atol=1e-12)
    assert out.follows == {"f2": None, "f1": "leader", "f3": "leader", "f4": "leader"}
    assert "leader" not in orders


def test_a_promoted_follower_leads_the_mission_translated_to_its_slot() -> None:
    """The leader fails: F1 takes over the mission shifted by its slot's offset, so its reference does not
    jump (it equals the one it reported), and everybody listens to F1 from the next period on."""
    t, out = _run(_executive(), "leader", 0.9)
    orders = dict(out.commands)
    lead = orders["f1"]
    assert isinstance(lead, Lead) and out.follows["f1"] is None and out.follows["leader"] is None
    np.testing.assert_allclose(lead.trajectory.eval(t)[0], _team_at_slots(t)["f1"][:2], atol=1e-12)
    assert {n: out.follows[n] for n in ("f2", "f3", "f4")} == {"f2": "f1", "f3": "f1", "f4": "f1"}


def test_a_moderate_fault_slows_the_mission_to_one_minus_gamma() -> None:
    """§4.2.3: γ̂ = 0.35 → the leader's reference continues from where it is at 65 % of its speed; the
    faulty robot drives its weak motor 1/(1 − γ̂) harder."""
    t, out = _run(_executive(), "f3", 0.35)
    (faulty, accommodate), (robot, track) = out.commands
    assert faulty == "f3" and accommodate == Accommodate(1, pytest.approx(0.35))
    assert robot == "leader" and isinstance(track, Track) and out.follows == {}
    np.testing.assert_allclose(track.trajectory.eval(t)[0], MISSION.eval(t)[0], atol=1e-12)
    speed = np.linalg.norm(track.trajectory.eval(t + 10.0)[1]) / np.linalg.norm(MISSION.eval(t)[1])
    assert speed == pytest.approx(0.65, abs=1e-9)


def test_reassignment_is_done_once_every_follower_is_within_tolerance() -> None:
    """``reconfiguration_done`` waits for the slot ramps' end and every healthy follower's own report: on
    its reference before the ramps end, or 0.2 m off after, keeps it open; on it after closes it, with
    the time since the decision."""
    executive = _executive()
    t, out = _run(executive, "f2", 0.85)
    (assignment,) = [e for e in out.events if e[0] == "assignment"]
    t_end = math.ceil(assignment[2]["transition"]["end_s"] / TS) * TS
    assert t_end > t + TS
    assert executive.after_control(t + TS, _steps(t + TS, {}, None)).events == []
    off = _steps(t_end, {}, None)
    f = off["f3"].fields
    off["f3"] = ControlStep(np.zeros(2), f._replace(x_est=f.x_ref + 0.2), estimate=off["f3"].estimate)
    assert executive.after_control(t_end, off).events == []
    done = executive.after_control(t_end + TS, _steps(t_end + TS, {}, None)).events
    assert [e[0] for e in done] == ["reconfiguration_done"] and done[0][2]["duration_s"] == pytest.approx(
        t_end + TS - t
    )


class _Near:
    """A contact watch that saw ``robot`` near another at ``t_s``."""

    def __init__(self, robot: str, t_s: float) -> None:
        self.last_near_s = {robot: t_s}

    def near_since(self, name: str, t: float) -> bool:
        return t - self.last_near_s.get(name, -math.inf) <= 1.0  # ContactWatchParams.hold_s


@pytest.mark.parametrize("near_at", [45.0, 45.3])
def test_no_decision_on_an_alarm_raised_near_contact(near_at: float) -> None:
    """F2 raises an alarm at 45 s; the contact watch saw it touching at the alarm (45 s) or during the
    diagnosis window (45.3 s): the alarm is dismissed as raised in contact, F2's detector re-armed, and no
    decision follows; the same alarm 2 s after the contact is decided as usual."""
    watch = _Near("f2", near_at)
    executive = TeamExecutive(
        NAMES,
        SLOTS,
        MISSION,
        ExecutiveParams(ftcc=FTCCParams(new_slots_m=DIAMOND)),
        contact=watch,  # type: ignore[arg-type]
    )
    events, commands = [], []
    for k in range(20):
        t = round(45.0 + k * TS, 9)
        if t < near_at:  # the watch has not seen it yet
            watch.last_near_s = {}
        else:
            watch.last_near_s = {"f2": near_at}
        out = executive.after_control(t, _steps(t, {"f2": 0.85}, "f2" if k == 0 else None))
        events += out.events
        commands += out.commands
    assert [e[0] for e in events] == ["alarm_in_contact"] and events[0][1] == "f2"
    assert ("f2", RearmDiagnosis(1)) in commands
    t, out = _run(executive, "f2", 0.85, t0=48.0)
    assert [e[0] for e in out.events] == ["decision", "assignment"]
