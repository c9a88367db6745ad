"""The robot's drive as the diagnosis models it: the two motors of eq. 4.6 driving the robot's mass and
the floor (beyond the thesis's bare rotors), discretised for the period-mean encoder speed.

On the robot the motors accelerate 11.4 kg through the gearbox and the wheels, and the floor resists a
turn (tyre and caster scrub) and a swinging caster: ``wheel_inertia_matrix`` is the robot's inertia seen
by the wheels, ``wheel_load_torque`` and ``caster_load_torque`` the known loads, ``robot_drive_model`` the
exact zero-order-hold model the fault filters run on (``controllers.fault.fdd.monitor``). Nominal robot values
come from ``controllers.qgv``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from controllers.drive.low_level import body_velocity
from controllers.fault.fdd.kalman import discretise
from controllers.qgv import (
    CASTER_AXIS_BEHIND_Q_M,
    CASTER_SWIVEL_DAMPING_NM_S,
    CASTER_TRAIL_M,
    COM_BEHIND_Q_M,
    HALF_AXLE_M,
    MASS_KG,
    WHEEL_INERTIA_KG_M2,
    WHEEL_RADIUS_M,
    YAW_INERTIA_Q_KG_M2,
    MotorModel,
)

TURN_RESISTANCE_NM = 0.52
"""T_c of ``wheel_load_torque``: yaw torque [N·m] of tyre and caster scrub at |ω| ≫ ω_s (identified)."""
TURN_RESISTANCE_RATE_RAD_S = 0.12
"""ω_s of ``wheel_load_torque`` [rad/s]: yaw rate at which the scrub torque reaches tanh(1) of T_c."""


def wheel_inertia_matrix(
    mass_kg: float = MASS_KG,
    yaw_inertia_kg_m2: float = YAW_INERTIA_Q_KG_M2,
    wheel_inertia_kg_m2: float = WHEEL_INERTIA_KG_M2,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> np.ndarray:
    """The robot's inertia as seen by the two wheels [kg·m²], (left, right), from its kinetic energy.

    With v = r(ω_L + ω_R)/2 and ω = r(ω_R − ω_L)/(2h) (eqs. 2.5–2.6), ½ m v² + ½ I_q ω² + ½ J_w Σω_i²
    = ½ ω_wᵀ M ω_w with M = m r²/4 [[1, 1], [1, 1]] + I_q r²/(4h²) [[1, −1], [−1, 1]] + J_w I.
    For the QGV the two couplings nearly cancel (m r²/4 = 0.0173, I_q r²/4h² = 0.0172 kg·m²), so the
    wheels are almost decoupled, each with ≈ 0.036 kg·m² (the bare wheel and rotor: 1.4e-3).
    """
    r2 = wheel_radius_m**2
    lin = mass_kg * r2 / 4.0
    rot = yaw_inertia_kg_m2 * r2 / (4.0 * half_axle_m**2)
    return np.array([[lin + rot, lin - rot], [lin - rot, lin + rot]]) + wheel_inertia_kg_m2 * np.eye(2)


def wheel_load_torque(
    wheel_speed_rad_s: np.ndarray,
    mass_kg: float = MASS_KG,
    com_behind_q_m: float = COM_BEHIND_Q_M,
    turn_resistance_nm: float = TURN_RESISTANCE_NM,
    turn_resistance_rate_rad_s: float = TURN_RESISTANCE_RATE_RAD_S,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> np.ndarray:
    """Load torque [N·m] on each wheel (left, right) beyond the inertia M of ``wheel_inertia_matrix``.

    Positive opposes forward rotation: M ω̇_w = N K_c i − N² b ω_w − τ_load. From the wheel speeds
    ω_w [rad/s] (v, ω by eqs. 2.5–2.6):

    * centre of mass e behind q (rigid-body terms of the nonholonomic model, absent from M): the
      forward force m e ω² [N] that keeps the centre of mass on its circle, and the yaw torque
      −m e v ω [N·m] (the wheels then need less yaw torque in a forward turn);
    * turning resistance T_c tanh(ω/ω_s) [N·m]: tyre and caster scrub on the floor, a smooth Coulomb
      torque against the yaw rate, identified on the physics twin (fault-free ch3 runs and
      ``spin_in_place``, truth currents and speeds): T_c = 0.52 N·m, ω_s = 0.12 rad/s, no dependence
      on v; 0 on straight lines (``openloop_step``).

    Split between the wheels: force F → r F/2 each, yaw torque T → ∓ r T/(2h) (left, right).
    """
    w = np.asarray(wheel_speed_rad_s, dtype=float)
    v, om = body_velocity(w[0], w[1], half_axle_m, wheel_radius_m)
    force = mass_kg * com_behind_q_m * om**2
    yaw = -mass_kg * com_behind_q_m * v * om + turn_resistance_nm * np.tanh(om / turn_resistance_rate_rad_s)
    return _on_wheels(force, yaw, half_axle_m, wheel_radius_m)


def _on_wheels(force: float, yaw: float, half_axle_m: float, wheel_radius_m: float) -> np.ndarray:
    """Load torque [N·m] on each wheel (left, right) of a forward force F [N] and a yaw torque T [N·m]
    opposing the drive: r F/2 each, ∓ r T/(2h)."""
    r, h = wheel_radius_m, half_axle_m
    return np.array([r * force / 2.0 - r * yaw / (2.0 * h), r * force / 2.0 + r * yaw / (2.0 * h)])


def caster_load_torque(
    swivel_rad: float,
    swivel_rate_rad_s: float,
    damping_nm_s: float = CASTER_SWIVEL_DAMPING_NM_S,
    axis_behind_q_m: float = CASTER_AXIS_BEHIND_Q_M,
    trail_m: float = CASTER_TRAIL_M,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> np.ndarray:
    """Load torque [N·m] on each wheel (left, right) from the caster swinging round its swivel.

    The swivel (angle δ [rad] to the body's axis, 0 trailing straight behind, rate δ̇ [rad/s]) is
    damped, c_s δ̇ [N·m]; the only force that can turn it is the floor's lateral force on the caster
    wheel, a trail e behind the axis: F_n = −c_s δ̇ / e along n = (−sin δ, cos δ) (body axes; the
    swivel's inertia, ≈ 2e-4 kg·m², is neglected). Applied at the contact c = (−d − e cos δ, −e sin δ)
    (d: axis behind q), it loads the drive with

        F = −c_s δ̇ sin δ / e   [N]   (forward),   T = −c_s δ̇ (d cos δ + e) / e   [N·m]   (yaw),

    split between the wheels as in ``wheel_load_torque``. A chattering lab follower's caster makes T as
    large as the whole scrub torque T_c (docs/parameters.md, "caster load").
    """
    f_n = -damping_nm_s * swivel_rate_rad_s / trail_m
    force = f_n * math.sin(swivel_rad)
    yaw = f_n * (axis_behind_q_m * math.cos(swivel_rad) + trail_m)
    return _on_wheels(force, yaw, half_axle_m, wheel_radius_m)


class DriveModel(NamedTuple):
    """Discrete drive model of ``robot_drive_model``: x(k+1) = A x + B u(k) + B_prev u(k−1) + G τ_load,
    y = C x, with u the motor volts [V] and τ_load the wheel loads [N·m] (left, right)."""

    A: np.ndarray
    B: np.ndarray
    B_prev: np.ndarray
    C: np.ndarray
    G: np.ndarray


def robot_drive_model(
    motor: MotorModel, Ts: float, load_inertia: np.ndarray | None = None, input_delay_s: float = 0.0
) -> DriveModel:
    """Discrete model of the two drive motors of a robot, for the period-averaged encoder speed.

    Continuous model: eqs. 4.3–4.5 per motor, I ω̇ = K_c i − b ω − τ_load/N and L_a i̇ = E − K_c ω − R_a i,
    with ω the **motor-shaft** speed, where the inertia is the 2×2 matrix I_m I + M/N² (M the robot's
    inertia at the wheels, ``wheel_inertia_matrix``) instead of the bare rotor: on the robot the motors
    accelerate 11.4 kg, which makes the mechanical time constant ≈ 84 ms instead of 0.4 ms. τ_load [N·m]
    is the wheel-side load (``wheel_load_torque``), reaching the motor through the ideal N:1 gear.

    Measurement: the encoder speed of period k is the count difference over the period divided by Ts,
    i.e. the **mean** speed over the period, not the speed at its end (at Ts = 0.05 s < 84 ms the two
    differ by up to 30 % after a step). The state is therefore augmented with that mean:
    x = (ω_L, ω_R, i_L, i_R, ω̄_L, ω̄_R), ω̄(k+1) = (1/Ts)∫_k^{k+1} ω dt, which is an exact linear
    function of (ω(k), i(k), E(k)) under a zero-order hold (``discretise`` on the model with the
    integrals z = ∫ω appended, reset each period). y = N·(encoder speed) = ω̄.

    Input delay d = ``input_delay_s`` (0 ≤ d < Ts): the volts commanded at k reach the motors d later
    (the radio link), so over [k, k + 1] the motors see u(k − 1) for d, then u(k): exactly
    B_prev = Φ(Ts − d) Γ(d) and B = Γ(Ts − d), with Φ, Γ the ZOH matrices of the continuous model.
    τ_load is held over the whole period (G = Γ_τ(Ts)).
    """
    if not 0.0 <= input_delay_s < Ts:
        raise ValueError(f"input_delay_s must be in [0, Ts), got {input_delay_s!r}")
    M = wheel_inertia_matrix() if load_inertia is None else np.asarray(load_inertia, dtype=float)
    n = motor.gear_ratio
    J = motor.rotor_inertia_kg_m2 * np.eye(2) + M / n**2
    Jinv = np.linalg.inv(J)
    kc, b = motor.torque_const_nm_a, motor.viscous_friction_nm_s
    ra, la = motor.resistance_ohm, motor.inductance_h
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    # continuous states (ω, i, z = ∫ω); inputs (E, τ_load)
    A_c = np.block([[-b * Jinv, kc * Jinv, Z2], [-kc / la * I2, -ra / la * I2, Z2], [I2, Z2, Z2]])
    B_c = np.block([[Z2, -Jinv / n], [I2 / la, Z2], [Z2, Z2]])
    phi, gam = discretise(A_c, B_c, Ts)
    phi_late, gam_late = discretise(A_c, B_c, Ts - input_delay_s)
    gam_early = discretise(A_c, B_c, input_delay_s)[1] if input_delay_s > 0.0 else np.zeros_like(gam)
    scale = np.diag([1.0, 1.0, 1.0, 1.0, 1.0 / Ts, 1.0 / Ts])  # z(k+1)/Ts = ω̄; z(k) = 0 each period
    A = scale @ phi
    A[:, 4:] = 0.0
    return DriveModel(
        A=A,
        B=scale @ gam_late[:, :2],
        B_prev=scale @ phi_late @ gam_early[:, :2],
        C=np.hstack([np.zeros((2, 4)), I2]),
        G=scale @ gam[:, 2:],
    )
