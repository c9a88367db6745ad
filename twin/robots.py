"""The I/O layer between the twin and the controllers: builds each robot's ground-station controller
from its scenario entry and adapts it to the loop's :class:`~twin.loop.RobotController` interface.

The controllers themselves (``controllers/``) never see the simulator: an adapter hands them mocap samples
and encoder readings and takes PWM duty back, exactly what a real-robot I/O layer would do.
"""

from __future__ import annotations

import cmath
import math
from pathlib import Path

import numpy as np

from controllers.avoidance import ImpedanceAvoidance
from controllers.command import TrackerOutput
from controllers.fdd import DriveFaultMonitor
from controllers.formation import FormationSlot, FormationTrajectory
from controllers.ftcc import ParkingPath
from controllers.low_level import DriverModel, InverseMotorMap, MotorModel, body_velocity
from controllers.nmpc import NMPCParams, NonlinearMPCTracker
from controllers.nonlinear_formation import NonlinearFormationController, NonlinearFormationParams
from controllers.openloop import Chirp, DutyProgram, DutyReplay
from controllers.tracking import TrackerParams, TrajectoryTracker
from controllers.trajectory import Circle, Lissajous, Polyline, Trajectory
from twin.loop import ControlStep
from twin.mocap import MocapSample
from twin.runlog import table_columns
from twin.scenario import (
    CircleCfg,
    ControllerCfg,
    FormationCfg,
    LissajousCfg,
    OpenLoopCfg,
    PolylineCfg,
    ReplayCfg,
    RobotCfg,
    Scenario,
    ScenarioError,
    TrackingCfg,
    TrajectoryCfg,
    resolve_relative,
)


def make_trajectory(cfg: TrajectoryCfg) -> Trajectory:
    if isinstance(cfg, LissajousCfg):
        return Lissajous(center_m=cfg.center_m, amplitude_m=cfg.amplitude_m, period_s=cfg.period_s)
    if isinstance(cfg, CircleCfg):
        return Circle(center_m=cfg.center_m, radius_m=cfg.radius_m,
                      angular_rate_rad_s=cfg.angular_rate_rad_s, phase_rad=cfg.phase_rad)
    assert isinstance(cfg, PolylineCfg)
    return Polyline(corners_m=np.array(cfg.corners_m, dtype=float), speed_m_s=cfg.speed_m_s,
                    blend_radius_m=cfg.blend_radius_m, closed=cfg.closed)


def trajectory_of(cfg: ControllerCfg) -> Trajectory | None:
    """The reference a controller tracks (for metrics and plots), or None for open-loop controllers."""
    return make_trajectory(cfg.trajectory) if isinstance(cfg, TrackingCfg) else None


YAW_RATE_FILTER_S = 0.2
"""Time constant [s] of the low pass on the yaw rate a leader broadcasts (``TrackingAdapter.broadcast``).
Assumption: 4 control periods; on a circle (constant ω) it adds no error, in a transient a 0.2 s lag."""


