"""The UAV team's side of the UAV–WMR forest-fire mission (thesis §3.5, Fig. 3.6, §3.6.5): who flies where,
when, and what the leader WMR, the mobile ground station, decides from the UAVs' detections.

Phases of each UAV (``UavPhase``):

1. ``carried``: on its carrier's pad, rotors off, until ``takeoff_s`` (Fig. 3.6 step i);
2. ``takeoff``: straight up off the (moving or stopped) pad to the team's altitude plus its own offset
   (``controllers.aerial.uav_carrier.TakeOff``), then ``hold`` there until every UAV is up;
3. ``search`` (step ii): the UAV leader flies ``search_path_m`` at ``search_speed_m_s`` from above its
   carrier; each follower keeps its slot (l_d, φ_d) in the leader's frame by eqs. 3.36–3.39
   (``controllers.formation.leader_follower.follower_reference``; the leader's measured position and
   velocity, the path's heading as the leader's φ_l);
4. ``observe`` (step iii): the first detection raises the alarm, which reaches every UAV and the leader WMR
   after the team link's delay; the UAVs ring the detection at ``observe_radius_m`` while all their
   detections go to the leader WMR (same delay), whose ``SpreadEstimator`` fits the spread model;
5. ``perimeter`` (step iv): after ``observe_s``, the leader WMR plans the perimeter path of the estimated
   model (``PerimeterPath``: the UAVs ``formation_angle`` apart, ``perimeter_standoff_m`` outside the
   predicted front) and sends it (same delay); it re-estimates and re-plans every ``replan_s`` from the
   detections that keep coming, the path's phase continuing;
6. ``return`` after ``track_s`` on the perimeter: each UAV flies to above its carrier, then ``landing``
   (``controllers.aerial.uav_carrier.Landing``) to ``landed``.

The mission reads no simulated state of the fire: only the detections it is given
(``controllers.aerial.fire_detection``) and the UAVs' and pads' positions and velocities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from controllers.aerial.fire_detection import FireDetection
from controllers.aerial.fire_perimeter import PerimeterPath, SpreadEstimator
from controllers.aerial.uav_carrier import FOOT_DROP_M, FlightReference, Landing, LandingPhase, TakeOff
from controllers.formation.leader_follower import FormationSlot, follower_reference

RETURN_CAPTURE_M = 0.3
"""Horizontal distance above the pad [m] at which a returning UAV begins its landing."""


class UavPhase(Enum):
    CARRIED = "carried"
    TAKEOFF = "takeoff"
    HOLD = "hold"
    SEARCH = "search"
    OBSERVE = "observe"
    PERIMETER = "perimeter"
    RETURN = "return"
    LANDING = "landing"
    LANDED = "landed"


AIRBORNE = {UavPhase.HOLD, UavPhase.SEARCH, UavPhase.OBSERVE, UavPhase.PERIMETER, UavPhase.RETURN}


@dataclass(frozen=True)
class MissionPlan:
    """The mission's settings (the scenario's ``aerial`` block, SI units, angles in radians)."""

    takeoff_s: float
    altitude_m: float
    climb_m_s: float
    search_path_m: tuple[tuple[float, float], ...]
    search_speed_m_s: float
    observe_s: float
    observe_radius_m: float
    perimeter_speed_m_s: float
    perimeter_standoff_m: float
    formation_angle_rad: float
    replan_s: float
    track_s: float
    link_delay_s: float = 0.0


@dataclass(frozen=True)
class UavSpec:
    name: str
    carrier: str
    slot: FormationSlot | None
    """In the UAV leader's frame during the search; None: the leader."""
    altitude_offset_m: float = 0.0


@dataclass(frozen=True)
class UavView:
    """What the mission knows of a UAV and its carrier's pad: positions [m] and velocities [m/s], world."""

    position: np.ndarray
    velocity: np.ndarray
    pad: np.ndarray
    pad_velocity: np.ndarray


@dataclass
class _Uav:
    spec: UavSpec
    index: int
    phase: UavPhase = UavPhase.CARRIED
    takeoff: TakeOff | None = None
    landing: Landing | None = None
    hold_m: np.ndarray | None = None


