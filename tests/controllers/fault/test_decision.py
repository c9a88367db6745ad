"""Decision (§4.2, Remark 4.6) and motion re-coordination by time-scaling (§4.2.3)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.fault.decision import (
    GAMMA_BAR,
    TimeScaledTrajectory,
    decide,
    recoordination_speed_factor,
)
from controllers.tracking.trajectory import Circle


@pytest.mark.parametrize(
    ("gamma", "expected"),
    [
        ([0.0, 0.0], "none"),
        ([0.05, 0.0], "none"),  # below the detection threshold: estimation noise
        ([0.0, 0.35], "recoordinate"),  # §4.3.3
        ([0.0, GAMMA_BAR - 1e-9], "recoordinate"),
        ([GAMMA_BAR, 0.0], "reassign"),  # γ = γ̄ is severe (§4.2)
        ([0.0, 0.85], "reassign"),  # §4.3.2
        ([0.35, 0.9], "reassign"),  # the severe fault dominates
    ],
)
def test_decide(gamma, expected):
    assert decide(np.array(gamma)) == expected


def test_speed_factor():
    assert recoordination_speed_factor(0.35) == pytest.approx(0.65)
    assert recoordination_speed_factor(0.0) == 1.0


def _circle_and_scaled() -> tuple[Circle, TimeScaledTrajectory]:
    base = Circle(center_m=(1.0, -0.5), radius_m=2.0, angular_rate_rad_s=0.3)
    return base, TimeScaledTrajectory(base, t_switch=10.0, factor=recoordination_speed_factor(0.38))


def test_time_scaling_is_continuous_and_slows_the_speed():
    """p continuous at t_switch, ṗ scaled by 1 − γ (≈ 62 % speed, §4.4.2), the path itself unchanged."""
    base, scaled = _circle_and_scaled()
    p_before, v_before, _ = scaled.eval(10.0 - 1e-9)
    p_after, v_after, _ = scaled.eval(10.0)
    np.testing.assert_allclose(p_after, p_before, atol=1e-8)
    np.testing.assert_allclose(v_after, 0.62 * v_before, atol=1e-8)
    for t in (0.0, 5.0, 9.99):
        np.testing.assert_array_equal(scaled.eval(t)[0], base.eval(t)[0])
    # After the switch the reference stays on the circle and covers 0.62 of the base arc length.
    p, v, _ = scaled.eval(30.0)
    assert np.linalg.norm(p - np.array([1.0, -0.5])) == pytest.approx(2.0)
    assert np.linalg.norm(v) == pytest.approx(0.62 * 2.0 * 0.3)
    np.testing.assert_allclose(p, base.eval(10.0 + 0.62 * 20.0)[0], atol=1e-12)


@pytest.mark.parametrize("t", [3.0, 12.0, 25.0])
def test_time_scaled_derivatives_match_finite_differences(t):
    """ṗ and p̈ equal central differences of p and ṗ (h = 1e-5 s) on both sides of the switch."""
    _, scaled = _circle_and_scaled()
    h = 1e-5
    p_m, v_m, _ = scaled.eval(t - h)
    p_p, v_p, _ = scaled.eval(t + h)
    _, v, a = scaled.eval(t)
    np.testing.assert_allclose(v, (p_p - p_m) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(a, (v_p - v_m) / (2 * h), atol=1e-7)


def test_factor_outside_unit_interval_rejected():
    with pytest.raises(ValueError):
        TimeScaledTrajectory(Circle(), t_switch=0.0, factor=1.5)