class TrackingAdapter:
    """Chapter-3 tracker on the ground station: starts at the first valid mocap sample, zero duty before.

    Optionally with impedance obstacle avoidance (eqs. 3.41–3.43: the on-board scan's closest left and
    right obstacles → (v_c, ω_c) added to the LMPC's (v, ω), Fig. 3.5, the LMPC's turn rate yielding
    by the nearest obstacle's authority λ, ``controllers.tracking`` step 5), and, for a follower, a
    :class:`~controllers.formation.FormationTrajectory` fed by the leader's broadcasts. Every robot with
    followers broadcasts ``[t, x, y, yaw, vx, vy, ω, ax, ay]`` from its own estimate and commands.

    A follower does not avoid its own leader. The scanner sees every robot (Assumption 3.1), but the
    follower keeps a slot relative to its leader, often closer than d_max (1 m in §3.7.3): avoiding it
    would push the follower off its slot all the time (0.26 m RMS in ``ch3_exp3_cluttered``), while the
    thesis's Fig. 3.30 shows corrections only while the obstacle is passed. A side whose closest hit
    lies within ``LEADER_RADIUS_M`` of the leader's position (newest broadcast, placed with the
    follower's own estimate of the previous period) is dropped, as if nothing were seen on that side;
    the follower still avoids the other robots and the obstacles on its other side.
    """

    LEADER_RADIUS_M = 0.45
    """Hits within this distance [m] of the leader's reference point q are the leader's: the QGV's
    farthest point from q (front of the arm, rear corners) is ~0.33 m away, plus up to one control
    period of motion of both robots at v_max (2 × 2.5 cm) and the team link's delay."""

    def __init__(self, tracker: TrajectoryTracker, avoidance: ImpedanceAvoidance | None = None,
                 formation: FormationTrajectory | None = None, fdd: DriveFaultMonitor | None = None) -> None:
        self.tracker = tracker
        self.fdd = fdd
        self._driver = DriverModel()
        self._duty = np.zeros(2)  # duty commanded last period: what drove the wheels over that period
        self.avoidance = avoidance
        self.formation = formation
        self.started = False
        self._parked_from: float | None = None  # FTCC: from this time [s] on the robot is parked (zero duty)
        self._accommodation: np.ndarray | None = None  # FTCC: duty gain per wheel of a leaving robot (``park``)
        self._scan = np.full(4, np.nan)
        self._correction = (math.nan, math.nan)
        self._last: TrackerOutput | None = None
        self._yaw_rate = 0.0  # the encoders' yaw rate, low-passed [rad/s] (``broadcast``)
        Ts = tracker.params.Ts_s
        self._yaw_rate_gain = Ts / (YAW_RATE_FILTER_S + Ts)  # first-order low pass, one step per period
        self._planned = False  # tracking a planned path (``follow_plan``): no reactive avoidance

    def on_range(self, scan: np.ndarray) -> None:
        if self.avoidance is None or self._planned:
            return
        self._scan = scan = self._without_leader(scan)
        self._correction = self.avoidance.step(*scan)
        self.tracker.set_velocity_correction(*self._correction, authority=self.avoidance.authority)

    def _without_leader(self, scan: np.ndarray) -> np.ndarray:
        """[d_left, α_left, d_right, α_right] (m, rad) with a side whose hit is the leader set to unseen."""
        leader = None if self.formation is None else self.formation.last_message
        if leader is None or self._last is None:
            return scan
        own = self._last.estimate
        out = scan.copy()
        for col in (0, 2):
            if np.isfinite(out[col]):
                hit = complex(own.x, own.y) + out[col] * cmath.exp(1j * (own.yaw + out[col + 1]))
                if abs(hit - leader.position_m) < self.LEADER_RADIUS_M:
                    out[col], out[col + 1] = math.inf, math.nan
        return out

    def on_team_message(self, payload: np.ndarray) -> None:
        if self.formation is not None:
            self.formation.update(*payload)

    def broadcast(self, t: float) -> np.ndarray | None:
        """The leader's state for its followers' ``FormationTrajectory.update``: the estimated pose and
        velocity, the yaw rate the encoders measure (eqs. 2.5–2.6), low-passed with time constant
        ``YAW_RATE_FILTER_S``, and the commanded acceleration.

        The measured yaw rate, not the commanded one: on the physics plant the tyres' and caster's
        turning resistance makes a robot turn slower than commanded (ch3_sim2_triangle_qgv: ω_cmd
        0.324 rad/s for a true 0.250 on its circle), and a follower's slot velocity ṗ_fr = ṗ_l +
        ω × R(φ_l) l with the commanded ω was 5.5 cm/s off its position's derivative, which the
        follower's MPC settled as a 4–7 cm steady offset (4.9° formation angle error). The low pass:
        in the lab the encoders' yaw rate varies by 0.03 rad/s from period to period (quantisation and
        the leader's own wobble), 2.4 cm/s of slot velocity at 0.75 m, which the slow inner follower of
        ch4_exp2_degraded turned into ω commands jumping by 0.7–0.8 rad/s per period (std) and a γ̂
        noisy enough to miss its steady-state bound; filtered, 0.28–0.31 rad/s, and its steady γ̂ error
        fell from 0.02–0.04 to 0.001–0.009 (seeds 0–2), formation errors unchanged."""
        out = self._last
        if out is None:
            return None
        e = out.estimate
        return np.array([t, e.x, e.y, e.yaw, e.vx, e.vy, self._yaw_rate, out.accel_cmd[0], out.accel_cmd[1]])

    def on_measurement(self, s: MocapSample) -> None:
        if not self.started and s.valid:
            self.tracker.start(s.t_capture, s.x, s.y, s.yaw)
            self.started = True
        self.tracker.on_measurement(s.t_capture, s.x, s.y, s.yaw, s.valid)

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        w = body_velocity(*encoder_speed.tolist())[1]  # the encoders' yaw rate over the period that just ended
        self._yaw_rate += self._yaw_rate_gain * (w - self._yaw_rate)
        fdd_fields, fdd_events = self._diagnose(t, encoder_speed)
        idle = "waiting_for_mocap" if not self.started else "parked" if self._is_parked(t) else None
        if idle is not None:
            self._duty = np.zeros(2)
            return ControlStep(self._duty, {"mpc_status": idle, **fdd_fields}, fdd_events)
        out = self._last = self.tracker.step(t)
        self._duty = out.duty if self._accommodation is None else np.clip(out.duty * self._accommodation, -1.0, 1.0)
        est = out.estimate
        fields = {
            "v_cmd": out.v_cmd, "w_cmd": out.w_cmd,
            "x_ref": out.ref_position[0], "y_ref": out.ref_position[1], "yaw_ref": out.ref_heading,
            "x_est": est.x, "y_est": est.y, "vx_est": est.vx, "vy_est": est.vy,
            "xi": out.xi, "mpc_cost": out.mpc_cost, "mpc_status": out.mpc_status,
            "v_c": self._correction[0], "w_c": self._correction[1],
            "d_left": self._scan[0], "alpha_left": self._scan[1],
            "d_right": self._scan[2], "alpha_right": self._scan[3],
        }
        fields.update(fdd_fields)
        events = [("solver_fallback", {"status": out.mpc_status})] if out.fallback else []
        solve_us = None if out.solve_time_s is None else out.solve_time_s * 1e6
        return ControlStep(self._duty, fields, events + fdd_events, solve_us=solve_us)

    # ------------------------------------------------------------------- FTCC (twin.supervisor)
    def pose_estimate(self) -> tuple[float, float, float] | None:
        """The ground station's newest estimate (x [m], y [m], yaw [rad]) of this robot, None before the first."""
        if self._last is None:
            return None
        e = self._last.estimate
        return e.x, e.y, e.yaw

    def reference_error_m(self) -> float | None:
        """Distance [m] from the newest estimate to the reference of the last period (None before the first)."""
        if self._last is None:
            return None
        e, ref = self._last.estimate, self._last.ref_position
        return math.hypot(e.x - ref[0], e.y - ref[1])

    def set_trajectory(self, trajectory: Trajectory) -> None:
        """Track ``trajectory`` from the next period on (re-coordination, a promoted leader)."""
        self.tracker.trajectory = trajectory

    def set_slot(self, slot: FormationSlot) -> None:
        """Keep ``slot`` in the (possibly new) leader's frame from the next broadcast on."""
        assert self.formation is not None, "only a follower has a slot"
        self.formation.slot = slot

    def follow_plan(self, path: Trajectory) -> None:
        """Track a collision-free planned path (chapter 5's CPTD + PSO, D kept along the whole path) with
        the reactive avoidance off until ``rejoin``: the plan already keeps every robot D = 0.5 m apart,
        and the impedance law, active out to d_max = 1.5 m, would push the robot off it (measured on
        ch5_sim_pso: F4's path passing 0.7 m from the stopped leader, ω_c up to 0.55 rad/s, 0.47 m off
        its slot at the plan's end)."""
        self.tracker.trajectory = path
        self._planned = True
        self.tracker.set_velocity_correction(0.0, 0.0)
        self._correction, self._scan = (0.0, 0.0), np.full(4, np.nan)  # nothing sensed or corrected

    def rejoin(self, slot: FormationSlot) -> None:
        """Back to following the leader's broadcasts, now in ``slot`` (after tracking a planned path),
        with the reactive avoidance back on."""
        assert self.formation is not None, "only a follower rejoins"
        self.formation.slot = slot
        self.tracker.trajectory = self.formation
        self._planned = False

    def lead(self, trajectory: Trajectory) -> None:
        """Stop following: track ``trajectory`` as the team's leader (§4.3.1, the promoted follower)."""
        assert self.formation is not None, "only a follower is promoted"
        self.tracker.trajectory = trajectory
        self.formation = None

    def park(self, path: ParkingPath, wheel: int, gamma_hat: float, hold_s: float = 2.0) -> None:
        """Leave the formation along ``path``; from its arrival + ``hold_s`` [s] on, command zero duty.

        While leaving, the diagnosed motor's duty is divided by 1 − γ̂ (saturating at ±1): with one motor
        at 15 % the tracker alone cannot turn toward that motor's side and the robot would veer into the
        team. Fault accommodation of the leaving robot only (assumption; the thesis does not say how it
        gets out); the re-coordinated robots keep the thesis's uncompensated low level."""
        self.formation = None
        self.tracker.trajectory = path
        self._parked_from = path.arrival_s + hold_s
        self._accommodation = np.ones(2)
        self._accommodation[wheel] = 1.0 / max(1.0 - gamma_hat, 1e-3)

    def rearm_fdd(self, wheel: int) -> None:
        """A dismissed alarm (decision ``none``): the wheel's motor may be detected again."""
        if self.fdd is not None:
            self.fdd.detector.rearm(wheel)

    def _is_parked(self, t: float) -> bool:
        return self._parked_from is not None and t >= self._parked_from - 1e-9

    def _diagnose(self, t: float, encoder_speed: np.ndarray) -> tuple[dict, list]:
        """Chapter-4 FDD: the volts the ground station believes it applied over the period that just ended
        (its last duty through ``DriverModel``), the encoder speeds of that period and the robot's own
        pose estimate of the previous period (velocity and yaw, for the monitor's slip gate) → γ̂,
        detections."""
        if self.fdd is None:
            return {}, []
        est = None if self._last is None else self._last.estimate
        pose = None if est is None else (est.vx, est.vy, est.yaw)
        gamma, new = self.fdd.step(self._driver.voltage(self._duty), encoder_speed, t, pose=pose)
        raw = self.fdd.gamma_tskf
        fields = {"gamma_hat_left": float(gamma[0]), "gamma_hat_right": float(gamma[1]),
                  "gamma_tskf_left": float(raw[0]), "gamma_tskf_right": float(raw[1])}
        events = [("fault_detected", {"wheel": ("left", "right")[i], "gamma_hat": float(gamma[i])}) for i in new]
        return fields, events


