"""The robot-level monitor: estimation and isolation through the drive model, persistence across
unobservable periods, the diagnosis output, start-up and slip gates, and the selectable ASKF."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.fault.fdd.drive_model import robot_drive_model, wheel_load_torque
from controllers.fault.fdd.kalman import DETECTION_PERSISTENCE_STEPS, DETECTION_THRESHOLD
from controllers.fault.fdd.monitor import DriveFaultMonitor, MonitorParams
from controllers.qgv import WHEEL_RADIUS_M, MotorModel

TS = 0.05  # filter period of §4.3 [s]
PARAMS = MonitorParams()
INPUT_DELAY_S, STARTUP_S, SLIP_M_S, SLIP_HOLD_S = (
    PARAMS.input_delay_s,
    PARAMS.startup_s,
    PARAMS.slip_m_s,
    PARAMS.slip_hold_s,
)


def _turning_input(k: int) -> np.ndarray:
    """A slowly varying turning input [V] (u_L ≠ u_R, so the load model is exercised) at period k."""
    return np.array([5.0 + 1.5 * np.sin(0.4 * k * TS), 7.0 + 1.5 * np.cos(0.3 * k * TS)])


def _drive_data(gamma_true: np.ndarray, k0: int, n: int, seed: int = 0, volts=_turning_input, gamma_at=None):
    """(t, u [V], wheel speed [rad/s]) from the monitor's own model (delay, load, period mean) with the
    input ``volts(k)`` (default ``_turning_input``) and γ stepping at k0, or ``gamma_at(k)`` if given."""
    motor = MotorModel()
    m = robot_drive_model(motor, TS, input_delay_s=INPUT_DELAY_S)
    rng = np.random.default_rng(seed)
    x, u_prev = np.zeros(6), np.zeros(2)
    for k in range(n):
        u = volts(k)
        g = gamma_at(k) if gamma_at is not None else gamma_true if k >= k0 else np.zeros(2)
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
    assert np.max(np.abs(est[k0 + 20 :, faulty] - 0.35)) < 0.02
    assert np.mean(np.abs(est[k0 + 40 :, faulty] - 0.35)) < 0.005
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
    """The diagnosis output: the median of the filter's γ̂ (``gamma_filter``) over the last
    ``diagnosis_samples`` observable samples, held while there are none, restarted at a detection from
    the samples of the detecting run; ``diagnosis_samples=0`` returns the filter's γ̂ itself."""
    n_diag = 12
    mon = DriveFaultMonitor(MotorModel(), TS, MonitorParams(diagnosis_samples=n_diag))
    raw_mon = DriveFaultMonitor(MotorModel(), TS, MonitorParams(diagnosis_samples=0))
    k0, window, run, out = 60, [], [], []
    for t, u, w in _drive_data(np.array([0.35, 0.0]), k0, 200, volts=_left_volts_cycling(0.8)):
        g, new = mon.step(u, w, t)
        g_raw, _ = raw_mon.step(u, w, t)
        np.testing.assert_array_equal(g_raw, mon.gamma_filter)
        raw, obs = mon.gamma_filter[0], mon.observable[0]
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


@pytest.mark.parametrize("faulty", [0, 1])
def test_monitor_with_the_augmented_filter_diagnoses_as_the_two_stage_one(faulty):
    """``filter="askf"`` (filterpy's augmented-state filter) on the same data: the same detections at the
    same times and the same diagnosis to 1e-9 (the two filters are equal to round-off)."""
    gamma_true = np.zeros(2)
    gamma_true[faulty] = 0.6
    tskf, askf = DriveFaultMonitor(MotorModel(), TS), DriveFaultMonitor(MotorModel(), TS, MonitorParams(filter="askf"))
    found: dict[str, list[tuple[int, float]]] = {"tskf": [], "askf": []}
    worst = 0.0
    for t, u, w in _drive_data(gamma_true, 80, 200, seed=4 + faulty):
        g_t, new_t = tskf.step(u, w, t)
        g_a, new_a = askf.step(u, w, t)
        found["tskf"] += [(i, t) for i in new_t]
        found["askf"] += [(i, t) for i in new_a]
        worst = max(worst, float(np.max(np.abs(g_t - g_a))))
    assert found["tskf"] == found["askf"] and [i for i, _ in found["tskf"]] == [faulty]
    assert worst < 1e-9 and abs(float(g_a[faulty]) - 0.6) < 0.02


