"""Scenario files: the YAML schema, its validation, and loading by id or path.

A scenario is one experiment of the thesis (ids in SPEC.md §4) or a validation run. Files live in
``scenarios/<id>.yaml``. Validation is strict (pydantic, ``extra="forbid"``): unknown keys, wrong types,
out-of-range values and timing that is not an integer multiple of the physics step are refused with a
:class:`ScenarioError` whose message names the file, the field and the offending value. The CLI turns
that into exit code 2 before anything is written.

Units are SI in every key; angles are radians unless the key says ``_deg``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from controllers.assignment import FORMATION_LIBRARY, formation_slots
from twin.mocap import PROFILES as MOCAP_PROFILES
from twin.mocap import MocapParams
from twin.radio import PROFILES as RADIO_PROFILES
from twin.radio import RadioParams

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"

Duty = Annotated[float, Field(ge=-1.0, le=1.0)]
Vec2 = tuple[float, float]


class ScenarioError(ValueError):
    """Invalid scenario input. The message names the file, the field and the value."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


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
    period_s: float = Field(gt=0)


class CircleCfg(_Strict):
    """Circle of eqs. 3.46–3.47: x = cx + R cos(ωt + θ0), y = cy + R sin(ωt + θ0)."""

    type: Literal["circle"]
    center_m: Vec2 = (0.0, 0.0)
    radius_m: float = Field(gt=0)
    angular_rate_rad_s: float
    phase_rad: float = 0.0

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


TrajectoryCfg = Annotated[Union[LissajousCfg, CircleCfg, PolylineCfg], Field(discriminator="type")]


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
    # chapter-4 fault detection and diagnosis on the ground station (controllers.fdd.DriveFaultMonitor):
    # γ̂ per wheel in control.parquet, fault_detected events. Off by default (existing runs unchanged).
    fdd: bool = False

    @model_validator(mode="after")
    def _horizons(self) -> "_TrackerCfg":
        if self.horizon_ctrl > self.horizon_pred:
            raise ValueError(
                f"horizon_ctrl ({self.horizon_ctrl}) must not exceed horizon_pred ({self.horizon_pred})"
            )
        if min(self.q_diag) < 0 or min(self.r_diag) <= 0:
            raise ValueError(f"q_diag must be ≥ 0 and r_diag > 0, got {self.q_diag}, {self.r_diag}")
        return self


class TrackingCfg(_TrackerCfg):
    """A robot tracking its own reference trajectory (the single robot, or a formation's leader)."""

    type: Literal["trajectory_tracking"]
    trajectory: TrajectoryCfg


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

    t_s: float = Field(ge=0)
    duty: tuple[Duty, Duty]


class ChirpCfg(_Strict):
    """Linear chirp of duty on one or both wheels, added to the step program while active."""

    wheel: Literal["left", "right", "both"]
    t_start_s: float = Field(ge=0)
    t_end_s: float = Field(gt=0)
    f0_hz: float = Field(ge=0)
    f1_hz: float = Field(ge=0)
    amplitude: float = Field(gt=0, le=1)

    @model_validator(mode="after")
    def _order(self) -> "ChirpCfg":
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


ControllerCfg = Annotated[Union[TrackingCfg, FormationCfg, OpenLoopCfg, ReplayCfg], Field(discriminator="type")]


# ---------------------------------------------------------------------------------------------- robots
class RobotCfg(_Strict):
    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    start: Pose
    controller: ControllerCfg


class FaultCfg(_Strict):
    """Actuator fault on one wheel's motor driver (eq. 4.9 for loss of effectiveness)."""

    robot: str
    wheel: Literal["left", "right"]
    t_s: float = Field(ge=0)
    kind: Literal["loss_of_effectiveness", "stuck", "outage"]
    gamma: float = Field(default=0.0, ge=0, le=1)
    stuck_duty: Duty = 0.0
    t_end_s: float | None = None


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


# ---------------------------------------------------------------------------------- sensors and links
class MocapOverrides(_Strict):
    """Fields that override the selected OptiTrack profile (see ``twin.mocap.MocapParams``)."""

    rate_hz: float | None = Field(default=None, gt=0)
    latency_s: float | None = Field(default=None, ge=0)
    pos_noise_std_m: float | None = Field(default=None, ge=0)
    yaw_noise_std_rad: float | None = Field(default=None, ge=0)
    dropout_enter_prob: float | None = Field(default=None, ge=0, le=1)
    dropout_exit_prob: float | None = Field(default=None, gt=0, le=1)


class RadioOverrides(_Strict):
    """Fields that override the selected radio profile (see ``twin.radio.RadioParams``)."""

    delay_s: float | None = Field(default=None, ge=0)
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
    t_s: float = Field(ge=0)
    wheel: Literal["left", "right"] = "right"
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
    diagnosis_window_s: float = Field(default=0.5, ge=0)
    park_distance_m: float = Field(default=1.0, ge=0)
    park_speed_m_s: float = Field(default=0.1, gt=0)
    done_tolerance_m: float = Field(default=0.1, gt=0)
    # how the healthy followers reach their new slots: "formation" (the formation controller drives them
    # there) or "pso" (chapter 5: the team stops, CPTD + PSO plans minimum-time paths, the followers track
    # them, then the formation controller takes over and the leader resumes)
    reconfiguration: Literal["formation", "pso"] = "formation"
    pso_intervals: int = Field(default=2, ge=1, le=10)
    pso_safety_distance_m: float = Field(default=0.5, gt=0)
    pso_settle_s: float = Field(default=4.0, ge=0)
    virtual_fault: VirtualFaultCfg | None = None


