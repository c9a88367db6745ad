"""Scenario schema, part 1: what each robot is. Poses, controllers (their reference paths in
``twin.scenario.trajectories``), faults and obstacles (validated by pydantic, ``extra="forbid"``; SI units,
radians unless the key says ``_deg``)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from controllers.drive.low_level import InverseMotorMap, check_speed_limits
from controllers.qgv import HALF_AXLE_M, WHEEL_RADIUS_M, DriverModel, MotorModel, Wheel
from twin.scenario.hardware import HardwareCfg
from twin.scenario.strict import MAX_TIME_S, Strict, Time, Vec2
from twin.scenario.trajectories import TrajectoryCfg

Duty = Annotated[float, Field(ge=-1.0, le=1.0)]
NOMINAL_MOTOR_MAP = InverseMotorMap(MotorModel(), DriverModel())
"""The ground station's duty map, for the speed limits a tracker may ask for."""
MAX_REFERENCE_SPEED_M_S = 10.0 * WHEEL_RADIUS_M * NOMINAL_MOTOR_MAP.max_wheel_speed_rad_s
"""A reference path faster than ten times the QGV's top speed (≈ 9.8 m/s) is refused: no experiment asks
for it, and far beyond it the feedforward overflows."""
_Strict = Strict


# --------------------------------------------------------------------------------------------- poses
class Pose(_Strict):
    """Initial pose of the robot's reference point q (midpoint of the driven axle)."""

    x_m: float
    """x of q in the world frame at t = 0 [m]; it must lie on the arena's floor."""
    y_m: float
    """y of q in the world frame at t = 0 [m]; it must lie on the arena's floor."""
    heading_deg: float = 0.0
    """Heading at t = 0, counter-clockwise from the world x axis [deg]."""

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)


