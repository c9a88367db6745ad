"""Leader–follower formation references (thesis §3.3, eqs. 3.32–3.40, Figs. 3.2–3.3).

A follower j keeps the slot (l_d, φ_d): distance l_d [m] and angle φ_d [rad] of its desired position
in the leader's frame (x forward, y left, REP 103), φ_d counter-clockwise from the leader's forward
axis. So φ_d = 180° is straight behind, 135° behind-left, 225° behind-right and 270° abreast on the
right (docs/decisions.md, "formation angles").

Sign convention of eqs. 3.32–3.35. Eqs. 3.32–3.33 read, regrouped,

    l_dx =  (x_f − x_l) cos φ_l + (y_f − y_l) sin φ_l,
    l_dy = −(x_f − x_l) sin φ_l + (y_f − y_l) cos φ_l,

i.e. (l_dx, l_dy) = R(φ_l)ᵀ (p_f − p_l): the follower's position in the leader's frame, x forward,
y left. Eqs. 3.36–3.37 are their inverse, p_fr = p_l + R(φ_l)(l_dx, l_dy), and eqs. 3.34–3.35,
(l_dx, l_dy) = l_d (cos φ_d, sin φ_d), put the slot at the polar angle φ_d counter-clockwise from the
leader's heading. The printed equations therefore already give these angle meanings: no sign flip is
needed (φ_d = 135° → (l_dx, l_dy) = l_d(−0.71, +0.71), behind and to the left).
Eqs. 3.38–3.39 are the time derivative of 3.36–3.37 for a fixed slot:
ṗ_fr = ṗ_l + φ̇_l S R(φ_l) l with S the 90° rotation.

Distributed use (§3.3, Fig. 3.5): each follower runs its own ``TrajectoryTracker`` on a
``FormationTrajectory``, fed with the leader's state as broadcast over the team radio link.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from controllers.tracking.trajectory import TrajectorySample

_SERIES_TURN_RAD = 1e-4
"""Below this |ω·τ| [rad] the arc integrals use their Taylor series (relative error < 1e-13)."""
_MIN_SPEED_M_S = 1e-9
"""Below this speed [m/s] the leader's direction of travel is taken from its yaw."""


@dataclass(frozen=True)
class FormationSlot:
    """A follower's slot (l_d, φ_d) in the leader's frame (eqs. 3.34–3.35; module docstring)."""

    distance_m: float
    """l_d: distance from the leader's reference point q [m]."""
    angle_rad: float
    """φ_d: angle counter-clockwise from the leader's forward axis [rad] (π = straight behind)."""

    @classmethod
    def from_degrees(cls, distance_m: float, angle_deg: float) -> FormationSlot:
        """The slot at l_d [m], φ_d [deg] (the thesis and the scenarios give φ_d in degrees)."""
        return cls(float(distance_m), math.radians(angle_deg))

    @classmethod
    def from_offset(cls, offset_m: np.ndarray | tuple[float, float]) -> FormationSlot:
        """The slot at the leader-frame offset (l_dx, l_dy) [m] (eqs. 3.34–3.35 inverted)."""
        dx, dy = (float(c) for c in offset_m)
        return cls(math.hypot(dx, dy), math.atan2(dy, dx) % (2 * math.pi))

    @property
    def offset_m(self) -> np.ndarray:
        """(l_dx, l_dy) = l_d (cos φ_d, sin φ_d), eqs. 3.34–3.35: the slot in the leader's frame [m]."""
        return self.distance_m * np.array([math.cos(self.angle_rad), math.sin(self.angle_rad)])

    def _world_offset(self, leader_yaw: float) -> complex:
        """R(φ_l)(l_dx, l_dy) as a complex number x + iy [m] (eqs. 3.36–3.37 without p_l)."""
        return self.distance_m * cmath.exp(1j * (leader_yaw + self.angle_rad))


@dataclass(frozen=True)
class SlotTransition:
    """A slot change at a bounded speed: the offset in the leader's frame moves from ``start_m``
    (l_dx, l_dy) [m] through the waypoints ``via_m`` to the new slot's, in straight lines at ``speed_m_s``
    from ``t0_s`` [s] on, instead of jumping (the follower would then drive straight at its v_max, through
    whatever is in between). Assumption (the thesis switches slots instantly, §4.3): a ramp makes the
    transition the motion the team executive checked for clearance
    (``controllers.reconfiguration.transition_check``)."""

    start_m: tuple[float, float]
    t0_s: float
    speed_m_s: float
    via_m: tuple[tuple[float, float], ...] = ()
    leg_speeds_m_s: tuple[float, ...] = ()
    """A speed per leg [m/s] (start → first waypoint → … → slot), instead of ``speed_m_s`` for all."""

    def _legs(self, end: FormationSlot) -> list[tuple[complex, complex, float]]:
        """(start, end, speed) of every leg."""
        corners = self.corners(end)
        speeds = self.leg_speeds_m_s or (self.speed_m_s,) * (len(corners) - 1)
        return [(a, b, v) for a, b, v in zip(corners[:-1], corners[1:], speeds, strict=True)]

    def corners(self, end: FormationSlot) -> list[complex]:
        """The ramp's corners, start to the new slot (leader frame, x + iy) [m]."""
        e = end.offset_m
        return [complex(*self.start_m), *(complex(*v) for v in self.via_m), complex(float(e[0]), float(e[1]))]

    def offset(self, end: FormationSlot, t: float) -> tuple[complex, complex]:
        """The offset l(t) and its rate l̇(t) (leader frame, x + iy) [m, m/s] toward ``end`` at t [s]."""
        elapsed = max(t - self.t0_s, 0.0)
        legs = self._legs(end)
        for a, b, speed in legs:
            length = abs(b - a)
            if elapsed * speed < length:
                direction = (b - a) / length
                return a + elapsed * speed * direction, (speed * direction if t >= self.t0_s else 0j)
            elapsed -= length / speed
        return legs[-1][1], 0j

    def end_s(self, end: FormationSlot) -> float:
        """When the offset reaches the new slot [s]."""
        return self.t0_s + sum(abs(b - a) / v for a, b, v in self._legs(end))


