"""A re-assignment on the move that is checked for contact before it is committed (``reconfiguration:
formation``).

The thesis's re-assignment (§4.3) switches every healthy follower to its new slot at once and sends the
faulty robot 45° off its heading, which can drive a follower through the leader (why, the margins and what
was measured: ``docs/decisions.md``, "transition check"). Here the team executive (``controllers.station.team``)
asks :func:`search` for a transition whose forecast (``controllers.reconfiguration.transition_check``) keeps
every pair of footprints apart until the run's end:

- each healthy follower reaches its new slot along a ramp in the (new) leader's frame
  (``controllers.formation.leader_follower.SlotTransition``), from where its reference is now, as fast as its
  speed limit allows with the leader's velocity added (``ramp_speed_m_s``), at most ``speed_m_s``: straight, or,
  when the straight ramp of a follower of the tightest pair is not clear, across the leader's back or front
  (``ROUTES``; a follower crossing from one side of the leader to the other), or started later
  (``RAMP_DELAYS_S``: the faulty robot gets out of the way first);
- the faulty robot drives in a straight line at its exit speed (``exit_speed_m_s``: what its diagnosed
  motor allows) to a parking place; candidates ±45°, ±90° and 0° off its heading (never behind it), the side
  away from the team first (``controllers.fault.ftcc.parking_goal``), at 1, 2 and 3 × ``park_distance_m`` and
  1 to 3 m, nearest first, inside the floor, and finally stopping where it is;
- for each re-assignment option (the new formation and, with ``ftcc.mirror``, its mirror image,
  ``controllers.fault.ftcc``), the first candidate whose forecast is clear is taken.

When none is clear at the team's speed, the same candidates are tried with the team slowed down
(``WAIT_RATES``): the (new) leader's mission runs slower (``Paused`` with a rate) until the faulty robot has
reached its place. When no option and candidate is clear, :func:`search` returns the least tight one, not
``ok``, and the executive stops the team (every robot braking along its heading at the same rate) with a
``reconfiguration_failed`` event.

A planned (chapter-5) reconfiguration uses :func:`search` too, for the faulty robot's way out while the
team comes to rest, its parking place kept off the slots the planner will fill (``keep_off``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from controllers.fault.ftcc import ParkingPath, TeamPlan, parking_goal
from controllers.formation.leader_follower import FormationSlot, SlotTransition, follower_reference, relative_position
from controllers.reconfiguration.footprint import body_centre
from controllers.reconfiguration.transition_check import (
    Clearance,
    forecast_times,
    headings,
    margins,
    slot_xy,
    tightest,
    trajectory_xy,
)
from controllers.station.contract import ControlStep
from controllers.station.planned_reconfiguration import Pose
from controllers.tracking.trajectory import Paused, Trajectory

PAUSE_RAMP_S = 2.0
"""A paused mission comes to rest over this time [s] (0.22 m/s² from 0.43 m/s, well within the LMPC's
1.5 m/s²)."""
WAIT_RATES = (0.5, 0.25, 0.1)
"""Speed factors the team slows to while the faulty robot drives out, tried in turn (not 0: a robot at
rest turns on the spot when it starts again, its formation's slots swinging round with its heading)."""
PARK_ANGLES_DEG = (45.0, -45.0, 90.0, -90.0, 0.0)
"""Parking directions tried, off the robot's heading, positive toward the side away from the team."""
PARK_SCALES = (1.0, 2.0, 3.0)
"""Parking distances tried, in units of ``park_distance_m``..."""
PARK_DISTANCES_M = (1.0, 1.5, 2.0, 2.5, 3.0)
"""... and these [m] (a crowded floor: the lab's circle is swept by the team all round)."""


@dataclass(frozen=True)
class TransitionParams:
    """Settings of the checked transition (module docstring)."""

    speed_m_s: float = 0.4
    """Most speed of a follower's offset in the leader's frame during a slot change [m/s]."""
    speed_limits_m_s: Mapping[str, float] = field(default_factory=dict)
    """Each robot's v_max [m/s] (default 0.5, the tracker's)."""
    exit_share: float = 0.6
    """Share of the faulty robot's derated v_max, (1 − γ̂)·v_max, its way out may take (the rest: room for
    its tracker to correct on the weak motor)."""
    speed_share: float = 0.95
    """Share of v_max a follower may take on its ramp: with the leader's velocity and the formation's turn
    (ω_l × the larger of the ramp's end offsets) added (``ramp_speed_m_s``)."""
    margin_m: float = 0.05
    """Footprint clearance every pair of healthy robots keeps in the forecast [m] (or what it has at the
    decision, if less: a formation that is tighter than this is not made to open up)."""
    exit_margin_m: float = 0.10
    """Clearance the leaving robot keeps from every other [m] (it brakes and turns on a weak motor)."""
    end_s: float = math.inf
    """The run's end [s]: the forecast runs to it (at most ``horizon_s`` past the decision)."""
    horizon_s: float = 120.0
    floor_center_m: tuple[float, float] = (0.0, 0.0)
    floor_half_m: tuple[float, float] = (math.inf, math.inf)
    """Where a parking robot's q may stop [m] (the floor less ``footprint.REACH_M``)."""


@dataclass(frozen=True)
class Transition:
    """The transition chosen for one re-assignment option."""

    transitions: dict[str, SlotTransition]
    """Each healthy follower's ramp to its new slot."""
    park_goal_m: tuple[float, float] | None
    """The faulty robot's parking place (None: virtual, or no clear candidate)."""
    check: Clearance
    """The forecast's tightest moment with that goal (or the best candidate's when none is clear)."""
    end_s: float
    """When the last follower's offset reaches its new slot [s]."""
    resume_s: float | None = None
    """The leader's mission runs at ``rate`` (``Paused``) from the decision until then [s] while the faulty
    robot drives out (None: the team goes on at its speed)."""
    rate: float = 1.0
    ramps: dict[str, tuple[str, float]] = field(default_factory=dict)
    """Each follower's ramp: its route (``straight``, or a detour of ``ROUTES``) and its delay [s]."""


def search(
    plan: TeamPlan,
    mission: Trajectory,
    poses: Mapping[str, Pose],
    steps: Mapping[str, ControlStep],
    fixed: Mapping[str, Pose],
    params: TransitionParams,
    park_distance_m: float,
    park_speed_m_s: float,
    keep_off: Mapping[str, Pose] | None = None,
    keep_off_m: float = 0.0,
) -> Transition:
    """The first clear transition for ``plan`` decided at ``plan.t`` (module docstring).

    keep_off: poses (named) whose body centres the faulty robot's, parked, must stay ``keep_off_m`` from
    (``controllers.reconfiguration.footprint.body_centre``): the slots a planned reconfiguration will bring
    the followers to.
    mission: what the (new) leader will track; poses: the ground station's estimates; steps: this
    period's (for the followers' references); fixed: robots that stand still (parked before, virtual)."""
    t = plan.t
    times = forecast_times(t, min(params.end_s, t + params.horizon_s))
    park_speed_m_s = exit_speed_m_s(plan, params, park_speed_m_s)
    if plan.faulty not in poses or plan.faulty in fixed:  # virtual: nothing leaves
        team = _team_forecast(plan, mission, poses, steps, fixed, params, times, {})
        return team.transition(None, team.check)
    best: Transition | None = None
    kept_off: Clearance | None = None  # the parking place closest to keeping off, when none does
    straight = _team_forecast(plan, mission, poses, steps, fixed, params, times, {})
    exits = []  # (goal, path, the leaving robot's forecast) of each parking place kept off the slots
    for goal in _parking_candidates(poses[plan.faulty], straight.forecast, park_distance_m, params):
        path = ParkingPath(poses[plan.faulty][:2], goal, park_speed_m_s, t)
        leaving = headings(trajectory_xy(path, times), poses[plan.faulty][2])
        parked = body_centre(np.array([goal[0], goal[1], leaving[-1][2]]))  # at the goal
        apart = {n: float(np.hypot(*(parked - body_centre(np.array(g))))) for n, g in (keep_off or {}).items()}
        if apart and (n := min(apart, key=apart.__getitem__)) and apart[n] < keep_off_m:
            if kept_off is None or apart[n] - keep_off_m > kept_off.margin_m:
                kept_off = Clearance(apart[n] - keep_off_m, apart[n], (plan.faulty, f"{n}'s slot"), path.arrival_s)
            continue
        exits.append((goal, path, leaving))
    for rate in (1.0, *WAIT_RATES):  # on the move first; else the team slows down until the robot is out
        for goal, path, leaving in exits:
            resume = None if rate == 1.0 else path.arrival_s + PAUSE_RAMP_S
            team_mission = mission if resume is None else Paused(mission, t, PAUSE_RAMP_S, resume, rate)
            team = _team_forecast(plan, team_mission, poses, steps, fixed, params, times, {plan.faulty: leaving})
            if best is None or team.check.margin_m > best.check.margin_m:
                best = team.transition(goal, team.check, resume, rate)
            if team.check.ok:
                return best
    if best is None:  # every parking place is too close to a slot: refused, the closest named
        assert kept_off is not None
        return straight.transition(None, kept_off)
    return best


@dataclass(frozen=True)
class _TeamForecast:
    """The healthy team's references from the decision on, and its tightest moment."""

    forecast: dict[str, np.ndarray]
    transitions: dict[str, SlotTransition]
    end_s: float
    check: Clearance
    ramps: dict[str, tuple[str, float]]

    def transition(
        self, goal: tuple[float, float] | None, check: Clearance, resume_s: float | None = None, rate: float = 1.0
    ) -> Transition:
        return Transition(self.transitions, goal, check, self.end_s, resume_s, rate, self.ramps)


def _team_forecast(
    plan: TeamPlan,
    mission: Trajectory,
    poses: Mapping[str, Pose],
    steps: Mapping[str, ControlStep],
    fixed: Mapping[str, Pose],
    params: TransitionParams,
    times: np.ndarray,
    leaving: Mapping[str, np.ndarray],
) -> _TeamForecast:
    """The leader on ``mission``, every healthy follower ramping to its new slot, the fixed robots and the
    ``leaving`` one's forecast poses. A follower of the tightest pair whose ramp is not clear is re-routed
    (across the leader's back or front: ``ROUTES``) or, when that does not help, starts its ramp later
    (``RAMP_DELAYS_S``: the leaving robot gets out of the way first), one follower at a time."""
    leader = headings(trajectory_xy(mission, times), poses[plan.leader][2])
    # the leader's velocity once a slowed team has slowed (the ramps mostly run after that)
    _, velocity, accel = mission.eval(plan.t + (PAUSE_RAMP_S if isinstance(mission, Paused) else 0.0))
    speed2 = float(np.dot(velocity, velocity))
    turn = abs(float(velocity[0] * accel[1] - velocity[1] * accel[0])) / speed2 if speed2 > 1e-12 else 0.0
    starts = current_offsets(plan.slots, (*leader[0, :2], leader[0, 2]), poses, steps)
    ramps = dict.fromkeys(plan.slots, ("straight", 0.0))

    def forecast(choice: dict[str, tuple[str, float]]) -> _TeamForecast:
        return _forecast_ramps(plan, leader, velocity, turn, starts, choice, poses, fixed, leaving, params, times)

    best = forecast(ramps)
    for _ in range(2 * len(plan.slots)):
        if best.check.ok:
            break
        movable = [n for n in best.check.pair if n in ramps and ramps[n] == ("straight", 0.0)]
        if not movable:
            break
        name = movable[0]
        options = [(r, 0.0) for r in ROUTES] + [(route, d) for d in RAMP_DELAYS_S for route in ("straight", *ROUTES)]
        found = max((forecast(ramps | {name: o}) for o in options), key=lambda f: f.check.margin_m)
        if found.check.margin_m <= best.check.margin_m:
            break
        best, ramps = found, found.ramps
    return best


RAMP_DELAYS_S = (2.0, 4.0, 8.0)
"""Later starts of a follower's ramp [s], tried when no route is clear at once."""
ROUTES = ("behind", "ahead")
"""Detours of a slot ramp: across the leader's back, or its front, ``ROUTE_CLEAR_M`` from its q."""
ROUTE_CLEAR_M = 0.8
"""How far behind (ahead of) the leader's q a detour crosses [m]: its rear 0.38 m + a follower's front
0.10 m + 0.32 m of room (ahead: its front 0.10 m + a follower's rear 0.38 m + 0.32 m)."""


def _via(route: str, start: np.ndarray, end: np.ndarray) -> tuple[tuple[float, float], ...]:
    if route == "straight":
        return ()
    x = min(start[0], end[0], -ROUTE_CLEAR_M) if route == "behind" else max(start[0], end[0], ROUTE_CLEAR_M)
    return ((float(x), float(start[1])), (float(x), float(end[1])))


def _forecast_ramps(
    plan: TeamPlan,
    leader: np.ndarray,
    velocity: np.ndarray,
    turn_rad_s: float,
    starts: Mapping[str, np.ndarray],
    ramps: Mapping[str, tuple[str, float]],
    poses: Mapping[str, Pose],
    fixed: Mapping[str, Pose],
    leaving: Mapping[str, np.ndarray],
    params: TransitionParams,
    times: np.ndarray,
) -> _TeamForecast:
    """The forecast with each follower's (route, delay) of ``ramps``, and its tightest moment; velocity
    [m/s] and turn_rad_s [rad/s]: the leader's at the decision."""
    forecast = {plan.leader: leader}
    transitions = {}
    c, s = math.cos(leader[0, 2]), math.sin(leader[0, 2])
    for name, slot in plan.slots.items():
        start = starts[name]
        route, delay = ramps[name]
        via = _via(route, start, slot.offset_m)
        corners = [start, *(np.array(v) for v in via), slot.offset_m]
        reach = max(float(np.hypot(*start)), float(np.hypot(*slot.offset_m)))
        limit = params.speed_share * params.speed_limits_m_s.get(name, 0.5) - turn_rad_s * reach
        speeds = []
        for a, b in zip(corners, corners[1:]):  # each leg as fast as the follower's speed limit allows
            move = b - a
            direction = np.array([c * move[0] - s * move[1], s * move[0] + c * move[1]]) / max(np.hypot(*move), 1e-9)
            speeds.append(min(ramp_speed_m_s(velocity, direction, limit), params.speed_m_s))
        start_m = (float(start[0]), float(start[1]))
        transitions[name] = SlotTransition(start_m, plan.t + delay, min(speeds), via, tuple(speeds))
        forecast[name] = headings(slot_xy(leader, slot, transitions[name], times), poses[name][2])
    for name, pose in fixed.items():
        forecast[name] = np.tile(np.asarray(pose, dtype=float), (len(times), 1))
    end = max((tr.end_s(plan.slots[n]) for n, tr in transitions.items()), default=plan.t)
    names = sorted(forecast)
    need = margins(forecast, [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]], params.margin_m)
    both = {**forecast, **leaving}
    for gone in leaving:
        need |= margins(both, [(gone, n) for n in names], params.exit_margin_m)
    return _TeamForecast(forecast, transitions, end, tightest(both, times, need), dict(ramps))


