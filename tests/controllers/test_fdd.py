"""FDD (thesis §4.1): exact ZOH motor model, TSKF ≡ augmented KF, γ convergence, detection, and the
robot-level monitor (load model, caster load, radio delay, gates, persistence, diagnosis output)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete

from controllers.caster import CASTER_AXIS_BEHIND_Q_M, CASTER_TRAIL_M
from controllers.fdd import (
    CASTER_SWIVEL_DAMPING_NM_S,
    DETECTION_PERSISTENCE_STEPS,
    DETECTION_THRESHOLD,
    INPUT_DELAY_S,
    QGV_COM_BEHIND_Q_M,
    QGV_MASS_KG,
    SLIP_HOLD_S,
    SLIP_M_S,
    STARTUP_S,
    TURN_RESISTANCE_NM,
    TURN_RESISTANCE_RATE_RAD_S,
    DriveFaultMonitor,
    FaultDetector,
    TwoStageKalmanFilter,
    augmented_reference_filter,
    caster_load_torque,
    discretise,
    motor_model,
    robot_drive_model,
    set_augmented_transition,
    wheel_load_torque,
)
from controllers.low_level import HALF_AXLE_M, WHEEL_RADIUS_M, MotorModel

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


# ------------------------------------------------------------------------------- robot-level FDD
def test_wheel_load_zero_on_straight_lines_and_opposes_turning():
    """No load driving straight (openloop_step: the no-load model holds); in a turn the scrub torque
    opposes the yaw rate (it loads the outer wheel, drives the inner one back), and spinning in place
    adds the common-mode force m e ω² that keeps the centre of mass on its circle about q."""
    np.testing.assert_allclose(wheel_load_torque(np.array([5.0, 5.0])), 0.0, atol=1e-15)
    w = 1.0  # rad/s, spinning in place: wheel speeds ∓ h ω / r
    spin = wheel_load_torque(np.array([-HALF_AXLE_M * w, HALF_AXLE_M * w]) / WHEEL_RADIUS_M)
    common = (spin[0] + spin[1]) / 2.0
    assert common == pytest.approx(WHEEL_RADIUS_M * QGV_MASS_KG * QGV_COM_BEHIND_Q_M * w**2 / 2.0)
    differential = (spin[1] - spin[0]) / 2.0  # right wheel loaded against the CCW turn
    assert differential == pytest.approx(
        WHEEL_RADIUS_M / (2 * HALF_AXLE_M) * TURN_RESISTANCE_NM * np.tanh(w / TURN_RESISTANCE_RATE_RAD_S))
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
        CASTER_SWIVEL_DAMPING_NM_S * abs(rate))  # the trail's arm only: d cos δ = 0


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


def _turning_input(k: int) -> np.ndarray:
    """A slowly varying turning input [V] (u_L ≠ u_R, so the load model is exercised) at period k."""
    return np.array([5.0 + 1.5 * np.sin(0.4 * k * TS), 7.0 + 1.5 * np.cos(0.3 * k * TS)])


def _drive_data(gamma_true: np.ndarray, k0: int, n: int, seed: int = 0, volts=_turning_input):
    """(t, u [V], wheel speed [rad/s]) from the monitor's own model (delay, load, period mean) with the
    input ``volts(k)`` (default ``_turning_input``) and γ stepping at k0."""
    motor = MotorModel()
    m = robot_drive_model(motor, TS, input_delay_s=INPUT_DELAY_S)
    rng = np.random.default_rng(seed)
    x, u_prev = np.zeros(6), np.zeros(2)
    for k in range(n):
        u = volts(k)
        g = gamma_true if k >= k0 else np.zeros(2)
        load = wheel_load_torque(x[:2] / motor.gear_ratio)
        x = m.A @ x + m.B @ ((1 - g) * u) + m.B_prev @ ((1 - g) * u_prev) + m.G @ load
        u_prev = u
        yield k * TS, u, (m.C @ x + rng.normal(0.0, 0.05, 2)) / motor.gear_ratio


@pytest.mark.parametrize("faulty", [0, 1])
def test_drive_monitor_estimates_and_isolates_a_fault(faulty):
    """γ = 0.35 on one wheel while turning: detected within 0.5 s on that wheel only, γ̂ within 0.02
    after 1 s, steady error < 0.005; the healthy wheel never crosses the threshold."""
    mon = DriveFaultMonitor(MotorModel(), TS)
    gamma_true = np.zeros(2)
    gamma_true[faulty] = 0.35
    k0 = 100
    est, detections = [], {}
    for t, u, w in _drive_data(gamma_true, k0, 300, seed=faulty):
        g, new = mon.step(u, w, t)
        est.append(g)
        detections.update({i: t for i in new})
    est = np.array(est)
    assert list(detections) == [faulty] and 0.0 < detections[faulty] - k0 * TS <= 0.5
    assert np.max(np.abs(est[k0 + 20:, faulty] - 0.35)) < 0.02
    assert np.mean(np.abs(est[k0 + 40:, faulty] - 0.35)) < 0.005
    assert np.max(np.abs(est[:, 1 - faulty])) < DETECTION_THRESHOLD


def _left_volts_cycling(low: float):
    """Left motor: 3 periods at 4 V, then 3 at ``low`` V, repeated (one observable period in three
    at 4 V, none at ``low``: the gate needs this and the previous period ≥ 1.5 V); right at 5 V."""
    return lambda k: np.array([4.0 if k % 6 < 3 else low, 5.0])


@pytest.mark.parametrize(("low", "detected"), [(0.8, True), (-0.8, False)])
def test_drive_monitor_persistence_holds_below_the_gate_but_not_through_a_reversal(low, detected):
    """γ = 0.35 on the left motor, driven at 4 V for 3 periods out of 6 (2 of them observable). The
    low-volt periods carry no information on γ: the run holds across them and the motor is detected
    after 5 observable samples; when the low periods reverse the motor (−0.8 V), they break the run and
    the motor is never detected (a reversal is where the scrub and the caster reverse)."""
    mon = DriveFaultMonitor(MotorModel(), TS)
    k0, found = 60, {}
    for t, u, w in _drive_data(np.array([0.35, 0.0]), k0, 160, volts=_left_volts_cycling(low)):
        for i in mon.step(u, w, t)[1]:
            found[i] = t
    if detected:
        assert list(found) == [0] and found[0] - k0 * TS <= 6 * 3 * TS  # 5 observable = 3 cycles
    else:
        assert found == {}


def test_drive_monitor_returns_the_median_of_observable_samples_restarted_at_detection():
    """The diagnosis output: the median of the filter's γ̂ (``gamma_tskf``) over the last
    ``diagnosis_samples`` observable samples, held while there are none, restarted at a detection from
    the samples of the detecting run; ``diagnosis_samples=0`` returns the filter's γ̂ itself."""
    n_diag = 12
    mon = DriveFaultMonitor(MotorModel(), TS, diagnosis_samples=n_diag)
    raw_mon = DriveFaultMonitor(MotorModel(), TS, diagnosis_samples=0)
    k0, window, run, out = 60, [], [], []
    for t, u, w in _drive_data(np.array([0.35, 0.0]), k0, 200, volts=_left_volts_cycling(0.8)):
        g, new = mon.step(u, w, t)
        g_raw, _ = raw_mon.step(u, w, t)
        np.testing.assert_array_equal(g_raw, mon.gamma_tskf)
        raw, obs = mon.gamma_tskf[0], mon.observable[0]
        if obs:
            run = run + [raw] if raw > DETECTION_THRESHOLD else []
            window = (window + [raw])[-n_diag:]
        if 0 in new:
            assert len(run) == DETECTION_PERSISTENCE_STEPS
            window = run[-n_diag:]
        if window:
            assert g[0] == pytest.approx(float(np.median(window)), abs=1e-12)
        out.append(g[0])
    # settled; 0.014 off here because the data's load is the model's at the period's start speed, with
    # no caster, while the monitor evaluates it over the period (4 V ↔ 0.8 V steps: abrupt turns)
    assert abs(out[-1] - 0.35) < 0.03 and np.ptp(out[-40:]) < 0.01


