"""The thesis's filters and detector (§4.1): exact ZOH motor model, TSKF ≡ augmented KF (filterpy), γ
convergence, detection persistence and latching."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy.linalg import block_diag
from scipy.signal import cont2discrete

from controllers.fault.fdd.drive_model import robot_drive_model
from controllers.fault.fdd.kalman import (
    DETECTION_THRESHOLD,
    AugmentedStateFilter,
    FaultDetector,
    TwoStageKalmanFilter,
    discretise,
    motor_model,
)
from controllers.fault.fdd.monitor import MonitorParams
from controllers.qgv import MotorModel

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


def _filterpy_askf(A, B, C, Qx, Rm, Qg, n_known: int = 0) -> KalmanFilter:
    """The augmented-state filter on [x; γ] written directly with filterpy (the independent reference):
    F = [[A, −B diag(u)], [0, I]] is set before each predict, Q = blkdiag(Qx, Qγ), H = [C, 0]."""
    n, m = B.shape
    kf = KalmanFilter(dim_x=n + m, dim_z=C.shape[0], dim_u=n_known or m)
    kf.x = np.zeros(n + m)
    kf.P = block_diag(Qx, Qg)
    kf.Q = block_diag(Qx, Qg)
    kf.R = np.array(Rm, dtype=float)
    kf.H = np.hstack([C, np.zeros((C.shape[0], m))])
    kf.B = np.vstack([np.eye(n), np.zeros((m, n))]) if n_known else np.vstack([B, np.zeros((m, m))])
    return kf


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
    askf = _filterpy_askf(A, B, C, QX, R, QG)
    ours = AugmentedStateFilter(A, B, C, QX, R, QG)
    worst_x = worst_gamma = worst_P = worst_ours = 0.0
    for _, u, y in _simulate(np.array([0.0, 0.85]), k0=40, n_steps=120):
        x_hat, gamma_hat = tskf.step(u, y)
        askf.F = np.block([[A, -B @ np.diag(u)], [np.zeros((2, 4)), np.eye(2)]])
        askf.predict(u=u)
        askf.update(y)
        _, gamma_ours = ours.step(u, y)
        worst_x = max(worst_x, np.max(np.abs(askf.x[:4] - x_hat)))
        worst_gamma = max(worst_gamma, np.max(np.abs(askf.x[4:] - gamma_hat)))
        worst_P = max(worst_P, np.max(np.abs(askf.P[:4, :4] - tskf.P)))
        worst_ours = max(worst_ours, np.max(np.abs(askf.x[4:] - gamma_ours)))
    assert worst_x < 1e-9  # rad/s and A, states of order 250 rad/s
    assert worst_gamma < 1e-12
    assert worst_P < 1e-12
    assert worst_ours < 1e-12  # the selectable ASKF is that filter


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
    assert np.mean(err[k0 + 40 :]) < 0.0065  # the thesis's steady error
    assert np.max(np.abs(estimates[:, 1 - faulty])) < DETECTION_THRESHOLD
    assert np.max(np.abs(estimates[:k0, faulty])) < DETECTION_THRESHOLD


def test_fault_detector_persistence_and_latching():
    """A run of persistence_steps samples above 0.1 detects once; a shorter spike does not."""
    det = FaultDetector(threshold=0.1, persistence_steps=3)
    seq = [[0.0, 0.5], [0.0, 0.5], [0.0, 0.0], [0.2, 0.5], [0.2, 0.5], [0.2, 0.5], [0.2, 0.5], [0.2, 0.5]]
    reports = [det.update(np.array(g), 0.05 * k) for k, g in enumerate(seq)]
    assert reports == [[], [], [], [], [], [0, 1], [], []]
    assert det.detection_times == {0: pytest.approx(0.25), 1: pytest.approx(0.25)}


def test_fault_detector_rearmed_motor_needs_a_fresh_run():
    """After ``rearm`` (a dismissed alarm) the motor is reported again, after a whole new persistence
    run from the re-arm on; the other motor stays latched."""
    det = FaultDetector(threshold=0.1, persistence_steps=3)
    for k in range(3):
        det.update(np.array([0.5, 0.5]), 0.05 * k)
    det.rearm(0)
    assert det.detection_times == {1: pytest.approx(0.1)}
    reports = [det.update(np.array([0.5, 0.5]), 0.05 * k) for k in range(3, 6)]
    assert reports == [[], [], [0]] and det.detection_times[0] == pytest.approx(0.25)


def test_detector_run_holds_on_nan_and_breaks_on_minus_inf():
    """NaN (no information) neither extends nor breaks a run; −inf (a gate that says the model fails)
    and a sample at or below the threshold break it."""
    det = FaultDetector(persistence_steps=3)
    feed = [0.5, np.nan, np.nan, 0.5, 0.5]  # 3 samples above, 2 without information in between
    reports = [det.update(np.array([g, g]), 0.05 * k) for k, g in enumerate(feed)]
    assert reports[:4] == [[], [], [], []] and reports[4] == [0, 1]
    assert det.detection_times == {0: pytest.approx(0.2), 1: pytest.approx(0.2)}
    broken = FaultDetector(persistence_steps=3)
    for k, g in enumerate([0.5, 0.5, -np.inf, 0.5, 0.5, 0.05, 0.5, 0.5]):
        assert broken.update(np.array([g, 0.0]), 0.05 * k) == []
    assert broken.run_length(0) == 2 and broken.run_length(1) == 0


def test_two_stage_filter_with_known_input_and_delayed_fault_matrix_equals_augmented_filter():
    """The optional ``known`` term and E_k (here the delayed-input fault matrix of DriveFaultMonitor)
    keep the TSKF equal to the ASKF on [x; γ] with F = [[A, E_k], [0, I]] and the same known input."""
    m = robot_drive_model(MotorModel(), TS, input_delay_s=MonitorParams().input_delay_s)
    Qx, Rm, Qg = 0.01 * np.eye(6), 0.01 * np.eye(2), 0.001 * np.eye(2)
    tskf = TwoStageKalmanFilter(m.A, m.B, m.C, Qx, Rm, Qg)
    askf = _filterpy_askf(m.A, m.B, m.C, Qx, Rm, Qg, n_known=6)  # its input: the whole known drive term
    ours = AugmentedStateFilter(m.A, m.B, m.C, Qx, Rm, Qg)
    rng = np.random.default_rng(3)
    u_prev, worst = np.zeros(2), 0.0
    for k in range(80):
        u = np.array([6.0 + np.sin(0.3 * k), 4.0 + np.cos(0.2 * k)])
        E = -(m.B @ np.diag(u) + m.B_prev @ np.diag(u_prev))
        known = m.B_prev @ u_prev + m.G @ np.array([0.1, -0.1])
        y = 40.0 * np.array([5.0, 3.0]) + rng.normal(0.0, 0.1, 2)
        _, g = tskf.step(u, y, known, E)
        _, g_ours = ours.step(u, y, known, E)
        askf.F = np.block([[m.A, E], [np.zeros((2, 6)), np.eye(2)]])
        askf.predict(u=m.B @ u + known)
        askf.update(y)
        worst = max(worst, np.max(np.abs(askf.x[6:] - g)), np.max(np.abs(askf.x[6:] - g_ours)))
        u_prev = u
    assert worst < 1e-9
