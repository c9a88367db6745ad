"""Mocap pose/velocity estimator (Remark 3.1): noise, latency, dropouts, known input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from controllers.tracking.estimator import EstimatorParams, PoseEstimator

T = 0.01  # 100 Hz mocap
PARAMS = EstimatorParams()
SIGMA, Q = PARAMS.position_noise_std_m, PARAMS.accel_noise_density_m2_s3


def steady_state() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-axis CV filter at steady state: (posterior covariance P, gain K, error covariance E).

    P and K come from the discrete algebraic Riccati equation. E is the covariance of the actual
    error on a track without process noise (constant velocity): the Lyapunov equation of
    e⁺ = (I − KH)F e − Kν. E ≤ P, because the filter also expects random accelerations.
    """
    F = np.array([[1.0, T], [0.0, 1.0]])
    W = Q * np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
    H = np.array([[1.0, 0.0]])
    prior = scipy.linalg.solve_discrete_are(F.T, H.T, W, np.array([[SIGMA**2]]))
    K = prior @ H.T / (H @ prior @ H.T + SIGMA**2)
    closed = (np.eye(2) - K @ H) @ F
    E = scipy.linalg.solve_discrete_lyapunov(closed, SIGMA**2 * K @ K.T)
    return prior - K @ H @ prior, K, E


def run_track(position, accel=None, latency_s=0.0, duration_s=20.0, seed=0, valid=lambda k: True):
    """Feed noisy samples of position(t); return (times, estimates at arrival, truth at arrival)."""
    est, rng = PoseEstimator(PARAMS), np.random.default_rng(seed)
    est.reset(0.0, *position(0.0), 0.0)
    if accel is not None:
        est.set_acceleration(0.0, accel)
    times, estimates, truth = [], [], []
    for k in range(1, round(duration_s / T)):
        t_capture = k * T
        est.update(t_capture, *(position(t_capture) + rng.normal(0.0, SIGMA, 2)), 0.0, valid(k))
        t = t_capture + latency_s
        e = est.estimate(t)
        times.append(t)
        estimates.append([e.x, e.y, e.vx, e.vy, e.age_s])
        truth.append(position(t))
    return np.array(times), np.array(estimates), np.array(truth)


VELOCITY = np.array([0.3, -0.2])


def constant_velocity(t: float) -> np.ndarray:
    return np.array([0.5, 1.0]) + VELOCITY * t


def test_velocity_noise_matches_the_derived_steady_state():
    times, est, _ = run_track(constant_velocity)
    settled = times > 2.0
    velocity_error = est[settled, 2:4] - VELOCITY
    P, _, E = steady_state()
    derived = math.sqrt(E[1, 1])  # 4.4 mm/s for σ = 1 mm, q = 1e-3 m²/s³ (the filter's own P: 8.7 mm/s)
    assert np.std(velocity_error, axis=0) == pytest.approx([derived, derived], rel=0.15)
    assert derived < math.sqrt(P[1, 1])
    assert np.all(np.abs(np.mean(velocity_error, axis=0)) < 4 * derived / math.sqrt(settled.sum() * T * 2))


def test_filter_covariance_converges_to_the_riccati_solution():
    est = PoseEstimator(PARAMS)
    est.reset(0.0, 0.0, 0.0, 0.0)
    for k in range(1, 1000):
        est.update(k * T, 0.0, 0.0, 0.0, True)
    P = steady_state()[0]
    np.testing.assert_allclose(est.position_velocity_std, np.sqrt(np.diag(P)), rtol=1e-6)


def test_latency_is_compensated_without_bias():
    """Estimates at t of samples captured at t − 10 ms are unbiased (a raw sample lags by v·10 ms)."""
    times, est, truth = run_track(constant_velocity, latency_s=0.01)
    settled = times > 2.0
    error = est[settled, :2] - truth[settled]
    n_independent = settled.sum() * T * 2  # samples decorrelate over ~0.5 s at this bandwidth
    assert np.all(np.abs(error.mean(axis=0)) < 4 * math.sqrt(steady_state()[2][0, 0] / n_independent))
    assert np.all(np.abs(error.mean(axis=0)) < 0.1 * np.abs(VELOCITY) * 0.01)
    np.testing.assert_allclose(est[settled, 4], 0.01)  # age of the latest sample


def test_known_acceleration_input_removes_the_velocity_lag():
    a = np.array([0.5, 0.0])

    def accelerating(t: float) -> np.ndarray:
        return 0.5 * a * t * t

    times, with_input, _ = run_track(accelerating, accel=a, duration_s=5.0)
    _, without_input, _ = run_track(accelerating, duration_s=5.0)
    settled = times > 2.0
    true_vx = a[0] * times[settled]
    lag_with = np.mean(true_vx - with_input[settled, 2])
    lag_without = np.mean(true_vx - without_input[settled, 2])
    assert abs(lag_with) < 2e-3
    assert lag_without == pytest.approx(0.075 * a[0], rel=0.1)  # √2·a/ω_n, ω_n = (q/σ²T)^¼


def test_dropouts_are_bridged_by_prediction():
    dropout = range(500, 540)  # 0.4 s without tracking
    times, est, truth = run_track(constant_velocity, duration_s=6.0, valid=lambda k: k not in dropout)
    in_gap = (times > 5.0) & (times < 5.4)
    assert est[in_gap, 4].max() == pytest.approx(0.4, abs=1e-9)
    assert np.max(np.linalg.norm(est[in_gap, :2] - truth[in_gap], axis=1)) < 0.01
    assert est[-1, 4] == pytest.approx(0.0)


def test_yaw_is_unwrapped_across_pi():
    est = PoseEstimator(PARAMS)
    yaws = [3.0, 3.1, -3.1, -3.0, 3.1]
    unwrapped = [3.0, 3.1, 2 * math.pi - 3.1, 2 * math.pi - 3.0, 3.1]
    for k, (yaw, expected) in enumerate(zip(yaws, unwrapped, strict=True)):
        est.update(k * T, 0.0, 0.0, yaw, True)
        assert est.estimate(k * T).yaw == pytest.approx(expected, abs=1e-12)


def test_first_valid_sample_initialises_and_invalid_ones_are_ignored():
    est = PoseEstimator(PARAMS)
    with pytest.raises(RuntimeError):
        est.estimate(0.0)
    est.update(0.0, 9.0, 9.0, 1.0, False)
    est.update(0.01, 1.0, 2.0, 0.5, True)
    state = est.estimate(0.02)
    assert (state.x, state.y, state.vx, state.vy, state.yaw) == (1.0, 2.0, 0.0, 0.0, 0.5)
    assert state.age_s == pytest.approx(0.01)
