"""The fault-tolerant cooperative control (FTCC) supervisor of the team: Algorithm 4.1 (thesis §4.2).

Each robot's own filter (``controllers.fault.fdd``) reports γ̂ per motor and its detections; the supervisor
turns a detection into one team decision and a new plan:

1. **Diagnosis window.** A detection opens a window of ``diagnosis_window_s``; the decision uses the
   median γ̂ of the detected motor over the window (γ̂ converges within a few samples, the median rejects
   the rising edge). This is the "detect γ^{j_i}, send γ^{j_i} to the leader" of lines 2–3.
2. **Decision** (§4.2, Remark 4.6; ``controllers.fault.decision.decide``): γ̂ ≥ γ̄ = 0.65 severe → the faulty
   robot leaves the formation and the task is re-assigned (lines 14–24); otherwise the team slows down
   (motion re-coordination, lines 4–13, ``controllers.fault.decision.recoordinated``). A median at or below
   the detection threshold dismisses the alarm (decision ``none``; the robot stays eligible).
3. **Re-assignment**, by either method of the thesis:
   - ``graph`` (§4.2.1): the reconfiguration embedded for this robot's failure
     (``controllers.fault.assignment.embedded_reconfigurations``); a faulty leader is replaced by the first
     follower (§4.3.1);
   - ``hungarian`` (§4.2.2): the leader sends the new formation's slots S (leader frame); each healthy
     follower's cost is its distance to each slot, from its position in the leader's frame at decision
     time (the ground station's estimates; Definition 4.1), and ``assign_slots`` solves eqs. 4.35–4.37.
     A faulty leader (future work in §6.2) is replaced by the first healthy follower, as in §4.3.1.
     With ``mirror`` the new formation's mirror image (y → −y in the leader's frame) is a second option
     (docs/decisions.md, "mirrored formations"): a follower on the left then keeps to the left instead of
     crossing the formation;
   The control graphs before and after, G and H, and T = H − G are part of every re-assignment plan.
   When there are options, ``decide``'s ``choose`` (the team executive's clearance check) picks one;
   without it, the cheaper assignment (the shape as given on a tie).

Only the first decision per robot counts: a later detection on the same robot (e.g. its healthy wheel,
flagged once the robot pivots on its dead one) is not a new fault of the team. This module decides; it
moves nothing (the team executive, ``controllers.station.team``, applies the plan to the robots).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from controllers.fault.assignment import (
    adjacency,
    assign_slots,
    cost_matrix,
    embedded_reconfigurations,
)
from controllers.fault.decision import (
    Decision,
    Recoordination,
    decide,
    recoordination_speed_factor,
)
from controllers.fault.fdd.kalman import DETECTION_THRESHOLD
from controllers.formation.leader_follower import FormationSlot, relative_position
from controllers.numerics import TIME_TOL_S
from controllers.qgv import WHEELS

Method = Literal["graph", "hungarian"]


@dataclass(frozen=True)
class FTCCParams:
    """Settings of the supervisor (module docstring)."""

    method: Method = "hungarian"
    new_slots_m: tuple[tuple[float, float], ...] = ()
    """S: the new formation's follower slots [m] in the leader's frame (``hungarian``), named S1, S2, …"""
    recoordination: Recoordination = "time_scaling"
    """Which reading of eq. 4.38 re-coordinates the team (``controllers.fault.decision``)."""
    detection_threshold: float = DETECTION_THRESHOLD
    """The window's median γ̂ must exceed it for any team action (``controllers.fault.fdd``)."""
    diagnosis_window_s: float = 0.5
    """From detection to decision [s]. Assumption: 10 control periods, longer than the 5-sample
    detection persistence and far shorter than the thesis's 2 s to convergence."""
    mirror: bool = False
    """``hungarian``: the new formation's mirror image is an option too (module docstring)."""