class DutyAdapter:
    """Open-loop duty program or replay: the duty at the control tick, no feedback."""

    def __init__(self, program: DutyProgram | DutyReplay) -> None:
        self.program = program

    def on_measurement(self, s: MocapSample) -> None:
        pass  # open loop: measurements are logged by the loop, not used

    def on_range(self, scan: np.ndarray) -> None:
        pass

    def on_team_message(self, payload: np.ndarray) -> None:
        pass

    def broadcast(self, t: float) -> None:
        return None

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        return ControlStep(self.program.duty(t), {})


def _tracker(cfg: TrackingCfg | FormationCfg, scn: Scenario, trajectory: Trajectory) -> TrajectoryTracker:
    """FL + LMPC (the thesis), the nonlinear-MPC peer with the same limits and I/O (``mpc: nonlinear``), or
    for a follower with ``law: nonlinear`` the chapter-5 law on its ``FormationTrajectory``."""
    motor_map = InverseMotorMap(MotorModel(), DriverModel())
    if isinstance(cfg, FormationCfg) and cfg.law == "nonlinear":
        assert isinstance(trajectory, FormationTrajectory)
        law = NonlinearFormationParams(k1=cfg.k1_per_s, k2=cfg.k2_per_s, lookahead_m=cfg.lookahead_m,
                                       Ts_s=scn.timing.control_period_s, v_max_m_s=cfg.v_max_m_s,
                                       w_max_rad_s=cfg.w_max_rad_s)
        return NonlinearFormationController(trajectory, law, motor_map)  # type: ignore[return-value]
    if cfg.mpc == "nonlinear":
        nmpc = NMPCParams(Ts_s=scn.timing.control_period_s, v_max_m_s=cfg.v_max_m_s, w_max_rad_s=cfg.w_max_rad_s,
                          reverse=cfg.reverse)
        return NonlinearMPCTracker(trajectory, nmpc, motor_map)  # type: ignore[return-value]
    params = TrackerParams(
        Ts_s=scn.timing.control_period_s, Q_diag=cfg.q_diag, R_diag=cfg.r_diag,
        horizon_pred=cfg.horizon_pred, horizon_ctrl=cfg.horizon_ctrl, accel_max_m_s2=cfg.accel_max_m_s2,
        v_max_m_s=cfg.v_max_m_s, w_max_rad_s=cfg.w_max_rad_s, terminal_cost=cfg.terminal_cost,
        reverse=cfg.reverse, velocity_source=cfg.velocity_source, xi_min_m_s=cfg.xi_min_m_s,
        discretisation=cfg.discretisation,
    )
    return TrajectoryTracker(trajectory, params, motor_map)


