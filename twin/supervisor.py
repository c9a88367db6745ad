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

With ``reconfiguration: pso`` (chapter 5) the healthy followers do not drive to their new slots under the
formation controller: the leader's reference comes to rest (``Paused``), the team settles, CPTD + PSO
(``controllers.reconfiguration.plan``, Table 5.1) plans minimum-time piecewise-constant (v, ω) from the
followers' estimated poses to the slots' world positions around the stopped leader, with the leader and
the parked robot as fixed obstacles, and every follower tracks its planned path (``PiecewiseArcs``:
the optimal inputs are the tracker's feedforward, through its low level and the drive chain); at the
plan's end the followers take their slots and the leader resumes.

Events: ``decision`` (with G, H, T for a re-assignment), ``assignment`` (slots, labels, cost matrix),
``reconfiguration`` (the PSO plan) and ``reconfiguration_done`` once every healthy follower is within
``done_tolerance_m`` of its reference (or, with PSO, at the plan's end, with each follower's error).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.cptd import PiecewiseArcs
from controllers.decision import recoordinated
from controllers.formation import FormationSlot, follower_reference
from controllers.ftcc import (
    WHEELS,
    FTCCParams,
    FTCCSupervisor,
    ParkingPath,
    TeamPlan,
    parking_goal,
)
from controllers.pso import PSOParams
from controllers.reconfiguration import plan as reconfiguration_plan
from controllers.trajectory import Paused, Translated
from twin.loop import ControlStep, RobotChain
from twin.scenario import FormationCfg, Scenario

PAUSE_RAMP_S = 2.0
"""The leader's reference comes to rest over this time [s] before a CPTD + PSO reconfiguration
(assumption: 0.22 m/s² from 0.43 m/s, well within the LMPC's 1.5 m/s²)."""

Event = tuple[str, str, dict[str, Any]]
"""(type, robot, fields) of an ``events.jsonl`` record."""


@dataclass
class _PSOStage:
    plan: TeamPlan
    t_plan: float
    paths: dict[str, PiecewiseArcs] | None = None
    t_end: float = math.inf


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
        names = scn.robot_names
        self.virtual = cfg.virtual_fault
        self._virtual_reported = False
        if self.virtual is not None:  # on paper only: a slot in the formation, no chain (§5.4)
            slots[self.virtual.robot] = FormationSlot.from_offset(self.virtual.slot_m)
            names = [names[0], *sorted([*names[1:], self.virtual.robot])]
        self.ftcc = FTCCSupervisor(names, slots, params)
        self._pending_done: float | None = None  # decision time of a re-assignment not yet completed
        self._pso: _PSOStage | None = None  # a chapter-5 reconfiguration under way
        self.seed = scn.seed
        self.wall_metrics: dict[str, float] = {}
        """Wall-clock figures (``pso_compute_s``): kept out of the logs, which stay deterministic."""
        self._speed_factor = 1.0  # the re-coordination already applied to the leader's reference

    def after_control(self, t: float, steps: list[ControlStep]) -> list[Event]:
        """Feed this period's γ̂ and detections to the supervisor and apply its plans; return the events."""
        events = self._report_virtual(t)
        for r, out in zip(self.robots, steps):
            detected = [WHEELS.index(f["wheel"]) for kind, f in out.events if kind == "fault_detected"]
            if detected or self.ftcc.diagnosing(r.name):
                gamma = np.array([out.fields["gamma_hat_left"], out.fields["gamma_hat_right"]])
                self.ftcc.observe(r.name, t, gamma, detected)
        if not self.ftcc.deciding and self._pso is None and self._pending_done is None:
            return events  # the usual period: nothing to decide, execute or check
        poses = {r.name: p for r in self.robots if (p := r.controller.pose_estimate()) is not None}
        if self._virtual_reported:
            poses[self.virtual.robot] = (*self.virtual.parked_at_m, 0.0)  # type: ignore[union-attr]
        for plan in self.ftcc.decide(t, poses):
            events += self._apply(plan, t, poses)
        if self._pso is not None:
            events += self._pso_step(t, poses)
        return events + self._check_done(t)

    def _report_virtual(self, t: float) -> list[Event]:
        """The virtual robot's diagnosis (``VirtualFaultCfg``): detected at t_s, its constant γ fed to
        the diagnosis window like a real robot's γ̂; a ``fault_injected`` event (``virtual: true``)."""
        v = self.virtual
        if v is None or t < v.t_s - 1e-9:
            return []
        first = not self._virtual_reported
        if not first and not self.ftcc.diagnosing(v.robot):
            return []  # decided: nothing more to report
        wheel = WHEELS.index(v.wheel)
        gamma = np.zeros(2)
        gamma[wheel] = v.gamma
        self.ftcc.observe(v.robot, t, gamma, [wheel] if first else [])
        if not first:
            return []
        self._virtual_reported = True
        return [("fault_injected", v.robot, {"wheel": v.wheel, "kind": "loss_of_effectiveness", "gamma": v.gamma,
                                             "virtual": True, "parked_at_m": list(v.parked_at_m)})]

    # ---------------------------------------------------------------- chapter 5: CPTD + PSO paths
    def _pso_step(self, t: float, poses: dict[str, tuple[float, float, float]]) -> list[Event]:
        """At ``t_plan``: plan minimum-time paths to the new slots (the team at rest; the leader and the
        parked robot are fixed obstacles) and let every healthy follower track its path; at its end the
        followers take their new slots and the leader resumes its mission."""
        stage = self._pso
        assert stage is not None
        plan = stage.plan
        if stage.paths is None and t >= stage.t_plan - 1e-9:
            followers = list(plan.slots)
            lx, ly, lyaw = poses[plan.leader]
            pose0 = np.array([poses[f] for f in followers])
            targets = np.array([follower_reference((lx, ly), (0.0, 0.0), lyaw, 0.0, plan.slots[f])[0] for f in followers])
            fixed = np.array([(lx, ly)] + [poses[n][:2] for n in self.ftcc.out])
            start = time.perf_counter()
            rec = reconfiguration_plan(pose0, targets, self.cfg.pso_intervals, self.cfg.pso_safety_distance_m,
                                       pso_params=PSOParams(seed=self.seed), obstacles=fixed)
            self.wall_metrics["pso_compute_s"] = time.perf_counter() - start
            stage.paths = {f: PiecewiseArcs(tuple(pose0[i]), tuple(rec.v[i]), tuple(rec.w[i]), rec.dt_s, t)
                           for i, f in enumerate(followers)}
            stage.t_end = t + rec.duration_s
            for f, path in stage.paths.items():
                self._adapter(f).follow_plan(path)
            return [("reconfiguration", plan.leader, {
                "method": "cptd_pso", "followers": followers, "start_poses": pose0.tolist(),
                "targets_m": targets.tolist(), "obstacles_m": fixed.tolist(),
                "obstacle_robots": [plan.leader, *self.ftcc.out], "pso_iterations": rec.pso.iterations,
                "pso_dt_s": rec.dt_s,
                "pso_T_s": rec.duration_s, "pso_feasible": rec.feasible, "pso_cost_s": rec.pso.cost,
                "pso_min_distance_m": rec.min_distance_m, "pso_history_s": rec.pso.history.tolist(),
                "v_m_s": rec.v.tolist(), "w_rad_s": rec.w.tolist(),
            })]
        if stage.paths is not None and t >= stage.t_end - 1e-9:
            errors = {f: float(np.hypot(*(np.array(poses[f][:2]) - path.eval(t)[0]))) for f, path in stage.paths.items()}
            for f, slot in plan.slots.items():
                self._adapter(f).rejoin(slot)
            leader = self._adapter(plan.leader)
            paused = leader.tracker.trajectory
            leader.set_trajectory(Paused(paused.base, paused.t_stop, paused.ramp_s, t_resume=t))
            self._pso = None
            return [("reconfiguration_done", plan.leader, {"duration_s": t - plan.t, "executed_error_m": errors,
                                                          "max_error_m": max(errors.values())})]
        return []

    # ------------------------------------------------------------------------------------ plans
    def _adapter(self, name: str) -> Any:
        return self.robots[self.index[name]].controller

    def _apply(self, plan: TeamPlan, t: float, poses: dict[str, tuple[float, float, float]]) -> list[Event]:
        decision = {"wheel": plan.wheel, "gamma_hat": plan.gamma_hat, "decision": plan.decision,
                    "leader_after": plan.leader}
        if plan.decision == "none":  # dismissed: the robot's detector may fire on that motor again
            if plan.faulty in self.index:
                self._adapter(plan.faulty).rearm_fdd(WHEELS.index(plan.wheel))
            return [("decision", plan.faulty, decision)]
        if plan.decision == "recoordinate":
            leader = self._adapter(plan.leader)
            leader.set_trajectory(recoordinated(leader.tracker.trajectory, t, 1.0 - plan.speed_factor / self._speed_factor,
                                                self.cfg.recoordination))
            self._speed_factor = plan.speed_factor
            return [("decision", plan.faulty, {**decision, "speed_factor": plan.speed_factor,
                                               "variant": self.cfg.recoordination})]
        new_leader = self._adapter(plan.leader)
        if new_leader.formation is not None:  # a follower takes over the mission (§4.3.1)
            mission = self._adapter(plan.faulty).tracker.trajectory
            offset = new_leader.formation.eval(t)[0] - mission.eval(t)[0]
            new_leader.lead(Translated(mission, (float(offset[0]), float(offset[1]))))
            self.robots[self.index[plan.leader]].leader = None
        goal = self._park(plan, t, poses)
        for name in plan.slots:
            self.robots[self.index[name]].leader = self.index[plan.leader]
        if self.cfg.reconfiguration == "pso":  # stop the team, plan once it is at rest (``_pso_step``)
            new_leader.set_trajectory(Paused(new_leader.tracker.trajectory, t, PAUSE_RAMP_S))
            self._pso = _PSOStage(plan, t + PAUSE_RAMP_S + self.cfg.pso_settle_s)
        else:
            for name, slot in plan.slots.items():
                self._adapter(name).set_slot(slot)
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

    def _park(self, plan: TeamPlan, t: float, poses: dict[str, tuple[float, float, float]]) -> np.ndarray:
        """Send the faulty robot clear of the team (``parking_goal``) and stop its broadcasts; return the
        goal [m] (the virtual robot's is where it stopped)."""
        if self.virtual is not None and plan.faulty == self.virtual.robot:
            return np.array(self.virtual.parked_at_m, dtype=float)
        faulty = self.robots[self.index[plan.faulty]]
        others = [p[:2] for n, p in poses.items() if n != plan.faulty and n not in self.ftcc.out]
        pose = poses[plan.faulty]
        goal = parking_goal(pose, np.array(others), self.cfg.park_distance_m)
        path = ParkingPath(pose[:2], (float(goal[0]), float(goal[1])), self.cfg.park_speed_m_s, t)
        faulty.controller.park(path, WHEELS.index(plan.wheel), plan.gamma_hat)
        faulty.leader = None
        return goal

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
