"""Feedforward commands from a reference trajectory (thesis §3.2.1, eqs. 3.18–3.20)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from controllers.numerics import wrap_angle

_MIN_SPEED_SQ = 1e-18
"""Below this squared reference speed [m²/s²] ω_r is set to 0: eq. 3.19 is 0/0 at rest (Remark 3.2)."""


def feedforward(
    dp: Sequence[float] | np.ndarray, ddp: Sequence[float] | np.ndarray, reverse: bool = False
) -> tuple[float, float, float]:
    """Reference velocities and heading (v_r [m/s], ω_r [rad/s], φ_r [rad]) of a trajectory.

    dp, ddp: reference velocity (ẋ_r, ẏ_r) [m/s] and acceleration (ẍ_r, ÿ_r) [m/s²].

    - v_r = ±√(ẋ_r² + ẏ_r²)                       (eq. 3.18; − when driving in reverse)
    - ω_r = (ÿ_r ẋ_r − ẍ_r ẏ_r)/(ẋ_r² + ẏ_r²)      (eq. 3.19; the same in both directions)
    - φ_r = atan2(ẏ_r, ẋ_r) + K_d π, K_d ∈ {0, 1}  (eq. 3.20; wrapped to (−π, π])

    At zero reference speed the heading is undefined: ω_r = 0 and φ_r = atan2(0, 0) + K_d π.
    """
    dx, dy = float(dp[0]), float(dp[1])
    speed_sq = dx * dx + dy * dy
    v_r = math.sqrt(speed_sq)
    w_r = (float(ddp[1]) * dx - float(ddp[0]) * dy) / speed_sq if speed_sq > _MIN_SPEED_SQ else 0.0
    phi_r = math.atan2(dy, dx) + (math.pi if reverse else 0.0)
    return (-v_r if reverse else v_r), w_r, wrap_angle(phi_r)