@dataclass
class FireMission:
    """The mission's state machine (module docstring): ``step`` every control period, ``detection`` for
    each fire seen; ``events`` collects what happened (time, type, fields) for the run's log."""

    plan: MissionPlan
    uavs: list[UavSpec]
    estimator: SpreadEstimator = field(default_factory=SpreadEstimator)
    path: PerimeterPath | None = None
    """The perimeter path in force (its ``spread``: the leader WMR's latest estimate)."""
    events: list[tuple[float, str, dict[str, Any]]] = field(default_factory=list)

    def __post_init__(self) -> None:
        leader = next(u for u in self.uavs if u.slot is None)
        ordered = [leader] + [u for u in self.uavs if u is not leader]
        self._team = {u.name: _Uav(u, i) for i, u in enumerate(ordered)}
        self._leader = leader.name
        self._inbox: list[tuple[float, str, Any]] = []
        self._t_search: float | None = None
        self._search: np.ndarray | None = None  # the leader's search path, from its start
        self._alarm: tuple[float, np.ndarray] | None = None  # when the alarm reached the team, where
        self._t_detected: float | None = None
        self._t_plan: float | None = None
        self._t_perimeter: float | None = None
        self._views: dict[str, UavView] = {}
        self._last_heading = 0.0

    # ------------------------------------------------------------------------------------ messages
    def phase(self, uav: str) -> UavPhase:
        return self._team[uav].phase

    def detection(self, t: float, uav: str, det: FireDetection) -> None:
        """A fire seen by ``uav`` at t [s]: the first raises the alarm; every one goes to the leader WMR."""
        if self._t_detected is None:
            self._t_detected = t
            self.events.append((t, "fire_detected", {"uav": uav, "centroid_m": det.centroid_m.tolist()}))
            self._send(t, "alarm", (uav, det.centroid_m.copy()))
        if len(det.boundary_m):
            self._send(t, "detection", (t, det.boundary_m.copy()))

    def _send(self, t: float, kind: str, payload: Any) -> None:
        self._inbox.append((t + self.plan.link_delay_s, kind, payload))

    def _deliver(self, t: float) -> None:
        due = [m for m in self._inbox if m[0] <= t + 1e-9]
        self._inbox = [m for m in self._inbox if m[0] > t + 1e-9]
        for t_arrive, kind, payload in due:
            if kind == "alarm" and self._alarm is None:
                self._alarm = (t_arrive, payload[1])
                self.events.append((t_arrive, "fire_alarm", {"from": payload[0]}))
                for u in self._team.values():
                    if u.phase in (UavPhase.SEARCH, UavPhase.HOLD):
                        u.phase = UavPhase.OBSERVE
            elif kind == "detection":
                self.estimator.add(*payload)
            elif kind == "plan":
                self.path = payload
                if self._t_perimeter is None:
                    self._t_perimeter = t_arrive
                for u in self._team.values():
                    if u.phase is UavPhase.OBSERVE:
                        u.phase = UavPhase.PERIMETER

    # ------------------------------------------------------------------------------------ the leader WMR
    def _plan(self, t: float) -> None:
        """The leader WMR's estimate and perimeter path (step iii), first after ``observe_s``, then every
        ``replan_s`` while the team follows the perimeter."""
        if self._alarm is None or t < self._alarm[0] + self.plan.observe_s:
            return
        if self._t_plan is not None and t < self._t_plan + self.plan.replan_s:
            return
        if any(u.phase in (UavPhase.RETURN, UavPhase.LANDING, UavPhase.LANDED) for u in self._team.values()):
            return
        estimate = self.estimator.spread()
        if estimate is None:
            return
        phase0 = 0.0
        if self.path is not None:  # continue where the team is along the path
            phase0 = self.path.phase0_rad + self.path.rate_rad_s * (t - self.path.t0_s)
        else:  # start where the UAV leader is, seen from the fire's centre
            centre, _, _ = estimate.ellipse(t)
            here = self._views[self._leader].position[:2] - centre
            u = np.array([math.cos(estimate.wind_dir_rad), math.sin(estimate.wind_dir_rad)])
            phase0 = math.atan2(here @ np.array([-u[1], u[0]]), here @ u)
        n = round(2 * math.pi / self.plan.formation_angle_rad)
        path = PerimeterPath(
            estimate, t, n, phase0, self.plan.perimeter_speed_m_s, self.plan.perimeter_standoff_m, self.plan.altitude_m
        )
        self._t_plan = t
        _, a, b = estimate.ellipse(t)
        self.events.append(
            (
                t,
                "fire_estimate",
                {
                    "ignition_m": list(estimate.ignition_m),
                    "t_ignition_s": estimate.t_ignition_s,
                    "head_rate_m_s": estimate.head_rate_m_s,
                    "wind_m_s": estimate.wind_m_s,
                    "wind_dir_deg": math.degrees(estimate.wind_dir_rad),
                    "burnt_area_m2": math.pi * a * b,
                    "fits": len(self.estimator.fits),
                },
            )
        )
        self._send(t, "plan", path)

    # ------------------------------------------------------------------------------------ every period
    def step(self, t: float, views: dict[str, UavView]) -> dict[str, FlightReference]:
        """Each UAV's reference for the period starting at t [s]."""
        self._views = views
        self._deliver(t)
        self._plan(t)
        self._team_transitions(t)
        return {name: self._reference(t, u, views[name]) for name, u in self._team.items()}

    def _team_transitions(self, t: float) -> None:
        team = self._team.values()
        if self._t_search is None and all(u.phase is UavPhase.HOLD for u in team):
            self._t_search = t
            lead = self._views[self._leader].position
            self._search = np.vstack([lead[:2], np.array(self.plan.search_path_m, dtype=float)])
            self.events.append((t, "search_start", {}))
            for u in team:
                u.phase = UavPhase.SEARCH
        if self._t_perimeter is not None and t >= self._t_perimeter + self.plan.track_s:
            for u in team:
                if u.phase in (UavPhase.PERIMETER, UavPhase.OBSERVE):
                    u.phase = UavPhase.RETURN
                    self.events.append((t, "uav_return", {"uav": u.spec.name}))

    def _altitude(self, u: _Uav) -> float:
        return self.plan.altitude_m + u.spec.altitude_offset_m

    def _reference(self, t: float, u: _Uav, view: UavView) -> FlightReference:
        if u.phase is UavPhase.CARRIED:
            if t < self.plan.takeoff_s:
                return FlightReference(view.pad + [0.0, 0.0, FOOT_DROP_M], view.pad_velocity, rotors_on=False)
            height = self._altitude(u) - view.pad[2] - FOOT_DROP_M
            u.takeoff, u.phase = TakeOff(t, height, self.plan.climb_m_s), UavPhase.TAKEOFF
            self.events.append((t, "uav_takeoff", {"uav": u.spec.name, "carrier": u.spec.carrier}))
        if u.phase is UavPhase.TAKEOFF:
            assert u.takeoff is not None
            if not u.takeoff.done(t):
                return u.takeoff.reference(t, view.pad, view.pad_velocity)
            u.phase, u.hold_m = UavPhase.HOLD, view.position.copy()
            self.events.append((t, "uav_airborne", {"uav": u.spec.name}))
        if u.phase is UavPhase.HOLD:
            assert u.hold_m is not None
            return FlightReference(u.hold_m, np.zeros(3))
        if u.phase is UavPhase.SEARCH:
            return self._search_reference(t, u)
        if u.phase is UavPhase.OBSERVE:
            assert self._alarm is not None
            angle = 2 * math.pi * u.index / len(self._team)
            ring = self._alarm[1] + self.plan.observe_radius_m * np.array([math.cos(angle), math.sin(angle)])
            return FlightReference(np.array([*ring, self._altitude(u)]), np.zeros(3))
        if u.phase is UavPhase.PERIMETER:
            assert self.path is not None
            p, v = self.path.references(t)[u.index % self.path.n]
            p[2] = self._altitude(u)
            return FlightReference(p, v)
        if u.phase is UavPhase.RETURN:
            above = view.pad + [0.0, 0.0, self._altitude(u) - view.pad[2]]
            if np.hypot(*(view.position - above)[:2]) < RETURN_CAPTURE_M:
                u.phase, u.landing = UavPhase.LANDING, Landing()
            else:
                return FlightReference(above, view.pad_velocity)
        if u.phase is UavPhase.LANDING:
            assert u.landing is not None
            ref = u.landing.reference(t, view.position, view.velocity, view.pad, view.pad_velocity)
            if u.landing.phase is LandingPhase.LANDED:
                u.phase = UavPhase.LANDED
                self.events.append((t, "uav_landed", {"uav": u.spec.name, "carrier": u.spec.carrier}))
            return ref
        return FlightReference(view.pad + [0.0, 0.0, FOOT_DROP_M], view.pad_velocity, rotors_on=False)

    def search_heading(self, t: float) -> float | None:
        """The search path's heading [rad] at t (the UAV leader's φ_l for its followers' slots, and every
        UAV's yaw while searching: the cameras' footprints then line up with the path); None outside it."""
        if self._t_search is None or self._alarm is not None:
            return None
        _, velocity = self._search_point(t)
        return math.atan2(velocity[1], velocity[0]) if np.hypot(*velocity) > 0 else self._last_heading

    def _search_point(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        assert self._search is not None and self._t_search is not None
        legs = np.diff(self._search, axis=0)
        lengths = np.hypot(legs[:, 0], legs[:, 1])
        s = self.plan.search_speed_m_s * (t - self._t_search)
        for start, leg, length in zip(self._search[:-1], legs, lengths):
            if length > 0 and s < length:
                direction = leg / length
                self._last_heading = math.atan2(direction[1], direction[0])
                return start + s * direction, self.plan.search_speed_m_s * direction
            s -= length
        return self._search[-1].copy(), np.zeros(2)

    def _search_reference(self, t: float, u: _Uav) -> FlightReference:
        point, velocity = self._search_point(t)
        if u.spec.slot is None:
            return FlightReference(np.array([*point, self._altitude(u)]), np.array([*velocity, 0.0]))
        lead = self._views[self._leader]
        heading = self.search_heading(t)
        assert heading is not None
        p, v = follower_reference(lead.position[:2], lead.velocity[:2], heading, 0.0, u.spec.slot)
        return FlightReference(np.array([*p, self._altitude(u)]), np.array([*v, 0.0]))