class TimingCfg(_Strict):
    physics_dt_s: float = Field(default=0.001, gt=0, le=0.01)
    control_period_s: float = Field(default=0.05, gt=0)


class MetricsCfg(_Strict):
    tracking_from_s: float = Field(default=5.0, ge=0)
    # formation errors are RMS over t ≥ formation_from_s (the settled part of the run)
    formation_from_s: float = Field(default=10.0, ge=0)
    # with a fault: formation errors "before" end at the first injected fault; "after" errors (against the
    # slots in force after the FTCC decision) are RMS over t ≥ decision + after_decision_s
    after_decision_s: float = Field(default=15.0, ge=0)


# -------------------------------------------------------------------------------------------- scenario
class Scenario(_Strict):
    id: str = Field(pattern=r"^[a-z0-9_]+$")
    description: str
    thesis_section: str | None = None
    duration_s: float = Field(gt=0, le=3600)
    seed: int = Field(default=0, ge=0)
    plant: Literal["mujoco", "kinematic"] = "mujoco"
    sensors: Literal["ideal", "lab"] = "ideal"
    arena: Literal["lab", "field"] = "lab"
    # sliding friction of the drive tyres on the floor (model default 0.9, models/qgv/README.md)
    tyre_floor_friction: float | None = Field(default=None, gt=0, le=3)
    timing: TimingCfg = TimingCfg()
    mocap: MocapOverrides = MocapOverrides()
    radio: RadioOverrides = RadioOverrides()
    # the leader's state broadcast to its followers (defaults: the same profile as the command radio)
    team_link: RadioOverrides = RadioOverrides()
    robots: list[RobotCfg] = Field(min_length=1)
    faults: list[FaultCfg] = Field(default_factory=list)
    obstacles: list[ObstacleCfg] = Field(default_factory=list)
    ftcc: FTCCCfg | None = None
    metrics: MetricsCfg = MetricsCfg()
    notes: str | None = None

    @model_validator(mode="after")
    def _consistency(self) -> "Scenario":
        names = [r.name for r in self.robots]
        if len(set(names)) != len(names):
            raise ValueError(f"robot names must be unique, got {names}")
        for i, f in enumerate(self.faults):
            if f.robot not in names:
                raise ValueError(f"faults.{i}.robot: unknown robot {f.robot!r} (robots: {names})")
        for i, r in enumerate(self.robots):
            c = r.controller
            if isinstance(c, FormationCfg) and (c.leader not in names or c.leader == r.name):
                raise ValueError(f"robots.{i}.controller.leader: {c.leader!r} is not another robot of {names}")
        if self.ftcc is not None:
            self._check_ftcc(self.ftcc, names)
        obstacle_names = [o.name for o in self.obstacles]
        if len(set(obstacle_names)) != len(obstacle_names):
            raise ValueError(f"obstacle names must be unique, got {obstacle_names}")
        dt = self.timing.physics_dt_s
        mocap, radio = self.mocap_params(), self.radio_params()  # the profile with the overrides applied
        checks = {
            "timing.control_period_s": self.timing.control_period_s,
            "mocap.latency_s": mocap.latency_s,
            "radio.delay_s": radio.delay_s,
            "team_link.delay_s": self.team_link_params().delay_s,
            "mocap.rate_hz (as a period)": 1.0 / mocap.rate_hz,
        }
        for key, value in checks.items():
            ensure_multiple(value, dt, key)
        return self

    def _check_ftcc(self, ftcc: FTCCCfg, names: list[str]) -> None:
        """A star formation led by robots[0] (Algorithm 4.1), and a new formation for one robot fewer."""
        followers = names[1:]
        if (v := ftcc.virtual_fault) is not None:
            if v.robot in names:
                raise ValueError(f"ftcc.virtual_fault.robot: {v.robot!r} is a real robot (robots: {names})")
            if ftcc.method != "hungarian":
                raise ValueError("ftcc.virtual_fault: needs method hungarian (the graph reconfigurations "
                                 "place every follower by its label)")
            followers = followers + [v.robot]
        if not isinstance(self.robots[0].controller, TrackingCfg):
            raise ValueError(f"ftcc: robots.0 ({names[0]!r}) must be a trajectory_tracking leader")
        for i, r in enumerate(self.robots[1:], start=1):
            if not isinstance(r.controller, FormationCfg) or r.controller.leader != names[0]:
                raise ValueError(f"ftcc: robots.{i} ({r.name!r}) must be a formation follower of {names[0]!r}")
            if r.controller.law != "lmpc":
                raise ValueError(f"ftcc: robots.{i}.controller.law: {r.controller.law!r}: the FTCC supervisor "
                                 "re-targets followers (promotion, parking, planned paths), which only the "
                                 "trajectory-tracking law 'lmpc' can follow")
        if ftcc.method == "hungarian":
            if ftcc.new_shape is not None:
                shapes = FORMATION_LIBRARY.get(len(followers), {})
                if ftcc.new_shape not in shapes:
                    raise ValueError(f"ftcc.new_shape: {ftcc.new_shape!r} is not a {len(followers)}-robot shape "
                                     f"of the library ({sorted(shapes)})")
            elif len(ftcc.new_slots_m) != len(followers) - 1:
                raise ValueError(f"ftcc.new_slots_m: {len(ftcc.new_slots_m)} slots given; after one fault "
                                 f"{len(followers) - 1} followers need a slot (or give ftcc.new_shape)")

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

    def leader_of(self, robot: str) -> str | None:
        """The robot whose broadcast ``robot`` follows, or None."""
        c = next(r.controller for r in self.robots if r.name == robot)
        return c.leader if isinstance(c, FormationCfg) else None

    @property
    def robot_names(self) -> list[str]:
        return [r.name for r in self.robots]


