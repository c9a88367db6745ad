"""Dynamic feedback linearisation of the unicycle (thesis §3.1.2, eqs. 3.5–3.14).

With the compensator state ξ (the linear velocity) the unicycle of eq. 2.4 becomes two double
integrators, ẍ = u1, ÿ = u2 (eq. 3.13), in the coordinates z = (x, y, ẋ, ẏ) = (x, y, ξ cos φ, ξ sin φ)
(eq. 3.12). The linear MPC of eqs. 3.21–3.27 works on the discretised double integrator.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from scipy.linalg import expm

A_CONTINUOUS = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), np.zeros((2, 2))]])
"""A_d of eq. 3.14 (state z = (x, y, ẋ, ẏ))."""
B_CONTINUOUS = np.vstack([np.zeros((2, 2)), np.eye(2)])
"""B_d of eq. 3.14 (input u = (ẍ, ÿ) [m/s²])."""


def linearised_state(x: float, y: float, xi: float, phi: float) -> np.ndarray:
    """z = (x, y, ξ cos φ, ξ sin φ) of eq. 3.12, in m and m/s."""
    return np.array([x, y, xi * math.cos(phi), xi * math.sin(phi)])


def discrete_double_integrator(Ts: float, method: Literal["zoh", "euler"] = "zoh") -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of z(k+1) = A z(k) + B u(k) (eq. 3.21) for the double integrator of eq. 3.14.

    - ``"zoh"`` (default): exact for an input held over each period Ts [s]:
      A = I + A_d Ts, B = [Ts²/2·I; Ts·I] (from the matrix exponential of [[A_d, B_d], [0, 0]]·Ts).
    - ``"euler"``: the thesis's forward-Euler A = I + A_d Ts, B = B_d Ts. Its B has no Ts²/2 term,
      so each predicted position misses u·Ts²/2 (1.25 mm per step at 1 m/s², Ts = 0.05 s).
    A is the same for both (A_d is nilpotent).
    """
    if method == "euler":
        return np.eye(4) + A_CONTINUOUS * Ts, B_CONTINUOUS * Ts
    if method != "zoh":
        raise ValueError(f"method must be 'zoh' or 'euler', not {method!r}")
    augmented = np.zeros((6, 6))
    augmented[:4, :4], augmented[:4, 4:] = A_CONTINUOUS, B_CONTINUOUS
    phi = expm(augmented * Ts)
    return phi[:4, :4], phi[:4, 4:]


class DynamicCompensator:
    """The dynamic compensator of eq. 3.11 with state ξ [m/s].

        ξ̇ = u1 cos φ + u2 sin φ,   v = ξ,   ω = (u2 cos φ − u1 sin φ)/ξ

    Discrete use. ``step`` holds u and φ over one control period dt and integrates ξ exactly
    (ξ is linear in t). It returns the velocity to hold over the period, v = mean of ξ over it
    = ξ(t) + a·dt/2 with a = u1 cos φ + u2 sin φ, so the displacement along the heading equals the
    zero-order-hold double integrator's (eq. 3.21 with ``discrete_double_integrator(dt, "zoh")``),
    and ω = u_⊥/v with u_⊥ = u2 cos φ − u1 sin φ, so the normal acceleration v·ω equals u_⊥.

    Singularity guard (Theorem 3.2, Remark 3.2). Eq. 3.11 divides by ξ, which vanishes when the
    robot stops or reverses. The denominator is sign(v)·max(|v|, ξ_min) (sign(0) = +1), so
    |ω| ≤ |u_⊥|/ξ_min: below ξ_min the commanded turn rate is that of a robot moving at ξ_min, and
    the caller's ω saturation bounds it further. Theorem 3.2's condition (3.15) keeps |ξ| away from
    0 when the reference speed is bounded away from 0; ``reset`` re-initialises ξ (start of a run,
    Remark 3.3: ξ(0) = v_r(0); anti-windup after the caller clips v).
    """

    def __init__(self, xi0: float, xi_min_m_s: float = 0.05) -> None:
        if xi_min_m_s <= 0.0:
            raise ValueError("xi_min_m_s must be positive")
        self.xi_min_m_s = xi_min_m_s
        self.xi = float(xi0)

    def reset(self, xi: float) -> None:
        """Set the compensator state ξ [m/s]."""
        self.xi = float(xi)

    def step(self, u: Sequence[float], phi: float, dt: float) -> tuple[float, float]:
        """(v [m/s], ω [rad/s]) to hold over [t, t+dt] for the input u = (ẍ, ÿ) [m/s²] at heading φ [rad].

        Advances ξ to ξ(t + dt) = ξ(t) + dt·(u1 cos φ + u2 sin φ).
        """
        c, s = math.cos(phi), math.sin(phi)
        accel = u[0] * c + u[1] * s
        v = self.xi + 0.5 * accel * dt
        self.xi += accel * dt
        denominator = math.copysign(max(abs(v), self.xi_min_m_s), v)
        return float(v), float((u[1] * c - u[0] * s) / denominator)
