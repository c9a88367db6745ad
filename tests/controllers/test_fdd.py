"""FDD (thesis §4.1): exact ZOH motor model, TSKF ≡ augmented KF, γ convergence, detection."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete

from controllers.fdd import (
    DETECTION_THRESHOLD,
    FaultDetector,
    TwoStageKalmanFilter,
    augmented_reference_filter,
    discretise,
    motor_model,
    set_augmented_transition,
)
from controllers.low_level import MotorModel

TS = 0.05  # filter period of §4.3 [s]
QX, R, QG = 0.01 * np.eye(4), 0.01 * np.eye(2), 0.001 * np.eye(2)  # §4.3


def _model(Ts: float = TS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A_c, B_c, C = motor_model(MotorModel())
    A, B = discretise(A_c, B_c, Ts)
    return A, B, C


def _simulate(gamma_true: np.ndarray, k0: int, n_steps: int, seed: int = 0):
    """Data from the discrete model (eq. 4.11) with γ stepping to gamma_true at step k0.

    Yields (t [s], u [V], y [rad/s]) per step; u varies slowly around 6 V (both motors forward).
    """
    A, B, C = _model()
    rng = np.random.default_rng(seed)
    x = np.zeros(4)
    for k in range(n_steps):
        t = k * TS
        u = np.array([6.0 + np.sin(0.5 * t), 6.0 + np.cos(0.3 * t)])
        gamma = gamma_true if k >= k0 else np.zeros(2)
        x = A @ x + B @ u - B @ np.diag(u) @ gamma + rng.multivariate_normal(np.zeros(4), QX)
        yield t, u, C @ x + rng.multivariate_normal(np.zeros(2), R)


def test_motor_model_dc_gain_matches_steady_state_motor():
    """Eq. 4.5's DC gain equals MotorModel's steady state: ω_m/E = K_c/(b R_a + K_c²) ≈ 42.0 rad/s/V."""
    motor = MotorModel()
    A_c, B_c, C = motor_model(motor)
    dc_gain = -C @ np.linalg.solve(A_c, B_c)
    wheel_gain = float(motor.steady_state_speed(1.0)) * motor.gear_ratio
    np.testing.assert_allclose(dc_gain, wheel_gain * np.eye(2), rtol=1e-12)
    assert dc_gain[0, 0] == pytest.approx(42.0, abs=0.1)


def test_reflected_inertia_slows_the_motor():
    """I = I_m + J/N²: the slowest eigenvalue's time constant grows with the reflected load."""
    motor = MotorModel()
    bare = -1.0 / np.max(np.linalg.eigvals(motor_model(motor)[0]).real)
    loaded = -1.0 / np.max(np.linalg.eigvals(motor_model(motor, load_inertia_kg_m2=0.01)[0]).real)
    assert bare < 1e-3 < loaded  # bare rotor: < 1 ms (so Euler at 50 ms is unstable)


def test_zoh_exact_and_euler_unstable():
    """The ZOH matches scipy's cont2discrete; Euler's I + A_c Ts has spectral radius ≫ 1 at Ts = 0.05 s."""
    A_c, B_c, C = motor_model(MotorModel())
    A, B = discretise(A_c, B_c, TS)
    Ad, Bd, *_ = cont2discrete((A_c, B_c, C, np.zeros((2, 2))), TS, method="zoh")
    np.testing.assert_allclose(A, Ad, atol=1e-12)
    np.testing.assert_allclose(B, Bd, rtol=1e-10)
    assert np.max(np.abs(np.linalg.eigvals(np.eye(4) + A_c * TS))) > 100.0


def test_two_stage_filter_equals_augmented_kalman_filter():
    """Eqs. 4.16–4.33 reproduce the ASKF on [x; γ] (filterpy) from the same prior, to round-off."""
    A, B, C = _model()
    tskf = TwoStageKalmanFilter(A, B, C, QX, R, QG)
    askf = augmented_reference_filter(A, B, C, QX, R, QG)
    worst_x = worst_gamma = worst_P = 0.0
    for _, u, y in _simulate(np.array([0.0, 0.85]), k0=40, n_steps=120):
        x_hat, gamma_hat = tskf.step(u, y)
        set_augmented_transition(askf, A, B, u)
        askf.predict(u=u)
        askf.update(y)
        worst_x = max(worst_x, np.max(np.abs(askf.x[:4] - x_hat)))
        worst_gamma = max(worst_gamma, np.max(np.abs(askf.x[4:] - gamma_hat)))
        worst_P = max(worst_P, np.max(np.abs(askf.P[:4, :4] - tskf.P)))
    assert worst_x < 1e-9  # rad/s and A, states of order 250 rad/s
    assert worst_gamma < 1e-12
    assert worst_P < 1e-12


@pytest.mark.parametrize("faulty", [0, 1])
def test_gamma_converges_and_healthy_motor_stays_quiet(faulty):
    """γ = 0.85 on one motor at k0 (§4.3.2): γ̂ within 0.02 after one sample, healthy γ̂ < threshold.

    The thesis reports 2 s and a 0.0065 steady error; on the exact ZOH model at Ts = 0.05 s the
    motor settles within the period (A ≈ 0), so y(k+1) = DC gain·(1 − γ)·u + noise and one sample fixes γ.
    """
    A, B, C = _model()
    tskf = TwoStageKalmanFilter(A, B, C, QX, R, QG)
    gamma_true = np.zeros(2)
    gamma_true[faulty] = 0.85
    k0, n = 100, 300
    # The fault acts from u(k0) on, so y(k0 + 1) is the first sample that shows it.
    estimates = np.array([tskf.step(u, y)[1] for _, u, y in _simulate(gamma_true, k0, n, seed=faulty)])
    err = np.abs(estimates[:, faulty] - 0.85)
    settled = k0 + int(np.flatnonzero(err[k0:] >= 0.02).max(initial=-1)) + 1  # first step after the last miss
    assert (settled - k0) * TS <= TS
    assert np.mean(err[k0 + 40:]) < 0.0065  # the thesis's steady error
    assert np.max(np.abs(estimates[:, 1 - faulty])) < DETECTION_THRESHOLD
    assert np.max(np.abs(estimates[:k0, faulty])) < DETECTION_THRESHOLD


def test_fault_detector_persistence_and_latching():
    """A run of persistence_steps samples above 0.1 detects once; a shorter spike does not."""
    det = FaultDetector(threshold=0.1, persistence_steps=3)
    seq = [[0.0, 0.5], [0.0, 0.5], [0.0, 0.0], [0.2, 0.5], [0.2, 0.5], [0.2, 0.5], [0.2, 0.5], [0.2, 0.5]]
    reports = [det.update(np.array(g), 0.05 * k) for k, g in enumerate(seq)]
    assert reports == [[], [], [], [], [], [0, 1], [], []]
    assert det.detection_times == {0: pytest.approx(0.25), 1: pytest.approx(0.25)}
