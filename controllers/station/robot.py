"""One robot's ground-station software: the closed-loop station of the thesis and an open-loop one.

:class:`TrackingStation` runs a chapter-3/5 tracker (FL + LMPC, its nonlinear-MPC peer or the chapter-5
leader–follower law) from the robot's mocap samples, with the optional impedance obstacle avoidance
(eqs. 3.41–3.43) on its range scan, a leader's broadcast for a follower (eqs. 3.32–3.40) and the
chapter-4 fault diagnosis on its encoders (``controllers.fault.fdd.monitor``); it obeys the team executive's
commands (``controllers.station.contract``). :class:`DutyStation` plays a duty program or a recording.
"""

from __future__ import annotations

import cmath
import math
from typing import Any, Protocol

import numpy as np

from controllers.drive.low_level import body_velocity
from controllers.drive.openloop import DutyProgram, DutyReplay
from controllers.fault.fdd.monitor import DriveFaultMonitor
from controllers.fault.fdd.thesis_monitor import ThesisFaultMonitor
from controllers.formation.avoidance import ImpedanceAvoidance
from controllers.formation.leader_follower import FormationTrajectory
from controllers.numerics import TIME_TOL_S
from controllers.qgv import WHEELS, DriverModel
from controllers.station.contract import (
    NOT_SCANNED,
    Accommodate,
    ControlFields,
    ControlStep,
    Event,
    FollowPlan,
    HoldDiagnosis,
    KeepSlot,
    Lead,
    LeaderBroadcast,
    Park,
    PoseSample,
    RangeScan,
    RearmDiagnosis,
    Rejoin,
    StationCommand,
    Track,
)
from controllers.tracking.command import TrackerOutput
from controllers.tracking.trajectory import Trajectory

YAW_RATE_FILTER_S = 0.2
"""Time constant [s] of the low pass on the yaw rate a leader broadcasts (``TrackingStation.broadcast``).
Assumption: 4 control periods; on a circle (constant ω) it adds no error, in a transient a 0.2 s lag."""

LEADER_RADIUS_M = 0.45
"""A follower's scan hits within this distance [m] of its leader's reference point q are the leader's: the
QGV's farthest point from q (front of the arm, rear corners) is about 0.33 m away, plus up to one control
period of motion of both robots at v_max (2 × 2.5 cm) and the team link's delay."""


class Tracker(Protocol):
    """What a station needs of a robot controller (``controllers.tracking.tracker``, ``controllers.tracking.nmpc``,
    ``controllers.formation.nonlinear``)."""

    trajectory: Trajectory

    def start(self, t0: float, x: float, y: float, yaw: float) -> None: ...

    def on_measurement(self, t_capture: float, x: float, y: float, yaw: float, valid: bool) -> None: ...

    def set_velocity_correction(self, v_c: float, w_c: float, authority: float = 0.0) -> None: ...

    def derate(self, factor: float) -> None: ...

    def step(self, t: float) -> TrackerOutput: ...


