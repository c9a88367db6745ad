"""Numerical conventions shared by the ground station and the twin: angle wrapping and the time tolerance."""

from __future__ import annotations

import math

import numpy as np

TIME_TOL_S = 1e-9
"""Slack [s] on comparisons of times computed two ways (a tick count times the physics step against a sum of
periods and delays): far below the 1 ms physics step, far above the round-off of either."""


def wrap_angle(a: float) -> float:
    """``a`` [rad] wrapped to (−π, π]; an angle already in that interval is returned unchanged (exactly)."""
    if -math.pi < a <= math.pi:
        return a
    w = math.remainder(a, 2.0 * math.pi)  # exact, in [−π, π]
    return math.pi if w <= -math.pi else w


def wrap_angles(a: np.ndarray | float) -> np.ndarray:
    """Element-wise :func:`wrap_angle` of an array [rad] (a new array)."""
    a = np.asarray(a, dtype=float)
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return np.where((a > -np.pi) & (a <= np.pi), a, wrapped)
