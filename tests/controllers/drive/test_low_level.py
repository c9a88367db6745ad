"""Wheel kinematics (eqs. 2.5–2.6) and the wheel-speed → PWM map (eqs. 4.3–4.4 at steady state)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.drive.low_level import InverseMotorMap, body_velocity, wheel_speeds
from controllers.qgv import DriverModel, MotorModel

MOTOR, DRIVER = MotorModel(), DriverModel()


def test_wheel_speeds_follow_eqs_2_5_2_6_and_invert():
    w_left, w_right = wheel_speeds(0.3, 0.5)
    assert w_left == pytest.approx((0.3 - 0.2 * 0.5) / 0.078)
    assert w_right == pytest.approx((0.3 + 0.2 * 0.5) / 0.078)
    v, w = body_velocity(w_left, w_right)
    assert (v, w) == (pytest.approx(0.3), pytest.approx(0.5))
    for v_in, w_in in [(0.1, 1.0), (-0.2, 0.0), (0.0, -2.0)]:
        assert body_velocity(*wheel_speeds(v_in, w_in)) == (pytest.approx(v_in), pytest.approx(w_in))


@pytest.mark.parametrize("load", [0.0, 0.05])
def test_steady_state_voltage_satisfies_the_motor_equations(load):
    """Eqs. 4.3–4.4 with dω/dt = di/dt = 0, motor speed N·ω_wheel, load τ_L/N at the motor."""
    for wheel_speed in [-8.0, 0.5, 10.0]:
        e = float(MOTOR.steady_state_voltage(wheel_speed, load))
        w_m = MOTOR.gear_ratio * wheel_speed
        i = (e - MOTOR.back_emf_v_s_rad * w_m) / MOTOR.resistance_ohm  # eq. 4.4
        torque_balance = MOTOR.torque_const_nm_a * i - MOTOR.viscous_friction_nm_s * w_m  # eq. 4.3
        assert torque_balance == pytest.approx(np.sign(wheel_speed) * load / MOTOR.gear_ratio, rel=1e-12)


def test_no_load_top_speed_is_about_one_metre_per_second():
    """docs/decisions.md, "drive": 12 V and 40:1 give a no-load wheel speed near 1 m/s."""
    top = InverseMotorMap(MOTOR, DRIVER).max_wheel_speed_rad_s * 0.078
    assert 0.9 < top < 1.0


@pytest.mark.parametrize("load", [0.0, 0.05])
def test_duty_round_trips_through_driver_and_motor(load):
    motor_map = InverseMotorMap(MOTOR, DRIVER, load_torque_nm=load)
    band_edge = float(MOTOR.steady_state_speed(DRIVER.deadband_duty * DRIVER.battery_v, load))
    magnitudes = np.linspace(band_edge, 0.99 * motor_map.max_wheel_speed_rad_s, 21)
    speeds = np.concatenate([-magnitudes, magnitudes])
    reached = MOTOR.steady_state_speed(DRIVER.voltage(motor_map.duty(speeds)), load)
    np.testing.assert_allclose(reached, speeds, rtol=0.0, atol=1e-9)


def test_small_commands_jump_over_the_deadband_and_zero_stays_zero():
    motor_map = InverseMotorMap(MOTOR, DRIVER)
    tiny = motor_map.duty(np.array([-1e-3, 0.0, 1e-3]))
    np.testing.assert_array_equal(tiny, [-DRIVER.deadband_duty, 0.0, DRIVER.deadband_duty])
    assert DRIVER.voltage(0.999 * DRIVER.deadband_duty) == 0.0
    assert MOTOR.steady_state_speed(DRIVER.voltage(tiny[2])) > 1e-3  # turns (faster than asked) rather than not


def test_duty_saturates_at_max_duty():
    motor_map = InverseMotorMap(MOTOR, DriverModel(max_duty=0.8))
    np.testing.assert_array_equal(motor_map.duty(np.array([100.0, -100.0])), [0.8, -0.8])
    top = motor_map.max_wheel_speed_rad_s
    assert motor_map.duty(np.array([top]))[0] == pytest.approx(0.8)


def test_load_below_stall_voltage_gives_no_motion():
    stall = MOTOR.steady_state_voltage(1e-12, load_torque_nm=0.05)
    assert MOTOR.steady_state_speed(0.99 * stall, load_torque_nm=0.05) == 0.0
