"""The Quanser QGV as the ground station believes it: the one source of its nominal values.

Every controller, the fault diagnosis and the MuJoCo model builder (``models/qgv/build_model.py``) take
the robot's nominal geometry, drive and mass properties from here; ``models/qgv/README.md`` (the model
card) tabulates them with their sources, and ``tests/controllers/test_qgv.py`` holds this module against
the card and the compiled model. The twin's *true* robot may differ from this belief (a scenario's
hardware); the ground station never sees the difference except through its measurements.

Frames: the reference point q is the midpoint of the driven axle (thesis §2.3); x forward, y left.
Wheels are ordered as :data:`WHEELS` everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

Wheel = Literal["left", "right"]
WHEELS: tuple[Wheel, Wheel] = ("left", "right")
"""Wheel order of every per-wheel array (left, right) and the names used in logs and events."""

# ------------------------------------------------------------------------------------------ geometry
WHEEL_RADIUS_M = 0.078
"""r of eq. 2.6 (thesis §2.7.1: "front wheels of radius r = 7.8 cm")."""
HALF_AXLE_M = 0.20
"""h of eq. 2.5: half the 0.40 m wheel-to-wheel axle (thesis §2.7.1; docs/decisions.md, "axle")."""
CASTER_AXIS_BEHIND_Q_M = 0.30
"""d: the rear caster's swivel axis behind q [m] (thesis §2.7.1)."""
CASTER_TRAIL_M = 0.03
"""e: swivel axis → caster axle [m]. Assumption: common for small casters; > 0 makes it self-align."""
CASTER_SWIVEL_DAMPING_NM_S = 0.01
"""c_s: viscous damping of the caster swivel [N·m·s/rad]. Assumption: damps shimmy; at 5 rad/s it costs
0.05 N·m, < 10 % of the caster's self-aligning torque."""

# --------------------------------------------------------------------------------- mass properties
MASS_KG = 11.4
"""Total mass [kg] (sum of the model's assumed part masses, model card): a heavy platform with an arm."""
COM_BEHIND_Q_M = 0.110
"""e_c: the centre of mass behind q [m] (trimesh mass properties of the model's parts)."""
YAW_INERTIA_COM_KG_M2 = 0.315
"""Yaw inertia about the centre of mass [kg·m²] (trimesh mass properties of the model's parts)."""
YAW_INERTIA_Q_KG_M2 = YAW_INERTIA_COM_KG_M2 + MASS_KG * COM_BEHIND_Q_M**2
"""Yaw inertia about q (parallel axis) [kg·m²]: the robot turns about q, its lateral velocity being zero
there."""
WHEEL_INERTIA_KG_M2 = 1.209e-3
"""One drive wheel about its axle [kg·m²] (trimesh: a 0.40 kg hub and tyre)."""

# --------------------------------------------------------------------------------------- drive chain
GEAR_RATIO = 40.0
"""N = motor speed / wheel speed. Assumption: with 12 V a no-load rim speed of ≈ 1 m/s, above the 0.5 m/s
the controllers use (Table 5.1), and a stall force above the tyre's grip (docs/decisions.md, "drive")."""
BATTERY_V = 12.0
"""Battery voltage [V]. Assumption: a 12 V pack (docs/decisions.md, "drive")."""
DEADBAND_DUTY = 0.03
"""Neutral band of the motor driver's PWM (duty below it gives 0 V). Assumption: 3 % of full scale."""
ENCODER_COUNTS_PER_WHEEL_REV = 1024 * 4 * GEAR_RATIO
"""Encoder counts per wheel revolution. Assumption: a 1024-line motor-shaft encoder in quadrature (×4)
behind the gearbox."""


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
    gear_ratio: float = GEAR_RATIO
    """N (:data:`GEAR_RATIO`)."""

    def stall_voltage(self, load_torque_nm: float) -> float:
        """Voltage [V] that balances the load torque [N·m] at the wheel at zero speed."""
        return self.resistance_ohm * load_torque_nm / (self.gear_ratio * self.torque_const_nm_a)

    def volts_per_wheel_rad_s(self) -> float:
        """dE/dω_wheel at steady state [V·s/rad]: back-EMF plus the resistive drop of viscous friction."""
        kt, n = self.torque_const_nm_a, self.gear_ratio
        return n * (self.back_emf_v_s_rad + self.resistance_ohm * self.viscous_friction_nm_s / kt)

    def steady_state_voltage(self, wheel_speed_rad_s: float | np.ndarray, load_torque_nm: float = 0.0) -> np.ndarray:
        """Armature voltage E [V] that holds the wheel at the given speed [rad/s] against τ_L [N·m]."""
        w = np.asarray(wheel_speed_rad_s, dtype=float)
        return self.volts_per_wheel_rad_s() * w + np.sign(w) * self.stall_voltage(load_torque_nm)

    def steady_state_speed(self, voltage: float | np.ndarray, load_torque_nm: float = 0.0) -> np.ndarray:
        """Steady wheel speed [rad/s] at armature voltage E [V] against τ_L [N·m] (0 while |E| ≤ stall voltage)."""
        e = np.asarray(voltage, dtype=float)
        excess = np.maximum(np.abs(e) - self.stall_voltage(load_torque_nm), 0.0)
        return np.sign(e) * excess / self.volts_per_wheel_rad_s()


@dataclass(frozen=True)
class DriverModel:
    """The motor driver (HiQ board, thesis §2.7): a PWM H-bridge with a neutral band, E = V_batt·d for
    d_0 ≤ |d| ≤ d_max, E = 0 for |d| < d_0 (duty saturated at ±d_max first)."""

    battery_v: float = BATTERY_V
    deadband_duty: float = DEADBAND_DUTY
    max_duty: float = 1.0
    """Full duty is available (assumption)."""

    def voltage(self, duty: float | np.ndarray) -> np.ndarray:
        """Armature voltage [V] for a duty cycle in [−1, 1]."""
        d = np.clip(np.asarray(duty, dtype=float), -self.max_duty, self.max_duty)
        return np.where(np.abs(d) >= self.deadband_duty, self.battery_v * d, 0.0)