# ----------------------------------------------------------------------------------------- controllers
class _TrackerCfg(_Strict):
    """Settings of the chapter-3 tracker shared by every closed-loop controller: feedforward (3.18–3.20),
    FL (3.5–3.14), LMPC (3.21–3.27), and the optional impedance obstacle avoidance (3.41–3.43)."""

    reverse: bool = False
    """Drive backwards along the reference (eqs. 3.18, 3.20 with K_d = 1): v ∈ [−v_max, 0] instead of
    [0, v_max]."""
    horizon_pred: int = Field(default=5, ge=1, le=100)
    """N_p: the LMPC's prediction horizon in control periods (Table 3.1, p)."""
    horizon_ctrl: int = Field(default=2, ge=1, le=100)
    """N_c: the LMPC's control horizon in control periods, read as move blocking (the last move held to N_p;
    Table 3.1, c); at most ``horizon_pred``."""
    terminal_cost: bool = True
    """Eq. 3.27's DARE terminal weight, on by default: with eq. 3.22 alone and p = 5, c = 2, Ts = 0.05 s the
    position error decays with a 5.7 s time constant (0.81 s with it); see controllers/tracking/lmpc.py."""
    q_diag: tuple[float, float, float, float] = (1.0, 1.0, 0.8, 0.8)
    """Diagonal of the LMPC's state weight Q on the (x, y, ẋ, ẏ) errors, each ≥ 0 (thesis §3.6)."""
    r_diag: tuple[float, float] = (0.1, 0.1)
    """Diagonal of the LMPC's input weight R on (ẍ, ÿ), each > 0 (thesis §3.6: R = 0.1·I)."""
    accel_max_m_s2: float = Field(default=1.5, gt=0)
    """Bound on each component of the input u = (ẍ, ÿ) [m/s²]. Assumption: below the tyre grip and well
    above the ∞ path's 0.12 m/s² (controllers.tracking.tracker)."""
    v_max_m_s: float = Field(default=0.5, gt=0)
    """Speed limit |v| [m/s] (Table 5.1: v ∈ [0, 0.5] m/s); with ``w_max_rad_s`` it must be within what the
    wheels reach at full duty (eqs. 2.5–2.6)."""
    w_max_rad_s: float = Field(default=2.0, gt=0)
    """Turn-rate limit |ω| [rad/s]. Assumption: above the ∞ path's peak ω_r of 1.22 rad/s and, with
    ``v_max_m_s``, within the wheels' reach."""
    velocity_source: Literal["estimate", "compensator"] = "estimate"
    """Where the LMPC's velocity states z3, z4 come from: "estimate", the filtered mocap velocity (Remark 3.1);
    "compensator", ξ(cos φ, sin φ) of eq. 3.12 (noise-free, blind to slip and motor lag)."""
    discretisation: Literal["zoh", "euler"] = "zoh"
    """The LMPC's model of eq. 3.21: "zoh", the exact zero-order hold of the double integrator; "euler", the
    thesis's forward-Euler form."""
    xi_min_m_s: float = Field(default=0.05, gt=0)
    """ξ_min: the dynamic compensator's singularity guard in ω = u_⊥/ξ (eq. 3.11, Remark 3.2) [m/s]."""
    avoidance: bool = False
    """Impedance obstacle avoidance with the on-board range scanner (eqs. 3.41–3.43, Table 3.1 parameters)."""
    mpc: Literal["linear", "nonlinear"] = "linear"
    """The tracking controller: "linear", FL + LMPC (the thesis); "nonlinear", the CasADi/IPOPT NMPC peer of
    twin bench (casadi needed)."""
    fdd: bool = False
    """Chapter-4 fault detection and diagnosis on the ground station (controllers.fault.fdd.monitor): γ̂ per wheel in
    control.parquet, fault_detected events. Off by default."""
    fdd_filter: Literal["tskf", "askf"] = "tskf"
    """The diagnosis filter: the thesis's two-stage filter ("tskf", eqs. 4.16–4.33) or the augmented-state one
    ("askf", filterpy)."""
    fdd_baseline_samples: int = Field(default=0, ge=0, le=2000)
    """Self-calibration of the FDD (controllers.fault.fdd.monitor.MonitorParams.baseline_samples): the robot's own
    healthy drive learnt over this many observable samples, faults judged relative to it; 0: off."""
    fdd_model: Literal["drive", "thesis"] = "drive"
    """The FDD's model: "drive", the project's diagnosis (drive model with the robot's loads, gates); "thesis",
    eq. 4.6's bare motor model and the two-stage filter, ungated (controllers.fault.fdd.thesis_monitor), for
    comparison."""

    @model_validator(mode="after")
    def _horizons(self) -> _TrackerCfg:
        if self.horizon_ctrl > self.horizon_pred:
            raise ValueError(f"horizon_ctrl ({self.horizon_ctrl}) must not exceed horizon_pred ({self.horizon_pred})")
        if min(self.q_diag) < 0 or min(self.r_diag) <= 0:
            raise ValueError(f"q_diag must be ≥ 0 and r_diag > 0, got {self.q_diag}, {self.r_diag}")
        # the limits the robot's wheels can reach at full duty (eqs. 2.5–2.6 through the nominal drive)
        check_speed_limits(self.v_max_m_s, self.w_max_rad_s, HALF_AXLE_M, WHEEL_RADIUS_M, NOMINAL_MOTOR_MAP)
        return self


class TrackingCfg(_TrackerCfg):
    """A robot tracking its own reference trajectory (the single robot, or a formation's leader)."""

    type: Literal["trajectory_tracking"]
    """Selects this controller: the chapter-3 tracker of the robot's own reference."""
    trajectory: TrajectoryCfg
    """The reference path the robot tracks (``type``: lissajous, circle or polyline); it must lie on the floor."""

    @model_validator(mode="after")
    def _trackable(self) -> TrackingCfg:
        speed = self.trajectory.peak_speed_m_s()
        if speed > MAX_REFERENCE_SPEED_M_S:
            raise ValueError(
                f"trajectory: a reference at {speed:.3g} m/s is beyond any QGV (refused above "
                f"{MAX_REFERENCE_SPEED_M_S:.1f} m/s, ten times its top speed)"
            )
        return self


