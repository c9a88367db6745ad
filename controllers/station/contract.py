"""The ground-station contract: what the lab PC's software receives and sends, robot by robot.

Each control period (thesis Figs. 3.5 and 4.1) a robot's station receives, in this order,

1. the motion-capture samples that have arrived since the last period (:class:`PoseSample`, OptiTrack's
   NatNet rigid body: pose, tracking-valid flag, mean error), ``on_measurement``;
2. its leader's newest broadcast, if one arrived over the team link (:class:`LeaderBroadcast`),
   ``on_team_message``;
3. its on-board range scan (:class:`RangeScan`), ``on_range``, when the robot has a scanner;
4. its wheel encoders (counts and the count-difference speed of the period that just ended), ``step``,

and returns a :class:`ControlStep`: the PWM duty per wheel to send over the radio, the period's
:class:`ControlFields` for ``control.parquet``, events, and its newest pose estimate. A robot with
followers is then asked for its ``broadcast``. A team executive (``controllers.station.team``) may send a
station :data:`StationCommand` between two periods (a new reference, slot, planned path, parking).

The twin's loop, a real-robot I/O layer and a network bridge all drive a station through exactly these
calls; a station never reads the simulator. Units are SI, angles in radians, wheels in the order of
``controllers.qgv.WHEELS``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

import numpy as np

from controllers.formation.leader_follower import FormationSlot, SlotTransition
from controllers.tracking.trajectory import Trajectory


@dataclass(slots=True)
class PoseSample:
    """One rigid body of one motion-capture frame, as the ground station receives it (NatNet: ``ID, x, y,
    z, qx, qy, qz, qw, MeanError, params``; bit 0 of params is the tracking-valid flag).

    A lost rigid body keeps its slot in the frame with ``valid`` False and NaN pose and error."""

    robot: int
    """Rigid body: the robot's row in the team (0 = the first robot of the scenario)."""
    t_capture: float
    """Exposure time [s]."""
    t_arrival: float
    """When the sample reaches the ground station [s] (exposure + latency)."""
    x: float
    """Position of the robot's reference point q, world frame [m]; NaN when not valid."""
    y: float
    z: float
    yaw: float
    """Heading [rad] in (−π, π]; NaN when not valid."""
    valid: bool
    """Tracking valid (NatNet params bit 0)."""
    mean_error_m: float
    """NatNet MeanError [m] (a quality level); NaN when not valid."""


class RangeScan(NamedTuple):
    """The on-board scanner's closest obstacle on each side (thesis Assumption 3.1, Fig. 3.4): distance [m]
    from q and angle [rad] at q from the robot's forward axis, positive to the left. Nothing seen on a
    side: distance inf, angle NaN."""

    d_left_m: float
    alpha_left_rad: float
    d_right_m: float
    alpha_right_rad: float

    @classmethod
    def unseen(cls) -> RangeScan:
        """Nothing on either side."""
        return cls(math.inf, math.nan, math.inf, math.nan)


NOT_SCANNED = RangeScan(math.nan, math.nan, math.nan, math.nan)
"""What a station logs for a period without a scan (no scanner, or its avoidance is off)."""


class LeaderBroadcast(NamedTuple):
    """A leader's state for its followers (eqs. 3.36–3.39 need p_l, ṗ_l, φ_l, φ̇_l), world frame.

    On the team link it travels as the float64 array ``as_array()`` (this field order)."""

    t_s: float
    """When the leader's station computed it [s]."""
    x_m: float
    y_m: float
    yaw_rad: float
    vx_m_s: float
    vy_m_s: float
    yaw_rate_rad_s: float
    ax_m_s2: float
    """Commanded acceleration (the FL's u = p̈), x [m/s²]."""
    ay_m_s2: float

    def as_array(self) -> np.ndarray:
        return np.array(self, dtype=float)

    @classmethod
    def from_array(cls, a: np.ndarray) -> LeaderBroadcast:
        return cls(*np.asarray(a, dtype=float).tolist())


LEADER_BROADCAST_WIDTH = len(LeaderBroadcast._fields)
"""Floats per team-link packet."""


