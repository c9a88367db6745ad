"""Shared helpers for the controller tests: the ideal kinematic unicycle and a closed-loop run."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from controllers.drive.low_level import InverseMotorMap, body_velocity
from controllers.qgv import DriverModel, MotorModel
from controllers.tracking.tracker import TrackerOutput, TrackerParams, TrajectoryTracker
from controllers.tracking.trajectory import Trajectory

MOCAP_PERIOD_S = 0.01


def arc_step(pose: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    """Exact unicycle motion (eq. 2.4) over dt for constant (v, ω); pose = (x, y, φ)."""
    x, y, phi = pose
    if abs(w) < 1e-12:
        return np.array([x + v * dt * math.cos(phi), y + v * dt * math.sin(phi), phi])
    phi1 = phi + w * dt
    return np.array([x + v / w * (math.sin(phi1) - math.sin(phi)), y - v / w * (math.cos(phi1) - math.cos(phi)), phi1])


def simulate(
    trajectory: Trajectory,
    params: TrackerParams,
    start_pose: tuple[float, float, float],
    duration_s: float,
    noise_std_m: float = 0.0,
    latency_s: float = 0.0,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, list[TrackerOutput]]:
    """Run the tracker on the ideal unicycle with 100 Hz mocap; return times, position errors, outputs.

    Samples (capture time, x, y, yaw) carry Gaussian position noise and reach the tracker latency_s
    after capture. The plant turns duty into wheel speeds with the ideal steady-state motor, the
    exact inverse of the tracker's map outside the driver's neutral band.
    """
    motor, driver = MotorModel(), DriverModel()
    tracker = TrajectoryTracker(trajectory, params, InverseMotorMap(motor, driver))
    rng = np.random.default_rng(seed)
    pose = np.array(start_pose, dtype=float)
    tracker.start(0.0, *pose)
    substeps = round(params.Ts_s / MOCAP_PERIOD_S)
    pending: list[tuple[float, np.ndarray]] = []  # (delivery time, sample) in flight
    times, errors, outputs = [], [], []
    for k in range(round(duration_s / params.Ts_s)):
        t = k * params.Ts_s
        while pending and pending[0][0] <= t + 1e-12:
            _, (tc, x, y, yaw) = pending.pop(0)
            tracker.on_measurement(tc, x, y, yaw, True)
        out = tracker.step(t)
        outputs.append(out)
        times.append(t)
        errors.append(pose[:2] - trajectory.eval(t)[0])
        v, w = body_velocity(*motor.steady_state_speed(driver.voltage(out.duty)))
        for j in range(substeps):
            pose = arc_step(pose, v, w, MOCAP_PERIOD_S)
            tc = t + (j + 1) * MOCAP_PERIOD_S
            noisy = pose[:2] + rng.normal(0.0, noise_std_m, 2)
            pending.append((tc + latency_s, np.array([tc, noisy[0], noisy[1], pose[2]])))
    return np.array(times), np.array(errors), outputs


@pytest.fixture
def unicycle() -> Callable[[np.ndarray, float, float, float], np.ndarray]:
    """``arc_step``: the exact unicycle."""
    return arc_step


@pytest.fixture
def closed_loop() -> Callable[..., tuple[np.ndarray, np.ndarray, list[TrackerOutput]]]:
    """``simulate``: the tracker around the ideal unicycle."""
    return simulate