class FormationCfg(_TrackerCfg):
    """A follower keeping the slot (l_d, φ_d) in its leader's frame (eqs. 3.32–3.40), from the leader's
    state as received over the team link. φ_d counter-clockwise from the leader's heading: 180° behind,
    135° behind-left, 225° behind-right, 270° abreast on the right."""

    type: Literal["formation"]
    """Selects this controller: a follower keeping a slot in its leader's frame."""
    leader: str = "leader"
    """Name of the robot whose broadcast state (over ``team_link``) this follower keeps its slot to; another
    robot of the scenario, not driven by an external ground station."""
    distance_m: float = Field(gt=0)
    """l_d: the slot's distance from the leader's q [m]; no longer than the floor is across."""
    angle_deg: float
    """φ_d: the slot's bearing, counter-clockwise from the leader's heading [deg] (180 behind, 135 behind-left,
    225 behind-right, 270 abreast on the right)."""
    law: Literal["lmpc", "nonlinear"] = "lmpc"
    """The follower's law: "lmpc", FL + LMPC tracking the slot's reference (chapter 3, the default);
    "nonlinear", the chapter-5 leader–follower law (eqs. 5.1–5.27, ``controllers.formation.nonlinear``) with
    gains k1, k2 [1/s] and look-ahead d [m]; the tracker settings other than the limits and avoidance do not
    apply to it."""
    k1_per_s: float = Field(default=1.0, gt=0)
    """k1 of the chapter-5 law (``law: nonlinear`` only) [1/s]. Assumption (the thesis gives none): a 1 s
    error time constant (docs/parameters.md)."""
    k2_per_s: float = Field(default=1.0, gt=0)
    """k2 of the chapter-5 law (``law: nonlinear`` only) [1/s]. Assumption (the thesis gives none): a 1 s
    error time constant (docs/parameters.md)."""
    lookahead_m: float = Field(default=0.2, gt=0)
    """d: the look-ahead of the chapter-5 law, the point ahead of the axle whose errors eqs. 5.26–5.27
    linearise (``law: nonlinear`` only) [m]. Assumption: the half axle (the thesis prints d = 1 m)."""


class DutyStepCfg(_Strict):
    """From ``t_s`` on, the program commands this (left, right) PWM duty."""

    t_s: Time
    """When the step starts, in run time [s]; it holds until the next step's ``t_s``."""
    duty: tuple[Duty, Duty]
    """(left, right) PWM duty from ``t_s`` on, each in [−1, 1] (±1: the full battery voltage)."""


class ChirpCfg(_Strict):
    """Linear chirp of duty on one or both wheels, added to the step program while active."""

    wheel: Literal["left", "right", "both"]
    """The wheel (or both) whose duty the chirp is added to."""
    t_start_s: Time
    """When the chirp starts, in run time [s]."""
    t_end_s: float = Field(gt=0, le=MAX_TIME_S)
    """When the chirp ends, in run time [s]; after ``t_start_s``."""
    f0_hz: float = Field(ge=0)
    """The chirp's frequency at ``t_start_s`` [Hz]."""
    f1_hz: float = Field(ge=0)
    """The chirp's frequency at ``t_end_s`` [Hz], reached linearly: d = A·sin(2π(f0·τ + (f1 − f0)·τ²/(2T)))."""
    amplitude: float = Field(gt=0, le=1)
    """A: the chirp's duty amplitude (0–1); the summed duty is saturated to [−1, 1]."""

    @model_validator(mode="after")
    def _order(self) -> ChirpCfg:
        if self.t_end_s <= self.t_start_s:
            raise ValueError(f"t_end_s ({self.t_end_s}) must be after t_start_s ({self.t_start_s})")
        return self


class OpenLoopCfg(_Strict):
    """Open-loop PWM program (steps and chirps), played at the control rate through the radio."""

    type: Literal["openloop"]
    """Selects this controller: a fixed PWM program, no feedback."""
    steps: list[DutyStepCfg] = Field(default_factory=list)
    """Duty steps, each held from its ``t_s`` to the next (taken in time order); zero duty before the first."""
    chirps: list[ChirpCfg] = Field(default_factory=list)
    """Chirps added to the steps' duty while each is active."""


class ReplayCfg(_Strict):
    """Replays per-wheel PWM from a CSV (columns t, duty_left, duty_right) or a run directory.

    A run directory's ``control.parquet`` is read for the robot named ``robot`` (default: this robot's
    own name). Relative paths are resolved against the scenario file's folder.
    """

    type: Literal["replay"]
    """Selects this controller: a recorded duty sequence, held from sample to sample (zero-order hold)."""
    source: str
    """A CSV file (columns t, duty_left, duty_right) or a run directory; relative to the scenario file's
    folder."""
    robot: str | None = None
    """The robot of the run directory's ``control.parquet`` to replay; none: this robot's own name."""