def current_offsets(
    names: Iterable[str], leader: Pose, poses: Mapping[str, Pose], steps: Mapping[str, ControlStep]
) -> dict[str, np.ndarray]:
    """Where each follower's reference is now in the frame of ``leader`` (x, y, yaw of the new leader's
    reference) [m] (its estimate where it has no reference)."""
    out = {}
    for name in names:
        f = steps[name].fields
        ref = (f.x_ref, f.y_ref) if math.isfinite(f.x_ref) else poses[name][:2]
        out[name] = relative_position(leader[:2], float(leader[2]), ref)
    return out


def slot_poses(slots: Mapping[str, FormationSlot], leader: Pose) -> dict[str, Pose]:
    """The world poses [m, m, rad] of ``slots`` around a leader at rest at ``leader`` (its heading)."""
    out = {}
    for name, slot in slots.items():
        p, _ = follower_reference(leader[:2], (0.0, 0.0), leader[2], 0.0, slot)
        out[name] = (float(p[0]), float(p[1]), leader[2])
    return out


def exit_speed_m_s(plan: TeamPlan, params: TransitionParams, park_speed_m_s: float) -> float:
    """The faulty robot's speed on its way out [m/s]: the park speed, or what its diagnosed motor allows."""
    limit = params.exit_share * (1.0 - plan.gamma_hat) * params.speed_limits_m_s.get(plan.faulty, 0.5)
    return min(park_speed_m_s, max(limit, MIN_RAMP_SPEED_M_S / 2))


