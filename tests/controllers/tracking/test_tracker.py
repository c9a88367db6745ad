"""Closed loop of the chapter-3 tracker around an ideal kinematic unicycle (thesis §3.6.1, §3.7.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.drive.low_level import InverseMotorMap
from controllers.qgv import DriverModel, MotorModel
from controllers.tracking.tracker import TrackerParams, TrajectoryTracker
from controllers.tracking.trajectory import Lissajous, Polyline, Stationary

INFINITY = Lissajous(center_m=(1.1, 0.9), amplitude_m=(0.7, 0.7), period_s=30.0)  # eqs. 3.44–3.45


def rmse(times: np.ndarray, errors: np.ndarray, t_from: float) -> float:
    e = errors[times >= t_from]
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


PHI0 = math.atan2(0.7 * 4 * math.pi / 30, 0.7 * 2 * math.pi / 30)  # φ_r(0) of the ∞ path
START = (1.0, 0.7, PHI0)  # §3.6.1: (x_o, y_o) = (1, 0.7); the thesis gives no heading
LAB = {
    "noise_std_m": 1e-3,
    "latency_s": 0.01,
}  # docs/decisions.md, "motion capture": ≈ 1 mm dynamic noise, ≈ 10 ms latency


@pytest.mark.parametrize("discretisation", ["zoh", "euler"])
def test_ideal_sensors_track_the_infinity_path(discretisation, closed_loop):
    times, errors, outputs = closed_loop(INFINITY, TrackerParams(discretisation=discretisation), START, 30.0)
    assert rmse(times, errors, 5.0) <= 0.005
    assert not any(o.fallback or o.saturated for o in outputs)


def test_estimated_velocity_does_not_degrade_tracking_with_ideal_sensors(closed_loop):
    """Remark 3.1's differentiated velocity vs the noise-free compensator velocity ξ(cos φ, sin φ)."""
    t, e_estimate, _ = closed_loop(INFINITY, TrackerParams(velocity_source="estimate"), START, 30.0)
    _, e_compensator, _ = closed_loop(INFINITY, TrackerParams(velocity_source="compensator"), START, 30.0)
    assert rmse(t, e_estimate, 5.0) <= rmse(t, e_compensator, 5.0) + 0.0005


def test_lab_sensors_track_the_infinity_path(closed_loop):
    times, errors, outputs = closed_loop(INFINITY, TrackerParams(), START, 30.0, **LAB, seed=3)
    assert rmse(times, errors, 5.0) <= 0.02
    assert not any(o.fallback for o in outputs)


def test_cost_converges_to_zero(closed_loop):
    """Fig. 3.9: J(k) → 0 as the robot converges onto the reference."""
    times, _, outputs = closed_loop(INFINITY, TrackerParams(), START, 30.0)
    costs = np.array([o.mpc_cost for o in outputs])
    assert np.max(costs[times >= 25.0]) < 1e-3 * costs[0]


def test_reverse_driving_tracks_with_negative_speed(closed_loop):
    times, errors, outputs = closed_loop(INFINITY, TrackerParams(reverse=True), (1.0, 0.7, PHI0 + math.pi), 30.0)
    assert rmse(times, errors, 5.0) <= 0.005
    assert all(o.v_cmd < 0.0 for o in outputs)
    assert outputs[0].ref_heading == pytest.approx(PHI0 - math.pi)


def test_square_path_of_the_lab_experiment(closed_loop):
    """§3.7.1: square from (−1.03, 1.1), 40 s; side 2 m at 0.2 m/s, corners blended with r = 0.25 m."""
    corners = np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])
    square = Polyline(corners, speed_m_s=0.2, blend_radius_m=0.25, closed=True)
    times, errors, _ = closed_loop(square, TrackerParams(), (-1.03, 1.1, 0.0), 40.0, **LAB)
    assert rmse(times, errors, 5.0) <= 0.01


def test_speed_saturation_keeps_the_compensator_state_consistent(closed_loop):
    """Anti-windup: with v_max below the path's 0.33 m/s peak, ξ stays within half a period of
    acceleration of the applied speed (ξ(t+Ts) leads the held v = mean ξ by a·Ts/2)."""
    params = TrackerParams(v_max_m_s=0.25)
    times, errors, outputs = closed_loop(INFINITY, params, START, 30.0)
    assert any(o.saturated for o in outputs)
    assert max(o.xi for o in outputs) <= 0.25 + math.sqrt(2) * params.accel_max_m_s2 * params.Ts_s / 2
    assert max(o.v_cmd for o in outputs) <= 0.25
    slow = np.array([o.v_ref < 0.2 for o in outputs]) & (times > 10.0)
    assert np.max(np.linalg.norm(errors[slow], axis=1)) < 0.2  # catches up when the path slows down


