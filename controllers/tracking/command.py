"""What every robot controller of the twin shares between its own law and the wheels.

The chapter-3 tracker (FL + LMPC), the nonlinear-MPC peer and the chapter-5 nonlinear formation
controller differ in how they compute their own (v, ω); around that they are the same: a pose estimator
fed by mocap samples (Remark 3.1), the obstacle-avoidance correction (v_c, ω_c) added before the wheel
mapping (Fig. 3.5) with an authority λ over the turn rate, the speed limits, and the wheel speeds of
eqs. 2.5–2.6 turned into PWM duty by the inverse motor map. :class:`CorrectedCommand` holds that part once.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np

from controllers.drive.low_level import InverseMotorMap, check_speed_limits, wheel_speeds
from controllers.tracking.estimator import EstimatedState, PoseEstimator


class TrackerOutput(NamedTuple):
    """Commands and diagnostics of one control period (immutable; a NamedTuple because one is built every
    period, and it builds about three times faster than a frozen dataclass of these fields)."""

    duty: np.ndarray
    """PWM duty (left, right) in [−1, 1]."""
    wheel_speed_cmd: np.ndarray
    """Commanded wheel speeds (left, right) [rad/s]."""
    v_cmd: float
    """Commanded linear velocity after correction and saturation [m/s]."""
    w_cmd: float
    """Commanded angular velocity after correction and saturation [rad/s]."""
    saturated: bool
    """True when v or ω was clipped."""
    accel_cmd: np.ndarray
    """u = p̈_r + δu, the linearised input (ẍ, ÿ) [m/s²]."""
    xi: float
    """Compensator state ξ at the end of the period [m/s]."""
    ref_position: np.ndarray
    """p_r(t) [m]."""
    ref_velocity: np.ndarray
    """ṗ_r(t) [m/s]."""
    ref_heading: float
    """φ_r(t) (eq. 3.20) [rad]."""
    v_ref: float
    """v_r(t) (eq. 3.18) [m/s]."""
    w_ref: float
    """ω_r(t) (eq. 3.19) [rad/s]."""
    estimate: EstimatedState
    """The estimator's state at t that this step used (Remark 3.1)."""
    mpc_cost: float = 0.0
    """J (eq. 3.22) at the solution (0 when the period solved no MPC)."""
    mpc_status: str = "none"
    """Solver status ("none": no MPC, e.g. the chapter-5 law; "holding": at a reference at rest)."""
    solve_time_s: float | None = None
    """Optimisation wall time [s] (None when the period solved no MPC: kept out of the solve statistics)."""
    fallback: bool = False
    """The MPC returned its fallback (log a ``solver_fallback`` event)."""


def clip(value: float, limit: float) -> float:
    """value clipped to [−limit, limit] (same unit)."""
    return min(max(value, -limit), limit)


class CorrectedCommand:
    """Estimator, avoidance correction and wheel command shared by the controllers (module docstring).

    ``params`` needs ``v_max_m_s``, ``w_max_rad_s``, ``half_axle_m``, ``wheel_radius_m`` and ``estimator``.
    """

    def __init__(self, params: Any, motor_map: InverseMotorMap) -> None:
        check_speed_limits(params.v_max_m_s, params.w_max_rad_s, params.half_axle_m, params.wheel_radius_m, motor_map)
        self.params = params
        self.motor_map = motor_map
        self.estimator = PoseEstimator(params.estimator)
        self._correction = (0.0, 0.0)
        self._own_share = 1.0  # 1 − λ of ``set_velocity_correction``

    def derate(self, factor: float) -> None:
        """Scale v_max and ω_max by ``factor`` ∈ (0, 1] from now on: a motor at 1 − γ of its effectiveness,
        driven 1/(1 − γ) harder, reaches 1 − γ of the wheel speed the limits were checked against."""
        if not 0.0 < factor <= 1.0:
            raise ValueError(f"derating factor {factor} is not in (0, 1]")
        p = self.params
        self.params = replace(p, v_max_m_s=p.v_max_m_s * factor, w_max_rad_s=p.w_max_rad_s * factor)

    def on_measurement(self, t_capture: float, x: float, y: float, yaw: float, valid: bool) -> None:
        """Feed one mocap sample (capture time [s], position [m], yaw [rad], tracking flag)."""
        self.estimator.update(t_capture, x, y, yaw, valid)

    def set_velocity_correction(self, v_c: float, w_c: float, authority: float = 0.0) -> None:
        """Set the correction (v_c [m/s], ω_c [rad/s]) added to (v, ω) from now on (Fig. 3.5).

        authority λ ∈ [0, 1]: the share of the turn rate the correction takes over,
        ω = (1 − λ)·ω_own + ω_c (0: the thesis's plain sum).
        """
        if not 0.0 <= authority <= 1.0:
            raise ValueError(f"authority must be in [0, 1], got {authority}")
        self._correction = (float(v_c), float(w_c))
        self._own_share = 1.0 - float(authority)

    def _corrected(self, v_own: float, w_own: float) -> tuple[float, float]:
        """(v, ω) after the correction, within the speed limits."""
        v_c, w_c = self._correction
        p = self.params
        return clip(v_own + v_c, p.v_max_m_s), clip(self._own_share * w_own + w_c, p.w_max_rad_s)

    def _uncorrected(self, v: float, w: float, v_own: float, w_own: float) -> bool:
        """True when the limits cut the corrected command (v, ω) of the law's own (v_own, ω_own)."""
        v_c, w_c = self._correction
        return v != v_own + v_c or w != self._own_share * w_own + w_c

    def _output(
        self,
        v: float,
        w: float,
        *,
        saturated: bool,
        accel_cmd: np.ndarray,
        xi: float,
        ref_position: np.ndarray,
        ref_velocity: np.ndarray,
        ref_heading: float,
        v_ref: float,
        w_ref: float,
        estimate: EstimatedState,
        mpc_cost: float = 0.0,
        mpc_status: str = "none",
        solve_time_s: float | None = None,
        fallback: bool = False,
    ) -> TrackerOutput:
        """The period's output for the command (v [m/s], ω [rad/s]): wheel speeds (eqs. 2.5–2.6) [rad/s],
        the PWM duty that should give them, and the controller's own fields (``TrackerOutput``)."""
        speeds = wheel_speeds(v, w, self.params.half_axle_m, self.params.wheel_radius_m)
        w_left, w_right = speeds.tolist()
        duty = np.array([self.motor_map.wheel_duty(w_left), self.motor_map.wheel_duty(w_right)])
        return TrackerOutput(
            duty,
            speeds,
            v,
            w,
            saturated,
            accel_cmd,
            xi,
            ref_position,
            ref_velocity,
            ref_heading,
            v_ref,
            w_ref,
            estimate,
            mpc_cost,
            mpc_status,
            solve_time_s,
            fallback,
        )