def _program(cfg: OpenLoopCfg) -> DutyProgram:
    steps = sorted(cfg.steps, key=lambda s: s.t_s)
    return DutyProgram(
        step_times_s=tuple(s.t_s for s in steps),
        step_duties=tuple(tuple(s.duty) for s in steps),
        chirps=tuple(Chirp(c.wheel, c.t_start_s, c.t_end_s, c.f0_hz, c.f1_hz, c.amplitude) for c in cfg.chirps),
    )


def load_replay(cfg: ReplayCfg, robot: str, scenario_file: Path) -> DutyReplay:
    """Duty sequence from a CSV (t, duty_left, duty_right) or a run directory's ``control.parquet``."""
    src = resolve_relative(cfg.source, scenario_file)
    if src.is_dir():
        cols = table_columns(src, "control", cfg.robot or robot)
        if not cols or not len(cols["t"]):
            raise ScenarioError(f"{scenario_file}: controller.source: value {cfg.source!r}: "
                                f"no control rows for robot {cfg.robot or robot!r}")
        return DutyReplay(cols["t"], np.column_stack([cols["duty_left"], cols["duty_right"]]))
    try:
        data = np.genfromtxt(src, delimiter=",", names=True)
        return DutyReplay(np.atleast_1d(data["t"]),
                          np.column_stack([np.atleast_1d(data["duty_left"]), np.atleast_1d(data["duty_right"])]))
    except (ValueError, KeyError) as e:
        raise ScenarioError(f"{scenario_file}: controller.source: value {cfg.source!r}: "
                            f"expected CSV columns t, duty_left, duty_right ({e})") from None


def make_controller(robot: RobotCfg, scn: Scenario, scenario_file: Path) -> TrackingAdapter | DutyAdapter:
    c = robot.controller
    if isinstance(c, (TrackingCfg, FormationCfg)):
        formation = None
        if isinstance(c, FormationCfg):
            slot = FormationSlot.from_degrees(c.distance_m, c.angle_deg)
            formation = FormationTrajectory(slot, (robot.start.x_m, robot.start.y_m))
        trajectory = formation if formation is not None else make_trajectory(c.trajectory)  # type: ignore[union-attr]
        avoidance = ImpedanceAvoidance(Ts=scn.timing.control_period_s) if c.avoidance else None
        fdd = DriveFaultMonitor(MotorModel(), scn.timing.control_period_s) if c.fdd else None
        return TrackingAdapter(_tracker(c, scn, trajectory), avoidance, formation, fdd)
    if isinstance(c, OpenLoopCfg):
        return DutyAdapter(_program(c))
    return DutyAdapter(load_replay(c, robot.name, scenario_file))