@dataclass(frozen=True)
class TeamPlan:
    """One decision of the supervisor and what it asks of every robot."""

    t: float
    """Decision time [s]."""
    faulty: str
    wheel: str
    gamma_hat: float
    """Median γ̂ of the faulty motor over the diagnosis window."""
    decision: Decision
    """``none``: the window's median γ̂ does not exceed the detection threshold (the alarm is dismissed)."""
    leader: str
    """The team's leader after the decision."""
    slots: dict[str, FormationSlot] = field(default_factory=dict)
    """Re-assignment: every healthy follower's slot in the (new) leader's frame."""
    slot_labels: dict[str, str] = field(default_factory=dict)
    """Re-assignment: follower → the slot's name (S1… for ``hungarian``; for ``graph``, the robot whose
    slot it takes, its own name if it keeps its slot)."""
    speed_factor: float = 1.0
    """Re-coordination: the leader's speed factor 1 − γ̂ (§4.2.3)."""
    G: np.ndarray | None = None
    H: np.ndarray | None = None
    cost: np.ndarray | None = None
    """``hungarian``: the cost matrix (healthy followers × slots) [m] of Definition 4.1."""
    cost_rows: tuple[str, ...] = ()
    mirrored: bool = False
    """``hungarian``: the slots are the mirror image of ``new_slots_m``."""

    @property
    def T(self) -> np.ndarray | None:
        return None if self.G is None or self.H is None else self.H - self.G

    @property
    def total_cost_m(self) -> float:
        """Σ of the assigned costs [m] (0 without a cost matrix)."""
        if self.cost is None:
            return 0.0
        rows = {name: i for i, name in enumerate(self.cost_rows)}
        slots = {label: int(label[1:]) - 1 for label in self.slot_labels.values()}
        return float(sum(self.cost[rows[f], slots[label]] for f, label in self.slot_labels.items()))


Chooser = Callable[[list[TeamPlan]], int]
"""Picks one of the re-assignment options (index into the list)."""


class FTCCSupervisor:
    """Algorithm 4.1 for a star formation (every follower follows the leader), names[0] the leader."""

    def __init__(self, names: Sequence[str], slots: Mapping[str, FormationSlot], params: FTCCParams) -> None:
        self.names = list(names)
        self.params = params
        self.leader = self.names[0]
        self.slots = dict(slots)
        """Current slot of every follower in the current leader's frame."""
        self.out: list[str] = []
        """Robots that have left the formation."""
        self.speed_factor = 1.0
        self._windows: dict[str, tuple[float, int, list[float]]] = {}  # robot → (t_detect, wheel, γ̂ samples)
        self._decided: set[str] = set()

    @property
    def deciding(self) -> bool:
        """True while a diagnosis window is open (``decide`` has work)."""
        return bool(self._windows)

    def diagnosing(self, robot: str) -> bool:
        """True while ``robot``'s diagnosis window is open (its γ̂ is being collected)."""
        return robot in self._windows

    def eligible(self, robot: str) -> bool:
        """Whether a detection on ``robot`` can still lead to a decision (not decided, not out)."""
        return robot not in self._decided and robot not in self.out

    def observe(self, robot: str, t: float, gamma_hat: np.ndarray, detected: Sequence[int]) -> None:
        """The robot's γ̂ (left, right) at t [s] and the motors its filter newly detected."""
        if not self.eligible(robot):
            return
        if robot not in self._windows and detected:
            self._windows[robot] = (t, int(detected[0]), [])
        if robot in self._windows:
            self._windows[robot][2].append(float(gamma_hat[self._windows[robot][1]]))

    def withdraw(self, robot: str) -> int | None:
        """Close ``robot``'s diagnosis window without a decision (its alarm was raised in a window that is
        no evidence about its motors); the window's motor (None: none was open)."""
        window = self._windows.pop(robot, None)
        return None if window is None else window[1]

    def decide(
        self, t: float, poses: Mapping[str, tuple[float, float, float]], choose: Chooser | None = None
    ) -> list[TeamPlan]:
        """Plans for the robots whose diagnosis window has closed by t [s]; ``poses`` are the ground
        station's estimates (x [m], y [m], yaw [rad]) of every robot; ``choose`` picks among
        re-assignment options (module docstring)."""
        plans = []
        for robot, (t_detect, wheel, samples) in list(self._windows.items()):
            if t < t_detect + self.params.diagnosis_window_s - TIME_TOL_S:
                continue
            del self._windows[robot]
            gamma = float(np.median(samples))
            g = np.zeros(2)
            g[wheel] = gamma
            decision = decide(g, self.params.detection_threshold)
            if decision == "none":  # not confirmed over the window: no team action, the robot stays eligible
                plans.append(TeamPlan(t, robot, WHEELS[wheel], gamma, "none", self.leader))
                continue
            self._decided.add(robot)
            if decision == "reassign":
                options = self._reassign(t, robot, WHEELS[wheel], gamma, poses)
                if choose is not None and len(options) > 1:
                    plan = options[choose(options)]
                else:
                    plan = min(options, key=lambda o: o.total_cost_m)
                self.out.append(robot)
                self.leader, self.slots = plan.leader, dict(plan.slots)
                plans.append(plan)
            else:
                self.speed_factor = min(self.speed_factor, recoordination_speed_factor(gamma))
                plans.append(
                    TeamPlan(
                        t, robot, WHEELS[wheel], gamma, "recoordinate", self.leader, speed_factor=self.speed_factor
                    )
                )
        return plans

    # ------------------------------------------------------------------------------ re-assignment
    def _team(self) -> list[str]:
        """The current team in label order, leader first (Remark 4.2)."""
        return [self.leader] + [n for n in self.names if n in self.slots]

    def _reassign(
        self, t: float, faulty: str, wheel: str, gamma: float, poses: Mapping[str, tuple[float, float, float]]
    ) -> list[TeamPlan]:
        """The re-assignment options for ``faulty`` (one, or the shape and its mirror image)."""
        team = self._team()
        followers = team[1:]
        G = adjacency([(self.leader, f) for f in followers], self.names)
        if self.params.method == "graph":
            rec = embedded_reconfigurations(team, self.slots)[faulty]
            owner = {s: f for f, s in self.slots.items()}  # slots are distinct in a formation
            labels = {f: owner.get(s, f) for f, s in rec.slots.items()}
            H = adjacency([(rec.leader, f) for f in rec.slots], self.names)
            return [TeamPlan(t, faulty, wheel, gamma, "reassign", rec.leader, dict(rec.slots), labels, G=G, H=H)]
        new_leader = followers[0] if faulty == self.leader else self.leader
        healthy = [f for f in followers if f not in (faulty, new_leader)]
        lx, ly, lyaw = poses[new_leader]
        rel = np.array([relative_position((lx, ly), lyaw, poses[f][:2]) for f in healthy]).reshape(-1, 2)
        shape = np.array(self.params.new_slots_m, dtype=float).reshape(-1, 2)
        mirror = shape * (1.0, -1.0)
        variants = [(shape, False)]
        if self.params.mirror and not _same_points(shape, mirror):
            variants.append((mirror, True))
        options = []
        for slots_xy, mirrored in variants:
            index = assign_slots(rel, slots_xy)
            slots = {f: FormationSlot.from_offset(slots_xy[k]) for f, k in zip(healthy, index) if k >= 0}
            options.append(
                TeamPlan(
                    t,
                    faulty,
                    wheel,
                    gamma,
                    "reassign",
                    new_leader,
                    slots,
                    {f: f"S{k + 1}" for f, k in zip(healthy, index) if k >= 0},
                    G=G,
                    H=adjacency([(new_leader, f) for f in slots], self.names),
                    cost=cost_matrix(rel, slots_xy),
                    cost_rows=tuple(healthy),
                    mirrored=mirrored,
                )
            )
        return options


