"""The §5.1 nonlinear leader–follower controller (eqs. 5.1–5.27) on the ideal unicycle."""

from __future__ import annotations

import math

import numpy as np

from controllers.drive.low_level import InverseMotorMap, body_velocity
from controllers.formation.leader_follower import FormationSlot, FormationTrajectory
from controllers.formation.nonlinear import NonlinearFormationController, NonlinearFormationParams
from controllers.qgv import DriverModel, MotorModel

MOCAP_PERIOD_S = 0.01


def _leader_on_circle(t: float, radius: float, rate: float) -> tuple[np.ndarray, float]:
    """Leader on x = R cos ωt, y = R sin ωt (ccw): position (2,) [m] and heading [rad]."""
    return radius * np.array([math.cos(rate * t), math.sin(rate * t)]), rate * t + math.pi / 2.0


def _run(
    unicycle,
    slot: FormationSlot,
    start: tuple[float, float, float],
    duration_s: float,
    params: NonlinearFormationParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Times and follower-to-slot distances [m] for a leader on the unit circle at 0.25 rad/s."""
    radius, rate = 1.0, 0.25
    motor, driver = MotorModel(), DriverModel()
    formation = FormationTrajectory(slot, start[:2])
    ctrl = NonlinearFormationController(formation, params, InverseMotorMap(motor, driver))
    pose = np.array(start, dtype=float)
    ctrl.start(0.0, *pose)
    times, errors = [], []
    for k in range(round(duration_s / params.Ts_s)):
        t = k * params.Ts_s
        p_l, yaw_l = _leader_on_circle(t, radius, rate)
        v_l = radius * rate
        formation.update(t, p_l[0], p_l[1], yaw_l, v_l * math.cos(yaw_l), v_l * math.sin(yaw_l), rate)
        out = ctrl.step(t)
        slot_pos = (
            p_l + np.array([[math.cos(yaw_l), -math.sin(yaw_l)], [math.sin(yaw_l), math.cos(yaw_l)]]) @ slot.offset_m
        )
        times.append(t)
        errors.append(float(np.linalg.norm(pose[:2] - slot_pos)))
        v, w = body_velocity(*motor.steady_state_speed(driver.voltage(out.duty)))
        for j in range(round(params.Ts_s / MOCAP_PERIOD_S)):
            pose = unicycle(pose, v, w, MOCAP_PERIOD_S)
            ctrl.on_measurement(t + (j + 1) * MOCAP_PERIOD_S, pose[0], pose[1], pose[2], True)
    return np.array(times), np.array(errors)


def test_control_law_gives_exponential_error_decay() -> None:
    """With the offset point c, eqs. 5.26–5.27 make ė = −diag(k1, k2) e exactly (module docstring).

    Checked on the continuous kinematics: ė computed from eqs. 5.11–5.12 at c equals −K e.
    """
    params = NonlinearFormationParams(k1=0.7, k2=1.3, lookahead_m=0.2)
    formation = FormationTrajectory(FormationSlot.from_degrees(0.6, 135.0), (0.0, 0.0))
    ctrl = NonlinearFormationController(formation, params, InverseMotorMap(MotorModel(), DriverModel()))
    leader, v_l, w_l = (0.3, -0.2, 0.4), 0.3, 0.2
    follower = (-0.4, 0.5, 1.1)
    v_f, w_f, l_star = ctrl.control_law(follower, leader, v_l, w_l)
    d = params.lookahead_m
    phi_e = follower[2] - leader[2]
    c = np.array(follower[:2]) + d * np.array([math.cos(follower[2]), math.sin(follower[2])])
    rot = np.array([[math.cos(leader[2]), math.sin(leader[2])], [-math.sin(leader[2]), math.cos(leader[2])]])
    l_c = rot @ (c - np.array(leader[:2]))  # eqs. 5.1–5.2 at c
    # velocity of c in the leader's frame: v_f ĥ + d ω_f ĥ⊥ with ĥ = (cos φ_e, sin φ_e)
    vc = v_f * np.array([math.cos(phi_e), math.sin(phi_e)]) + d * w_f * np.array([-math.sin(phi_e), math.cos(phi_e)])
    l_dot = np.array([w_l * l_c[1] - v_l, -w_l * l_c[0]]) + vc  # eqs. 5.11–5.12
    e = l_star - l_c
    np.testing.assert_allclose(-l_dot, -np.array([params.k1, params.k2]) * e, atol=1e-12)


def test_follower_converges_to_slot_behind_leader_on_circle(unicycle) -> None:
    """A follower starting 0.5 m off its slot (0.5 m straight behind) converges onto it.

    Bound: for a leader with constant (v_l, ω_l) the slot is an exact equilibrium of the law and of
    its zero-order hold (the held (v_f, ω_l) reproduce the slot's arc exactly), and the errors decay
    as e^{−k t} once the inputs leave saturation. With k1 = k2 = 1 s⁻¹: 0.5 m · e^{−10} = 23 µm at
    10 s, so below 1 mm allowing for the saturated start; the floor is what the constant-velocity
    estimator's prediction over the 10 ms mocap gap leaves of the arc (measured 1.3 µm): below 10 µm
    from 20 s on.
    """
    slot = FormationSlot.from_degrees(0.5, 180.0)
    p_l, yaw_l = _leader_on_circle(0.0, 1.0, 0.25)
    start = (p_l[0] + 0.3, p_l[1] - 0.9, yaw_l - 0.4)  # 0.5 m from the slot (1, −0.5)
    times, err = _run(unicycle, slot, start, 30.0, NonlinearFormationParams())
    assert err[0] > 0.45
    assert np.max(err[times >= 10.0]) < 1e-3
    assert np.max(err[times >= 20.0]) < 1e-5
