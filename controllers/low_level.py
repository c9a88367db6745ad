"""Low level: body velocities ↔ wheel speeds (eqs. 2.5–2.6) and wheel speed → PWM duty (§2.7, §4.1.1).

The ground station turns the commanded (v, ω) into wheel speeds and then into PWM duty cycles with an
inverse of what it believes about the drive: a DC motor at steady state (eqs. 4.3–4.4) behind a
gearbox, fed by a driver with a neutral band. Wheel order is (left, right) everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HALF_AXLE_M = 0.20
"""h of eq. 2.5: half the 0.40 m wheel-to-wheel axle (§2.7.1, SPEC §1)."""
WHEEL_RADIUS_M = 0.078
"""r of eq. 2.6 (§2.7.1)."""


def wheel_speeds(v: float, w: float, half_axle_m: float = HALF_AXLE_M,
                 wheel_radius_m: float = WHEEL_RADIUS_M) -> np.ndarray:
    """Wheel angular velocities (ω_L, ω_R) [rad/s] for body velocities v [m/s], ω [rad/s], shape (2,).

    v_R = v + hω, v_L = v − hω (eq. 2.5), ω_{R,L} = v_{R,L}/r (eq. 2.6). Scalar arithmetic: it runs
    every control period, where numpy's per-call overhead on two numbers is 20× the arithmetic.
    """
    turn = half_axle_m * w
    return np.array([(v - turn) / wheel_radius_m, (v + turn) / wheel_radius_m])


def body_velocity(
    w_left: float | np.ndarray,
    w_right: float | np.ndarray,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Inverse of ``wheel_speeds``: (v [m/s], ω [rad/s]) from wheel speeds [rad/s]."""
    v = wheel_radius_m * (w_right + w_left) / 2.0
    w = wheel_radius_m * (w_right - w_left) / (2.0 * half_axle_m)
    return v, w


@dataclass(frozen=True)
class MotorModel:
    """One drive motor and its gearbox (Table 4.1; eqs. 4.3–4.4).

    Steady state of eqs. 4.3–4.4 with motor speed ω_m = N·ω_wheel and a load torque τ_L at the wheel
    (Coulomb-like: it opposes the motion, sign(ω)·τ_L, reaching the motor as τ_L/N through an ideal
    gear): b ω_m + sign(ω)τ_L/N = K_t i and R_a i = E − K_e ω_m.
    """

    resistance_ohm: float = 2.06
    """R_a (Table 4.1)."""
    inductance_h: float = 0.238e-3
    """L_a (Table 4.1); no effect at steady state."""
    torque_const_nm_a: float = 0.0235
    """k_t (Table 4.1)."""
    back_emf_v_s_rad: float = 0.0235
    """k_e (Table 4.1)."""
    rotor_inertia_kg_m2: float = 1.07e-7
    """I_m = 1.07 g·cm² (Table 4.1); no effect at steady state."""
    viscous_friction_nm_s: float = 3.5077e-6
    """b (Table 4.1)."""
    gear_ratio: float = 40.0
    """N = motor speed / wheel speed. Assumption (SPEC §1): 40:1 gives ≈ 1 m/s no-load at 12 V."""

    def _stall_voltage(self, load_torque_nm: float) -> float:
        """Voltage [V] that balances the load torque at zero speed."""
        return self.resistance_ohm * load_torque_nm / (self.gear_ratio * self.torque_const_nm_a)

    def _volts_per_wheel_rad_s(self) -> float:
        """dE/dω_wheel at steady state [V·s/rad]: back-EMF plus the resistive drop of viscous friction."""
        kt, n = self.torque_const_nm_a, self.gear_ratio
        return n * (self.back_emf_v_s_rad + self.resistance_ohm * self.viscous_friction_nm_s / kt)

    def steady_state_voltage(self, wheel_speed_rad_s: float | np.ndarray, load_torque_nm: float = 0.0) -> np.ndarray:
        """Armature voltage E [V] that holds the wheel at the given speed [rad/s] against τ_L [N·m]."""
        w = np.asarray(wheel_speed_rad_s, dtype=float)
        return self._volts_per_wheel_rad_s() * w + np.sign(w) * self._stall_voltage(load_torque_nm)

    def steady_state_speed(self, voltage: float | np.ndarray, load_torque_nm: float = 0.0) -> np.ndarray:
        """Steady wheel speed [rad/s] at armature voltage E [V] against τ_L [N·m] (0 while |E| ≤ stall voltage)."""
        e = np.asarray(voltage, dtype=float)
        excess = np.maximum(np.abs(e) - self._stall_voltage(load_torque_nm), 0.0)
        return np.sign(e) * excess / self._volts_per_wheel_rad_s()


@dataclass(frozen=True)
class DriverModel:
    """What the ground station believes about the motor driver (HiQ board, §2.7).

    A PWM H-bridge with a neutral band: E = V_batt·d for d_0 ≤ |d| ≤ d_max, E = 0 for |d| < d_0
    (duty saturated at ±d_max first). The twin's driver has the same structure (plus quantisation).
    Assumptions (not in the thesis): 12 V battery (SPEC §1), 3 % neutral band, full duty available.
    """

    battery_v: float = 12.0
    deadband_duty: float = 0.03
    max_duty: float = 1.0

    def voltage(self, duty: float | np.ndarray) -> np.ndarray:
        """Armature voltage [V] for a duty cycle in [−1, 1]."""
        d = np.clip(np.asarray(duty, dtype=float), -self.max_duty, self.max_duty)
        return np.where(np.abs(d) >= self.deadband_duty, self.battery_v * d, 0.0)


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
        self._gain = motor._volts_per_wheel_rad_s() / driver.battery_v
        self._offset = motor._stall_voltage(load_torque_nm) / driver.battery_v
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


def check_speed_limits(v_max_m_s: float, w_max_rad_s: float, half_axle_m: float, wheel_radius_m: float,
                       motor_map: InverseMotorMap) -> None:
    """Raise ValueError unless the outer wheel can reach v_max + h·ω_max at full duty (eqs. 2.5–2.6)."""
    wheel_limit = wheel_radius_m * motor_map.max_wheel_speed_rad_s
    if v_max_m_s + half_axle_m * w_max_rad_s > wheel_limit:
        raise ValueError(
            f"v_max + h·w_max = {v_max_m_s + half_axle_m * w_max_rad_s:.3f} m/s "
            f"exceeds the wheel-speed capability {wheel_limit:.3f} m/s"
        )
