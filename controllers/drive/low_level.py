"""Low level: body velocities ↔ wheel speeds (eqs. 2.5–2.6) and wheel speed → PWM duty (§2.7, §4.1.1).

The ground station turns the commanded (v, ω) into wheel speeds and then into PWM duty cycles with an
inverse of what it believes about the drive: a DC motor at steady state (eqs. 4.3–4.4) behind a
gearbox, fed by a driver with a neutral band (``controllers.qgv``). Wheel order is (left, right) everywhere.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

from controllers.qgv import HALF_AXLE_M, WHEEL_RADIUS_M, DriverModel, MotorModel

Speed = TypeVar("Speed", float, np.ndarray)
"""A wheel speed or body velocity: one number, or an array of them (same unit)."""


def wheel_speeds(
    v: float, w: float, half_axle_m: float = HALF_AXLE_M, wheel_radius_m: float = WHEEL_RADIUS_M
) -> np.ndarray:
    """Wheel angular velocities (ω_L, ω_R) [rad/s] for body velocities v [m/s], ω [rad/s], shape (2,).

    v_R = v + hω, v_L = v − hω (eq. 2.5), ω_{R,L} = v_{R,L}/r (eq. 2.6). Scalar arithmetic: it runs
    every control period, where numpy's per-call overhead on two numbers is 20× the arithmetic.
    """
    turn = half_axle_m * w
    return np.array([(v - turn) / wheel_radius_m, (v + turn) / wheel_radius_m])


def body_velocity(
    w_left: Speed,
    w_right: Speed,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> tuple[Speed, Speed]:
    """Inverse of ``wheel_speeds``: (v [m/s], ω [rad/s]) from wheel speeds [rad/s]."""
    v = wheel_radius_m * (w_right + w_left) / 2.0
    w = wheel_radius_m * (w_right - w_left) / (2.0 * half_axle_m)
    return v, w


class InverseMotorMap:
    """Wheel speed [rad/s] → PWM duty, the inverse of ``DriverModel`` ∘ ``MotorModel`` at steady state.

    duty = E/V_batt with E = ``motor.steady_state_voltage(ω, load_torque_nm)``, saturated at ±max_duty.
    Deadband compensation: a non-zero duty inside the neutral band jumps to ±d_0, the smallest duty
    the driver passes (so the wheel turns, slightly faster than asked, instead of not at all);
    zero speed gives zero duty. Outside the band the map is the exact inverse.
    """

    def __init__(self, motor: MotorModel, driver: DriverModel, load_torque_nm: float = 0.0) -> None:
        self.motor = motor
        self.driver = driver
        self.load_torque_nm = load_torque_nm
        # duty = sign(ω)·(gain·|ω| + offset) before the deadband and saturation (eqs. 4.3–4.4 at steady state)
        self._gain = motor.volts_per_wheel_rad_s() / driver.battery_v
        self._offset = motor.stall_voltage(load_torque_nm) / driver.battery_v
        self._min_duty, self._max_duty = driver.deadband_duty, driver.max_duty

    @property
    def max_wheel_speed_rad_s(self) -> float:
        """Largest steady wheel speed the map can command [rad/s] (at ±max_duty)."""
        return float(self.motor.steady_state_speed(self.driver.voltage(self.driver.max_duty), self.load_torque_nm))

    def wheel_duty(self, wheel_speed_rad_s: float) -> float:
        """Duty cycle in [−max_duty, max_duty] for one wheel speed [rad/s] (scalar: every control period)."""
        w = float(wheel_speed_rad_s)
        if w == 0.0:
            return 0.0
        d = min(max(self._gain * abs(w) + self._offset, self._min_duty), self._max_duty)
        return d if w > 0.0 else -d

    def duty(self, wheel_speed_rad_s: np.ndarray) -> np.ndarray:
        """Duty cycles (``wheel_duty``) for a 1-D array of wheel speeds [rad/s]."""
        return np.array([self.wheel_duty(w) for w in wheel_speed_rad_s])


def check_speed_limits(
    v_max_m_s: float, w_max_rad_s: float, half_axle_m: float, wheel_radius_m: float, motor_map: InverseMotorMap
) -> None:
    """Raise ValueError unless the outer wheel can reach v_max + h·ω_max at full duty (eqs. 2.5–2.6)."""
    wheel_limit = wheel_radius_m * motor_map.max_wheel_speed_rad_s
    if v_max_m_s + half_axle_m * w_max_rad_s > wheel_limit:
        raise ValueError(
            f"v_max + h·w_max = {v_max_m_s + half_axle_m * w_max_rad_s:.3f} m/s "
            f"exceeds the wheel-speed capability {wheel_limit:.3f} m/s"
        )
