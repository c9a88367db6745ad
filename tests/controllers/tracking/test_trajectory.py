"""Reference trajectories (§3.6, §3.7) and their feedforward (eqs. 3.18–3.20)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.numerics import wrap_angle
from controllers.tracking.feedforward import feedforward
from controllers.tracking.trajectory import Circle, Lissajous, Paused, Polyline, Stationary

INFINITY = Lissajous(center_m=(1.1, 0.9), amplitude_m=(0.7, 0.7), period_s=30.0)
CIRCLE = Circle(center_m=(0.0, 0.0), radius_m=1.0, angular_rate_rad_s=0.25, phase_rad=0.3)
SQUARE = Polyline(np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]), 0.2, 0.25, closed=True)
TIMES = np.linspace(0.0, 45.0, 451)


@pytest.mark.parametrize("trajectory", [INFINITY, CIRCLE, SQUARE])
def test_derivatives_match_central_differences(trajectory):
    h = 1e-5
    for t in TIMES + 0.0123:  # off the polyline's piece boundaries at multiples of 0.1 s
        _, dp, ddp = trajectory.eval(t)
        (p_minus, dp_minus, _), (p_plus, dp_plus, _) = trajectory.eval(t - h), trajectory.eval(t + h)
        np.testing.assert_allclose((p_plus - p_minus) / (2 * h), dp, atol=1e-8)
        np.testing.assert_allclose((dp_plus - dp_minus) / (2 * h), ddp, atol=1e-6)


def test_infinity_is_eqs_3_44_3_45_with_t_inside_the_sine():
    for t in TIMES:
        p = INFINITY.eval(t)[0]
        np.testing.assert_allclose(
            p, [1.1 + 0.7 * math.sin(2 * math.pi * t / 30), 0.9 + 0.7 * math.sin(4 * math.pi * t / 30)]
        )


def test_feedforward_on_infinity_matches_the_analytic_expressions():
    wx, wy = 2 * math.pi / 30, 4 * math.pi / 30
    for t in TIMES:
        dx, dy = 0.7 * wx * math.cos(wx * t), 0.7 * wy * math.cos(wy * t)
        ddx, ddy = -0.7 * wx**2 * math.sin(wx * t), -0.7 * wy**2 * math.sin(wy * t)
        v_r, w_r, phi_r = feedforward(*INFINITY.eval(t)[1:])
        assert v_r == pytest.approx(math.hypot(dx, dy), rel=1e-12)
        assert w_r == pytest.approx((ddy * dx - ddx * dy) / (dx * dx + dy * dy), rel=1e-9, abs=1e-12)
        assert phi_r == pytest.approx(math.atan2(dy, dx), abs=1e-12)
        assert v_r > 0.10  # Remark 3.2: v_r never vanishes on the ∞ path


def test_feedforward_on_circle_is_radius_times_rate():
    for t in TIMES:
        v_r, w_r, phi_r = feedforward(*CIRCLE.eval(t)[1:])
        assert v_r == pytest.approx(1.0 * 0.25, rel=1e-12)
        assert w_r == pytest.approx(0.25, rel=1e-12)
        assert phi_r == pytest.approx(wrap_angle(0.25 * t + 0.3 + math.pi / 2), abs=1e-12)


def test_reverse_flips_speed_sign_and_heading_by_pi():
    for t in TIMES:
        forward = feedforward(*INFINITY.eval(t)[1:])
        backward = feedforward(*INFINITY.eval(t)[1:], reverse=True)
        assert backward[0] == pytest.approx(-forward[0])
        assert backward[1] == pytest.approx(forward[1])
        assert abs(wrap_angle(backward[2] - forward[2] - math.pi)) < 1e-12
        assert -math.pi <= backward[2] < math.pi


def test_feedforward_at_rest_is_zero_turn_rate():
    assert feedforward(*Stationary((0.5, -0.2)).eval(3.0)[1:]) == (0.0, 0.0, 0.0)


def test_square_has_constant_speed_finite_turn_rate_and_continuous_motion():
    lap_s = SQUARE.length_m / 0.2
    assert SQUARE.length_m == pytest.approx(4 * (2.0 - 2 * 0.25) + 2 * math.pi * 0.25)
    ts = np.linspace(0.0, lap_s, 4001)
    samples = [SQUARE.eval(t) for t in ts]
    positions = np.array([s[0] for s in samples])
    speeds = np.array([np.linalg.norm(s[1]) for s in samples])
    turn_rates = np.array([feedforward(s[1], s[2])[1] for s in samples])
    np.testing.assert_allclose(speeds, 0.2, rtol=1e-12)
    assert np.max(np.abs(turn_rates)) == pytest.approx(0.2 / 0.25, rel=1e-9)  # ω_r = v/r on a blend
    assert np.all(turn_rates <= 1e-12)  # clockwise corners: right turns only
    assert np.max(np.linalg.norm(np.diff(positions, axis=0), axis=1)) <= 0.2 * (ts[1] - ts[0]) + 1e-12
    np.testing.assert_allclose(SQUARE.eval(lap_s)[0], SQUARE.eval(0.0)[0], atol=1e-12)  # closed
    np.testing.assert_allclose(SQUARE.eval(0.0)[0], [-0.75, 1.0])  # leaves the blend of corner 0
    assert np.all(np.abs(positions) <= 1.0 + 1e-12)


def test_square_blend_is_tangent_to_both_sides_at_the_corner():
    corner_distance = np.array([np.linalg.norm(SQUARE.eval(t)[0] - [1.0, 1.0]) for t in np.linspace(0, 15, 3001)])
    blend_midpoint = math.hypot(0.25, 0.25) - 0.25  # distance from corner to the arc's middle
    assert corner_distance.min() == pytest.approx(blend_midpoint, abs=1e-6)


def test_open_polyline_holds_its_end_points():
    path = Polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), speed_m_s=0.5, blend_radius_m=0.1, closed=False)
    p_end, dp_end, _ = path.eval(path.length_m / 0.5 + 1.0)
    np.testing.assert_allclose(p_end, [1.0, 1.0], atol=1e-12)
    np.testing.assert_array_equal(dp_end, 0.0)
    p0, dp0, _ = path.eval(0.0)
    np.testing.assert_allclose(p0, [0.0, 0.0])
    np.testing.assert_allclose(dp0, [0.5, 0.0])
    np.testing.assert_array_equal(path.eval(-1.0)[1], 0.0)


@pytest.mark.parametrize(
    "corners, radius",
    [([[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]], 0.2), ([[0, 0], [1, 0], [0, 0]], 0.1), ([[0, 0], [0, 0], [1, 1]], 0.1)],
)
def test_polyline_rejects_impossible_blends(corners, radius):
    with pytest.raises(ValueError):
        Polyline(np.array(corners, dtype=float), 0.2, radius, closed=True)


def test_paused_reference_stops_holds_and_resumes_continuously():
    base = Polyline(corners_m=np.array([[0.0, 0.0], [100.0, 0.0]]), speed_m_s=0.4, closed=False)
    paused = Paused(base, t_stop=10.0, ramp_s=2.0, t_resume=20.0)
    np.testing.assert_allclose(paused.eval(11.0)[1], [0.2, 0.0])  # half the speed half-way through the ramp
    np.testing.assert_allclose(paused.eval(11.0)[2], [-0.2, 0.0])  # deceleration v/ramp
    held = paused.eval(15.0)
    np.testing.assert_allclose(held[0], [0.4 * 11.0, 0.0])  # s* = t_stop + ramp/2
    np.testing.assert_array_equal(held[1], [0.0, 0.0])
    for t in (12.0, 20.0):
        np.testing.assert_allclose(paused.eval(t - 1e-9)[0], paused.eval(t + 1e-9)[0], atol=1e-8)
    np.testing.assert_allclose(paused.eval(25.0)[0], [0.4 * 16.0, 0.0])


def test_paused_at_a_rate_runs_slower_then_resumes():
    """A mission slowed to ρ = 0.25: the speed ramps from v to ρ·v over the ramp, holds, and is v again
    from t_resume; the position is continuous (no step at either end)."""
    base = Polyline(((0.0, 0.0), (100.0, 0.0)), 0.4, closed=False)
    slowed = Paused(base, t_stop=10.0, ramp_s=2.0, t_resume=30.0, rate=0.25)
    assert slowed.eval(11.0)[1][0] == pytest.approx(0.4 * (1 - 0.75 * 0.5))
    assert slowed.eval(20.0)[1][0] == pytest.approx(0.1)
    assert slowed.eval(31.0)[1][0] == pytest.approx(0.4)
    x_hold = 4.0 + 0.4 * 2.0 * (1 + 0.25) / 2  # at the ramp's end
    assert slowed.eval(12.0)[0][0] == pytest.approx(x_hold)
    for t in (10.0, 12.0, 30.0):
        assert slowed.eval(t - 1e-6)[0][0] == pytest.approx(slowed.eval(t + 1e-6)[0][0], abs=1e-5)
