"""Scenario schema, part 1: what each robot is. Poses, reference trajectories, controllers, faults and
obstacles (validated by pydantic, ``extra="forbid"``; SI units, radians unless the key says ``_deg``)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from controllers.low_level import InverseMotorMap, check_speed_limits
from controllers.qgv import HALF_AXLE_M, WHEEL_RADIUS_M, DriverModel, MotorModel, Wheel
from controllers.trajectory import Polyline
from twin.scenario.hardware import HardwareCfg
from twin.scenario.strict import Strict

Duty = Annotated[float, Field(ge=-1.0, le=1.0)]
MAX_TIME_S = 3600.0
"""The longest run [s]: no time or period in a scenario may exceed it (an hour of simulated lab time)."""
Time = Annotated[float, Field(ge=0, le=MAX_TIME_S)]
"""A time in a run [s]."""
NOMINAL_MOTOR_MAP = InverseMotorMap(MotorModel(), DriverModel())
"""The ground station's duty map, for the speed limits a tracker may ask for."""
MAX_REFERENCE_SPEED_M_S = 10.0 * WHEEL_RADIUS_M * NOMINAL_MOTOR_MAP.max_wheel_speed_rad_s
"""A reference path faster than ten times the QGV's top speed (≈ 9.8 m/s) is refused: no experiment asks
for it, and far beyond it the feedforward overflows."""
Vec2 = tuple[float, float]


_Strict = Strict


# --------------------------------------------------------------------------------------------- poses
class Pose(_Strict):
    """Initial pose of the robot's reference point q (midpoint of the driven axle)."""

    x_m: float
    y_m: float
    heading_deg: float = 0.0

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)


# ---------------------------------------------------------------------------------------- trajectories
class LissajousCfg(_Strict):
    """The thesis's ∞ path, eqs. 3.44–3.45 (misprint fixed): x = cx + ax sin(2πt/T), y = cy + ay sin(4πt/T)."""

    type: Literal["lissajous"]
    center_m: Vec2 = (0.0, 0.0)
    amplitude_m: Vec2
    period_s: float = Field(gt=0, le=MAX_TIME_S)

    def extremes_m(self) -> list[Vec2]:
        """The corners of the box the path stays in [m]."""
        (cx, cy), (ax, ay) = self.center_m, self.amplitude_m
        return [(cx + sx * ax, cy + sy * ay) for sx in (-1, 1) for sy in (-1, 1)]

    def peak_speed_m_s(self) -> float:
        """An upper bound of the reference speed [m/s]."""
        w = 2.0 * math.pi / self.period_s
        return math.hypot(self.amplitude_m[0] * w, 2.0 * self.amplitude_m[1] * w)


class CircleCfg(_Strict):
    """Circle of eqs. 3.46–3.47: x = cx + R cos(ωt + θ0), y = cy + R sin(ωt + θ0)."""

    type: Literal["circle"]
    center_m: Vec2 = (0.0, 0.0)
    radius_m: float = Field(gt=0)
    angular_rate_rad_s: float
    phase_rad: float = 0.0

    def extremes_m(self) -> list[Vec2]:
        """The corners of the box the path stays in [m]."""
        (cx, cy), r = self.center_m, self.radius_m
        return [(cx + sx * r, cy + sy * r) for sx in (-1, 1) for sy in (-1, 1)]

    def peak_speed_m_s(self) -> float:
        """The reference speed R·|ω| [m/s] (eq. 3.18)."""
        return self.radius_m * abs(self.angular_rate_rad_s)

    @field_validator("angular_rate_rad_s")
    @classmethod
    def _nonzero(cls, v: float) -> float:
        if v == 0.0:
            raise ValueError("must be non-zero (v_r = R·ω would vanish, Remark 3.2)")
        return v


class PolylineCfg(_Strict):
    """Path through corners at constant speed with circular corner blends (the lab's square)."""

    type: Literal["polyline"]
    corners_m: list[Vec2] = Field(min_length=2)
    speed_m_s: float = Field(gt=0)
    blend_radius_m: float = Field(default=0.1, gt=0)
    closed: bool = True

    def extremes_m(self) -> list[Vec2]:
        """The corners [m] (the blended path stays inside their hull)."""
        return list(self.corners_m)

    def peak_speed_m_s(self) -> float:
        """The reference speed [m/s]."""
        return self.speed_m_s

    @model_validator(mode="after")
    def _geometry(self) -> PolylineCfg:
        """The path can be built: distinct consecutive corners, no reversal, sides long enough for the blends."""
        Polyline(np.array(self.corners_m, dtype=float), self.speed_m_s, self.blend_radius_m, self.closed)
        return self


TrajectoryCfg = Annotated[LissajousCfg | CircleCfg | PolylineCfg, Field(discriminator="type")]


