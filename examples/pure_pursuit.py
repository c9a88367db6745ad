"""A controller the thesis does not have, as a plug-in: pure pursuit (Coulter, "Implementation of the Pure
Pursuit Path Tracking Algorithm", CMU-RI-TR-92-01, 1992) along a closed polygon.

Each control period the robot steers towards the point of the path ``lookahead_m`` ahead of its
projection on the path: with α the bearing of that point from the robot's heading and L its distance,
the arc through it has curvature κ = 2 sin α / L, so ω = v·κ at the cruise speed v. (v, ω) become wheel
speeds (thesis eqs. 2.5–2.6) and PWM duty through the project's steady-state inverse motor map
(``controllers.drive.low_level.InverseMotorMap``). The controller only uses what a lab ground station receives:
the OptiTrack samples (``on_measurement``); before the first valid one it commands zero duty.

Scenario entry (``examples/pure_pursuit.yaml``)::

    controller:
      type: python
      factory: "pure_pursuit:make"
      params: {corners_m: [[-1, 1], [1, 1], [1, -1], [-1, -1]], speed_m_s: 0.2, lookahead_m: 0.3}
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from controllers.drive.low_level import InverseMotorMap, wheel_speeds
from controllers.qgv import DriverModel, MotorModel
from controllers.station.contract import ControlFields, ControlStep, PoseSample


class PurePursuit:
    """Pure pursuit of a closed polygon ``corners_m`` [m] at ``speed_m_s`` with look-ahead ``lookahead_m``;
    the yaw rate is limited to ``w_max_rad_s``."""

    def __init__(self, corners_m: Any, speed_m_s: float, lookahead_m: float, w_max_rad_s: float = 2.0) -> None:
        self.corners = np.asarray(corners_m, dtype=float)
        if self.corners.ndim != 2 or self.corners.shape[1] != 2 or len(self.corners) < 2:
            raise ValueError(f"corners_m: expected a list of at least two [x, y] points, got {corners_m!r}")
        if speed_m_s <= 0 or lookahead_m <= 0 or w_max_rad_s <= 0:
            raise ValueError("speed_m_s, lookahead_m and w_max_rad_s must be positive")
        self.speed, self.lookahead, self.w_max = float(speed_m_s), float(lookahead_m), float(w_max_rad_s)
        self.a = self.corners
        self.b = np.roll(self.corners, -1, axis=0)
        self.lengths = np.linalg.norm(self.b - self.a, axis=1)
        self.perimeter = float(self.lengths.sum())
        self.starts = np.concatenate([[0.0], np.cumsum(self.lengths)[:-1]])
        self.motor_map = InverseMotorMap(MotorModel(), DriverModel())
        self.pose: tuple[float, float, float] | None = None

    def on_measurement(self, s: PoseSample) -> None:
        if s.valid:
            self.pose = (s.x, s.y, s.yaw)

    def project(self, x: float, y: float) -> tuple[float, float]:
        """Arc length [m] of the path's point closest to (x, y), and the distance to it [m]."""
        d = self.b - self.a
        u = np.clip(((x - self.a[:, 0]) * d[:, 0] + (y - self.a[:, 1]) * d[:, 1]) / self.lengths**2, 0.0, 1.0)
        px, py = self.a[:, 0] + u * d[:, 0], self.a[:, 1] + u * d[:, 1]
        dist = np.hypot(px - x, py - y)
        k = int(np.argmin(dist))
        return float(self.starts[k] + u[k] * self.lengths[k]), float(dist[k])

    def point_at(self, s: float) -> tuple[float, float]:
        """The path's point at arc length s [m] (wrapped around the closed path)."""
        s %= self.perimeter
        k = int(np.searchsorted(self.starts, s, side="right") - 1)
        u = (s - self.starts[k]) / self.lengths[k]
        p = self.a[k] + u * (self.b[k] - self.a[k])
        return float(p[0]), float(p[1])

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        if self.pose is None:
            return ControlStep(np.zeros(2), ControlFields(mpc_status="waiting_for_mocap"))
        x, y, yaw = self.pose
        s, _ = self.project(x, y)
        gx, gy = self.point_at(s + self.lookahead)
        alpha = math.atan2(gy - y, gx - x) - yaw
        distance = max(math.hypot(gx - x, gy - y), 1e-6)
        w = min(max(self.speed * 2.0 * math.sin(alpha) / distance, -self.w_max), self.w_max)
        duty = self.motor_map.duty(wheel_speeds(self.speed, w))
        return ControlStep(duty, ControlFields(v_cmd=self.speed, w_cmd=w, x_ref=gx, y_ref=gy, mpc_status="pursuit"))


def make(params: dict[str, Any]) -> PurePursuit:
    """The plug-in factory: ``params`` are the scenario's ``controller.params``."""
    return PurePursuit(**params)