def relative_position(leader_pos: ArrayLike, leader_yaw: float, follower_pos: ArrayLike) -> np.ndarray:
    """(l_dx, l_dy) [m] of eqs. 3.32–3.33: the follower's position in the leader's frame.

    leader_pos, follower_pos (2,) [m]; leader_yaw φ_l [rad]. Its polar form (norm, atan2) is the
    achieved (l, φ), to compare with the slot's (l_d, φ_d).
    """
    dx, dy = np.asarray(follower_pos, dtype=float) - np.asarray(leader_pos, dtype=float)
    c, s = math.cos(leader_yaw), math.sin(leader_yaw)
    return np.array([dx * c + dy * s, -dx * s + dy * c])


def follower_reference(
    leader_pos: ArrayLike,
    leader_vel: ArrayLike,
    leader_yaw: float,
    leader_yaw_rate: float,
    slot: FormationSlot,
) -> tuple[np.ndarray, np.ndarray]:
    """The follower's reference position p_fr (2,) [m] and velocity ṗ_fr (2,) [m/s], eqs. 3.36–3.39.

    leader_pos p_l (2,) [m], leader_vel ṗ_l (2,) [m/s], leader_yaw φ_l [rad], leader_yaw_rate φ̇_l
    [rad/s], slot (l_d, φ_d). p_fr = p_l + R(φ_l) l, ṗ_fr = ṗ_l + φ̇_l S R(φ_l) l with
    l = (l_dx, l_dy) and S the 90° rotation.
    """
    r = slot._world_offset(leader_yaw)
    dr = 1j * leader_yaw_rate * r
    p = np.asarray(leader_pos, dtype=float) + (r.real, r.imag)
    dp = np.asarray(leader_vel, dtype=float) + (dr.real, dr.imag)
    return p, dp


@dataclass(frozen=True)
class LeaderState:
    """The leader's state as a follower believes it (received, or extrapolated to a later time)."""

    t_s: float
    """Time of the state [s]."""
    position_m: complex
    """p_l as x + iy [m]."""
    velocity_m_s: complex
    """ṗ_l as ẋ + iẏ [m/s]."""
    acceleration_m_s2: complex
    """p̈_l as ẍ + iÿ [m/s²] under the extrapolation model (``FormationTrajectory``): iω ṗ_l + a_t ĥ."""
    yaw_rad: float
    """φ_l [rad]."""
    yaw_rate_rad_s: float
    """φ̇_l [rad/s]."""


def _arc_integrals(w: float, tau: float) -> tuple[complex, complex]:
    """E1 = ∫₀^τ e^{iωs} ds and E2 = ∫₀^τ s e^{iωs} ds [s, s²], with Taylor series for small ωτ."""
    theta = w * tau
    if abs(theta) < _SERIES_TURN_RAD:
        e1 = tau * (1.0 + 0.5j * theta - theta**2 / 6.0)
        e2 = tau * tau * (0.5 + 1j * theta / 3.0 - theta**2 / 8.0)
        return e1, e2
    rot = cmath.exp(1j * theta)
    e1 = (rot - 1.0) / (1j * w)
    return e1, (tau * rot - e1) / (1j * w)


