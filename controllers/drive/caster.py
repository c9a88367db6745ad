"""Kinematic model of the QGV's passive rear swivel caster: is it aligned with its direction of travel?

The FDD's motor model has no caster (``controllers.fault.fdd.drive_model.wheel_load_torque`` lumps the
steady scrub). While the caster swings round, after the direction of travel of its swivel axis reverses (a
spin reversed, driving backwards), it drags sideways on the floor: an unmodelled torque on the wheels that
the filter reads as a change of effectiveness (docs/parameters.md, "caster gate"). The detector is therefore gated
off while the caster is misaligned (``controllers.fault.fdd.monitor.DriveFaultMonitor``).

Model. The swivel axis s lies ``d`` behind q on the body's axis; in body axes its velocity is
u = (v, −d ω) (v, ω by eqs. 2.5–2.6 from the encoders), direction ψ = atan2(−d ω, v). The caster
wheel touches the floor a trail ``e`` behind the axis along its heading θ_c = φ + δ (δ: swivel angle,
0 trailing straight behind). Rolling without lateral slip at the contact,
c = s − e (cos θ_c, sin θ_c) and ċ · (−sin θ_c, cos θ_c) = 0, give

    δ̇ = |u| sin(ψ − δ) / e − ω,

stable at δ = ψ (the caster trails); at ψ − δ = π it is at its unstable equilibrium and the body's own
turn −ω starts the swing. Integrated with ``substeps`` explicit Euler steps per period (|u|/e ≤ 37 s⁻¹
at the bounds of Table 3.1, so 5 ms steps are well inside stability). During a swing the model lags
MuJoCo's caster joint (the real caster also slides), which errs on the side of gating longer.

Misalignment is measured against the direction of the swivel axis's *mean* velocity over the last
``window`` periods: with lab sensors the followers' commands chatter from period to period, which swings
the instantaneous ψ while the caster stays put; over 0.25 s the chatter averages out and a reversal does
not.
"""

from __future__ import annotations

import math
from collections import deque

from controllers.numerics import wrap_angle
from controllers.qgv import CASTER_AXIS_BEHIND_Q_M, CASTER_TRAIL_M

MIN_AXIS_SPEED_M_S = 1e-3
"""Below this swivel-axis speed [m/s] the direction ψ is undefined: only the body's turn moves δ."""


class CasterModel:
    """δ of the module docstring, advanced one control period at a time from odometry (v, ω)."""

    def __init__(
        self,
        period_s: float,
        axis_behind_q_m: float = CASTER_AXIS_BEHIND_Q_M,
        trail_m: float = CASTER_TRAIL_M,
        substeps: int = 10,
        window: int = 5,
        swivel_rad: float = 0.0,
    ) -> None:
        if trail_m <= 0.0 or substeps < 1 or window < 1:
            raise ValueError("trail_m must be > 0, substeps and window >= 1")
        self.d, self.e = axis_behind_q_m, trail_m
        self.dt, self.substeps = period_s / substeps, substeps
        self.swivel_rad = swivel_rad
        """δ [rad], wrapped to (−π, π]."""
        self.misalignment_rad = 0.0
        """Direction of the mean swivel-axis velocity over the window minus δ [rad], wrapped (0 at rest)."""
        self._recent: deque[tuple[float, float]] = deque(maxlen=window)

    def step(self, v_m_s: float, w_rad_s: float) -> float:
        """Advance one period under constant (v [m/s], ω [rad/s]); return the misalignment's size [rad]."""
        ux, uy = v_m_s, -self.d * w_rad_s
        speed, psi = math.hypot(ux, uy), math.atan2(uy, ux)
        delta = self.swivel_rad
        for _ in range(self.substeps):
            rate = -w_rad_s + (speed * math.sin(psi - delta) / self.e if speed > MIN_AXIS_SPEED_M_S else 0.0)
            delta += rate * self.dt
        self.swivel_rad = wrap_angle(delta)
        self._recent.append((ux, uy))
        mx = sum(u[0] for u in self._recent) / len(self._recent)
        my = sum(u[1] for u in self._recent) / len(self._recent)
        moving = math.hypot(mx, my) > MIN_AXIS_SPEED_M_S
        self.misalignment_rad = wrap_angle(math.atan2(my, mx) - self.swivel_rad) if moving else 0.0
        return abs(self.misalignment_rad)