def _same_points(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two point sets (k, 2) are equal as sets (to 1 mm)."""
    return len(a) == len(b) and bool(np.all(np.abs(cost_matrix(a, b)).min(1) < 1e-3))


@dataclass(frozen=True)
class ParkingPath:
    """The leaving robot's reference: from ``start_m`` to ``goal_m`` in a straight line at ``speed_m_s``
    from ``t0`` [s] on, then holding the goal (v_r = 0 there: the adapter stops commanding once parked)."""

    start_m: tuple[float, float]
    goal_m: tuple[float, float]
    speed_m_s: float
    t0: float

    @property
    def arrival_s(self) -> float:
        """When the reference reaches the goal [s]."""
        return self.t0 + math.dist(self.start_m, self.goal_m) / self.speed_m_s

    def eval(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b = np.asarray(self.start_m, dtype=float), np.asarray(self.goal_m, dtype=float)
        length = float(np.linalg.norm(b - a))
        if length == 0.0 or t >= self.arrival_s:
            return b, np.zeros(2), np.zeros(2)
        d = (b - a) / length
        s = self.speed_m_s * max(t - self.t0, 0.0)
        return a + s * d, self.speed_m_s * d if t >= self.t0 else np.zeros(2), np.zeros(2)


def parking_goal(pose: tuple[float, float, float], team_xy: np.ndarray, distance_m: float) -> np.ndarray:
    """Where a robot that leaves the formation parks [m]: ``distance_m`` from its position, 45° off its
    heading toward the side away from the team's centroid (left on a tie), so it clears the formation
    while still rolling forward (a robot with a dead motor turns badly). Assumption (the thesis only
    says the robot "gets out from the formation and stops", §4.3.2, §4.4.1)."""
    x, y, yaw = pose
    heading = np.array([math.cos(yaw), math.sin(yaw)])
    left = np.array([-heading[1], heading[0]])
    centroid = np.mean(np.asarray(team_xy, dtype=float).reshape(-1, 2), axis=0) - (x, y)
    side = -1.0 if float(centroid @ left) > 1e-9 else 1.0
    return np.array([x, y]) + distance_m * (heading + side * left) / math.sqrt(2.0)