def test_drive_monitor_gates_start_up_and_slip():
    """A wheel that turns at half the commanded speed from the first command (γ = 0.5 in effect) is not
    flagged during the start-up window, and not while the pose estimate says the body moves unlike the
    wheels (a collision); it is flagged once neither holds."""
    motor = MotorModel()
    model = robot_drive_model(motor, TS, input_delay_s=INPUT_DELAY_S)
    dc = float((model.C @ np.linalg.solve(np.eye(6) - model.A, model.B + model.B_prev))[0, 0]) / motor.gear_ratio
    mon = DriveFaultMonitor(motor, TS)
    u = np.array([6.0, 6.0])
    wheel = np.array([0.5, 1.0]) * dc * u  # straight enough that the load model is ~0
    v = float(WHEEL_RADIUS_M * wheel.mean())
    detected = {}
    for k in range(120):
        t = k * TS
        pose = (0.0, 0.0, 0.0) if t < 3.0 else (v, 0.0, 0.0)  # body standing still before 3 s: slip
        for i in mon.step(u, wheel, t, pose=pose)[1]:
            detected[i] = t
    assert mon.slip < SLIP_M_S
    assert list(detected) == [0] and 3.0 + SLIP_HOLD_S <= detected[0] <= 3.0 + SLIP_HOLD_S + 0.5
    fresh = DriveFaultMonitor(motor, TS)
    first = next(k * TS for k in range(60) if fresh.step(u, wheel, k * TS)[1])
    assert STARTUP_S <= first <= STARTUP_S + 0.5


def test_two_stage_filter_with_known_input_and_delayed_fault_matrix_equals_augmented_filter():
    """The optional ``known`` term and E_k (here the delayed-input fault matrix of DriveFaultMonitor)
    keep the TSKF equal to the ASKF on [x; γ] with F = [[A, E_k], [0, I]] and the same known input."""
    m = robot_drive_model(MotorModel(), TS, input_delay_s=INPUT_DELAY_S)
    Qx, Rm, Qg = 0.01 * np.eye(6), 0.01 * np.eye(2), 0.001 * np.eye(2)
    tskf = TwoStageKalmanFilter(m.A, m.B, m.C, Qx, Rm, Qg)
    askf = augmented_reference_filter(m.A, m.B, m.C, Qx, Rm, Qg)
    askf.B = np.vstack([np.eye(6), np.zeros((2, 6))])  # the ASKF's input: the whole known drive term
    rng = np.random.default_rng(3)
    u_prev, worst = np.zeros(2), 0.0
    for k in range(80):
        u = np.array([6.0 + np.sin(0.3 * k), 4.0 + np.cos(0.2 * k)])
        E = -(m.B @ np.diag(u) + m.B_prev @ np.diag(u_prev))
        known = m.B_prev @ u_prev + m.G @ np.array([0.1, -0.1])
        y = 40.0 * np.array([5.0, 3.0]) + rng.normal(0.0, 0.1, 2)
        _, g = tskf.step(u, y, known, E)
        askf.F = np.block([[m.A, E], [np.zeros((2, 6)), np.eye(2)]])
        askf.predict(u=m.B @ u + known)
        askf.update(y)
        worst = max(worst, np.max(np.abs(askf.x[6:] - g)))
        u_prev = u
    assert worst < 1e-9
