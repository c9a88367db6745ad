"""Scenario schema, part 2: the experiment. Sensor and link profiles, the FTCC block, timing, metrics
windows and the :class:`Scenario` itself with its cross-field checks."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

from pydantic import Field, model_validator

from controllers.assignment import FORMATION_LIBRARY, formation_slots
from controllers.qgv import Wheel
from twin.lab.mocap import PROFILES as MOCAP_PROFILES
from twin.lab.mocap import MocapParams
from twin.lab.radio import PROFILES as RADIO_PROFILES
from twin.lab.radio import RadioParams
from twin.scenario.aerial import AerialCfg, FireCfg
from twin.scenario.arenas import floor
from twin.scenario.hardware import HardwareCfg, merged
from twin.scenario.robots import (
    MAX_REFERENCE_SPEED_M_S,
    MAX_TIME_S,
    ExternalCfg,
    FaultCfg,
    FormationCfg,
    ObstacleCfg,
    PythonCfg,
    RobotCfg,
    Time,
    TrackingCfg,
    Vec2,
    _Strict,
)


# ---------------------------------------------------------------------------------- sensors and links
class MocapOverrides(_Strict):
    """Fields that override the selected OptiTrack profile (see ``twin.lab.mocap.MocapParams``)."""

    rate_hz: float | None = Field(default=None, gt=0)
    latency_s: float | None = Field(default=None, ge=0, le=MAX_TIME_S)
    pos_noise_std_m: float | None = Field(default=None, ge=0)
    yaw_noise_std_rad: float | None = Field(default=None, ge=0)
    dropout_enter_prob: float | None = Field(default=None, ge=0, le=1)
    dropout_exit_prob: float | None = Field(default=None, gt=0, le=1)


class RadioOverrides(_Strict):
    """Fields that override the selected radio profile (see ``twin.lab.radio.RadioParams``)."""

    delay_s: float | None = Field(default=None, ge=0, le=MAX_TIME_S)
    loss_prob: float | None = Field(default=None, ge=0, lt=1)
    p_good_to_bad: float | None = Field(default=None, ge=0, le=1)
    p_bad_to_good: float | None = Field(default=None, gt=0, le=1)


class VirtualFaultCfg(_Strict):
    """A team member that exists only on paper (thesis §5.4: three real robots "plus a virtual faulty
    one"): it holds ``slot_m`` [m] (leader frame) in the formation until ``t_s`` [s], when a severe fault
    of γ = ``gamma`` on its ``wheel`` is reported to the supervisor as if its own FDD had diagnosed it;
    it is then out of the formation, stopped at ``parked_at_m`` [m] (world frame), a fixed obstacle for
    the chapter-5 planner. No body, no logs: it appears in ``events.jsonl`` only."""

    robot: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    slot_m: Vec2
    t_s: Time
    wheel: Wheel = "right"
    gamma: float = Field(default=0.9, gt=0, le=1)
    parked_at_m: Vec2


class FTCCCfg(_Strict):
    """The chapter-4 FTCC supervisor (``controllers.ftcc``, Algorithm 4.1): decision on the first detection
    of each robot's FDD (``fdd: true`` on the trackers), then re-assignment or re-coordination.

    ``hungarian`` needs the new formation: ``new_slots_m`` (leader frame [m], named S1, S2, … in order)
    or a ``new_shape`` of Fig. 4.6's library (``controllers.assignment.FORMATION_LIBRARY``) with
    ``new_spacing_m``. The leaving robot drives ``park_distance_m`` at ``park_speed_m_s`` 45° off its
    heading away from the team, then stops (``park_distance_m: 0`` stops it where it is)."""

    method: Literal["graph", "hungarian"] = "hungarian"
    new_slots_m: list[Vec2] = Field(default_factory=list)
    new_shape: str | None = None
    new_spacing_m: float = Field(default=1.0, gt=0)
    recoordination: Literal["time_scaling", "state_scaling"] = "time_scaling"
    diagnosis_window_s: float = Field(default=0.5, ge=0, le=MAX_TIME_S)
    park_distance_m: float = Field(default=1.0, ge=0)
    park_speed_m_s: float = Field(default=0.1, gt=0)
    done_tolerance_m: float = Field(default=0.1, gt=0)
    # not within that this long [s] after the slot ramps end: reconfiguration_failed with each residual
    done_timeout_s: float = Field(default=60.0, gt=0, le=MAX_TIME_S)
    # how the healthy followers reach their new slots: "formation" (the formation controller drives them
    # there) or "pso" (chapter 5: the team stops, CPTD + PSO plans minimum-time paths, the followers track
    # them, then the formation controller takes over and the leader resumes)
    reconfiguration: Literal["formation", "pso"] = "formation"
    # "formation": the followers' slot changes ramp in the leader's frame at most this fast [m/s] (and
    # within each follower's v_max), checked for contact before they are committed
    # (controllers.station.moving_reconfiguration)
    transition_speed_m_s: float = Field(default=0.4, gt=0, le=MAX_REFERENCE_SPEED_M_S)
    # hungarian: the new formation's mirror image is an option too (the cheaper clear one is taken)
    mirror: bool = False
    pso_intervals: int = Field(default=2, ge=1, le=10)
    pso_safety_distance_m: float = Field(default=0.5, gt=0)
    # what the planner keeps apart: "bodies" (footprint circles, 2·R + pso_body_margin_m between body
    # centres: contact-free whatever the headings) or "points" (the thesis: pso_safety_distance_m between q)
    pso_clearance: Literal["bodies", "points"] = "bodies"
    pso_body_margin_m: float = Field(default=0.08, ge=0, le=2)
    pso_settle_s: float = Field(default=4.0, ge=0, le=MAX_TIME_S)
    virtual_fault: VirtualFaultCfg | None = None


class CriterionCfg(_Strict):
    """An acceptance criterion on one metric of ``metrics.json``: ``min`` ≤ value ≤ ``max`` (either may be
    omitted, not both)."""

    min: float | None = None
    max: float | None = None

    @model_validator(mode="after")
    def _bounded(self) -> CriterionCfg:
        if self.min is None and self.max is None:
            raise ValueError("give min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min ({self.min}) is above max ({self.max})")
        return self


class TimingCfg(_Strict):
    physics_dt_s: float = Field(default=0.001, gt=0, le=0.01)
    control_period_s: float = Field(default=0.05, gt=0, le=MAX_TIME_S)


class MetricsCfg(_Strict):
    tracking_from_s: float = Field(default=5.0, ge=0, le=MAX_TIME_S)
    # formation errors are RMS over t ≥ formation_from_s (the settled part of the run)
    formation_from_s: float = Field(default=10.0, ge=0, le=MAX_TIME_S)
    # with a fault: formation errors "before" end at the first injected fault; "after" errors (against the
    # slots in force after the FTCC decision) are RMS over t ≥ decision + after_decision_s
    after_decision_s: float = Field(default=15.0, ge=0, le=MAX_TIME_S)


# -------------------------------------------------------------------------------------------- scenario
class Scenario(_Strict):
    id: str = Field(pattern=r"^[a-z0-9_]+$")
    description: str
    thesis_section: str | None = None
    duration_s: float = Field(gt=0, le=MAX_TIME_S)
    seed: int = Field(default=0, ge=0)
    plant: Literal["mujoco", "kinematic"] = "mujoco"
    sensors: Literal["ideal", "lab"] = "ideal"
    arena: Literal["lab", "field"] = "lab"
    # sliding friction of the drive tyres on the floor (model default 0.9, models/qgv/README.md)
    tyre_floor_friction: float | None = Field(default=None, gt=0, le=3)
    # the FDD takes no evidence from a robot whose footprint comes this close [m] to another's (by the
    # ground station's estimates), nor for 1 s after (controllers.station.contact_watch); 0: no gate
    fdd_contact_gate_m: float = Field(default=0.05, ge=0, le=1)
    timing: TimingCfg = TimingCfg()
    mocap: MocapOverrides = MocapOverrides()
    radio: RadioOverrides = RadioOverrides()
    # the leader's state broadcast to its followers (defaults: the same profile as the command radio)
    team_link: RadioOverrides = RadioOverrides()
    # the team's true hardware where it differs from the nominal QGV; a robot's own ``hardware`` overrides it
    # key by key (twin.scenario.hardware)
    hardware: HardwareCfg | None = None
    robots: list[RobotCfg] = Field(min_length=1)
    faults: list[FaultCfg] = Field(default_factory=list)
    obstacles: list[ObstacleCfg] = Field(default_factory=list)
    ftcc: FTCCCfg | None = None
    aerial: AerialCfg | None = None
    """UAVs carried by the robots (the fire mission, ``twin.scenario.aerial``)."""
    fire: FireCfg | None = None
    # the robots' firmware: no command received over the radio for this long [s] → motors stop (duty 0)
    # until the next one; none: no watchdog (twin serve arms one, docs/serve.md)
    watchdog_s: float | None = Field(default=None, gt=0, le=MAX_TIME_S)
    metrics: MetricsCfg = MetricsCfg()
    # what a run must show to pass: {metric of metrics.json: {min, max}}; twin run reports acceptance.<metric>
    # and acceptance_passed, twin sweep the pass rate (a metric a run does not have fails its criterion)
    acceptance: dict[str, CriterionCfg] = Field(default_factory=dict)
    notes: str | None = None

    @model_validator(mode="after")
    def _consistency(self) -> Scenario:
        names = [r.name for r in self.robots]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise ValueError(f"robots.{i}.name: {name!r} is used twice")
        for i, f in enumerate(self.faults):
            if f.robot not in names:
                raise ValueError(f"faults.{i}.robot: {f.robot!r} is not a robot of the scenario ({', '.join(names)})")
        for i, r in enumerate(self.robots):
            c = r.controller
            if isinstance(c, FormationCfg) and (c.leader not in names or c.leader == r.name):
                raise ValueError(
                    f"robots.{i}.controller.leader: {c.leader!r} is not another robot of the scenario "
                    f"({', '.join(names)})"
                )
            if isinstance(c, FormationCfg) and isinstance(self.robots[names.index(c.leader)].controller, ExternalCfg):
                raise ValueError(
                    f"robots.{i}.controller.leader: {c.leader!r} is driven by an external ground station, whose "
                    "team link the twin does not carry: make this follower external too"
                )
        if self.ftcc is not None:
            self._check_ftcc(self.ftcc, names)
        if self.aerial is not None:
            self._check_aerial(self.aerial, names)
        obstacle_names = [o.name for o in self.obstacles]
        for i, name in enumerate(obstacle_names):
            if name in obstacle_names[:i]:
                raise ValueError(f"obstacles.{i}.name: {name!r} is used twice")
        self._check_floor()
        dt = self.timing.physics_dt_s
        mocap, radio = self.mocap_params(), self.radio_params()  # the profile with the overrides applied
        checks = {
            "timing.control_period_s": self.timing.control_period_s,
            "mocap.latency_s": mocap.latency_s,
            "radio.delay_s": radio.delay_s,
            "team_link.delay_s": self.team_link_params().delay_s,
            "mocap.rate_hz (as a period)": 1.0 / mocap.rate_hz,
            **({} if self.watchdog_s is None else {"watchdog_s": self.watchdog_s}),
        }
        for key, value in checks.items():
            ensure_multiple(value, dt, key)
        return self

    def _check_floor(self) -> None:
        """Starts, obstacles, reference paths and the FTCC's parking place on the arena's floor; slots no
        longer than the floor is across."""
        fl = floor(self.arena)
        where = fl.describe()

        def on_floor(key: str, points: list[tuple[float, float]]) -> None:
            for x, y in points:
                if not fl.contains(x, y):
                    raise ValueError(f"{key}: ({x:g}, {y:g}) m is outside {where}")

        def within(key: str, length: float) -> None:
            if length > fl.diagonal_m:
                raise ValueError(f"{key}: {length:g} m is longer than {where} is across ({fl.diagonal_m:.2f} m)")

        for i, r in enumerate(self.robots):
            on_floor(f"robots.{i}.start", [(r.start.x_m, r.start.y_m)])
            c = r.controller
            if isinstance(c, TrackingCfg | PythonCfg | ExternalCfg) and c.trajectory is not None:
                on_floor(f"robots.{i}.controller.trajectory", c.trajectory.extremes_m())
            elif isinstance(c, FormationCfg):
                within(f"robots.{i}.controller.distance_m", c.distance_m)
        for i, o in enumerate(self.obstacles):
            on_floor(f"obstacles.{i}.center_m", [o.center_m])
        if self.aerial is not None:
            on_floor("aerial.search_path_m", list(self.aerial.search_path_m))
        if self.fire is not None:
            on_floor("fire.ignition_m", [self.fire.ignition_m])
        if self.ftcc is not None:
            for k, slot in enumerate(self.ftcc_slots()):
                within(f"ftcc.new_slots_m.{k}", math.hypot(*slot))
            if (v := self.ftcc.virtual_fault) is not None:
                on_floor("ftcc.virtual_fault.parked_at_m", [v.parked_at_m])
                within("ftcc.virtual_fault.slot_m", math.hypot(*v.slot_m))

    def _check_aerial(self, aerial: AerialCfg, names: list[str]) -> None:
        """UAVs fly on the physics plant, from robots of the scenario, on the tick grid; a fire to find."""
        if self.plant != "mujoco":
            raise ValueError(f"aerial: UAVs fly on the physics plant only (plant: {self.plant!r})")
        if self.fire is None:
            raise ValueError("aerial: the mission searches for a fire: give fire")
        for i, u in enumerate(aerial.uavs):
            if u.carrier not in names:
                raise ValueError(f"aerial.uavs.{i}.carrier: {u.carrier!r} is not a robot of the scenario ({names})")
            if u.name in names:
                raise ValueError(f"aerial.uavs.{i}.name: {u.name!r} is already a robot's name")
        ensure_multiple(1.0 / aerial.control_rate_hz, self.timing.physics_dt_s, "aerial.control_rate_hz (as a period)")
        ensure_multiple(1.0 / aerial.camera.rate_hz, self.timing.physics_dt_s, "aerial.camera.rate_hz (as a period)")
        ratio = aerial.control_rate_hz / aerial.camera.rate_hz  # the cameras are read in a control period
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(
                f"aerial.camera.rate_hz: {aerial.camera.rate_hz:g} Hz does not divide the UAVs' control rate "
                f"aerial.control_rate_hz ({aerial.control_rate_hz:g} Hz): a camera frame is taken in a control period"
            )

    def _check_ftcc(self, ftcc: FTCCCfg, names: list[str]) -> None:
        """A star formation led by robots[0] (Algorithm 4.1), and a new formation for one robot fewer."""
        followers = names[1:]
        if (v := ftcc.virtual_fault) is not None:
            if v.robot in names:
                raise ValueError(f"ftcc.virtual_fault.robot: {v.robot!r} is a real robot (robots: {names})")
            if ftcc.method != "hungarian":
                raise ValueError(
                    "ftcc.virtual_fault: needs method hungarian (the graph reconfigurations "
                    "place every follower by its label)"
                )
            followers = followers + [v.robot]
        if not isinstance(self.robots[0].controller, TrackingCfg):
            raise ValueError(f"ftcc: robots.0 ({names[0]!r}) must be a trajectory_tracking leader")
        for i, r in enumerate(self.robots[1:], start=1):
            if not isinstance(r.controller, FormationCfg) or r.controller.leader != names[0]:
                raise ValueError(f"ftcc: robots.{i} ({r.name!r}) must be a formation follower of {names[0]!r}")
            if r.controller.law != "lmpc":
                raise ValueError(
                    f"ftcc: robots.{i}.controller.law: {r.controller.law!r}: the FTCC supervisor "
                    "re-targets followers (promotion, parking, planned paths), which only the "
                    "trajectory-tracking law 'lmpc' can follow"
                )
        if ftcc.method == "hungarian":
            if ftcc.new_shape is not None:
                shapes = FORMATION_LIBRARY.get(len(followers), {})
                if ftcc.new_shape not in shapes:
                    raise ValueError(
                        f"ftcc.new_shape: {ftcc.new_shape!r} is not a {len(followers)}-robot shape "
                        f"of the library ({sorted(shapes)})"
                    )
            elif len(ftcc.new_slots_m) != len(followers) - 1:
                raise ValueError(
                    f"ftcc.new_slots_m: {len(ftcc.new_slots_m)} slots given; after one fault "
                    f"{len(followers) - 1} followers need a slot (or give ftcc.new_shape)"
                )

    def ftcc_slots(self) -> tuple[tuple[float, float], ...]:
        """The new formation's follower slots [m] in the leader's frame (``ftcc.new_slots_m`` or the shape)."""
        f = self.ftcc
        if f is None or f.method != "hungarian":
            return ()
        if f.new_shape is not None:  # the team after the fault: one robot fewer (the virtual one, if any)
            n_after = len(self.robots) - (f.virtual_fault is None)
            return tuple(map(tuple, formation_slots(n_after, f.new_shape, f.new_spacing_m)))
        return tuple(f.new_slots_m)

    def mocap_params(self) -> MocapParams:
        """The OptiTrack profile named by ``sensors`` with the ``mocap`` overrides applied."""
        return dataclasses.replace(MOCAP_PROFILES[self.sensors], **self.mocap.model_dump(exclude_none=True))

    def radio_params(self) -> RadioParams:
        """The radio profile that goes with ``sensors``, with the ``radio`` overrides applied."""
        return dataclasses.replace(RADIO_PROFILES[self.sensors], **self.radio.model_dump(exclude_none=True))

    def team_link_params(self) -> RadioParams:
        """The leader → follower broadcast link: the same profile, with the ``team_link`` overrides."""
        return dataclasses.replace(RADIO_PROFILES[self.sensors], **self.team_link.model_dump(exclude_none=True))

    def hardware_of(self, robot: str) -> HardwareCfg:
        """The robot's resolved hardware: nominal, then ``tyre_floor_friction``, the team's, its own."""
        own = next(r.hardware for r in self.robots if r.name == robot)
        return merged(self.hardware, own, self.tyre_floor_friction)

    def leader_of(self, robot: str) -> str | None:
        """The robot whose broadcast ``robot`` follows, or None."""
        c = next(r.controller for r in self.robots if r.name == robot)
        return c.leader if isinstance(c, FormationCfg) else None

    @property
    def robot_names(self) -> list[str]:
        return [r.name for r in self.robots]


def ensure_multiple(value: float, dt: float, key: str) -> int:
    """Return ``value / dt`` as an integer, or raise if it is not one (the loop runs on a tick grid)."""
    ticks = value / dt
    if not math.isfinite(ticks) or ticks > 1e12:  # beyond any run the loop could step
        raise ValueError(f"{key} = {value} s is not a usable multiple of the physics step {dt} s")
    n = round(ticks)
    if abs(n * dt - value) > 1e-9 * max(1.0, abs(value)):
        raise ValueError(f"{key} = {value} s is not an integer multiple of the physics step {dt} s")
    return n
