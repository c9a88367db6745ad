"""The drive model of the diagnosis: wheel and caster loads, the radio delay's split of the period."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.fault.fdd.drive_model import (
    TURN_RESISTANCE_NM,
    TURN_RESISTANCE_RATE_RAD_S,
    caster_load_torque,
    robot_drive_model,
    wheel_load_torque,
)
from controllers.qgv import (
    CASTER_AXIS_BEHIND_Q_M,
    CASTER_SWIVEL_DAMPING_NM_S,
    CASTER_TRAIL_M,
    COM_BEHIND_Q_M,
    HALF_AXLE_M,
    MASS_KG,
    WHEEL_RADIUS_M,
    MotorModel,
)

TS = 0.05  # filter period of §4.3 [s]


def test_wheel_load_zero_on_straight_lines_and_opposes_turning():
    """No load driving straight (openloop_step: the no-load model holds); in a turn the scrub torque
    opposes the yaw rate (it loads the outer wheel, drives the inner one back), and spinning in place
    adds the common-mode force m e ω² that keeps the centre of mass on its circle about q."""
    np.testing.assert_allclose(wheel_load_torque(np.array([5.0, 5.0])), 0.0, atol=1e-15)
    w = 1.0  # rad/s, spinning in place: wheel speeds ∓ h ω / r
    spin = wheel_load_torque(np.array([-HALF_AXLE_M * w, HALF_AXLE_M * w]) / WHEEL_RADIUS_M)
    common = (spin[0] + spin[1]) / 2.0
    assert common == pytest.approx(WHEEL_RADIUS_M * MASS_KG * COM_BEHIND_Q_M * w**2 / 2.0)
    differential = (spin[1] - spin[0]) / 2.0  # right wheel loaded against the CCW turn
    assert differential == pytest.approx(
        WHEEL_RADIUS_M / (2 * HALF_AXLE_M) * TURN_RESISTANCE_NM * np.tanh(w / TURN_RESISTANCE_RATE_RAD_S)
    )
    mirrored = wheel_load_torque(np.array([HALF_AXLE_M * w, -HALF_AXLE_M * w]) / WHEEL_RADIUS_M)
    np.testing.assert_allclose(mirrored, spin[::-1])


def test_caster_load_is_zero_without_swing_and_resists_the_turn_that_swings_it():
    """A caster at rest on its swivel (δ̇ = 0, whatever δ) loads nothing. Trailing straight behind
    (δ = 0), a swing δ̇ < 0 is what a left turn of the body does to it (the caster lags the body): the
    yaw load c_s|δ̇|(d + e)/e opposes that turn (loads the right wheel, drives the left one), with no
    forward part; swung sideways (δ = π/2) part of the force pulls back on both wheels alike."""
    np.testing.assert_allclose(caster_load_torque(0.7, 0.0), 0.0, atol=0.0)
    rate = -2.0  # rad/s
    tau = caster_load_torque(0.0, rate)
    yaw = (tau[1] - tau[0]) * HALF_AXLE_M / WHEEL_RADIUS_M  # yaw load [N·m] (positive opposes a left turn)
    expected = CASTER_SWIVEL_DAMPING_NM_S * abs(rate) * (CASTER_AXIS_BEHIND_Q_M + CASTER_TRAIL_M) / CASTER_TRAIL_M
    assert yaw == pytest.approx(expected) and tau[0] + tau[1] == pytest.approx(0.0, abs=1e-15)
    side = caster_load_torque(np.pi / 2, rate)
    force = (side[0] + side[1]) / WHEEL_RADIUS_M  # forward load [N]
    assert force == pytest.approx(-CASTER_SWIVEL_DAMPING_NM_S * rate / CASTER_TRAIL_M)
    assert (side[1] - side[0]) * HALF_AXLE_M / WHEEL_RADIUS_M == pytest.approx(
        CASTER_SWIVEL_DAMPING_NM_S * abs(rate)
    )  # the trail's arm only: d cos δ = 0


def test_input_delay_splits_the_period_without_changing_a_held_input():
    """With the radio latency d, u(k−1) acts for d and u(k) for Ts − d: B + B_prev equals the
    undelayed B (a constant input gives the same response whatever the delay), B_prev = 0 at d = 0, and
    B_prev grows with d."""
    motor = MotorModel()
    plain = robot_drive_model(motor, TS)
    np.testing.assert_allclose(plain.B_prev, 0.0, atol=0.0)
    d10, d20 = robot_drive_model(motor, TS, input_delay_s=0.01), robot_drive_model(motor, TS, input_delay_s=0.02)
    np.testing.assert_allclose(d20.B + d20.B_prev, plain.B, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d20.A, plain.A, atol=0.0)
    assert 0.0 < d10.B_prev[4, 0] < d20.B_prev[4, 0]
    with pytest.raises(ValueError):
        robot_drive_model(motor, TS, input_delay_s=TS)
