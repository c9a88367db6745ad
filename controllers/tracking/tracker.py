"""Single-robot trajectory tracking: feedback linearisation + linear MPC (thesis §3.2, Figs. 3.1, 3.5).

One control period (``TrajectoryTracker.step``), all on the ground station, no simulator access:

1. estimate (x, y, ẋ, ẏ) at t from the mocap samples received so far (``PoseEstimator``, Remark 3.1),
   latency compensated by prediction with the acceleration commanded in the previous periods;
2. reference p_r, ṗ_r, p̈_r at t, and the feedforward v_r, ω_r, φ_r (eqs. 3.18–3.20, for the log);
3. z_e = z − z_ref with z = (x, y, ẋ, ẏ) (eq. 3.12), LMPC δu (eqs. 3.21–3.27), u = p̈_r + δu, |u_i| ≤ a_max;
4. dynamic compensator (eq. 3.11): (v, ω) to hold over the period;
5. + the avoidance's correction (v_c, ω_c) (Fig. 3.5), saturated to |v| ≤ v_max, |ω| ≤ ω_max [m/s, rad/s]:
   v = sat(sat_dir(v_FL) + v_c), ω = sat((1 − λ)·sat(ω_FL) + ω_c), with v_FL ∈ [0, v_max] (Table 5.1:
   [0, 0.5] m/s; [−v_max, 0] when ``reverse``). Only v_c drives against that direction; a robot facing away
   from its reference stops and turns (ω = u_⊥/ξ_min with the direction's sign, eq. 3.11's guard), its
   scanner seeing ±100° ahead only. Anti-windup: ξ stays within the same limits, and if v was clipped ξ is
   reset to the clipped v minus v_c (docs/decisions.md, "compensator anti-windup"). λ ∈ [0, 1] is the
   correction's authority (``set_velocity_correction``; 0 by default, the thesis's plain sum;
   ``controllers.station.robot`` passes ``ImpedanceAvoidance.authority``; why: docs/decisions.md,
   "impedance avoidance"); v is not scaled. With λ = 0 again once the obstacle is behind, the robot
   returns to its reference (§3.6.3); a reference through an obstacle is a local minimum (it stops);
6. the acceleration these (v, ω) impose, tangential (ξ(t+Ts) − ξ(t))/Ts and normal v·ω, goes to the
   estimator as its known input from t on;
7. wheel speeds (eqs. 2.5–2.6) and PWM duty (``InverseMotorMap``).

z3, z4: ``"estimate"`` (default) is the filtered mocap velocity (Remark 3.1), closing the loop on what the
robot does (slip, motor lag, faults); ``"compensator"`` is ξ(cos φ, sin φ) (eq. 3.12), noise-free but
blind to a difference between commanded and actual speed. Holding: within ``hold_tolerance_m`` of a
reference at rest (|ṗ_r| ≤ ``hold_speed_m_s``, or ``moving(t)`` False) v = ω = 0 before the avoidance
correction, ξ = 0, no MPC solve (``mpc_status`` "holding"; why: docs/decisions.md, "holding at rest").
``step`` must be called every ``Ts_s`` seconds: the MPC model and the compensator are discretised at Ts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from controllers.drive.low_level import InverseMotorMap
from controllers.qgv import HALF_AXLE_M, WHEEL_RADIUS_M
from controllers.tracking.command import CorrectedCommand, TrackerOutput, clip
from controllers.tracking.estimator import EstimatedState, EstimatorParams
from controllers.tracking.feedback_linearisation import DynamicCompensator, discrete_double_integrator
from controllers.tracking.feedforward import feedforward
from controllers.tracking.lmpc import LinearMPC
from controllers.tracking.trajectory import Trajectory


@dataclass(frozen=True)
class TrackerParams:
    """Parameters of the chapter-3 tracker."""

    Ts_s: float = 0.05
    """Control period (Table 3.1)."""
    Q_diag: tuple[float, float, float, float] = (1.0, 1.0, 0.8, 0.8)
    """Diagonal of the state weight Q on (x, y, ẋ, ẏ) errors (§3.6)."""
    R_diag: tuple[float, float] = (0.1, 0.1)
    """Diagonal of the input weight R = 0.1·I (§3.6)."""
    horizon_pred: int = 5
    """N_p (Table 3.1, p)."""
    horizon_ctrl: int = 2
    """N_c (Table 3.1, c), read as move blocking (``controllers.tracking.lmpc``)."""
    accel_max_m_s2: float = 1.5
    """Bound on each component of u = (ẍ, ÿ). Assumption: below the grip limit of rubber on a
    lab floor (μ ≈ 0.5 → 5 m/s²) and well above the ∞ path's 0.12 m/s²."""
    v_max_m_s: float = 0.5
    """Speed limit |v| (Table 5.1: v ∈ [0, 0.5] m/s)."""
    w_max_rad_s: float = 2.0
    """Turn-rate limit |ω|. Assumption: above the ∞ path's peak ω_r of 1.22 rad/s and, with v_max,
    within the wheel-speed capability (v_max + h·ω_max ≤ r·ω_wheel,max, checked at construction)."""
    terminal_cost: bool = True
    """Use the DARE terminal weight of eq. 3.27 (the thesis's stabilising form, Theorem 3.3). Without
    it (eq. 3.22 alone) the 0.25 s horizon barely sees position errors: the unconstrained closed loop
    has a position time constant of 5.7 s (0.8 s with it), too slow for the ∞ path of §3.6.1."""
    reverse: bool = False
    """Drive backwards (eqs. 3.18, 3.20 with K_d = 1): ξ(0) = −|ṗ_r(0)|."""
    velocity_source: Literal["estimate", "compensator"] = "estimate"
    """Where z3, z4 come from (module docstring)."""
    xi_min_m_s: float = 0.05
    """Singularity guard of the compensator (``DynamicCompensator``)."""
    discretisation: Literal["zoh", "euler"] = "zoh"
    """MPC model (``discrete_double_integrator``); "euler" is the thesis's eq. 3.21."""
    half_axle_m: float = HALF_AXLE_M
    """h of eq. 2.5."""
    wheel_radius_m: float = WHEEL_RADIUS_M
    """r of eq. 2.6."""
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    """Mocap filter (``controllers.tracking.estimator``)."""
    hold_speed_m_s: float = 0.02
    """A reference slower than this [m/s] is at rest (module docstring, "Holding"). Assumption: above
    the lab estimator's velocity noise (≈ 9 mm/s, ``controllers.tracking.estimator``) that a follower's slot
    inherits from a resting leader's broadcast."""
    hold_tolerance_m: float = 0.1
    """Position error [m] within which a robot holds still at a reference at rest. Assumption: above
    the 6.6 cm a lab robot overshoots when its open path ends at 0.23 m/s (ch3_exp3_cluttered)."""


