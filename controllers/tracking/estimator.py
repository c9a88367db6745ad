"""Pose and velocity estimation from motion-capture samples (thesis Remark 3.1).

The linearised state z = (x, y, ẋ, ẏ) of eq. 3.12 needs the velocity of the reference point, which
the thesis obtains by numerically differentiating the measured position (Remark 3.1). A raw finite
difference of 1 mm noise at 100 Hz has 0.14 m/s of noise, half the reference speed, so the
derivative is filtered: a constant-velocity Kalman filter per axis.

Model (each axis, state s = (p, ṗ)): s(t+Δ) = F(Δ) s(t) + G(Δ) a + w, F = [[1, Δ], [0, 1]],
G = [Δ²/2, Δ], cov(w) = q·[[Δ³/3, Δ²/2], [Δ²/2, Δ]] (q: acceleration noise density [m²/s³]);
measurement p + ν, std(ν) = σ. a is the known input: the acceleration the controller commanded
(``set_acceleration``; zero if never given, the plain white-acceleration model). Both axes share F,
the noise and the sample times, so they share one 2×2 covariance.

Time. Each sample is filtered at its capture time; ``estimate(t)`` predicts the state forward to t
without changing the filter, so a fixed measurement latency (capture → controller) is compensated.
Invalid (dropped) samples are skipped: the estimate is then a pure prediction, and ``age_s`` grows.
Samples older than the last filtered one are ignored. Yaw is taken from the latest valid sample,
unwrapped to a continuous angle (no filtering, no prediction).

Tuning (defaults σ = 1 mm, the lab's dynamic mocap accuracy, and q = 1e-3 m²/s³; 100 Hz samples).
Steady state (discrete Riccati): position std 0.47 mm, velocity std 8.7 mm/s (the filter's own
covariance; on a track without random accelerations the actual errors are 0.42 mm, 4.5 mm/s). The equivalent
continuous filter has natural frequency ω_n = (q/(σ²T))^(1/4) = 17.8 rad/s (2.8 Hz, damping 1/√2).
An acceleration δa that the input does not explain (the model error) is followed with a velocity
lag of 0.075 s·δa and a position lag of 2.8 mm per m/s². Larger q: less lag, more noise.
Without the known input, δa is the whole acceleration: on the ∞ path of §3.6.1 the lag costs
8.1 mm RMS tracking error even with perfect samples. With it (the tracker supplies the acceleration
its (v, ω) impose), perfect samples give 0.59 mm, against 0.52 mm with the noise-free compensator
velocity, and lab samples (σ = 1 mm, 10 ms latency) 1.1 mm: the estimator does not degrade
tracking under the ``ideal`` sensor profile (tests/controllers/tracking/test_tracker.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controllers.numerics import wrap_angle


@dataclass(frozen=True)
class EstimatorParams:
    """Noise model of the pose estimator."""

    position_noise_std_m: float = 1e-3
    """σ: std of a mocap position sample [m]. Source: docs/decisions.md, "motion capture" (1–2 mm dynamic accuracy)."""
    accel_noise_density_m2_s3: float = 1e-3
    """q: spectral density of the white acceleration driving the model [m²/s³]. Assumption: trades
    velocity noise against lag (module docstring)."""
    initial_velocity_std_m_s: float = 0.5
    """Prior std of the velocity at ``reset`` [m/s]. Assumption: the robot's speed range."""


class EstimatedState(NamedTuple):
    """Estimate of the robot's reference point at a requested time."""

    x: float
    """[m]"""
    y: float
    """[m]"""
    vx: float
    """[m/s]"""
    vy: float
    """[m/s]"""
    yaw: float
    """Latest valid yaw, unwrapped [rad]."""
    age_s: float
    """Time since the capture of the latest valid sample [s]."""


