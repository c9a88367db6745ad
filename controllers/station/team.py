"""The team executive on the ground station: Algorithm 4.1 (thesis §4.2) turned into orders for the stations.

Every control period, after the robots' steps, the executive reads each robot's γ̂ and detections from its
``ControlStep`` (its own FDD, Algorithm 4.1 lines 2–3; the hop to the leader is instantaneous, since all
stations run on the one ground station) and feeds them to ``controllers.ftcc.FTCCSupervisor``, which
decides. The executive then returns a :class:`Rewiring`: the orders for the stations
(``controllers.station.contract``) and the new broadcast topology, which the loop (or a real-robot I/O
layer) applies before the next period. It holds no reference to any station or to the simulator.

- **re-assign**: the faulty robot parks (``controllers.ftcc.parking_goal``, then zero duty) and listens to
  nobody; a promoted follower leads, tracking the mission's reference translated to its current slot
  (``controllers.trajectory.Translated``); every healthy follower gets its new slot and listens to the
  (new) leader from the next period on;
- **re-coordinate**: the leader's reference is re-coordinated (``controllers.decision.recoordinated``,
  time-scaling by default); the followers follow its slower broadcast unchanged;
- with ``reconfiguration: pso`` (chapter 5) the followers reach their new slots along CPTD + PSO paths
  (``controllers.station.planned_reconfiguration``) while the leader's reference rests (``Paused``).

The executive owns the mission: the reference the current leader tracks, which it re-times, translates or
pauses. Events: ``decision`` (with G, H, T for a re-assignment), ``assignment`` (slots, labels, cost
matrix), ``reconfiguration`` (the PSO plan) and ``reconfiguration_done`` once every healthy follower is
within ``done_tolerance_m`` of its reference (with PSO: at the plan's end, with each follower's error).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import numpy as np

from controllers.decision import recoordinated
from controllers.formation import FormationSlot
from controllers.ftcc import FTCCParams, FTCCSupervisor, ParkingPath, TeamPlan, parking_goal
from controllers.numerics import TIME_TOL_S
from controllers.qgv import WHEELS
from controllers.station.contract import (
    ControlStep,
    KeepSlot,
    Lead,
    Park,
    RearmDiagnosis,
    StationCommand,
    Track,
)
from controllers.station.planned_reconfiguration import (
    PlannedReconfiguration,
    PlanningParams,
    Pose,
    TeamEvent,
)
from controllers.trajectory import Paused, Trajectory, Translated

PAUSE_RAMP_S = 2.0
"""The leader's reference comes to rest over this time [s] before a CPTD + PSO reconfiguration
(assumption: 0.22 m/s² from 0.43 m/s, well within the LMPC's 1.5 m/s²)."""


@dataclass(frozen=True)
class VirtualFault:
    """A team member that exists only on paper (thesis §5.4: three real robots "plus a virtual faulty
    one"): it holds ``slot_m`` [m] (leader frame) until ``t_s`` [s], when a severe fault of γ = ``gamma``
    on its ``wheel`` is reported as if its own FDD had diagnosed it; it is then out of the formation,
    stopped at ``parked_at_m`` [m] (world frame), a fixed obstacle for the chapter-5 planner."""

    robot: str
    slot_m: tuple[float, float]
    t_s: float
    wheel: str
    gamma: float
    parked_at_m: tuple[float, float]


@dataclass(frozen=True)
class ExecutiveParams:
    """Settings of the team executive (the scenario's ``ftcc`` block)."""

    ftcc: FTCCParams = field(default_factory=FTCCParams)
    park_distance_m: float = 1.0
    """The leaving robot drives this far, 45° off its heading away from the team (0: stops in place)."""
    park_speed_m_s: float = 0.1
    park_hold_s: float = 2.0
    """Zero duty from this long [s] after the parking reference has arrived (assumption: settling)."""
    done_tolerance_m: float = 0.1
    """Every healthy follower this close to its reference [m]: the re-assignment is done."""
    reconfiguration: Literal["formation", "pso"] = "formation"
    planning: PlanningParams = field(default_factory=PlanningParams)
    settle_s: float = 4.0
    """With PSO: the team rests this long [s] after the pause ramp before the plan is made."""
    virtual_fault: VirtualFault | None = None


class Rewiring(NamedTuple):
    """What the executive asks for after one period: log ``events``, send ``commands`` to the stations,
    and let each robot in ``follows`` listen to the named leader's broadcasts (None: to nobody)."""

    events: list[TeamEvent]
    commands: list[tuple[str, StationCommand]]
    follows: dict[str, str | None]


class TeamExecutive:
    """Algorithm 4.1 for a star formation led by ``names[0]`` (module docstring).

    names: the robots with a station, leader first; slots: every follower's slot in the leader's frame;
    mission: the reference the leader tracks."""

    def __init__(
        self, names: list[str], slots: Mapping[str, FormationSlot], mission: Trajectory, params: ExecutiveParams
    ) -> None:
        self.params = params
        self.names = list(names)
        self._mission = mission
        self._leader = self.names[0]
        slots = dict(slots)
        team = list(self.names)
        self.virtual = params.virtual_fault
        self._virtual_reported = False
        if self.virtual is not None:  # on paper only: a slot in the formation, no station
            slots[self.virtual.robot] = FormationSlot.from_offset(self.virtual.slot_m)
            team = [team[0], *sorted([*team[1:], self.virtual.robot])]
        self.ftcc = FTCCSupervisor(team, slots, params.ftcc)
        self._pending_done: float | None = None  # decision time of a re-assignment not yet completed
        self._pso: PlannedReconfiguration | None = None
        self._speed_factor = 1.0  # the re-coordination already applied to the mission
        self.wall_metrics: dict[str, float] = {}
        """Wall-clock figures (``pso_compute_s``): kept out of the logs, which stay deterministic."""

    def after_control(self, t: float, steps: Mapping[str, ControlStep]) -> Rewiring:
        """This period's steps by robot name → the rewiring to apply before the next period."""
        out = Rewiring(self._report_virtual(t), [], {})
        for name, step in steps.items():
            detected = [WHEELS.index(f["wheel"]) for kind, f in step.events if kind == "fault_detected"]
            if detected or self.ftcc.diagnosing(name):
                gamma = np.array([step.fields.gamma_hat_left, step.fields.gamma_hat_right])
                self.ftcc.observe(name, t, gamma, detected)
        if not self.ftcc.deciding and self._pso is None and self._pending_done is None:
            return out  # the usual period: nothing to decide, execute or check
        poses: dict[str, Pose] = {n: s.estimate for n, s in steps.items() if s.estimate is not None}
        if self._virtual_reported and self.virtual is not None:
            poses[self.virtual.robot] = (*self.virtual.parked_at_m, 0.0)
        for plan in self.ftcc.decide(t, poses):
            self._apply(plan, t, poses, steps, out)
        if self._pso is not None:
            self._pso_step(t, poses, out)
        self._check_done(t, steps, out)
        return out

    def _report_virtual(self, t: float) -> list[TeamEvent]:
        """The virtual robot's diagnosis: detected at t_s, its constant γ fed to the diagnosis window like a
        real robot's γ̂; a ``fault_injected`` event (``virtual: true``)."""
        v = self.virtual
        if v is None or t < v.t_s - TIME_TOL_S:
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
        return [
            (
                "fault_injected",
                v.robot,
                {
                    "wheel": v.wheel,
                    "kind": "loss_of_effectiveness",
                    "gamma": v.gamma,
                    "virtual": True,
                    "parked_at_m": list(v.parked_at_m),
                },
            )
        ]

    # ------------------------------------------------------------------------------------ plans
    def _track(self, out: Rewiring, robot: str, mission: Trajectory) -> None:
        self._mission = mission
        out.commands.append((robot, Track(mission)))

    def _apply(
        self, plan: TeamPlan, t: float, poses: dict[str, Pose], steps: Mapping[str, ControlStep], out: Rewiring
    ) -> None:
        decision = {
            "wheel": plan.wheel,
            "gamma_hat": plan.gamma_hat,
            "decision": plan.decision,
            "leader_after": plan.leader,
        }
        if plan.decision == "none":  # dismissed: the robot's detector may fire on that motor again
            if plan.faulty in self.names:
                out.commands.append((plan.faulty, RearmDiagnosis(WHEELS.index(plan.wheel))))
            out.events.append(("decision", plan.faulty, decision))
            return
        if plan.decision == "recoordinate":
            self._track(
                out,
                plan.leader,
                recoordinated(
                    self._mission, t, 1.0 - plan.speed_factor / self._speed_factor, self.params.ftcc.recoordination
                ),
            )
            self._speed_factor = plan.speed_factor
            out.events.append(
                (
                    "decision",
                    plan.faulty,
                    {**decision, "speed_factor": plan.speed_factor, "variant": self.params.ftcc.recoordination},
                )
            )
            return
        if plan.leader != self._leader:  # a follower takes over the mission (§4.3.1)
            f = steps[plan.leader].fields  # its reference this period: its slot in the old formation
            offset = np.array([f.x_ref, f.y_ref]) - self._mission.eval(t)[0]
            self._mission = Translated(self._mission, (float(offset[0]), float(offset[1])))
            self._leader = plan.leader
            out.commands.append((plan.leader, Lead(self._mission)))
            out.follows[plan.leader] = None
        goal = self._park(plan, t, poses, out)
        for name in plan.slots:
            out.follows[name] = plan.leader
        if self.params.reconfiguration == "pso":  # stop the team, plan once it is at rest
            self._track(out, plan.leader, Paused(self._mission, t, PAUSE_RAMP_S))
            self._pso = PlannedReconfiguration(plan, t + PAUSE_RAMP_S + self.params.settle_s, self.params.planning)
        else:
            out.commands.extend((name, KeepSlot(slot)) for name, slot in plan.slots.items())
            self._pending_done = t
        assignment = {
            "method": self.params.ftcc.method,
            "leader": plan.leader,
            "labels": plan.slot_labels,
            "slots": {
                n: {"distance_m": s.distance_m, "angle_deg": math.degrees(s.angle_rad)} for n, s in plan.slots.items()
            },
            "park_goal_m": [float(goal[0]), float(goal[1])],
        }
        if plan.cost is not None:
            assignment |= {"cost_m": plan.cost.tolist(), "cost_rows": list(plan.cost_rows)}
        assert plan.G is not None and plan.H is not None and plan.T is not None  # every re-assignment has them
        matrices = {"G": plan.G.tolist(), "H": plan.H.tolist(), "T": plan.T.tolist()}
        out.events.extend(
            [("decision", plan.faulty, {**decision, **matrices}), ("assignment", plan.faulty, assignment)]
        )

    def _park(self, plan: TeamPlan, t: float, poses: dict[str, Pose], out: Rewiring) -> np.ndarray:
        """Send the faulty robot clear of the team (``parking_goal``) and stop its broadcasts; return the
        goal [m] (the virtual robot's is where it stopped)."""
        if self.virtual is not None and plan.faulty == self.virtual.robot:
            return np.array(self.virtual.parked_at_m, dtype=float)
        others = [p[:2] for n, p in poses.items() if n != plan.faulty and n not in self.ftcc.out]
        pose = poses[plan.faulty]
        goal = parking_goal(pose, np.array(others), self.params.park_distance_m)
        path = ParkingPath(pose[:2], (float(goal[0]), float(goal[1])), self.params.park_speed_m_s, t)
        out.commands.append(
            (
                plan.faulty,
                Park(path, path.arrival_s + self.params.park_hold_s, WHEELS.index(plan.wheel), plan.gamma_hat),
            )
        )
        out.follows[plan.faulty] = None
        return goal

    def _pso_step(self, t: float, poses: dict[str, Pose], out: Rewiring) -> None:
        assert self._pso is not None
        report = self._pso.step(t, poses, list(self.ftcc.out))
        if self._pso.compute_s is not None:
            self.wall_metrics["pso_compute_s"] = self._pso.compute_s
        out.commands.extend(report.commands)
        if report.finished:  # the followers are in their slots: the leader resumes its mission
            paused = self._mission
            assert isinstance(paused, Paused)
            self._track(out, self._pso.plan.leader, Paused(paused.base, paused.t_stop, paused.ramp_s, t_resume=t))
            self._pso = None
        out.events.extend(report.events)

    def _check_done(self, t: float, steps: Mapping[str, ControlStep], out: Rewiring) -> None:
        """After a re-assignment (from the next period on: the steps before it tracked the old slots)."""
        if self._pending_done is None or t <= self._pending_done:
            return
        errors = [_reference_error_m(steps[n]) for n in self.ftcc.slots if n in steps]
        if len(errors) < len(self.ftcc.slots) or any(e is None or e > self.params.done_tolerance_m for e in errors):
            return
        t0, self._pending_done = self._pending_done, None
        out.events.append(
            (
                "reconfiguration_done",
                self.ftcc.leader,
                {"duration_s": t - t0, "max_error_m": max((e for e in errors if e is not None), default=0.0)},
            )
        )


def _reference_error_m(step: ControlStep) -> float | None:
    """Distance [m] from the station's estimate to its reference this period (None: not tracking)."""
    f = step.fields
    error = math.hypot(f.x_est - f.x_ref, f.y_est - f.y_ref)
    return error if math.isfinite(error) else None