def test_velocity_correction_is_added_before_the_wheel_mapping():
    motor_map = InverseMotorMap(MotorModel(), DriverModel())
    plain, corrected = (TrajectoryTracker(INFINITY, TrackerParams(), motor_map) for _ in range(2))
    for tracker in (plain, corrected):
        tracker.start(0.0, *START)
    corrected.set_velocity_correction(-0.05, 0.3)
    a, b = plain.step(0.0), corrected.step(0.0)
    assert (b.v_cmd - a.v_cmd, b.w_cmd - a.w_cmd) == (pytest.approx(-0.05), pytest.approx(0.3))
    assert b.xi == a.xi  # the correction does not leak into the compensator


def test_a_large_correction_wins_and_does_not_wind_the_compensator_up():
    """v_c = −2 m/s held for 2 s (an obstacle straight ahead): v stays at −v_max every period and ξ
    within [0, v_max], so the tracker never cancels the correction (the old reset ξ = v − v_c wound ξ up
    to 2.5 m/s and kept v at +0.5 m/s)."""
    tracker = TrajectoryTracker(INFINITY, TrackerParams(), InverseMotorMap(MotorModel(), DriverModel()))
    tracker.start(0.0, *START)
    tracker.set_velocity_correction(-2.0, 0.0)
    outputs = [tracker.step(0.05 * k) for k in range(40)]
    assert all(o.v_cmd == -0.5 and 0.0 <= o.xi <= 0.5 and o.saturated for o in outputs)


def test_authority_hands_the_turn_rate_to_the_correction():
    """ω = (1 − λ)·ω_FL + ω_c: λ = 1 gives ω = ω_c exactly; v is left to v_FL + v_c; λ ∉ [0, 1] refused."""
    motor_map = InverseMotorMap(MotorModel(), DriverModel())
    plain, corrected = (TrajectoryTracker(INFINITY, TrackerParams(), motor_map) for _ in range(2))
    for tracker in (plain, corrected):
        tracker.start(0.0, START[0] + 0.05, START[1], START[2] + 0.3)  # off the path: ω_FL ≠ 0
    corrected.set_velocity_correction(-0.05, 0.4, authority=1.0)
    a, b = plain.step(0.0), corrected.step(0.0)
    assert abs(a.w_cmd) > 0.1 and b.w_cmd == pytest.approx(0.4)
    assert b.v_cmd == pytest.approx(a.v_cmd - 0.05)
    with pytest.raises(ValueError, match="authority"):
        corrected.set_velocity_correction(0.0, 0.0, authority=1.5)


def test_limits_beyond_the_wheel_capability_are_rejected():
    with pytest.raises(ValueError, match="wheel-speed capability"):
        TrajectoryTracker(
            INFINITY, TrackerParams(v_max_m_s=0.9, w_max_rad_s=2.0), InverseMotorMap(MotorModel(), DriverModel())
        )


def test_holds_still_near_a_reference_at_rest_and_tracks_when_farther():
    """Remark 3.2's v_r = 0: within hold_tolerance_m of a resting reference the command is exactly zero
    (ξ = 0, no MPC solve) except for an avoidance correction; 0.3 m away it drives there as usual."""
    motor_map = InverseMotorMap(MotorModel(), DriverModel())
    tracker = TrajectoryTracker(Stationary((1.0, 2.0)), TrackerParams(), motor_map)
    tracker.start(0.0, 1.05, 2.03, 0.7)
    out = tracker.step(0.0)
    assert (out.v_cmd, out.w_cmd, out.xi, out.mpc_status) == (0.0, 0.0, 0.0, "holding")
    np.testing.assert_array_equal(out.duty, 0.0)
    tracker.set_velocity_correction(-0.1, 0.2)
    out = tracker.step(0.05)
    assert (out.v_cmd, out.w_cmd) == (pytest.approx(-0.1), pytest.approx(0.2))
    far = TrajectoryTracker(Stationary((1.0, 2.0)), TrackerParams(), motor_map)
    far.start(0.0, 0.7, 2.0, 0.0)  # 0.3 m behind, facing it
    out = far.step(0.0)
    assert out.mpc_status == "solved" and out.v_cmd > 0.0
