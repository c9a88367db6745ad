"""Take-off from and landing on a moving carrier WMR (thesis §3.5 steps i–ii and the mission's end; the
thesis author's companion work: Ghamry, Dong, Kamel and Zhang, "Real-time autonomous take-off, tracking
and landing of UAV on a moving UGV platform", MED 2016).

Both are references for the flight controller (``controllers.aerial.quadrotor``) built from the carrier's pad as
the UAV knows it (position [m] and velocity [m/s] of the pad's top centre, e.g. from the motion capture or
the carrier's broadcast):

- **take-off** (:class:`TakeOff`): from resting on the pad, climb at ``climb_m_s`` to ``height_m`` above it
  while matching the pad's horizontal velocity (so the feet leave the pad straight up, whatever the
  carrier does), then hold there until the mission takes the UAV over (``done``);
- **landing** (:class:`Landing`), three phases: *approach*: hold ``approach_height_m`` above the pad with
  the pad's velocity fed forward until the horizontal error is under ``capture_radius_m`` and the
  velocity error under ``capture_speed_m_s``; *descend*: come down at ``descent_m_s`` over the pad,
  returning to the approach if the horizontal error grows past ``abort_radius_m``; *landed*: once the
  feet are within ``touchdown_gap_m`` of the pad, the rotors stop (thrust 0) and the UAV rests on the
  pad, carried by its friction.

``FOOT_DROP_M`` is the UAV's centre of mass above its feet (``models/uav``): references are for the centre.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

FOOT_DROP_M = 0.085


@dataclass(frozen=True)
class FlightReference:
    """Position [m] and velocity [m/s] references of the UAV's centre, and whether the rotors run."""

    position_m: np.ndarray
    velocity_m_s: np.ndarray
    rotors_on: bool = True


@dataclass
class TakeOff:
    """Climb straight up off a moving pad (module docstring)."""

    t0_s: float
    height_m: float = 3.0
    climb_m_s: float = 0.8

    def reference(self, t_s: float, pad_m: np.ndarray, pad_velocity_m_s: np.ndarray) -> FlightReference:
        rise = min(self.climb_m_s * max(t_s - self.t0_s, 0.0), self.height_m)
        climbing = rise < self.height_m
        p = pad_m + np.array([0.0, 0.0, FOOT_DROP_M + rise])
        v = np.array([pad_velocity_m_s[0], pad_velocity_m_s[1], self.climb_m_s if climbing else 0.0])
        return FlightReference(p, v)

    def done(self, t_s: float) -> bool:
        return t_s >= self.t0_s + self.height_m / self.climb_m_s


class LandingPhase(Enum):
    APPROACH = "approach"
    DESCEND = "descend"
    LANDED = "landed"


@dataclass
class Landing:
    """Land on a moving pad (module docstring); ``phase`` and ``t_landed_s`` tell where it is."""

    approach_height_m: float = 1.5
    descent_m_s: float = 0.4
    capture_radius_m: float = 0.04
    capture_speed_m_s: float = 0.1
    abort_radius_m: float = 0.10
    touchdown_gap_m: float = 0.02
    phase: LandingPhase = LandingPhase.APPROACH
    t_landed_s: float | None = None
    _t_descent: float = field(default=0.0, repr=False)

    def reference(
        self,
        t_s: float,
        uav_m: np.ndarray,
        uav_velocity_m_s: np.ndarray,
        pad_m: np.ndarray,
        pad_velocity_m_s: np.ndarray,
    ) -> FlightReference:
        above = uav_m - pad_m
        miss = float(np.hypot(above[0], above[1]))
        gap = above[2] - FOOT_DROP_M  # the feet above the pad's top
        if self.phase is LandingPhase.APPROACH:
            speed_miss = float(np.linalg.norm(uav_velocity_m_s[:2] - pad_velocity_m_s[:2]))
            hover_miss = abs(gap - self.approach_height_m)
            if miss < self.capture_radius_m and speed_miss < self.capture_speed_m_s and hover_miss < 0.1:
                self.phase, self._t_descent = LandingPhase.DESCEND, t_s
        elif self.phase is LandingPhase.DESCEND:
            if miss > self.abort_radius_m:
                self.phase = LandingPhase.APPROACH
            elif gap < self.touchdown_gap_m:
                self.phase, self.t_landed_s = LandingPhase.LANDED, t_s
        vel = np.array([pad_velocity_m_s[0], pad_velocity_m_s[1], 0.0])
        if self.phase is LandingPhase.LANDED:
            return FlightReference(pad_m + np.array([0.0, 0.0, FOOT_DROP_M]), vel, rotors_on=False)
        height = self.approach_height_m
        if self.phase is LandingPhase.DESCEND:
            height = max(self.approach_height_m - self.descent_m_s * (t_s - self._t_descent), -0.05)
            vel[2] = -self.descent_m_s if height > -0.05 else 0.0  # aim a little into the pad: contact
        return FlightReference(pad_m + np.array([0.0, 0.0, FOOT_DROP_M + height]), vel)
