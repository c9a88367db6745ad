"""The FTCC supervisor on the ground station: applies ``controllers.ftcc`` plans to the robots' chains.

Every control period, after the robots' steps (``twin.loop``, step 3), the supervisor reads each robot's
γ̂ and detections from its ``ControlStep`` (its own FDD: Algorithm 4.1, lines 2–3, with the radio hop to
the leader taken as instantaneous, since all controllers run on the one ground station), and hands the
supervisor the ground station's pose estimates. A plan is then applied, with no access to the simulator:

- **re-assign**: the faulty robot parks (``controllers.ftcc.parking_goal``, then zero duty) and stops
  broadcasting to anyone; a promoted follower tracks the mission's reference translated to its current
  slot (``controllers.trajectory.Translated``); every healthy follower gets its new slot and listens to
  the (new) leader's broadcasts over its own team link from the next period on;
- **re-coordinate**: the leader's reference is re-coordinated (``controllers.decision.recoordinated``,
  time-scaling by default); the followers follow its slower broadcast unchanged.

Events: ``decision`` (with G, H, T for a re-assignment), ``assignment`` (slots, labels, cost matrix) and
``reconfiguration_done`` once every healthy follower is within ``done_tolerance_m`` of its reference.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from controllers.decision import recoordinated
from controllers.formation import FormationSlot
from controllers.ftcc import WHEELS, FTCCParams, FTCCSupervisor, ParkingPath, TeamPlan, parking_goal
from controllers.trajectory import Translated
from twin.loop import ControlStep, RobotChain
from twin.scenario import FormationCfg, Scenario

Event = tuple[str, str, dict[str, Any]]
"""(type, robot, fields) of an ``events.jsonl`` record."""


class TeamSupervisor:
    """Algorithm 4.1 in the loop for the scenario's ``ftcc`` block (module docstring)."""

    def __init__(self, scn: Scenario, robots: list[RobotChain]) -> None:
        cfg = scn.ftcc
        assert cfg is not None
        self.cfg = cfg
        self.robots = robots
        self.index = {r.name: i for i, r in enumerate(robots)}
        slots = {r.name: FormationSlot.from_degrees(r.controller.distance_m, r.controller.angle_deg)
                 for r in scn.robots if isinstance(r.controller, FormationCfg)}
        params = FTCCParams(method=cfg.method, new_slots_m=scn.ftcc_slots(), recoordination=cfg.recoordination,
                            diagnosis_window_s=cfg.diagnosis_window_s)
        self.ftcc = FTCCSupervisor(scn.robot_names, slots, params)
        self._pending_done: float | None = None  # decision time of a re-assignment not yet completed
        self._speed_factor = 1.0  # the re-coordination already applied to the leader's reference

    def after_control(self, t: float, steps: list[ControlStep]) -> list[Event]:
        """Feed this period's γ̂ and detections to the supervisor and apply its plans; return the events."""
        for r, out in zip(self.robots, steps):
            gamma = np.array([out.fields.get("gamma_hat_left", math.nan), out.fields.get("gamma_hat_right", math.nan)])
            if np.isnan(gamma).any():
                continue
            detected = [WHEELS.index(f["wheel"]) for kind, f in out.events if kind == "fault_detected"]
            self.ftcc.observe(r.name, t, gamma, detected)
        poses = {r.name: p for r in self.robots if (p := getattr(r.controller, "pose_estimate", lambda: None)()) is not None}
        events: list[Event] = []
        for plan in self.ftcc.decide(t, poses):
            events += self._apply(plan, t, poses)
        return events + self._check_done(t)

    # ------------------------------------------------------------------------------------ plans
    def _adapter(self, name: str) -> Any:
        return self.robots[self.index[name]].controller

    def _apply(self, plan: TeamPlan, t: float, poses: dict[str, tuple[float, float, float]]) -> list[Event]:
        decision = {"wheel": plan.wheel, "gamma_hat": plan.gamma_hat, "decision": plan.decision,
                    "leader_after": plan.leader}
        if plan.decision == "none":
            return [("decision", plan.faulty, decision)]
        if plan.decision == "recoordinate":
            leader = self._adapter(plan.leader)
            leader.set_trajectory(recoordinated(leader.tracker.trajectory, t, 1.0 - plan.speed_factor / self._speed_factor,
                                                self.cfg.recoordination))
            self._speed_factor = plan.speed_factor
            return [("decision", plan.faulty, {**decision, "speed_factor": plan.speed_factor,
                                               "variant": self.cfg.recoordination})]
        faulty = self.robots[self.index[plan.faulty]]
        others = [p[:2] for n, p in poses.items() if n != plan.faulty and n not in self.ftcc.out]
        pose = poses[plan.faulty]
        goal = parking_goal(pose, np.array(others), self.cfg.park_distance_m)
        path = ParkingPath(pose[:2], (float(goal[0]), float(goal[1])), self.cfg.park_speed_m_s, t)
        new_leader = self._adapter(plan.leader)
        if new_leader.formation is not None:  # a follower takes over the mission (§4.3.1)
            mission = self._adapter(plan.faulty).tracker.trajectory
            offset = new_leader.formation.eval(t)[0] - mission.eval(t)[0]
            new_leader.lead(Translated(mission, (float(offset[0]), float(offset[1]))))
            self.robots[self.index[plan.leader]].leader = None
        faulty.controller.park(path, WHEELS.index(plan.wheel), plan.gamma_hat)
        faulty.leader = None
        for name, slot in plan.slots.items():
            self._adapter(name).set_slot(slot)
            self.robots[self.index[name]].leader = self.index[plan.leader]
        self._pending_done = t
        assignment = {
            "method": self.cfg.method, "leader": plan.leader, "labels": plan.slot_labels,
            "slots": {n: {"distance_m": s.distance_m, "angle_deg": math.degrees(s.angle_rad)} for n, s in plan.slots.items()},
            "park_goal_m": [float(goal[0]), float(goal[1])],
        }
        if plan.cost is not None:
            assignment |= {"cost_m": plan.cost.tolist(), "cost_rows": list(plan.cost_rows)}
        matrices = {"G": plan.G.tolist(), "H": plan.H.tolist(), "T": plan.T.tolist()}  # type: ignore[union-attr]
        return [("decision", plan.faulty, {**decision, **matrices}), ("assignment", plan.faulty, assignment)]

    def _check_done(self, t: float) -> list[Event]:
        """After a re-assignment (from the next period on: the steps before it tracked the old slots)."""
        if self._pending_done is None or t <= self._pending_done:
            return []
        errors = [self._adapter(n).reference_error_m() for n in self.ftcc.slots]
        if any(e is None or e > self.cfg.done_tolerance_m for e in errors):
            return []
        t0, self._pending_done = self._pending_done, None
        return [("reconfiguration_done", self.ftcc.leader, {"duration_s": t - t0,
                                                            "max_error_m": max(errors, default=0.0)})]