class PoseEstimator:
    """Constant-velocity Kalman filter on mocap positions, with an optional known acceleration input.

    ``reset`` (or the first valid sample, with zero velocity) initialises the filter.
    ``set_acceleration`` declares the acceleration commanded from a given time on (zero before any).
    The 2-state filter is written out in scalars: it runs on every 100 Hz sample, and numpy's per-call
    overhead on 2×2 arrays would cost ten times the arithmetic.
    """

    def __init__(self, params: EstimatorParams | None = None) -> None:
        self.params = params or EstimatorParams()
        self._t: float | None = None  # time of the filtered state [s]
        self._s = (0.0, 0.0, 0.0, 0.0)  # x, y [m], vx, vy [m/s]
        self._P = (0.0, 0.0, 0.0)  # shared per-axis covariance: p_pp, p_pv, p_vv
        self._yaw = 0.0
        self._inputs: list[tuple[float, float, float]] = []  # (start time [s], ax, ay [m/s²])

    def reset(self, t: float, x: float, y: float, yaw: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Seed the state at time t [s]: position [m], yaw [rad], velocity [m/s]; forget the inputs."""
        self._t = float(t)
        self._s = (float(x), float(y), float(vx), float(vy))
        self._P = (self.params.position_noise_std_m**2, 0.0, self.params.initial_velocity_std_m_s**2)
        self._yaw = float(yaw)
        self._inputs = []

    def set_acceleration(self, t: float, accel: Sequence[float] | np.ndarray) -> None:
        """Known input: the acceleration (ẍ, ÿ) [m/s²] is ``accel`` from time t [s] on."""
        kept = [seg for seg in self._inputs if seg[0] < t]
        self._inputs = kept + [(float(t), float(accel[0]), float(accel[1]))]

    def _propagate(self, s: tuple[float, float, float, float], t0: float, t1: float) -> tuple[float, ...]:
        """State s at t0 [s] moved to t1 [s] under the piecewise-constant known acceleration."""
        x, y, vx, vy = s
        ax = ay = 0.0
        lo = t0
        for start, bx, by in self._inputs:
            if start <= t0:
                ax, ay = bx, by
                continue
            if start >= t1:
                break
            d = start - lo
            x, y, vx, vy = x + vx * d + 0.5 * ax * d * d, y + vy * d + 0.5 * ay * d * d, vx + ax * d, vy + ay * d
            lo, ax, ay = start, bx, by
        d = t1 - lo
        return x + vx * d + 0.5 * ax * d * d, y + vy * d + 0.5 * ay * d * d, vx + ax * d, vy + ay * d

    def update(self, t_capture: float, x: float, y: float, yaw: float, valid: bool) -> None:
        """Filter one mocap sample captured at t_capture [s] (position [m], yaw [rad])."""
        if not valid:
            return
        if self._t is None:
            self.reset(t_capture, x, y, yaw)
            return
        dt = t_capture - self._t
        if dt < 0.0:
            return
        q = self.params.accel_noise_density_m2_s3
        px, py, pvx, pvy = self._propagate(self._s, self._t, t_capture)
        p00, p01, p11 = self._P
        # P ← F P Fᵀ + q [[Δ³/3, Δ²/2], [Δ²/2, Δ]]
        p00 = p00 + 2.0 * dt * p01 + dt * dt * p11 + q * dt**3 / 3.0
        p01 = p01 + dt * p11 + q * dt * dt / 2.0
        p11 = p11 + q * dt
        innovation_var = p00 + self.params.position_noise_std_m**2
        k0, k1 = p00 / innovation_var, p01 / innovation_var
        ex, ey = x - px, y - py
        self._s = (px + k0 * ex, py + k0 * ey, pvx + k1 * ex, pvy + k1 * ey)
        self._P = (p00 - k0 * p00, p01 - k0 * p01, p11 - k1 * p01)
        self._t = float(t_capture)
        active = [k for k, seg in enumerate(self._inputs) if seg[0] <= self._t]
        self._inputs = self._inputs[active[-1] :] if active else self._inputs  # drop inputs now in the past
        self._yaw += wrap_angle(float(yaw - self._yaw))

    def estimate(self, t: float) -> EstimatedState:
        """The state predicted to time t [s] (the filter itself is unchanged)."""
        if self._t is None:
            raise RuntimeError("PoseEstimator has no sample yet: call reset() or update() first")
        x, y, vx, vy = self._propagate(self._s, self._t, t)
        return EstimatedState(x, y, vx, vy, self._yaw, t - self._t)

    @property
    def position_velocity_std(self) -> tuple[float, float]:
        """Current posterior std of one axis's position [m] and velocity [m/s]."""
        return math.sqrt(self._P[0]), math.sqrt(self._P[2])
