"""Wheel encoders: angle quantisation (both directions) and the count-difference speed estimate."""

import math

import numpy as np
import pytest

from twin.lab.encoders import EncoderParams, Encoders


def test_default_resolution_is_1024_lines_x4_quadrature_x40_gear():
    p = EncoderParams()
    assert p.counts_per_rev == 1024 * 4 * 40 == EncoderParams.from_motor_encoder().counts_per_rev
    assert p.rad_per_count == pytest.approx(2 * math.pi / 163_840)


def test_counts_quantise_the_wheel_angle():
    p = EncoderParams(counts_per_rev=100.0)  # coarse, so one count is 3.6 deg
    enc = Encoders(p)
    step = p.rad_per_count
    np.testing.assert_array_equal(enc.read(0.0, np.array([0.0, 0.999 * step])), [0, 0])
    np.testing.assert_array_equal(enc.read(0.1, np.array([1.001 * step, 2 * math.pi + 1e-9])), [1, 100])
    angles = np.random.default_rng(0).uniform(-50, 50, 2)
    counts = enc.read(0.2, angles)
    assert np.all((counts * step <= angles) & (angles < (counts + 1) * step))  # floor: error < 1 count


def test_negative_rotation_counts_down_consistently():
    p = EncoderParams(counts_per_rev=100.0)
    enc = Encoders(p)
    step = p.rad_per_count
    np.testing.assert_array_equal(enc.read(0.0, np.array([-0.5 * step, -1.5 * step])), [-1, -2])
    theta = np.array([0.37, 5.2])
    # floor is anti-symmetric up to one count: counts(-θ) = -counts(θ) - 1 off the count edges
    np.testing.assert_array_equal(enc.read(0.1, -theta), -enc.read(0.1, theta) - 1)


@pytest.mark.parametrize("omega", [6.4, -3.1])  # rad/s at the wheel (0.5 m/s ~ 6.4 rad/s)
def test_speed_of_constant_speed_wheel_within_one_count_per_period(omega):
    enc = Encoders(EncoderParams())
    period = 0.05  # the FDD/control period (s)
    theta0 = np.array([0.123, -2.0])
    assert np.all(enc.speed(enc.read(0.0, theta0), 0.0) == 0.0)  # first call: no interval yet
    for k in range(1, 200):
        t = k * period
        w = enc.speed(enc.read(t, theta0 + omega * t), t)
        assert np.all(np.abs(w - omega) <= enc.params.rad_per_count / period + 1e-12)


def test_invalid_use_rejected():
    with pytest.raises(ValueError, match="counts_per_rev"):
        EncoderParams(counts_per_rev=0.0)
    with pytest.raises(ValueError, match="quadrature"):
        EncoderParams.from_motor_encoder(quadrature=3)
    enc = Encoders(EncoderParams())
    with pytest.raises(ValueError, match="shape"):
        enc.read(0.0, np.zeros(3))
    enc.read(1.0, np.zeros(2))
    with pytest.raises(ValueError, match="earlier"):
        enc.read(0.5, np.zeros(2))
    enc.speed(np.zeros(2, dtype=int), 1.0)
    with pytest.raises(ValueError, match="exceed"):
        enc.speed(np.zeros(2, dtype=int), 1.0)