def test_a_hold_gates_detection_and_names_the_gate():
    """A real fault (γ = 0.6 on the left motor from 2 s) held by the contact watch from 1.9 s to 4 s: no
    detection while held (``gate == "contact"`` every held period, the persistence runs broken), detected
    within the persistence after the hold ends."""
    mon = DriveFaultMonitor(MotorModel(), TS)
    detected, gates = [], {}
    for t, u, speed in _drive_data(np.array([0.6, 0.0]), 40, 120):
        if 1.9 <= t < 4.0:
            mon.hold(4.0)
        new = mon.step(u, speed, t)[1]
        gates[round(t, 2)] = mon.gate
        detected += [(t, i) for i in new]
    assert all(gates[round(k * TS, 2)] == "contact" for k in range(38, 80))
    assert gates[1.8] == "" and gates[4.0] == ""
    (t, wheel), *_ = detected
    assert wheel == 0 and 4.0 + (DETECTION_PERSISTENCE_STEPS - 1) * TS - 1e-9 <= t <= 4.0 + 0.5


def _weak_drive_data(weak: float, k_fault: int, gamma: float, n: int, seed: int = 3):
    """``_drive_data`` for a robot whose left drive gives ``1 − weak`` of the nominal torque from the start
    (a winding, battery or gearbox off the model) and loses ``gamma`` more of it at ``k_fault``."""

    def gamma_at(k: int) -> np.ndarray:
        return np.array([1.0 - (1.0 - weak) * ((1.0 - gamma) if k >= k_fault else 1.0), 0.0])

    return _drive_data(np.zeros(2), 0, n, seed=seed, gamma_at=gamma_at)


def test_self_calibration_takes_a_weak_healthy_drive_as_the_robots_own_and_still_finds_a_fault() -> None:
    """A left drive 15 % weaker than the model: the absolute diagnosis calls it a fault (γ̂ ≈ 0.15 > 0.1);
    with 40 samples of self-calibration it is the robot's baseline (no alarm), and a real γ = 0.5 later is
    detected and diagnosed as 0.5 of what the robot had."""
    plain = DriveFaultMonitor(MotorModel(), TS)
    calibrated = DriveFaultMonitor(MotorModel(), TS, MonitorParams(baseline_samples=40))
    alarms: dict[str, list[tuple[float, int]]] = {"plain": [], "calibrated": []}
    diagnosis = []
    for t, u, w in _weak_drive_data(0.15, k_fault=200, gamma=0.5, n=400):
        alarms["plain"] += [(t, i) for i in plain.step(u, w, t)[1]]
        g, new = calibrated.step(u, w, t)
        alarms["calibrated"] += [(t, i) for i in new]
        diagnosis.append(g)
    assert alarms["plain"] and alarms["plain"][0][0] < 200 * TS  # the weak drive alone raised an alarm
    assert calibrated.gamma_baseline is not None and calibrated.gamma_baseline[0] == pytest.approx(0.15, abs=0.02)
    assert [i for _, i in alarms["calibrated"]] == [0] and 0 < alarms["calibrated"][0][0] - 200 * TS <= 0.6
    assert np.mean(np.array(diagnosis)[260:, 0]) == pytest.approx(0.5, abs=0.02)


def test_the_thesis_literal_monitor_diagnoses_a_bare_motor() -> None:
    """Eq. 4.6 + TSKF, ungated (``fdd_model: thesis``): on data from its own bare-motor model it finds
    γ = 0.35 within 0.5 s and sizes it within 0.02, with no alarm before (on the robot, whose mass and
    loads eq. 4.6 leaves out, it does not hold: ``tests/twin/run/test_fdd_loop.py``)."""
    from scipy.signal import cont2discrete

    from controllers.fault.fdd.kalman import motor_model
    from controllers.fault.fdd.thesis_monitor import ThesisFaultMonitor

    motor = MotorModel()
    A_c, B_c, C = motor_model(motor)
    A, B, *_ = cont2discrete((A_c, B_c, C, np.zeros((2, 2))), TS, method="zoh")  # scipy, independent of ours
    thesis, x = ThesisFaultMonitor(motor, TS), np.zeros(4)
    rng = np.random.default_rng(1)
    detected, est = {}, []
    for k in range(200):
        u = _turning_input(k)
        g = np.array([0.35, 0.0]) if k >= 100 else np.zeros(2)
        x = A @ x + B @ ((1 - g) * u)
        w = (C @ x + rng.normal(0.0, 0.05, 2)) / motor.gear_ratio
        gamma, new = thesis.step(u, w, (k + 1) * TS)
        detected.update({i: (k + 1) * TS for i in new})
        est.append(gamma[0])
    assert list(detected) == [0] and 0 < detected[0] - 100 * TS <= 0.5 + TS
    assert abs(np.mean(est[140:]) - 0.35) < 0.02