class TrajectoryTracker(CorrectedCommand):
    """The chapter-3 single-robot controller (module docstring)."""

    def __init__(self, trajectory: Trajectory, params: TrackerParams, motor_map: InverseMotorMap) -> None:
        super().__init__(params, motor_map)
        self.trajectory = trajectory
        A, B = discrete_double_integrator(params.Ts_s, params.discretisation)
        a_max = np.full(2, params.accel_max_m_s2)
        self.mpc = LinearMPC(
            A,
            B,
            np.diag(params.Q_diag),
            np.diag(params.R_diag),
            params.horizon_pred,
            params.horizon_ctrl,
            -a_max,
            a_max,
            terminal_cost=params.terminal_cost,
        )
        self.compensator = DynamicCompensator(0.0, params.xi_min_m_s)

    def start(self, t0: float, x: float, y: float, yaw: float) -> None:
        """Begin at time t0 [s] from the measured pose (robot at rest): ξ(t0) = v_r(t0) (Remark 3.3)."""
        _, dp_r, ddp_r = self.trajectory.eval(t0)
        self.compensator.reset(feedforward(dp_r, ddp_r, self.params.reverse)[0])
        self.estimator.reset(t0, x, y, yaw)

    def step(self, t: float) -> TrackerOutput:
        """Commands for the control period starting at t [s]."""
        p = self.params
        est = self.estimator.estimate(t)
        p_r, dp_r, ddp_r = self.trajectory.eval(t)
        (xr, yr), (dxr, dyr), (ax_r, ay_r) = p_r.tolist(), dp_r.tolist(), ddp_r.tolist()  # floats: ``lmpc``
        v_r, w_r, phi_r = feedforward((dxr, dyr), (ax_r, ay_r), p.reverse)
        phi = est.yaw
        if p.velocity_source == "estimate":
            vx, vy = est.vx, est.vy
        else:
            vx, vy = self.compensator.xi * math.cos(phi), self.compensator.xi * math.sin(phi)
        z_err = (est.x - xr, est.y - yr, vx - dxr, vy - dyr)
        moving = getattr(self.trajectory, "moving", None)  # optional (``controllers.tracking.trajectory.Trajectory``)
        at_rest = not moving(t) if moving is not None else math.hypot(dxr, dyr) <= p.hold_speed_m_s
        if at_rest and math.hypot(z_err[0], z_err[1]) <= p.hold_tolerance_m:
            return self._hold(t, est, p_r, dp_r, phi_r, v_r, w_r)
        a_max = p.accel_max_m_s2
        sol = self.mpc.solve(z_err, (-a_max - ax_r, -a_max - ay_r), (a_max - ax_r, a_max - ay_r))
        u = (ax_r + sol.u[0], ay_r + sol.u[1])

        xi_start = self.compensator.xi
        v_fl, w_fl = self.compensator.step(u, phi, p.Ts_s)
        v_c = self._correction[0]
        v_lo, v_hi = (-p.v_max_m_s, 0.0) if p.reverse else (0.0, p.v_max_m_s)  # the driving direction
        if (v_fl > 0.0) if p.reverse else (v_fl < 0.0):
            # v_FL against the driving direction (ξ ≈ 0, braking): eq. 3.11's guarded denominator
            # sign(v)·max(|v|, ξ_min) takes the direction's sign instead, so the robot turns toward u
            w_fl = -w_fl
        v_own, w_own = min(max(v_fl, v_lo), v_hi), clip(w_fl, p.w_max_rad_s)  # the tracker's, within limits
        v, w = self._corrected(v_own, w_own)
        # anti-windup (module docstring, step 5): ξ within the direction's limits, and what v leaves of it
        xi_end = min(max(v - v_c if v != v_own + v_c else self.compensator.xi, v_lo), v_hi)
        if xi_end != self.compensator.xi:
            self.compensator.reset(xi_end)
        tangential = (self.compensator.xi - xi_start) / p.Ts_s
        c, s = math.cos(phi), math.sin(phi)
        self.estimator.set_acceleration(t, (tangential * c - v * w * s, tangential * s + v * w * c))
        return self._output(
            v,
            w,
            saturated=self._uncorrected(v, w, v_fl, w_fl),
            accel_cmd=np.array(u),
            xi=self.compensator.xi,
            ref_position=p_r,
            ref_velocity=dp_r,
            ref_heading=phi_r,
            v_ref=v_r,
            w_ref=w_r,
            mpc_cost=sol.cost,
            mpc_status=sol.status,
            solve_time_s=sol.solve_time_s,
            fallback=sol.fallback,
            estimate=est,
        )

    def _hold(
        self, t: float, est: EstimatedState, p_r: np.ndarray, dp_r: np.ndarray, phi_r: float, v_r: float, w_r: float
    ) -> TrackerOutput:
        """Hold still at a reference at rest (module docstring, "Holding")."""
        v, w = self._corrected(0.0, 0.0)
        self.compensator.reset(0.0)
        self.estimator.set_acceleration(t, (0.0, 0.0))
        return self._output(
            v,
            w,
            saturated=False,
            accel_cmd=np.zeros(2),
            xi=0.0,
            ref_position=p_r,
            ref_velocity=dp_r,
            ref_heading=phi_r,
            v_ref=v_r,
            w_ref=w_r,
            estimate=est,
            mpc_status="holding",
        )
