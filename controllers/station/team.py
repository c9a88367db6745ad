"""The team executive on the ground station: Algorithm 4.1 (thesis §4.2) turned into orders for the stations.

Every control period, after the robots' steps, the executive reads each robot's γ̂ and detections from its
``ControlStep`` (its own FDD, Algorithm 4.1 lines 2–3; the hop to the leader is instantaneous, since all
stations run on the one ground station) and feeds them to ``controllers.fault.ftcc.FTCCSupervisor``, which
decides. The executive then returns a :class:`Rewiring`: the orders for the stations
(``controllers.station.contract``) and the new broadcast topology, which the loop (or a real-robot I/O
layer) applies before the next period. It holds no reference to any station or to the simulator.

- **re-assign**: the faulty robot parks (``controllers.fault.ftcc.parking_goal``, then zero duty) and listens to
  nobody; a promoted follower leads, tracking the mission's reference translated to its current slot
  (``controllers.tracking.trajectory.Translated``); every healthy follower gets its new slot and listens to the
  (new) leader from the next period on;
- **re-coordinate**: the leader's reference is re-coordinated (``controllers.fault.decision.recoordinated``,
  time-scaling by default); the followers follow its slower broadcast unchanged;
- with ``reconfiguration: pso`` (chapter 5) the followers reach their new slots along CPTD + PSO paths
  (``controllers.station.planned_reconfiguration``) while the leader's reference rests (``Paused``).

The executive owns the mission: the reference the current leader tracks, which it re-times, translates or
pauses. Events: ``decision`` (with G, H, T for a re-assignment), ``assignment`` (slots, labels, cost
matrix), ``reconfiguration`` (the PSO plan) and ``reconfiguration_done`` once every healthy follower is
within ``done_tolerance_m`` of its reference (with PSO: at the plan's end, with each follower's error), or
``reconfiguration_failed`` with each one's residual if that has not happened ``done_timeout_s`` after the
slot ramps (``controllers.station.completion``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from controllers.fault.decision import recoordinated
from controllers.fault.ftcc import Chooser, FTCCSupervisor, ParkingPath, TeamPlan
from controllers.formation.leader_follower import FormationSlot
from controllers.numerics import TIME_TOL_S
from controllers.qgv import WHEELS
from controllers.reconfiguration.cptd import PiecewiseArcs
from controllers.reconfiguration.footprint import BODY_CENTRE_BEHIND_Q_M, BODY_RADIUS_M
from controllers.station.completion import CompletionWatch
from controllers.station.contact_watch import ContactWatch
from controllers.station.contract import (
    Accommodate,
    ControlStep,
    KeepSlot,
    Lead,
    Park,
    RearmDiagnosis,
    Track,
)
from controllers.station.moving_reconfiguration import (
    PAUSE_RAMP_S,
    Transition,
    current_offsets,
    exit_speed_m_s,
    search,
    slot_poses,
)
from controllers.station.planned_reconfiguration import (
    PlannedReconfiguration,
    Pose,
    TeamEvent,
)
from controllers.station.team_settings import ExecutiveParams, Rewiring
from controllers.tracking.trajectory import Paused, Trajectory, Translated


class TeamExecutive:
    """Algorithm 4.1 for a star formation led by ``names[0]`` (module docstring).

    names: the robots with a station, leader first; slots: every follower's slot in the leader's frame;
    mission: the reference the leader tracks."""

    def __init__(
        self,
        names: list[str],
        slots: Mapping[str, FormationSlot],
        mission: Trajectory,
        params: ExecutiveParams,
        contact: ContactWatch | None = None,
    ) -> None:
        self.params = params
        self.contact = contact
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
        self._completion = CompletionWatch(params.done_tolerance_m, params.done_timeout_s)
        self._choices: dict[int, Transition] = {}  # the transition found for the option ``choose`` picked
        self._pso: PlannedReconfiguration | None = None
        self._speed_factor = 1.0  # the re-coordination already applied to the mission
        self._deferred_speed: float | None = None  # a re-coordination decided while the team is at rest
        self._stopped = False  # a planned reconfiguration failed: the team stays at rest
        self.wall_metrics: dict[str, float] = {}
        """Wall-clock figures (``pso_compute_s``): kept out of the logs, which stay deterministic."""

    def after_control(self, t: float, steps: Mapping[str, ControlStep]) -> Rewiring:
        """This period's steps by robot name → the rewiring to apply before the next period."""
        out = Rewiring(self._report_virtual(t), [], {})
        for name, step in steps.items():
            detected = [WHEELS.index(f["wheel"]) for kind, f in step.events if kind == "fault_detected"]
            if not self.ftcc.eligible(name):
                continue
            if (detected or self.ftcc.diagnosing(name)) and self._in_contact(name, t):
                self._dismiss_in_contact(name, t, step, detected, out)
            elif detected or self.ftcc.diagnosing(name):
                gamma = np.array([step.fields.gamma_hat_left, step.fields.gamma_hat_right])
                self.ftcc.observe(name, t, gamma, detected)
        if not self.ftcc.deciding and self._pso is None and not self._completion.pending:
            return out  # the usual period: nothing to decide, execute or check
        poses: dict[str, Pose] = {n: s.estimate for n, s in steps.items() if s.estimate is not None}
        if self._virtual_reported and self.virtual is not None:
            poses[self.virtual.robot] = (*self.virtual.parked_at_m, 0.0)
        choose = self._chooser(t, poses, steps) if self.params.reconfiguration == "formation" else None
        for plan in self.ftcc.decide(t, poses, choose):
            self._apply(plan, t, poses, steps, out)
        if self._pso is not None:
            self._pso_step(t, poses, out)
        errors = {n: _reference_error_m(steps[n]) if n in steps else None for n in self.ftcc.slots}
        if (verdict := self._completion.check(t, self.ftcc.leader, errors)) is not None:
            out.events.append(verdict)
        return out

    def _in_contact(self, name: str, t: float) -> bool:
        """Whether ``name`` was near contact within the contact watch's hold (``ContactWatchParams.hold_s``)."""
        return self.contact is not None and self.contact.near_since(name, t)

    def _dismiss_in_contact(self, name: str, t: float, step: ControlStep, detected: list[int], out: Rewiring) -> None:
        """An alarm raised, or a diagnosis window open, while the robot was near contact: no evidence about
        its motors. Counted (``alarm_in_contact``), the window closed, the detector re-armed."""
        if (wheel := self.ftcc.withdraw(name)) is not None and wheel not in detected:
            detected = [*detected, wheel]
        for wheel in detected:
            side = WHEELS[wheel]
            gamma = step.fields.gamma_hat_left if wheel == 0 else step.fields.gamma_hat_right
            assert self.contact is not None
            near = self.contact.last_near_s.get(name)
            out.events.append(("alarm_in_contact", name, {"wheel": side, "gamma_hat": gamma, "near_contact_s": near}))
            out.commands.append((name, RearmDiagnosis(wheel)))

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

    def _recoordinate(self, out: Rewiring, leader: str, t: float, speed_factor: float) -> None:
        """The mission from t on at ``speed_factor`` of its speed (§4.2.3; relative to the factor in force)."""
        variant = self.params.ftcc.recoordination
        self._track(out, leader, recoordinated(self._mission, t, 1.0 - speed_factor / self._speed_factor, variant))
        self._speed_factor = speed_factor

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
            if plan.faulty in self.names:  # it goes on with its diagnosed motor driven harder
                out.commands.append((plan.faulty, Accommodate(WHEELS.index(plan.wheel), plan.gamma_hat)))
            if self._pso is not None or self._stopped:  # the team is at rest: slow down once it moves again
                self._deferred_speed = plan.speed_factor
            else:
                self._recoordinate(out, plan.leader, t, plan.speed_factor)
            out.events.append(
                (
                    "decision",
                    plan.faulty,
                    {**decision, "speed_factor": plan.speed_factor, "variant": self.params.ftcc.recoordination},
                )
            )
            return
        real = plan.faulty in self.names
        mission = self._mission_for(plan, t, steps)
        goal: tuple[float, float] | None = None
        if self.params.reconfiguration == "pso":  # the team comes to rest where it is, the faulty robot leaves
            mission = Paused(mission, t, PAUSE_RAMP_S)
            ref, velocity, _ = mission.eval(t)
            heading = math.atan2(velocity[1], velocity[0]) if np.hypot(*velocity) > 0 else poses[plan.leader][2]
            here = current_offsets(plan.slots, (float(ref[0]), float(ref[1]), heading), poses, steps)
            held = replace(plan, slots={n: FormationSlot.from_offset(o) for n, o in here.items()})
            rest, _, _ = mission.eval(t + PAUSE_RAMP_S)  # where the leader will stand
            slots = slot_poses(plan.slots, (float(rest[0]), float(rest[1]), heading))
            clear = self._park_clearance_m()
            choice = self._search(held, mission, poses, steps, slots, clear)
            transition: dict[str, object] = {"check": choice.check.as_dict()}
            if choice.check.ok:
                self._promote(plan, mission, out)
                if plan.leader == self._leader:
                    self._track(out, plan.leader, mission)
                t_plan = t + PAUSE_RAMP_S + self.params.settle_s
                if real and choice.park_goal_m is not None:
                    goal = choice.park_goal_m
                    t_plan = max(t_plan, self._park(plan, t, poses[plan.faulty], goal, out))
                out.follows.update(dict.fromkeys(plan.slots, plan.leader))
                out.commands.extend((n, KeepSlot(slot)) for n, slot in held.slots.items())
                self._pso = PlannedReconfiguration(plan, t_plan, self.params.planning)
            else:
                self._halt(plan, t, steps, out, choice)
        else:
            found = self._choices.pop(id(plan), None)
            choice = found if found is not None else self._search(plan, mission, poses, steps)
            transition = {
                "speed_m_s": {n: list(tr.leg_speeds_m_s) for n, tr in choice.transitions.items()},
                "end_s": choice.end_s,
                "ramps": {n: {"route": r, "delay_s": d} for n, (r, d) in choice.ramps.items()},
                "check": choice.check.as_dict(),
            }
            if choice.check.ok:
                if choice.resume_s is not None:  # the team waits while the faulty robot drives out
                    mission = Paused(mission, t, PAUSE_RAMP_S, choice.resume_s, choice.rate)
                    transition |= {"resume_s": choice.resume_s, "wait_rate": choice.rate}
                    if plan.leader == self._leader:
                        self._track(out, plan.leader, mission)
                self._promote(plan, mission, out)
                if real and choice.park_goal_m is not None:
                    goal = choice.park_goal_m
                    self._park(plan, t, poses[plan.faulty], goal, out)
                out.follows.update(dict.fromkeys(plan.slots, plan.leader))
                out.commands.extend((n, KeepSlot(slot, choice.transitions[n])) for n, slot in plan.slots.items())
                self._completion.start(t, choice.end_s)
            else:
                self._halt(plan, t, steps, out, choice)
        if self.virtual is not None and plan.faulty == self.virtual.robot:
            goal = self.virtual.parked_at_m
        assignment: dict[str, object] = {
            "method": self.params.ftcc.method,
            "leader": plan.leader,
            "labels": plan.slot_labels,
            "slots": {
                n: {"distance_m": s.distance_m, "angle_deg": math.degrees(s.angle_rad)} for n, s in plan.slots.items()
            },
            "mirrored": plan.mirrored,
            "park_goal_m": None if goal is None else [float(goal[0]), float(goal[1])],
        }
        if transition:
            assignment["transition"] = transition
        if plan.cost is not None:
            assignment |= {"cost_m": plan.cost.tolist(), "cost_rows": list(plan.cost_rows)}
        assert plan.G is not None and plan.H is not None and plan.T is not None  # every re-assignment has them
        matrices = {"G": plan.G.tolist(), "H": plan.H.tolist(), "T": plan.T.tolist()}
        events: list[TeamEvent] = [
            ("decision", plan.faulty, {**decision, **matrices}),
            ("assignment", plan.faulty, assignment),
        ]
        out.events[:0] = events  # before the reconfiguration_failed of a halt

    def _mission_for(self, plan: TeamPlan, t: float, steps: Mapping[str, ControlStep]) -> Trajectory:
        """What ``plan``'s leader tracks: the mission, translated to a promoted follower's slot (§4.3.1)."""
        if plan.leader == self._leader:
            return self._mission
        f = steps[plan.leader].fields  # its reference this period: its slot in the old formation
        offset = np.array([f.x_ref, f.y_ref]) - self._mission.eval(t)[0]
        return Translated(self._mission, (float(offset[0]), float(offset[1])))

    def _promote(self, plan: TeamPlan, mission: Trajectory, out: Rewiring) -> None:
        """A follower takes over the mission (§4.3.1)."""
        if plan.leader == self._leader:
            return
        self._mission, self._leader = mission, plan.leader
        out.commands.append((plan.leader, Lead(mission)))
        out.follows[plan.leader] = None

    def _fixed(self, plan: TeamPlan, poses: Mapping[str, Pose]) -> dict[str, Pose]:
        """Robots that stand still during ``plan``'s transition: parked before, or the virtual faulty one."""
        out = {n: poses[n] for n in self.ftcc.out if n != plan.faulty and n in poses}
        if self.virtual is not None and self.virtual.robot in poses:
            out[self.virtual.robot] = poses[self.virtual.robot]
        return out

    def _search(
        self,
        plan: TeamPlan,
        mission: Trajectory,
        poses: Mapping[str, Pose],
        steps: Mapping[str, ControlStep],
        keep_off: Mapping[str, Pose] | None = None,
        keep_off_m: float = 0.0,
    ) -> Transition:
        p = self.params
        fixed = self._fixed(plan, poses)
        return search(
            plan, mission, poses, steps, fixed, p.transition, p.park_distance_m, p.park_speed_m_s, keep_off, keep_off_m
        )

    def _park_clearance_m(self) -> float:
        """How far a robot parked before a planned reconfiguration keeps its body centre from every new
        slot's [m]: the planner's D (as between body centres) with 0.1 m to spare, and beyond the followers'
        impedance avoidance (``avoidance_range_m`` between the bodies' surfaces), which would otherwise hold
        the follower in that slot off it for good."""
        planning = self.params.planning
        d = planning.distance_m + (0.0 if planning.clearance == "bodies" else 2 * BODY_CENTRE_BEHIND_Q_M)
        return max(d + 0.1, self.params.avoidance_range_m + 2 * BODY_RADIUS_M)

    def _chooser(self, t: float, poses: Mapping[str, Pose], steps: Mapping[str, ControlStep]) -> Chooser:
        """Pick the cheapest re-assignment option whose transition is clear (else the least tight one)."""

        def choose(options: list[TeamPlan]) -> int:
            order = sorted(range(len(options)), key=lambda k: options[k].total_cost_m)
            found = {}
            for k in order:
                found[k] = self._search(options[k], self._mission_for(options[k], t, steps), poses, steps)
                if found[k].check.ok:
                    break
            k = next((k for k in found if found[k].check.ok), max(found, key=lambda k: found[k].check.margin_m))
            self._choices[id(options[k])] = found[k]
            return k

        return choose

    def _halt(
        self, plan: TeamPlan, t: float, steps: Mapping[str, ControlStep], out: Rewiring, choice: Transition
    ) -> None:
        """No clear transition: every robot brakes to rest along its own heading over ``PAUSE_RAMP_S`` (the
        same deceleration for all keeps the formation's geometry; following a faulty leader's broadcasts
        would swing the slots round with its yaw) and the team stays there."""
        self._stopped = True
        for name, step in steps.items():
            if name == plan.faulty:
                self._brake(plan, t, step, PAUSE_RAMP_S, out)
            elif name not in self.ftcc.out and step.estimate is not None:
                out.commands.append((name, Track(_braking(step, t, PAUSE_RAMP_S))))
                out.follows[name] = None
        c = choice.check
        reason = (
            f"no transition keeps the footprints apart: {c.pair[0]} and {c.pair[1]} would come "
            f"{c.clearance_m:.3f} m apart at t = {c.t_s:.1f} s ({-c.margin_m:.3f} m inside the margin)"
        )
        out.events.append(("reconfiguration_failed", plan.leader, {"reason": reason, "team": "stopped"}))

    def _park(self, plan: TeamPlan, t: float, pose: Pose, goal: tuple[float, float], out: Rewiring) -> float:
        """Send the faulty robot to ``goal`` [m] at its exit speed, its diagnosed motor accommodated, then zero
        duty from the returned time [s]; it listens to nobody from now on."""
        path = ParkingPath(pose[:2], goal, exit_speed_m_s(plan, self.params.transition, self.params.park_speed_m_s), t)
        hold = path.arrival_s + self.params.park_hold_s
        out.commands.append((plan.faulty, Park(path, hold, WHEELS.index(plan.wheel), plan.gamma_hat)))
        out.follows[plan.faulty] = None
        return hold

    def _brake(self, plan: TeamPlan, t: float, step: ControlStep, ramp_s: float, out: Rewiring) -> None:
        """The faulty robot, out of the formation, brakes to rest along its heading over ``ramp_s`` [s] (its
        diagnosed motor driven 1/(1 − γ̂) harder), and stays there until a plan moves it: with one weak
        motor it cannot follow a turning slot (measured: F1 at γ = 0.75 in the lab triangle veers into the
        leader 2 s after the decision)."""
        path = _braking(step, t, ramp_s)
        out.commands.append((plan.faulty, Park(path, math.inf, WHEELS.index(plan.wheel), plan.gamma_hat)))
        out.follows[plan.faulty] = None

    def _pso_step(self, t: float, poses: dict[str, Pose], out: Rewiring) -> None:
        assert self._pso is not None
        report = self._pso.step(t, poses, list(self.ftcc.out))
        if self._pso.compute_s is not None:
            self.wall_metrics["pso_compute_s"] = self._pso.compute_s
        out.commands.extend(report.commands)
        plan_t = self._pso.plan.t
        if report.finished:  # the followers are in their slots: the leader resumes its mission
            paused = self._mission
            assert isinstance(paused, Paused)
            self._track(out, self._pso.plan.leader, Paused(paused.base, paused.t_stop, paused.ramp_s, t_resume=t))
            self._completion.start(plan_t, t)  # done once every follower holds its new slot
            self._pso = None
            if self._deferred_speed is not None:
                self._recoordinate(out, self._leader, t, self._deferred_speed)
                self._deferred_speed = None
        elif report.failed:  # the team stays stopped, the leader paused for good
            self._pso = None
            self._stopped = True
        out.events.extend(report.events)


def _braking(step: ControlStep, t: float, ramp_s: float) -> Trajectory:
    """A reference that brings the robot to rest along its heading over ``ramp_s`` from t [s]: its
    estimated forward speed ramped to zero (``Paused`` of a straight line), the distance v·ramp/2."""
    assert step.estimate is not None  # a robot told to stop has been tracking
    x, y, yaw = step.estimate
    f = step.fields
    v = max(f.vx_est * math.cos(yaw) + f.vy_est * math.sin(yaw), 0.0) if math.isfinite(f.vx_est) else 0.0
    return Paused(PiecewiseArcs((x, y, yaw), (v,), (0.0,), ramp_s, t), t, ramp_s)


def _reference_error_m(step: ControlStep) -> float | None:
    """Distance [m] from the station's estimate to its reference this period (None: not tracking)."""
    f = step.fields
    error = math.hypot(f.x_est - f.x_ref, f.y_est - f.y_ref)
    return error if math.isfinite(error) else None