FACTORY_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*$"
"""``module:callable``, the module dotted (``pkg.mod:make``)."""


class PythonCfg(_Strict):
    """Your own controller (``docs/plugins.md``): ``factory`` names ``module:callable``, the module found
    next to the scenario file first, then on the Python path; ``callable(params)`` returns an object with the
    ground-station contract's methods (``controllers.station.contract``; ``step`` at least). With
    ``deadline`` a step that takes longer than the control period is dropped, as the lab's 20 Hz loop
    would drop it (wall-clock dependent: such a run is not reproducible). ``trajectory``, if given, is the
    reference the controller is asked to follow, for the tracking metrics and plots only."""

    type: Literal["python"]
    """Selects this controller: your own Python ground station (docs/plugins.md)."""
    factory: str = Field(pattern=FACTORY_PATTERN)
    """``module:callable`` (``pkg.mod:make``); the module is looked for next to the scenario file first, then
    on the Python path."""
    params: dict[str, Any] = Field(default_factory=dict)
    """Passed as is to ``callable(params)``, once per run: anything YAML holds."""
    deadline: bool = False
    """Drop a step that takes longer than the control period, as the lab's fixed-rate loop would (the run then
    depends on the wall clock and is not reproducible)."""
    trajectory: TrajectoryCfg | None = None
    """The reference the controller is asked to follow, for the tracking metrics and plots only; none: no
    tracking metrics."""


class ExternalCfg(_Strict):
    """A robot driven by a ground station outside the twin, over the lab's network interfaces (``twin serve``,
    ``docs/serve.md``): OptiTrack's NatNet stream out, PWM duty over UDP in. ``trajectory``: as for
    :class:`PythonCfg`, for the metrics and plots only."""

    type: Literal["external"]
    """Selects this controller: a ground station outside the twin (``twin serve``, docs/serve.md)."""
    trajectory: TrajectoryCfg | None = None
    """The reference the outside ground station follows, for the tracking metrics and plots only; none: no
    tracking metrics."""


ControllerCfg = Annotated[
    TrackingCfg | FormationCfg | OpenLoopCfg | ReplayCfg | PythonCfg | ExternalCfg, Field(discriminator="type")
]


# ---------------------------------------------------------------------------------------------- robots
class RobotCfg(_Strict):
    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    """The robot's name (lower case, digits, _), unique in the scenario: it names the robot in the logs,
    events and metrics, and in ``leader``, ``faults`` and ``carrier`` references."""
    start: Pose
    """Where the robot's q stands at t = 0, and its heading; it must not overlap an obstacle, a wall or
    another robot."""
    controller: ControllerCfg
    """What drives the robot (``type``: trajectory_tracking, formation, openloop, replay, python or
    external)."""
    hardware: HardwareCfg | None = None
    """The twin's true robot where it differs from the nominal QGV, key by key over the scenario's
    ``hardware`` default (twin.scenario.hardware); the ground station never sees it."""


ACTUATOR_FAULTS = ("loss_of_effectiveness", "stuck", "outage")
"""On one wheel's motor driver (eq. 4.9 for loss of effectiveness): ``twin.lab.motor_driver``."""
SENSOR_FAULTS = ("encoder_dropout", "encoder_freeze", "marker_occlusion", "pose_bias")
LINK_FAULTS = ("radio_outage", "station_delay")
"""Sensor and link faults (thesis §6.2's future work; ``twin.lab.sensor_faults``)."""


