"""Chapter 5's reconfiguration after a re-assignment (thesis §5.2–5.3): stop, plan, track, rejoin.

Instead of letting the formation controller drive the healthy followers to their new slots, the team
executive (``controllers.station.team``) brings the leader's reference to rest (``Paused``) and sends the
faulty robot out along a way checked for contact (``controllers.station.moving_reconfiguration.search``,
the team at rest); this sequence then

1. waits until ``t_plan`` (the ramp and a settling time, and the faulty robot parked) so the team is at rest;
2. plans minimum-time piecewise-constant (v, ω) by CPTD + PSO (``controllers.reconfiguration.plan.plan``,
   Table 5.1) from the followers' estimated poses to their slots' world positions around the stopped
   leader (headings free, as eq. 5.48), with the leader, the robots out of the formation and the scenario's
   static obstacles as fixed obstacles, and orders every follower to track its path (``PiecewiseArcs``:
   the optimal inputs become the tracker's feedforward). With ``clearance: bodies`` the distance
   constraint holds between body centres (``controllers.reconfiguration.footprint``) at 2·R + ``body_margin_m``, so that
   no two footprints touch anywhere along the paths; ``points`` keeps the thesis's D between reference
   points;
3. at the plan's end (``reconfiguration_executed``, with the executed error) orders every follower back
   into the formation in its new slot; the executive then resumes the leader's mission.

When the swarm finds no plan with a zero penalty the team stays stopped: a ``reconfiguration_failed``
event says why, and the mission does not resume.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from controllers.fault.ftcc import TeamPlan
from controllers.formation.leader_follower import follower_reference
from controllers.numerics import TIME_TOL_S
from controllers.reconfiguration.cptd import PiecewiseArcs
from controllers.reconfiguration.footprint import BODY_CENTRE_BEHIND_Q_M, BODY_RADIUS_M, body_centre
from controllers.reconfiguration.plan import plan as reconfiguration_plan
from controllers.reconfiguration.pso import PSOParams
from controllers.station.contract import FollowPlan, Rejoin, StationCommand

TeamEvent = tuple[str, str, dict[str, Any]]
"""(type, robot, fields) of an ``events.jsonl`` record raised by the team executive."""
Pose = tuple[float, float, float]
"""(x [m], y [m], yaw [rad]) as the ground station estimates it."""


@dataclass(frozen=True)
class PlanningParams:
    """The CPTD + PSO problem of the sequence (Table 5.1 defaults)."""

    intervals: int = 2
    """n: constant-input intervals per path (eqs. 5.41–5.43)."""
    safety_distance_m: float = 0.5
    """D between reference points, with ``clearance: points`` (Table 5.1)."""
    seed: int = 0
    """Seed of the swarm (``PSOParams.seed``): the run's seed, so a run is reproducible."""
    clearance: Literal["points", "bodies"] = "bodies"
    """What the distance constraint keeps apart (module docstring)."""
    body_margin_m: float = 0.08
    """With ``bodies``: the footprints' circles at least this far apart [m] (tracking error of the execution)."""
    static_obstacles: tuple[tuple[float, float, float], ...] = ()
    """Fixed obstacles (x [m], y [m], circumradius [m]) every path keeps clear of."""

    @property
    def distance_m(self) -> float:
        """D of the planner [m]."""
        return 2.0 * BODY_RADIUS_M + self.body_margin_m if self.clearance == "bodies" else self.safety_distance_m

    @property
    def body_offset_m(self) -> float:
        return BODY_CENTRE_BEHIND_Q_M if self.clearance == "bodies" else 0.0

    def obstacle_distance_m(self, radius_m: float) -> float:
        """D_o of an obstacle of circumradius ``radius_m`` [m]: a body's circle (or a point's D) plus it."""
        if self.clearance == "bodies":
            return BODY_RADIUS_M + radius_m + self.body_margin_m
        return self.safety_distance_m + radius_m


@dataclass
class StageReport:
    """What one period of the sequence asks for: events to log and commands to send."""

    events: list[TeamEvent] = field(default_factory=list)
    commands: list[tuple[str, StationCommand]] = field(default_factory=list)
    finished: bool = False
    """The plan was executed: the executive resumes the mission."""
    failed: bool = False
    """No contact-free plan: the team stays stopped."""