class FormationTrajectory:
    """A follower's reference trajectory (``controllers.tracking.trajectory.Trajectory``) from the leader's broadcast.

    ``update`` receives the leader's state sent at t_sent: pose (x, y, yaw), world velocity (vx, vy),
    yaw rate and, optionally, world acceleration (ax, ay). ``eval(t)`` extrapolates the newest message
    to t and returns the slot's p_fr, ṗ_fr (eqs. 3.36–3.39) and p̈_fr, so the unchanged
    ``TrajectoryTracker`` can track it (its feedforward and MPC need p̈_r).

    Extrapolation model (τ = t − t_sent): constant turn rate ω and constant tangential acceleration
    a_t (a unicycle, eq. 2.4, with constant ω and v̇):

        φ_l(τ) = φ_l + ωτ,  ṗ_l(τ) = e^{iωτ}(ṗ_l + a_t τ ĥ),  p̈_l(τ) = iω ṗ_l(τ) + a_t e^{iωτ} ĥ

    positions by exact integration (complex notation, x + iy), ĥ the unit vector along ṗ_l (along
    the yaw when the leader is at rest) and a_t = (ax, ay)·ĥ. The normal part of (ax, ay) is not
    used: the turn rate carries it (v·ω). With ax = ay = 0 (the default: a leader that sends no
    acceleration) this is the constant-velocity, constant-turn-rate model, exact for a leader on a
    circle or a straight line at constant speed. The slot's acceleration adds the rotation of the
    offset: p̈_fr = p̈_l − ω² R(φ_l) l (φ̈_l = 0 in the model).

    Messages. The newest t_sent wins: a message older than the one held (reordered by the link) is
    ignored. Before the first message the reference holds the follower's start position with zero
    velocity and acceleration (v_r = 0: the tracker's ξ(0) = 0 is guarded, Remark 3.2); when the
    leader's initial state is known, send it with ``update`` before the tracker's ``start`` instead.
    """

    def __init__(self, slot: FormationSlot, start_position_m: tuple[float, float]) -> None:
        self.slot = slot
        self.transition: SlotTransition | None = None
        """A ramp from another offset to ``slot`` (None: at the slot)."""
        self.start_position_m = np.array(start_position_m, dtype=float)
        self._msg: LeaderState | None = None
        self._tangential_accel = 0.0  # a_t of the held message [m/s²]
        self._direction = 1.0 + 0.0j  # ĥ of the held message

    @property
    def last_message(self) -> LeaderState | None:
        """The newest message received (None before the first)."""
        return self._msg

    def update(
        self,
        t_sent: float,
        x: float,
        y: float,
        yaw: float,
        vx: float,
        vy: float,
        yaw_rate: float,
        ax: float = 0.0,
        ay: float = 0.0,
    ) -> None:
        """Receive the leader's state at t_sent [s]: pose [m, m, rad], velocity [m/s], yaw rate [rad/s],
        acceleration [m/s²]. Ignored if older than the message held."""
        if self._msg is not None and t_sent < self._msg.t_s:
            return
        velocity = complex(vx, vy)
        speed = abs(velocity)
        direction = velocity / speed if speed > _MIN_SPEED_M_S else cmath.exp(1j * yaw)
        a_t = (complex(ax, ay) * direction.conjugate()).real
        self._direction, self._tangential_accel = direction, a_t
        accel = 1j * yaw_rate * velocity + a_t * direction  # the model's p̈_l at t_sent
        self._msg = LeaderState(float(t_sent), complex(x, y), velocity, accel, float(yaw), float(yaw_rate))

    def leader_at(self, t: float) -> LeaderState:
        """The leader's state extrapolated from the newest message to t [s] (class docstring).

        Raises RuntimeError before the first message.
        """
        m = self._msg
        if m is None:
            raise RuntimeError("FormationTrajectory has no leader message yet")
        w, a_t, h = m.yaw_rate_rad_s, self._tangential_accel, self._direction
        tau = t - m.t_s
        e1, e2 = _arc_integrals(w, tau)
        rot = cmath.exp(1j * w * tau)
        velocity = rot * (m.velocity_m_s + a_t * tau * h)
        return LeaderState(
            t_s=t,
            position_m=m.position_m + m.velocity_m_s * e1 + a_t * h * e2,
            velocity_m_s=velocity,
            acceleration_m_s2=1j * w * velocity + a_t * rot * h,
            yaw_rad=m.yaw_rad + w * tau,
            yaw_rate_rad_s=w,
        )

    def eval(self, t: float) -> TrajectorySample:
        """p_fr (2,) [m], ṗ_fr (2,) [m/s], p̈_fr (2,) [m/s²] at t [s] (eqs. 3.36–3.39)."""
        if self._msg is None:
            return self.start_position_m.copy(), np.zeros(2), np.zeros(2)
        leader = self.leader_at(t)
        pl, vl, w = leader.position_m, leader.velocity_m_s, leader.yaw_rate_rad_s
        if self.transition is None:
            p, dp = follower_reference((pl.real, pl.imag), (vl.real, vl.imag), leader.yaw_rad, w, self.slot)
            ddp = leader.acceleration_m_s2 - w * w * self.slot._world_offset(leader.yaw_rad)
            return p, dp, np.array([ddp.real, ddp.imag])
        # a moving offset l(t): p = p_l + R l, ṗ = ṗ_l + R(iω l + l̇), p̈ = p̈_l + R(−ω² l + 2iω l̇) (l̈ = 0)
        offset, rate = self.transition.offset(self.slot, t)
        rot = cmath.exp(1j * leader.yaw_rad)
        pos = pl + rot * offset
        vel = vl + rot * (1j * w * offset + rate)
        acc = leader.acceleration_m_s2 + rot * (-w * w * offset + 2j * w * rate)
        return np.array([pos.real, pos.imag]), np.array([vel.real, vel.imag]), np.array([acc.real, acc.imag])
