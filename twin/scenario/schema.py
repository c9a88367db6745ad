"""Scenario schema, part 2: the experiment. Sensor and link profiles, timing, metrics windows and the
:class:`Scenario` itself with its cross-field checks (the FTCC block is ``twin.scenario.ftcc``)."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

from pydantic import Field, model_validator

from controllers.fault.assignment import FORMATION_LIBRARY, formation_slots
from twin.lab.mocap import PROFILES as MOCAP_PROFILES
from twin.lab.mocap import MocapParams
from twin.lab.radio import PROFILES as RADIO_PROFILES
from twin.lab.radio import RadioParams
from twin.scenario.aerial import AerialCfg, FireCfg
from twin.scenario.arenas import floor
from twin.scenario.ftcc import FTCCCfg
from twin.scenario.hardware import HardwareCfg, merged
from twin.scenario.robots import ExternalCfg, FaultCfg, FormationCfg, ObstacleCfg, PythonCfg, RobotCfg, TrackingCfg
from twin.scenario.strict import MAX_TIME_S, Strict

_Strict = Strict


# ---------------------------------------------------------------------------------- sensors and links
class MocapOverrides(_Strict):
    """Fields that override the selected OptiTrack profile (see ``twin.lab.mocap.MocapParams``)."""

    rate_hz: float | None = Field(default=None, gt=0)
    """Frame rate of the motion capture [Hz]; its period a whole number of physics steps. None: the profile's,
    100 Hz (the V100:R2's 100 FPS, thesis §2.7.3)."""
    latency_s: float | None = Field(default=None, ge=0, le=MAX_TIME_S)
    """Capture-to-controller latency [s], a whole number of physics steps. None: the profile's (ideal 0; lab
    0.010 s, assumption: camera exposure + Motive + NatNet transport)."""
    pos_noise_std_m: float | None = Field(default=None, ge=0)
    """Std of the Gaussian noise on x, y and z [m]. None: the profile's (ideal 0; lab 0.001 m, comparable
    systems' 1–2 mm dynamic accuracy)."""
    yaw_noise_std_rad: float | None = Field(default=None, ge=0)
    """Std of the Gaussian noise on yaw [rad]. None: the profile's (ideal 0; lab 0.2° = 0.0035 rad,
    assumption: 1 mm marker noise over a ~0.3 m marker baseline)."""
    dropout_enter_prob: float | None = Field(default=None, ge=0, le=1)
    """Per-frame probability (0–1) that a tracked rigid body is lost. None: the profile's (ideal 0; lab
    0.00202, assumption: 1 % of frames lost)."""
    dropout_exit_prob: float | None = Field(default=None, gt=0, le=1)
    """Per-frame probability (0–1] that a lost rigid body is tracked again: bursts of 1/p frames on average.
    None: the profile's (ideal 1; lab 0.2, assumption: bursts of 5 frames)."""


class RadioOverrides(_Strict):
    """Fields that override the selected radio profile (see ``twin.lab.radio.RadioParams``)."""

    delay_s: float | None = Field(default=None, ge=0, le=MAX_TIME_S)
    """One-way delay from send to arrival [s], a whole number of physics steps. None: the profile's (ideal 0;
    lab 0.02 s, assumption: 802.11 + the QuaRC stack between the ground-station PC and the Gumstix)."""
    loss_prob: float | None = Field(default=None, ge=0, lt=1)
    """Probability [0, 1) that a packet is lost while the channel is Good (i.i.d. per packet). None: the
    profile's (ideal 0; lab 0.01, assumption: a lightly loaded indoor WLAN)."""
    p_good_to_bad: float | None = Field(default=None, ge=0, le=1)
    """Per-packet probability (0–1) that the channel enters the Bad, burst-loss, state (Gilbert–Elliott).
    None: the profile's, 0 (no bursts)."""
    p_bad_to_good: float | None = Field(default=None, gt=0, le=1)
    """Per-packet probability (0–1] that the channel leaves the Bad state: bursts of 1/p packets on average.
    None: the profile's, 1."""


class CriterionCfg(_Strict):
    """An acceptance criterion on one metric of ``metrics.json``: ``min`` ≤ value ≤ ``max`` (either may be
    omitted, not both)."""

    min: float | None = None
    """The lowest passing value of the metric, in the metric's own unit; none: no lower bound."""
    max: float | None = None
    """The highest passing value of the metric, in the metric's own unit; none: no upper bound."""

    @model_validator(mode="after")
    def _bounded(self) -> CriterionCfg:
        if self.min is None and self.max is None:
            raise ValueError("give min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min ({self.min}) is above max ({self.max})")
        return self


class TimingCfg(_Strict):
    physics_dt_s: float = Field(default=0.001, gt=0, le=0.01)
    """The MuJoCo physics step [s]: every period and delay of the scenario must be a whole number of it.
    Default 1 ms (project convention, model card models/qgv/README.md; 2 ms is tested too)."""
    control_period_s: float = Field(default=0.05, gt=0, le=MAX_TIME_S)
    """T_s: the ground station's control period [s]. Default 50 ms (thesis Table 3.1)."""


class MetricsCfg(_Strict):
    tracking_from_s: float = Field(default=5.0, ge=0, le=MAX_TIME_S)
    """Tracking errors (``tracking_rmse_m``, ``max_tracking_error_m``) are taken over t ≥ tracking_from_s [s],
    past the start-up transient, and up to the first FTCC decision."""
    formation_from_s: float = Field(default=10.0, ge=0, le=MAX_TIME_S)
    """Formation errors are RMS over t ≥ formation_from_s [s] (the settled part of the run)."""
    after_decision_s: float = Field(default=15.0, ge=0, le=MAX_TIME_S)
    """With a fault: formation errors "before" end at the first injected fault; "after" errors (against the
    slots in force after the FTCC decision) are RMS over t ≥ decision + after_decision_s [s]."""


# -------------------------------------------------------------------------------------------- scenario
class Scenario(_Strict):
    id: str = Field(pattern=r"^[a-z0-9_]+$")
    """The scenario's id (lower case, digits, _): a run goes to ``<out>/<id>/``."""
    description: str
    """What the experiment is; its first line is what ``twin list`` shows."""
    thesis_section: str | None = None
    """The thesis section the scenario reproduces (e.g. "3.6.1"); none for a validation run."""
    duration_s: float = Field(gt=0, le=MAX_TIME_S)
    """Simulated length of the run [s], at most an hour."""
    seed: int = Field(default=0, ge=0)
    """The run's seed (≥ 0): every random component (mocap, each radio link, sensor faults, the PSO swarm)
    draws its own stream from it (``twin.lab.rng``), so a seed reproduces a run."""
    plant: Literal["mujoco", "kinematic"] = "mujoco"
    """The plant: "mujoco", the physics twin; "kinematic", the thesis's ideal unicycle (it ignores the
    mechanical ``hardware`` keys; UAVs need the physics plant)."""
    sensors: Literal["ideal", "lab"] = "ideal"
    """The OptiTrack and radio profile (``twin.lab.mocap``, ``twin.lab.radio``): "ideal", what the thesis
    simulated; "lab", latency, noise, dropouts and packet loss. ``mocap``, ``radio``, ``team_link`` override it."""
    arena: Literal["lab", "field"] = "lab"
    """The world: "lab", the OptiTrack lab (6 × 6 m); "field", the open field (200 × 200 m). Starts, paths,
    obstacles and slots must lie on its floor."""
    tyre_floor_friction: float | None = Field(default=None, gt=0, le=3)
    """Sliding friction of the drive tyres on the floor, the default of every robot's ``hardware.tyre_friction``;
    none: the model default 0.9 (models/qgv/README.md)."""
    fdd_contact_gate_m: float = Field(default=0.05, ge=0, le=1)
    """The FDD takes no evidence from a robot whose footprint comes this close [m] to another's (by the ground
    station's estimates), nor for 1 s after (controllers.station.contact_watch); 0: no gate."""
    timing: TimingCfg = TimingCfg()
    """The physics step and the ground station's control period."""
    mocap: MocapOverrides = MocapOverrides()
    """Overrides of the OptiTrack profile named by ``sensors``, key by key."""
    radio: RadioOverrides = RadioOverrides()
    """Overrides of the command radio (ground station → each robot) of the ``sensors`` profile, key by key."""
    team_link: RadioOverrides = RadioOverrides()
    """The leader's state broadcast to its followers (defaults: the same profile as the command radio)."""
    hardware: HardwareCfg | None = None
    """The team's true hardware where it differs from the nominal QGV; a robot's own ``hardware`` overrides it
    key by key (twin.scenario.hardware)."""
    robots: list[RobotCfg] = Field(min_length=1)
    """The team (at least one robot, names unique); with ``ftcc``, robots[0] is the trajectory-tracking leader
    and every other robot its formation follower."""
    faults: list[FaultCfg] = Field(default_factory=list)
    """Faults injected during the run: actuator, sensor and link faults of the named robots."""
    obstacles: list[ObstacleCfg] = Field(default_factory=list)
    """Box obstacles, static or moving (names unique)."""
    ftcc: FTCCCfg | None = None
    """The chapter-4 fault-tolerant cooperative control supervisor (Algorithm 4.1); none: no team reaction to a
    fault."""
    aerial: AerialCfg | None = None
    """UAVs carried by the robots (the fire mission, ``twin.scenario.aerial``)."""
    fire: FireCfg | None = None
    """The fire of the UAV–WMR mission (``controllers.aerial.fire_spread``); ``aerial`` needs it."""
    watchdog_s: float | None = Field(default=None, gt=0, le=MAX_TIME_S)
    """The robots' firmware: no command received over the radio for this long [s] → motors stop (duty 0) until
    the next one; none: no watchdog (twin serve arms one, docs/serve.md)."""
    metrics: MetricsCfg = MetricsCfg()
    """The time windows of the errors in ``metrics.json``."""
    acceptance: dict[str, CriterionCfg] = Field(default_factory=dict)
    """What a run must show to pass: {metric of metrics.json: {min, max}}; twin run reports acceptance.<metric>
    and acceptance_passed, twin sweep the pass rate (a metric a run does not have fails its criterion)."""
    notes: str | None = None
    """Free text: the choices and sources behind the scenario's values (a ``calibration`` file adds a line); it
    changes nothing in the run."""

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
