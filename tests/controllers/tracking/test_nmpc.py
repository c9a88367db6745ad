"""Nonlinear MPC (CasADi + IPOPT) around the ideal kinematic unicycle: the bench peer of FL + LMPC."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.drive.low_level import InverseMotorMap, body_velocity
from controllers.qgv import DriverModel, MotorModel
from controllers.tracking.nmpc import NMPCParams, NonlinearMPCTracker, _unicycle_arc
from controllers.tracking.trajectory import Lissajous

casadi = pytest.importorskip("casadi", reason="the NMPC needs CasADi: pip install casadi (the 'bench' extra)")

INFINITY = Lissajous(center_m=(1.1, 0.9), amplitude_m=(0.7, 0.7), period_s=30.0)  # eqs. 3.44–3.45
PHI0 = math.atan2(0.7 * 4 * math.pi / 30, 0.7 * 2 * math.pi / 30)  # φ_r(0)
MOCAP_PERIOD_S = 0.01


def _closed_loop(unicycle, start: tuple[float, float, float], duration_s: float):
    """The NMPC (default parameters) around the exact unicycle, 100 Hz perfect mocap: times, errors, outputs."""
    params = NMPCParams()
    motor, driver = MotorModel(), DriverModel()
    tracker = NonlinearMPCTracker(INFINITY, params, InverseMotorMap(motor, driver))
    pose = np.array(start, dtype=float)
    tracker.start(0.0, *pose)
    times, errors, outputs = [], [], []
    for k in range(round(duration_s / params.Ts_s)):
        t = k * params.Ts_s
        out = tracker.step(t)
        times.append(t)
        errors.append(pose[:2] - INFINITY.eval(t)[0])
        outputs.append(out)
        v, w = body_velocity(*motor.steady_state_speed(driver.voltage(out.duty)))
        for j in range(round(params.Ts_s / MOCAP_PERIOD_S)):
            pose = unicycle(pose, v, w, MOCAP_PERIOD_S)
            tracker.on_measurement(t + (j + 1) * MOCAP_PERIOD_S, pose[0], pose[1], pose[2], True)
    return np.array(times), np.array(errors), outputs


def test_tracks_the_infinity_path(unicycle) -> None:
    """§3.6.1 path from (1, 0.7): RMSE over t ≥ 5 s within 1 cm, every solve accepted, inputs off
    their bounds once caught up."""
    times, errors, outputs = _closed_loop(unicycle, (1.0, 0.7, PHI0), 30.0)
    late = times >= 5.0
    assert float(np.sqrt(np.mean(np.sum(errors[late] ** 2, axis=1)))) <= 0.01
    assert not any(o.fallback for o in outputs)
    assert not any(o.saturated for o, t in zip(outputs, times) if t >= 5.0)  # only the initial catch-up


def test_large_initial_error_respects_the_input_bounds_and_converges(unicycle) -> None:
    """Starting 1 m off the path and facing away: |v| ≤ 0.5 m/s, |ω| ≤ 2 rad/s, and caught up by 15 s."""
    times, errors, outputs = _closed_loop(unicycle, (0.1, 0.9, PHI0 + math.pi), 15.0)
    v = np.array([o.v_cmd for o in outputs])
    w = np.array([o.w_cmd for o in outputs])
    assert np.max(np.abs(v)) == pytest.approx(0.5) and np.max(np.abs(w)) <= 2.0 + 1e-9
    assert any(o.saturated for o in outputs) and not any(o.fallback for o in outputs)
    assert np.max(np.linalg.norm(errors[times >= 12.0], axis=1)) < 0.01


def test_velocity_correction_is_added_to_the_mpc_command() -> None:
    """Fig. 3.5: (v_c, ω_c) add to the optimiser's (v, ω) before the wheel-speed map (eqs. 2.5–2.6)."""
    mm = InverseMotorMap(MotorModel(), DriverModel())
    plain, corrected = (NonlinearMPCTracker(INFINITY, NMPCParams(), mm) for _ in range(2))
    for tracker in (plain, corrected):
        tracker.start(0.0, 1.1, 0.9, PHI0)
    corrected.set_velocity_correction(-0.1, 0.3)
    a, b = plain.step(0.0), corrected.step(0.0)
    assert b.v_cmd - a.v_cmd == pytest.approx(-0.1) and b.w_cmd - a.w_cmd == pytest.approx(0.3)
    v, w = body_velocity(*(b.wheel_speed_cmd))
    assert (v, w) == pytest.approx((b.v_cmd, b.w_cmd))


def test_prediction_model_is_the_exact_unicycle_arc(unicycle) -> None:
    """The NLP's shooting step equals the exact arc of eq. 2.4 (the test plant) to rounding."""
    for v, w in [(0.3, 0.0), (0.5, 2.0), (-0.2, -1.3)]:
        pose = np.array([0.4, -0.2, 2.5])
        step = np.array(_unicycle_arc(casadi, casadi.DM(pose), casadi.DM([v, w]), 0.05)).ravel()
        np.testing.assert_allclose(step, unicycle(pose, v, w, 0.05), atol=1e-15)