class TrackingStation:
    """A closed-loop robot on the ground station; zero duty until its first valid mocap sample.

    Avoidance: the range scan's closest left and right obstacles give (v_c, ω_c), added to the tracker's
    (v, ω) with the nearest obstacle's authority λ over its turn rate (Fig. 3.5, ``controllers.tracking.tracker``
    step 5). A follower does not avoid its own leader: the scanner sees every robot (Assumption 3.1), but
    a follower keeps a slot relative to its leader, often closer than d_max (1 m in §3.7.3), and avoiding
    it would push the follower off its slot all the time, while the thesis's Fig. 3.30 shows corrections
    only while the obstacle is passed. A side whose closest hit lies within :data:`LEADER_RADIUS_M` of the
    leader's position (newest broadcast, placed with the follower's own estimate of the previous period) is
    dropped, as if nothing were seen there; the follower still avoids everything else.

    Every robot with followers broadcasts its estimated pose and velocity, the yaw rate its encoders
    measure (eqs. 2.5–2.6), low-passed over :data:`YAW_RATE_FILTER_S`, and its commanded acceleration. The
    measured yaw rate, not the commanded one: tyre and caster scrub make a robot turn slower than
    commanded (docs/decisions.md, "leader broadcast").
    """

    def __init__(
        self,
        tracker: Tracker,
        Ts_s: float,
        avoidance: ImpedanceAvoidance | None = None,
        formation: FormationTrajectory | None = None,
        fdd: DriveFaultMonitor | ThesisFaultMonitor | None = None,
        driver: DriverModel | None = None,
    ) -> None:
        self.tracker = tracker
        self.avoidance = avoidance
        self.formation = formation
        self.fdd = fdd
        self._driver = driver or DriverModel()
        self._duty = np.zeros(2)  # duty commanded last period: what drove the wheels over that period
        self.started = False
        self._parked_from: float | None = None  # from this time [s] on the robot is parked (zero duty)
        self._accommodation: np.ndarray | None = None  # duty gain per wheel (``Park``, ``Accommodate``)
        self._scan = NOT_SCANNED
        self._correction = (math.nan, math.nan)
        self._last: TrackerOutput | None = None
        self._yaw_rate = 0.0  # the encoders' yaw rate, low-passed [rad/s]
        self._yaw_rate_gain = Ts_s / (YAW_RATE_FILTER_S + Ts_s)  # first-order low pass, one step per period
        self._planned = False  # tracking a planned path (``FollowPlan``): no reactive avoidance

    # ------------------------------------------------------------------------------------- inputs
    def on_measurement(self, s: PoseSample) -> None:
        if not self.started and s.valid:
            self.tracker.start(s.t_capture, s.x, s.y, s.yaw)
            self.started = True
        self.tracker.on_measurement(s.t_capture, s.x, s.y, s.yaw, s.valid)

    def on_range(self, scan: RangeScan) -> None:
        if self.avoidance is None or self._planned:
            return
        self._scan = scan = self._without_leader(scan)
        self._correction = self.avoidance.step(*scan)
        self.tracker.set_velocity_correction(*self._correction, authority=self.avoidance.authority)

    def _without_leader(self, scan: RangeScan) -> RangeScan:
        """The scan with a side whose hit is the leader set to unseen (class docstring)."""
        leader = None if self.formation is None else self.formation.last_message
        if leader is None or self._last is None:
            return scan
        own = self._last.estimate
        out = list(scan)
        for col in (0, 2):
            if math.isfinite(out[col]):
                hit = complex(own.x, own.y) + out[col] * cmath.exp(1j * (own.yaw + out[col + 1]))
                if abs(hit - leader.position_m) < LEADER_RADIUS_M:
                    out[col], out[col + 1] = math.inf, math.nan
        return RangeScan(*out)

    def on_team_message(self, message: LeaderBroadcast) -> None:
        if self.formation is not None:
            self.formation.update(*message)

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        out = self._last
        if out is None:
            return None
        e = out.estimate
        return LeaderBroadcast(
            t, e.x, e.y, e.yaw, e.vx, e.vy, self._yaw_rate, float(out.accel_cmd[0]), float(out.accel_cmd[1])
        )

    # --------------------------------------------------------------------------------------- step
    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        w = body_velocity(*encoder_speed.tolist())[1]  # the encoders' yaw rate over the period that just ended
        self._yaw_rate += self._yaw_rate_gain * (w - self._yaw_rate)
        fdd_fields, fdd_events = self._diagnose(t, encoder_speed)
        idle = "waiting_for_mocap" if not self.started else "parked" if self._is_parked(t) else None
        if idle is not None:
            self._duty = np.zeros(2)
            return ControlStep(
                self._duty, ControlFields(mpc_status=idle, **fdd_fields), fdd_events, estimate=self._estimate()
            )
        out = self._last = self.tracker.step(t)
        self._duty = out.duty if self._accommodation is None else np.clip(out.duty * self._accommodation, -1.0, 1.0)
        est = out.estimate
        fields = ControlFields(
            v_cmd=out.v_cmd,
            w_cmd=out.w_cmd,
            x_ref=out.ref_position[0],
            y_ref=out.ref_position[1],
            yaw_ref=out.ref_heading,
            x_est=est.x,
            y_est=est.y,
            vx_est=est.vx,
            vy_est=est.vy,
            xi=out.xi,
            mpc_cost=out.mpc_cost,
            mpc_status=out.mpc_status,
            v_c=self._correction[0],
            w_c=self._correction[1],
            d_left=self._scan[0],
            alpha_left=self._scan[1],
            d_right=self._scan[2],
            alpha_right=self._scan[3],
            **fdd_fields,
        )
        events: list[Event] = [("solver_fallback", {"status": out.mpc_status})] if out.fallback else []
        solve_us = None if out.solve_time_s is None else out.solve_time_s * 1e6
        return ControlStep(self._duty, fields, events + fdd_events, solve_us=solve_us, estimate=(est.x, est.y, est.yaw))

    def _estimate(self) -> tuple[float, float, float] | None:
        if self._last is None:
            return None
        e = self._last.estimate
        return e.x, e.y, e.yaw

    def _is_parked(self, t: float) -> bool:
        return self._parked_from is not None and t >= self._parked_from - TIME_TOL_S

    def _diagnose(self, t: float, encoder_speed: np.ndarray) -> tuple[dict[str, Any], list[Event]]:
        """Chapter-4 FDD: the volts the ground station believes it applied over the period that just ended
        (its last duty through ``DriverModel``), the encoder speeds of that period and the robot's own pose
        estimate of the previous period (velocity and yaw, for the monitor's slip gate) → γ̂, detections."""
        if self.fdd is None:
            return {}, []
        est = None if self._last is None else self._last.estimate
        pose = None if est is None else (est.vx, est.vy, est.yaw)
        gamma, new = self.fdd.step(self._driver.voltage(self._duty), encoder_speed, t, pose=pose)
        raw = self.fdd.gamma_filter
        fields: dict[str, Any] = {
            "fdd_gate": self.fdd.gate,
            "gamma_hat_left": float(gamma[0]),
            "gamma_hat_right": float(gamma[1]),
            "gamma_tskf_left": float(raw[0]),
            "gamma_tskf_right": float(raw[1]),
        }
        events: list[Event] = [("fault_detected", {"wheel": WHEELS[i], "gamma_hat": float(gamma[i])}) for i in new]
        return fields, events

    # ----------------------------------------------------------------------------------- commands
    def command(self, order: StationCommand) -> None:
        """Obey the team executive (``controllers.station.contract`` lists the orders)."""
        if isinstance(order, Track):
            self.tracker.trajectory = order.trajectory
        elif isinstance(order, KeepSlot):
            formation = self._follower()
            formation.slot, formation.transition = order.slot, order.transition
        elif isinstance(order, Lead):
            self._follower()
            self.tracker.trajectory = order.trajectory
            self.formation = None
        elif isinstance(order, FollowPlan):
            self._follow_plan(order.path)
        elif isinstance(order, Rejoin):
            formation = self._follower()
            formation.slot, formation.transition = order.slot, None
            self.tracker.trajectory = formation
            self._planned = False
        elif isinstance(order, Park):
            self._park(order)
        elif isinstance(order, Accommodate):
            self._accommodate(order.wheel, order.gamma_hat)
        elif isinstance(order, HoldDiagnosis):
            if self.fdd is not None:
                self.fdd.hold(order.until_s)
        elif isinstance(order, RearmDiagnosis):
            if self.fdd is not None:
                self.fdd.detector.rearm(order.wheel)
        else:
            raise TypeError(f"TrackingStation cannot follow {order!r}")

    def _follower(self) -> FormationTrajectory:
        if self.formation is None:
            raise TypeError("only a formation follower takes a slot, rejoins or is promoted")
        return self.formation

    def _follow_plan(self, path: Trajectory) -> None:
        """Track a planned path with the reactive avoidance off: the plan keeps every robot D apart along
        its whole length, and the impedance law, active out to d_max = 1.5 m, would push the robot off it
        (docs/decisions.md, "planned paths")."""
        self.tracker.trajectory = path
        self._planned = True
        self.tracker.set_velocity_correction(0.0, 0.0)
        self._correction, self._scan = (0.0, 0.0), NOT_SCANNED

    def _park(self, order: Park) -> None:
        """Leave the formation along the path, then stop. While leaving, the diagnosed motor's duty is
        divided by 1 − γ̂ (saturating at ±1): with one motor at 15 % the tracker alone cannot turn toward
        that motor's side and the robot would veer into the team (docs/decisions.md, "leaving robot")."""
        self.formation = None
        self.tracker.trajectory = order.path
        self._parked_from = order.parked_from_s
        self._accommodate(order.wheel, order.gamma_hat)

    def _accommodate(self, wheel: int, gamma_hat: float) -> None:
        """Drive the motor diagnosed at γ̂ 1/(1 − γ̂) harder from now on (its duty saturating at ±1), and
        ask of the robot no more than that motor can give: v_max and ω_max × (1 − γ̂) (once)."""
        first = self._accommodation is None
        self._accommodation = np.ones(2)
        self._accommodation[wheel] = 1.0 / max(1.0 - gamma_hat, 1e-3)
        if first:
            self.tracker.derate(max(1.0 - gamma_hat, 0.05))


class DutyStation:
    """Open-loop duty program or replay: the duty at the control tick, no feedback, no commands."""

    def __init__(self, program: DutyProgram | DutyReplay) -> None:
        self.program = program

    def on_measurement(self, s: PoseSample) -> None:
        pass  # open loop: the loop logs the measurements, the program does not use them

    def on_range(self, scan: RangeScan) -> None:
        pass

    def on_team_message(self, message: LeaderBroadcast) -> None:
        pass

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        return None

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        return ControlStep(self.program.duty(t))

    def command(self, order: StationCommand) -> None:
        raise TypeError(f"an open-loop station cannot follow {order!r}")