def ensure_multiple(value: float, dt: float, key: str) -> int:
    """Return ``value / dt`` as an integer, or raise if it is not one (the loop runs on a tick grid)."""
    n = round(value / dt)
    if abs(n * dt - value) > 1e-9 * max(1.0, abs(value)):
        raise ValueError(
            f"{key} = {value} s is not an integer multiple of the physics step {dt} s"
        )
    return n


# --------------------------------------------------------------------------------------------- loading
def scenario_path(ref: str) -> Path:
    """Resolve a scenario id (``scenarios/<id>.yaml``) or a path to a YAML file."""
    p = Path(ref)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = SCENARIO_DIR / f"{ref}.yaml"
    if not candidate.exists():
        known = ", ".join(sorted(q.stem for q in SCENARIO_DIR.glob("*.yaml")))
        raise ScenarioError(f"{ref}: no such scenario id or file (known ids: {known})")
    return candidate


def _format_validation_error(path: Path, err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        loc = ".".join(str(x) for x in e["loc"] if not (isinstance(x, str) and x in _UNION_TAGS))
        value = e.get("input")
        field = loc or "(top level)"
        lines.append(f"{path}: {field}: value {value!r}: {e['msg']}")
    return "\n".join(lines)


_UNION_TAGS = {"lissajous", "circle", "polyline", "trajectory_tracking", "formation", "openloop", "replay"}


def load_scenario(ref: str, overrides: dict[str, Any] | None = None) -> tuple[Scenario, Path]:
    """Load and validate a scenario by id or path, applying top-level ``overrides`` (CLI flags).

    Raises :class:`ScenarioError` naming the file, the field and the value on any invalid input.
    """
    path = scenario_path(ref)
    raw = _read_raw(path, ())
    raw = {**raw, **{k: v for k, v in (overrides or {}).items() if v is not None}}
    try:
        scn = Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(_format_validation_error(path, e)) from None
    _check_files(scn, path)
    return scn, path


def scenario_dict(ref: str) -> dict[str, Any]:
    """The scenario's keys as written, ``base:`` resolved, not validated (to derive variants from)."""
    return _read_raw(scenario_path(ref), ())


def _read_raw(path: Path, chain: tuple[Path, ...]) -> dict[str, Any]:
    """The file's top-level keys; with ``base: <id or path>``, the base scenario's keys updated by this
    file's (top level only: a ``robots`` or ``faults`` given here replaces the base's whole list)."""
    try:
        raw = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: file not found") from None
    except yaml.YAMLError as e:
        raise ScenarioError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(raw, dict):
        raise ScenarioError(f"{path}: (top level): value {raw!r}: expected a mapping of keys")
    if "base" not in raw:
        return raw
    base = raw.pop("base")
    base_path = scenario_path(str(base)) if not Path(str(base)).suffix else resolve_relative(str(base), path)
    if base_path.resolve() in {p.resolve() for p in (*chain, path)}:
        raise ScenarioError(f"{path}: base: value {base!r}: the bases form a cycle")
    return {**_read_raw(base_path, (*chain, path)), **raw}


def _check_files(scn: Scenario, path: Path) -> None:
    for i, robot in enumerate(scn.robots):
        c = robot.controller
        if isinstance(c, ReplayCfg):
            src = resolve_relative(c.source, path)
            if not src.exists():
                raise ScenarioError(
                    f"{path}: robots.{i}.controller.source: value {c.source!r}: no such file or directory"
                )


def resolve_relative(ref: str, scenario_file: Path) -> Path:
    p = Path(ref)
    return p if p.is_absolute() or p.exists() else (scenario_file.parent / p)


def list_scenarios() -> list[tuple[str, str]]:
    """(id, one-line description) of every scenario in ``scenarios/``."""
    out = []
    for p in sorted(SCENARIO_DIR.glob("*.yaml")):
        raw = _read_raw(p, ())
        out.append((p.stem, str(raw.get("description", "")).strip().splitlines()[0] if raw else ""))
    return out