MIN_RAMP_SPEED_M_S = 0.05
"""Slowest ramp [m/s] (a leader at the followers' speed limit leaves no room: they catch up this slowly)."""


def ramp_speed_m_s(leader_velocity: np.ndarray, direction: np.ndarray, limit_m_s: float) -> float:
    """The largest s [m/s] with |ṗ_l + s·d| ≤ ``limit_m_s``: a follower whose offset moves at s along the
    world direction d (unit) while the leader moves at ṗ_l stays within its speed limit (no less than
    ``MIN_RAMP_SPEED_M_S``)."""
    along = float(np.dot(leader_velocity, direction))
    disc = along * along - float(np.dot(leader_velocity, leader_velocity)) + limit_m_s * limit_m_s
    return max(-along + math.sqrt(disc), MIN_RAMP_SPEED_M_S) if disc >= 0.0 else MIN_RAMP_SPEED_M_S


def _parking_candidates(
    pose: Pose, forecast: Mapping[str, np.ndarray], park_distance_m: float, params: TransitionParams
) -> list[tuple[float, float]]:
    """Parking places to try, in order (module docstring); the last one is where the robot is."""
    x, y, yaw = pose
    team = np.array([p[0, :2] for p in forecast.values()])
    preferred = parking_goal(pose, team, 1.0) - (x, y)
    side = 1.0 if math.cos(yaw) * preferred[1] - math.sin(yaw) * preferred[0] > 0.0 else -1.0
    out = []
    distances = (
        sorted({s * park_distance_m for s in PARK_SCALES} | set(PARK_DISTANCES_M)) if park_distance_m > 0 else []
    )
    for distance in distances:
        for angle in PARK_ANGLES_DEG:
            a = yaw + side * math.radians(angle)
            gx, gy = x + distance * math.cos(a), y + distance * math.sin(a)
            inside = all(
                abs(g - c) <= h for g, c, h in zip((gx, gy), params.floor_center_m, params.floor_half_m, strict=True)
            )
            if inside:
                out.append((gx, gy))
    out.append((x, y))
    return out