class PlannedReconfiguration:
    """The sequence of the module docstring for one re-assignment ``plan`` decided at ``plan.t``."""

    def __init__(self, plan: TeamPlan, t_plan: float, params: PlanningParams) -> None:
        self.plan, self.t_plan, self.params = plan, t_plan, params
        self.paths: dict[str, PiecewiseArcs] | None = None
        self.t_end = math.inf
        self.compute_s: float | None = None
        """Wall time of the PSO [s] (kept out of the deterministic logs)."""

    def step(self, t: float, poses: dict[str, Pose], fixed_robots: list[str]) -> StageReport:
        """Period at t [s] with the ground station's pose estimates; ``fixed_robots`` are out of the formation."""
        if self.paths is None and t >= self.t_plan - TIME_TOL_S:
            return self._start(t, poses, fixed_robots)
        if self.paths and t >= self.t_end - TIME_TOL_S:
            return self._finish(t, poses)
        return StageReport()

    def _start(self, t: float, poses: dict[str, Pose], fixed_robots: list[str]) -> StageReport:
        plan, p = self.plan, self.params
        followers = list(plan.slots)
        lx, ly, lyaw = poses[plan.leader]
        pose0 = np.array([poses[f] for f in followers])
        targets = np.array([follower_reference((lx, ly), (0.0, 0.0), lyaw, 0.0, plan.slots[f])[0] for f in followers])
        fixed = np.array([poses[plan.leader]] + [poses[n] for n in fixed_robots])
        robots = body_centre(fixed) if p.clearance == "bodies" else fixed[:, :2]
        obstacles = np.array([*robots, *(o[:2] for o in p.static_obstacles)])
        obstacle_distance = [p.distance_m] * len(robots) + [p.obstacle_distance_m(o[2]) for o in p.static_obstacles]
        start = time.perf_counter()
        rec = reconfiguration_plan(
            pose0,
            targets,
            p.intervals,
            p.distance_m,
            pso_params=PSOParams(seed=p.seed),
            obstacles=obstacles,
            body_offset_m=p.body_offset_m,
            obstacle_distance_m=np.array(obstacle_distance),
        )
        self.compute_s = time.perf_counter() - start
        info = {
            "method": "cptd_pso",
            "followers": followers,
            "start_poses": pose0.tolist(),
            "targets_m": targets.tolist(),
            "obstacles_m": obstacles.tolist(),
            "obstacle_robots": [plan.leader, *fixed_robots],
            "obstacle_distance_m": obstacle_distance,
            "clearance": p.clearance,
            "D_m": p.distance_m,
            "pso_iterations": rec.pso.iterations,
            "pso_dt_s": rec.dt_s,
            "pso_T_s": rec.duration_s,
            "pso_feasible": rec.feasible,
            "pso_cost_s": rec.pso.cost,
            "pso_min_distance_m": rec.min_distance_m,
            "pso_history_s": rec.pso.history.tolist(),
            "v_m_s": rec.v.tolist(),
            "w_rad_s": rec.w.tolist(),
        }
        if not rec.feasible:  # no contact-free plan: stay stopped, say why
            self.paths = {}
            reason = (
                f"no plan keeps D = {p.distance_m:.2f} m ({p.clearance}) and reaches every slot "
                f"(closest {rec.min_distance_m:.2f} m, cost {rec.pso.cost:.2f} s for T = {rec.duration_s:.2f} s "
                f"after {rec.pso.iterations} iterations)"
            )
            events: list[TeamEvent] = [
                ("reconfiguration", plan.leader, info),
                ("reconfiguration_failed", plan.leader, {"reason": reason, "team": "stopped"}),
            ]
            return StageReport(events, failed=True)
        self.paths = {
            f: PiecewiseArcs(tuple(pose0[i]), tuple(rec.v[i]), tuple(rec.w[i]), rec.dt_s, t)
            for i, f in enumerate(followers)
        }
        self.t_end = t + rec.duration_s
        return StageReport(
            [("reconfiguration", plan.leader, info)], [(f, FollowPlan(path)) for f, path in self.paths.items()]
        )

    def _finish(self, t: float, poses: dict[str, Pose]) -> StageReport:
        assert self.paths is not None
        plan = self.plan
        errors = {f: float(np.hypot(*(np.array(poses[f][:2]) - path.eval(t)[0]))) for f, path in self.paths.items()}
        event = (
            "reconfiguration_executed",
            plan.leader,
            {"duration_s": t - plan.t, "executed_error_m": errors, "max_error_m": max(errors.values())},
        )
        return StageReport([event], [(f, Rejoin(slot)) for f, slot in plan.slots.items()], finished=True)