class ControlFields(NamedTuple):
    """The station's columns of ``control.parquet`` for one period (``docs/logs.md``); NaN or "" where a
    station has nothing to report."""

    v_cmd: float = math.nan
    """Commanded linear velocity after correction and saturation [m/s]."""
    w_cmd: float = math.nan
    """Commanded yaw rate [rad/s]."""
    x_ref: float = math.nan
    """Reference position p_r(t) [m]."""
    y_ref: float = math.nan
    yaw_ref: float = math.nan
    """Reference heading φ_r(t), eq. 3.20 [rad]."""
    x_est: float = math.nan
    """The station's position estimate at t [m] (Remark 3.1)."""
    y_est: float = math.nan
    vx_est: float = math.nan
    """The station's velocity estimate at t [m/s]."""
    vy_est: float = math.nan
    xi: float = math.nan
    """Dynamic compensator state ξ, eq. 3.11 [m/s]."""
    mpc_cost: float = math.nan
    """LMPC objective J(k), eq. 3.22."""
    mpc_status: str = ""
    """Solver status, or what the station is doing instead (waiting_for_mocap, parked, holding)."""
    v_c: float = math.nan
    """Obstacle-avoidance correction, eq. 3.43 [m/s]."""
    w_c: float = math.nan
    """[rad/s]."""
    d_left: float = math.nan
    """The range scan used this period (:class:`RangeScan`) [m]."""
    alpha_left: float = math.nan
    """[rad]."""
    d_right: float = math.nan
    alpha_right: float = math.nan
    gamma_hat_left: float = math.nan
    """Diagnosed loss of effectiveness γ̂ of the left motor (``controllers.fault.fdd.monitor``)."""
    gamma_hat_right: float = math.nan
    gamma_tskf_left: float = math.nan
    """The diagnosis filter's own γ̂ of this period (eq. 4.18 for the two-stage filter)."""
    gamma_tskf_right: float = math.nan
    fdd_gate: str = ""
    """The FDD gate that kept this period from the detector (``DriveFaultMonitor.gate``: contact, slip,
    caster, range, startup, baseline), "" if none did."""


CONTROL_COLUMNS: tuple[str, ...] = ControlFields._fields
"""The station's columns of ``control.parquet``, in order."""

Event = tuple[str, dict[str, Any]]
"""(type, fields) of an ``events.jsonl`` record raised by a station (the loop adds t and the robot)."""


@dataclass
class ControlStep:
    """What a station returns for one control period."""

    duty: np.ndarray
    """PWM duty (left, right) in [−1, 1] to send over the radio."""
    fields: ControlFields = ControlFields()
    events: list[Event] = field(default_factory=list)
    solve_us: float | None = None
    """Wall time of the optimisation [µs], kept out of the (deterministic) logs."""
    estimate: tuple[float, float, float] | None = None
    """The station's newest pose estimate (x [m], y [m], yaw [rad]), None before the first: what the team
    executive knows of where the robot is."""
    transmit: bool = True
    """False: nothing goes over the radio this period (an external ground station's commands go out as
    they arrive, not at the twin's control ticks); ``duty`` is then what the robot was last sent."""


# ------------------------------------------------------------------------------ executive → station
@dataclass(frozen=True)
class Track:
    """Track ``trajectory`` from the next period on (re-coordination, a paused or resumed mission)."""

    trajectory: Trajectory


@dataclass(frozen=True)
class KeepSlot:
    """Keep ``slot`` in the (possibly new) leader's frame from its next broadcast on; with ``transition``
    reach it along that ramp (``controllers.formation.leader_follower.SlotTransition``) instead of at once."""

    slot: FormationSlot
    transition: SlotTransition | None = None


@dataclass(frozen=True)
class Lead:
    """Stop following: track ``trajectory`` as the team's leader (§4.3.1, a promoted follower)."""

    trajectory: Trajectory


@dataclass(frozen=True)
class FollowPlan:
    """Track a collision-free planned path (chapter 5) with the reactive avoidance off until :class:`Rejoin`."""

    path: Trajectory


@dataclass(frozen=True)
class Rejoin:
    """Back to following the leader's broadcasts in ``slot``, the reactive avoidance back on."""

    slot: FormationSlot


@dataclass(frozen=True)
class Park:
    """Leave the formation along ``path``; from ``parked_from_s`` [s] on command zero duty. While leaving,
    the diagnosed motor (``wheel`` 0 left, 1 right) is driven 1/(1 − ``gamma_hat``) harder."""

    path: Trajectory
    parked_from_s: float
    wheel: int
    gamma_hat: float


@dataclass(frozen=True)
class RearmDiagnosis:
    """A dismissed alarm: the motor ``wheel`` (0 left, 1 right) may be detected again."""

    wheel: int


@dataclass(frozen=True)
class Accommodate:
    """A diagnosed loss of effectiveness the robot goes on with (re-coordination): drive the motor
    ``wheel`` (0 left, 1 right) 1/(1 − ``gamma_hat``) harder from now on (its duty saturating at ±1)."""

    wheel: int
    gamma_hat: float


@dataclass(frozen=True)
class HoldDiagnosis:
    """The robot is in contact, or about to be: its FDD takes no evidence before ``until_s`` [s]."""

    until_s: float


StationCommand = Track | KeepSlot | Lead | FollowPlan | Rejoin | Park | RearmDiagnosis | Accommodate | HoldDiagnosis


class RobotStation(Protocol):
    """One robot's ground-station software (module docstring)."""

    def on_measurement(self, sample: PoseSample) -> None: ...

    def on_range(self, scan: RangeScan) -> None: ...

    def on_team_message(self, message: LeaderBroadcast) -> None: ...

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        """What this robot tells its followers after its step at t [s] (None: nothing to tell yet)."""

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        """The period starting at t [s]; encoder counts (int, per wheel) and speeds [rad/s] (the mean over
        the period that just ended)."""

    def command(self, order: StationCommand) -> None:
        """Obey the team executive (raise TypeError for an order the station cannot follow)."""