class FaultCfg(_Strict):
    """A fault of one robot from ``t_s`` [s] to ``t_end_s`` (none: to the end of the run).

    Actuator faults, on ``wheel``'s motor driver: ``loss_of_effectiveness`` (``gamma``), ``stuck`` (at
    ``stuck_duty``), ``outage``. Sensor faults: ``encoder_dropout`` (``wheel``'s encoder loses each
    reading with probability ``prob``: the ground station gets the previous count), ``encoder_freeze``
    (its count stays as it was at ``t_s``), ``marker_occlusion`` (the rigid body is lost: every sample
    invalid), ``pose_bias`` (every sample offset by ``offset_m`` in the world frame and
    ``offset_yaw_deg``; a jump is a bias that does not end). Link faults: ``radio_outage`` (every command
    packet lost; the firmware watchdog, if any, stops the robot), ``station_delay`` (the ground station
    stalls: its commands leave ``delay_s`` late)."""

    robot: str
    """The faulty robot: the name of a robot of the scenario."""
    wheel: Wheel | None = None
    """The wheel whose motor driver or encoder fails; needed by the actuator and encoder faults, unused by the
    others."""
    t_s: Time
    """Onset of the fault, in run time [s]."""
    kind: Literal[
        "loss_of_effectiveness",
        "stuck",
        "outage",
        "encoder_dropout",
        "encoder_freeze",
        "marker_occlusion",
        "pose_bias",
        "radio_outage",
        "station_delay",
    ]
    """What fails (class docstring): an actuator fault on ``wheel``'s motor driver, a sensor fault, or a link
    fault."""
    gamma: float = Field(default=0.0, ge=0, le=1)
    """γ of ``loss_of_effectiveness`` (0–1): the driver's volts become (1 − γ) of the commanded (eq. 4.9,
    u_F = (1 − γ)·u)."""
    stuck_duty: Duty = 0.0
    """The duty a ``stuck`` driver outputs whatever the command, in [−1, 1]."""
    prob: float = Field(default=1.0, gt=0, le=1)
    """``encoder_dropout``: the probability (0–1] that each reading, one per control period, is lost."""
    offset_m: tuple[float, float] = (0.0, 0.0)
    """``pose_bias``: the offset (x, y) added to every valid mocap sample, world frame [m]; |offset| ≤ 5 m."""
    offset_yaw_deg: float = Field(default=0.0, ge=-180.0, le=180.0)
    """``pose_bias``: the offset added to every valid sample's yaw [deg]."""
    delay_s: float = Field(default=0.0, ge=0, le=10.0)
    """``station_delay``: how late the ground station's commands leave while the fault lasts [s]."""
    t_end_s: Time | None = None
    """End of the fault, in run time [s], after ``t_s``; none: it lasts to the end of the run."""

    @model_validator(mode="after")
    def _ends_after_it_starts(self) -> FaultCfg:
        if self.t_end_s is not None and self.t_end_s <= self.t_s:
            raise ValueError(f"t_end_s ({self.t_end_s}) must be after t_s ({self.t_s})")
        if self.wheel is None and (self.kind in ACTUATOR_FAULTS or self.kind.startswith("encoder_")):
            raise ValueError(f"wheel: a {self.kind} fault needs the wheel (left or right)")
        if self.kind == "pose_bias" and max(map(abs, self.offset_m)) > 5.0:
            raise ValueError(f"offset_m: {self.offset_m} m is beyond any marker mix-up (|offset| ≤ 5 m)")
        return self

    @property
    def actuator(self) -> bool:
        return self.kind in ACTUATOR_FAULTS


class ObstacleCfg(_Strict):
    """Box obstacle, 1 × 1 m by default; static, or moving as p(t) = center + velocity·t."""

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    """The obstacle's name (lower case, digits, _), unique among the obstacles."""
    center_m: Vec2
    """The box's centre (x, y) in the world frame at t = 0 [m]; it must lie on the floor."""
    size_m: Vec2 = (1.0, 1.0)
    """The box's full length along x and width along y [m], both positive."""
    height_m: float = Field(default=0.5, gt=0)
    """The box's height above the floor [m]."""
    velocity_m_s: Vec2 = (0.0, 0.0)
    """Constant velocity (vx, vy) of a moving obstacle, world frame [m/s]; (0, 0): static."""

    @property
    def moving(self) -> bool:
        return self.velocity_m_s != (0.0, 0.0)

    @model_validator(mode="after")
    def _physical(self) -> ObstacleCfg:
        if min(self.size_m) <= 0.0:
            raise ValueError(f"size_m: {self.size_m} must be positive")
        if math.hypot(*self.velocity_m_s) > MAX_REFERENCE_SPEED_M_S:
            raise ValueError(f"velocity_m_s: {self.velocity_m_s} is faster than {MAX_REFERENCE_SPEED_M_S:.1f} m/s")
        return self
