"""Chapter 5's reconfiguration after a re-assignment (thesis §5.2–5.3): stop, plan, track, rejoin.

Instead of letting the formation controller drive the healthy followers to their new slots, the team
executive (``controllers.station.team``) brings the leader's reference to rest (``Paused``), and this
sequence then

1. waits until ``t_plan`` (the ramp plus a settling time) so the team is at rest;
2. plans minimum-time piecewise-constant (v, ω) by CPTD + PSO (``controllers.reconfiguration.plan``,
   Table 5.1) from the followers' estimated poses to their slots' world positions around the stopped
   leader, with the leader and the robots out of the formation as fixed obstacles, and orders every
   follower to track its path (``PiecewiseArcs``: the optimal inputs become the tracker's feedforward);
3. at the plan's end orders every follower back into the formation in its new slot, and reports the
   executed error; the executive then resumes the leader's mission.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.cptd import PiecewiseArcs
from controllers.formation import follower_reference
from controllers.ftcc import TeamPlan
from controllers.numerics import TIME_TOL_S
from controllers.pso import PSOParams
from controllers.reconfiguration import plan as reconfiguration_plan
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
    """D: every pair of robots, and every robot and fixed obstacle, at least this far apart (Table 5.1)."""
    seed: int = 0
    """Seed of the swarm (``PSOParams.seed``): the run's seed, so a run is reproducible."""


@dataclass
class StageReport:
    """What one period of the sequence asks for: events to log and commands to send."""

    events: list[TeamEvent] = field(default_factory=list)
    commands: list[tuple[str, StationCommand]] = field(default_factory=list)
    finished: bool = False
    """The followers are back in formation: the executive resumes the mission."""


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
        if self.paths is not None and t >= self.t_end - TIME_TOL_S:
            return self._finish(t, poses)
        return StageReport()

    def _start(self, t: float, poses: dict[str, Pose], fixed_robots: list[str]) -> StageReport:
        plan, p = self.plan, self.params
        followers = list(plan.slots)
        lx, ly, lyaw = poses[plan.leader]
        pose0 = np.array([poses[f] for f in followers])
        targets = np.array([follower_reference((lx, ly), (0.0, 0.0), lyaw, 0.0, plan.slots[f])[0] for f in followers])
        fixed = np.array([(lx, ly)] + [poses[n][:2] for n in fixed_robots])
        start = time.perf_counter()
        rec = reconfiguration_plan(
            pose0, targets, p.intervals, p.safety_distance_m, pso_params=PSOParams(seed=p.seed), obstacles=fixed
        )
        self.compute_s = time.perf_counter() - start
        self.paths = {
            f: PiecewiseArcs(tuple(pose0[i]), tuple(rec.v[i]), tuple(rec.w[i]), rec.dt_s, t)
            for i, f in enumerate(followers)
        }
        self.t_end = t + rec.duration_s
        event = (
            "reconfiguration",
            plan.leader,
            {
                "method": "cptd_pso",
                "followers": followers,
                "start_poses": pose0.tolist(),
                "targets_m": targets.tolist(),
                "obstacles_m": fixed.tolist(),
                "obstacle_robots": [plan.leader, *fixed_robots],
                "pso_iterations": rec.pso.iterations,
                "pso_dt_s": rec.dt_s,
                "pso_T_s": rec.duration_s,
                "pso_feasible": rec.feasible,
                "pso_cost_s": rec.pso.cost,
                "pso_min_distance_m": rec.min_distance_m,
                "pso_history_s": rec.pso.history.tolist(),
                "v_m_s": rec.v.tolist(),
                "w_rad_s": rec.w.tolist(),
            },
        )
        return StageReport([event], [(f, FollowPlan(path)) for f, path in self.paths.items()])

    def _finish(self, t: float, poses: dict[str, Pose]) -> StageReport:
        assert self.paths is not None
        plan = self.plan
        errors = {f: float(np.hypot(*(np.array(poses[f][:2]) - path.eval(t)[0]))) for f, path in self.paths.items()}
        event = (
            "reconfiguration_done",
            plan.leader,
            {"duration_s": t - plan.t, "executed_error_m": errors, "max_error_m": max(errors.values())},
        )
        return StageReport([event], [(f, Rejoin(slot)) for f, slot in plan.slots.items()], finished=True)