# ----------------------------------------------------------------------------------------- controllers
class _TrackerCfg(_Strict):
    """Settings of the chapter-3 tracker shared by every closed-loop controller: feedforward (3.18–3.20),
    FL (3.5–3.14), LMPC (3.21–3.27), and the optional impedance obstacle avoidance (3.41–3.43)."""

    reverse: bool = False
    horizon_pred: int = Field(default=5, ge=1, le=100)
    horizon_ctrl: int = Field(default=2, ge=1, le=100)
    # Eq. 3.27's DARE terminal weight is on by default: with eq. 3.22 alone and p = 5, c = 2, Ts = 0.05 s
    # the position error decays with a 5.7 s time constant (0.81 s with it); see controllers/lmpc.py.
    terminal_cost: bool = True
    q_diag: tuple[float, float, float, float] = (1.0, 1.0, 0.8, 0.8)
    r_diag: tuple[float, float] = (0.1, 0.1)
    accel_max_m_s2: float = Field(default=1.5, gt=0)
    v_max_m_s: float = Field(default=0.5, gt=0)
    w_max_rad_s: float = Field(default=2.0, gt=0)
    velocity_source: Literal["estimate", "compensator"] = "estimate"
    discretisation: Literal["zoh", "euler"] = "zoh"
    xi_min_m_s: float = Field(default=0.05, gt=0)
    # impedance obstacle avoidance with the on-board range scanner (Table 3.1 parameters)
    avoidance: bool = False
    # "linear": FL + LMPC (the thesis); "nonlinear": the CasADi/IPOPT NMPC peer of twin bench (casadi needed)
    mpc: Literal["linear", "nonlinear"] = "linear"
    # chapter-4 fault detection and diagnosis on the ground station (controllers.fdd.monitor): γ̂ per wheel
    # in control.parquet, fault_detected events. Off by default. fdd_filter: the diagnosis filter, the
    # thesis's two-stage filter (tskf, eqs. 4.16–4.33) or the augmented-state one (askf, filterpy)
    fdd: bool = False
    fdd_filter: Literal["tskf", "askf"] = "tskf"
    # self-calibration of the FDD (controllers.fdd.monitor.MonitorParams.baseline_samples): the robot's own
    # healthy drive learnt over this many observable samples, faults judged relative to it; 0: off
    fdd_baseline_samples: int = Field(default=0, ge=0, le=2000)
    # "drive": the project's diagnosis (drive model with the robot's loads, gates); "thesis": eq. 4.6's bare
    # motor model and the two-stage filter, ungated (controllers.fdd.thesis_monitor), for comparison
    fdd_model: Literal["drive", "thesis"] = "drive"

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
    trajectory: TrajectoryCfg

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
    leader: str = "leader"
    distance_m: float = Field(gt=0)
    angle_deg: float
    # "lmpc": FL + LMPC tracking the slot's reference (chapter 3, the default); "nonlinear": the
    # chapter-5 leader–follower law (eqs. 5.1–5.27, ``controllers.nonlinear_formation``) with gains
    # k1, k2 [1/s] and look-ahead d [m]; the tracker settings above other than the limits and
    # avoidance do not apply to it
    law: Literal["lmpc", "nonlinear"] = "lmpc"
    k1_per_s: float = Field(default=1.0, gt=0)
    k2_per_s: float = Field(default=1.0, gt=0)
    lookahead_m: float = Field(default=0.2, gt=0)


class DutyStepCfg(_Strict):
    """From ``t_s`` on, the program commands this (left, right) PWM duty."""

    t_s: Time
    duty: tuple[Duty, Duty]


class ChirpCfg(_Strict):
    """Linear chirp of duty on one or both wheels, added to the step program while active."""

    wheel: Literal["left", "right", "both"]
    t_start_s: Time
    t_end_s: float = Field(gt=0, le=MAX_TIME_S)
    f0_hz: float = Field(ge=0)
    f1_hz: float = Field(ge=0)
    amplitude: float = Field(gt=0, le=1)

    @model_validator(mode="after")
    def _order(self) -> ChirpCfg:
        if self.t_end_s <= self.t_start_s:
            raise ValueError(f"t_end_s ({self.t_end_s}) must be after t_start_s ({self.t_start_s})")
        return self


class OpenLoopCfg(_Strict):
    """Open-loop PWM program (steps and chirps), played at the control rate through the radio."""

    type: Literal["openloop"]
    steps: list[DutyStepCfg] = Field(default_factory=list)
    chirps: list[ChirpCfg] = Field(default_factory=list)


class ReplayCfg(_Strict):
    """Replays per-wheel PWM from a CSV (columns t, duty_left, duty_right) or a run directory.

    A run directory's ``control.parquet`` is read for the robot named ``robot`` (default: this robot's
    own name). Relative paths are resolved against the scenario file's folder.
    """

    type: Literal["replay"]
    source: str
    robot: str | None = None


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
    factory: str = Field(pattern=FACTORY_PATTERN)
    params: dict[str, Any] = Field(default_factory=dict)
    deadline: bool = False
    trajectory: TrajectoryCfg | None = None


class ExternalCfg(_Strict):
    """A robot driven by a ground station outside the twin, over the lab's network interfaces (``twin serve``,
    ``docs/serve.md``): OptiTrack's NatNet stream out, PWM duty over UDP in. ``trajectory``: as for
    :class:`PythonCfg`, for the metrics and plots only."""

    type: Literal["external"]
    trajectory: TrajectoryCfg | None = None


ControllerCfg = Annotated[
    TrackingCfg | FormationCfg | OpenLoopCfg | ReplayCfg | PythonCfg | ExternalCfg, Field(discriminator="type")
]


# ---------------------------------------------------------------------------------------------- robots
class RobotCfg(_Strict):
    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    start: Pose
    controller: ControllerCfg
    # the twin's true robot where it differs from the nominal QGV, over the scenario's ``hardware`` default
    # (twin.scenario.hardware); the ground station never sees it
    hardware: HardwareCfg | None = None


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
    wheel: Wheel | None = None
    t_s: Time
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
    gamma: float = Field(default=0.0, ge=0, le=1)
    stuck_duty: Duty = 0.0
    prob: float = Field(default=1.0, gt=0, le=1)
    offset_m: tuple[float, float] = (0.0, 0.0)
    offset_yaw_deg: float = Field(default=0.0, ge=-180.0, le=180.0)
    delay_s: float = Field(default=0.0, ge=0, le=10.0)
    t_end_s: Time | None = None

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
    center_m: Vec2
    size_m: Vec2 = (1.0, 1.0)
    height_m: float = Field(default=0.5, gt=0)
    velocity_m_s: Vec2 = (0.0, 0.0)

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
