"""Reference trajectories with analytic derivatives (thesis §3.2, §3.6, §3.7).

Every trajectory maps time t [s] to the reference position p_r(t) [m], velocity ṗ_r(t) [m/s] and
acceleration p̈_r(t) [m/s²] of the robot's reference point q (the midpoint of the driven axle). The
derivatives are exact, so the feedforward of eqs. 3.18–3.20 and the reference acceleration that the
tracker feeds forward are free of numerical differentiation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

TrajectorySample = tuple[np.ndarray, np.ndarray, np.ndarray]
"""(p, ṗ, p̈): position [m], velocity [m/s], acceleration [m/s²], each shape (2,)."""


class Trajectory(Protocol):
    """A planar reference trajectory.

    A trajectory may also define ``moving(t) -> bool``: True while the reference moves *or turns* at
    t. The tracker holds still at a reference at rest (``controllers.tracking.tracker``, "Holding") and judges
    rest by ``moving`` when it exists, else by the speed |ṗ_r|; a reference that turns on the spot
    (``controllers.reconfiguration.cptd.PiecewiseArcs`` with v = 0, ω ≠ 0) has ṗ_r = 0 but is not at rest.
    """

    def eval(self, t: float) -> TrajectorySample:
        """Position (2,) [m], velocity (2,) [m/s] and acceleration (2,) [m/s²] at time t [s]."""
        ...


@dataclass(frozen=True)
class Lissajous:
    """The ∞-shaped trajectory of eqs. 3.44–3.45 (simulation) and 3.50–3.51 (experiment).

    x_r = c_x + a_x sin(2πt/T),  y_r = c_y + a_y sin(4πt/T).

    The thesis prints ``sin(2π/30)·t``; the plotted figure-eight needs t inside the sine
    (docs/decisions.md, "infinity trajectory").
    With a_x = a_y = 0.7 m and T = 30 s the speed stays in [0.102, 0.328] m/s, so v_r > 0 throughout.
    """

    center_m: tuple[float, float] = (1.1, 0.9)
    amplitude_m: tuple[float, float] = (0.7, 0.7)
    period_s: float = 30.0

    def eval(self, t: float) -> TrajectorySample:
        wx = 2.0 * math.pi / self.period_s  # angular rate of x [rad/s]; y's is 2·wx
        wy = 2.0 * wx
        (cx, cy), (ax, ay) = self.center_m, self.amplitude_m
        sx, cos_x, sy, cos_y = math.sin(wx * t), math.cos(wx * t), math.sin(wy * t), math.cos(wy * t)
        return (
            np.array([cx + ax * sx, cy + ay * sy]),
            np.array([ax * wx * cos_x, ay * wy * cos_y]),
            np.array([-ax * wx * wx * sx, -ay * wy * wy * sy]),
        )


@dataclass(frozen=True)
class Circle:
    """Circular trajectory of eqs. 3.46–3.47: x_r = c_x + R cos(ωt + θ0), y_r = c_y + R sin(ωt + θ0).

    Feedforward (eqs. 3.18–3.19): v_r = R|ω|, ω_r = ω (counter-clockwise for ω > 0).
    """

    center_m: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 1.0
    angular_rate_rad_s: float = 0.25
    phase_rad: float = 0.0

    def eval(self, t: float) -> TrajectorySample:
        w, r = self.angular_rate_rad_s, self.radius_m
        theta = w * t + self.phase_rad
        c, s = math.cos(theta), math.sin(theta)
        return (
            np.array([self.center_m[0] + r * c, self.center_m[1] + r * s]),
            np.array([-r * w * s, r * w * c]),
            np.array([-r * w * w * c, -r * w * w * s]),
        )


@dataclass(frozen=True)
class Translated:
    """``base`` shifted by a constant ``offset_m`` (2,) [m]: the same motion along a parallel copy of the path.

    A follower promoted to leader (§4.2.1, ``controllers.fault.ftcc``) takes over the mission's reference
    translated to its own slot, so the team keeps its shape and the parked faulty leader, stopped on
    the original path, is not driven into.
    """

    base: Trajectory
    offset_m: tuple[float, float]

    def eval(self, t: float) -> TrajectorySample:
        p, dp, ddp = self.base.eval(t)
        return p + np.asarray(self.offset_m, dtype=float), dp, ddp


@dataclass(frozen=True)
class Paused:
    """``base`` slowed to ``rate`` × its speed (0: brought to rest) from ``t_stop`` [s] and back to its speed
    at ``t_resume`` [s] (chapter-5 reconfiguration; a team waiting for a faulty robot to drive out).

    The reference's clock s(t) runs at rate 1 until t_stop, slows linearly to ρ = ``rate`` over ``ramp_s``
    (deceleration |p̈| = (1 − ρ)·v/ramp_s on a straight path), runs at ρ, and at 1 again from t_resume:
    s = t_stop + τ − (1 − ρ)τ²/(2·ramp) in the ramp (τ = t − t_stop), s_r = t_stop + ramp·(1 + ρ)/2 at its
    end, s_r + ρ(τ − ramp) after it, s(t_resume) + (t − t_resume) from t_resume. The position is continuous
    throughout; the speed steps back up at t_resume (the LMPC's acceleration bound shapes the restart).
    """

    base: Trajectory
    t_stop: float
    ramp_s: float = 2.0
    t_resume: float = float("inf")
    rate: float = 0.0

    def _clock(self, t: float) -> tuple[float, float, float]:
        """s(t), ṡ(t), s̈(t) (class docstring)."""
        tau, rho, ramp = t - self.t_stop, self.rate, self.ramp_s
        if tau < 0.0:
            return t, 1.0, 0.0
        if t >= self.t_resume:
            return self._clock(self.t_resume - 1e-12)[0] + (t - self.t_resume), 1.0, 0.0
        if tau >= ramp:
            return self.t_stop + 0.5 * ramp * (1.0 + rho) + rho * (tau - ramp), rho, 0.0
        return (
            self.t_stop + tau - (1.0 - rho) * tau * tau / (2.0 * ramp),
            1.0 - (1.0 - rho) * tau / ramp,
            -(1.0 - rho) / ramp,
        )

    def eval(self, t: float) -> TrajectorySample:
        s, rate, accel = self._clock(t)
        p, dp, ddp = self.base.eval(s)
        if rate == 1.0 and accel == 0.0:
            return p, dp, ddp
        return p, dp * rate, ddp * rate**2 + dp * accel


@dataclass(frozen=True)
class Stationary:
    """A fixed point with zero derivatives (open-loop and hold scenarios). v_r = 0: see Remark 3.2."""

    position_m: tuple[float, float] = (0.0, 0.0)

    def eval(self, t: float) -> TrajectorySample:
        return np.asarray(self.position_m, dtype=float), np.zeros(2), np.zeros(2)


def _left_normal(d: np.ndarray) -> np.ndarray:
    return np.array([-d[1], d[0]])


@dataclass(frozen=True)
class _Line:
    start: np.ndarray  # (2,) [m]
    direction: np.ndarray  # (2,) unit vector
    length: float  # [m]

    def sample(self, s: float, speed: float) -> TrajectorySample:
        return self.start + s * self.direction, speed * self.direction, np.zeros(2)


@dataclass(frozen=True)
class _Arc:
    center: np.ndarray  # (2,) [m]
    radius: float  # [m]
    start_angle: float  # polar angle of the start point about the centre [rad]
    turn: float  # +1 counter-clockwise (left turn), -1 clockwise
    length: float  # [m]

    def sample(self, s: float, speed: float) -> TrajectorySample:
        beta = self.start_angle + self.turn * s / self.radius
        radial = np.array([np.cos(beta), np.sin(beta)])
        return (
            self.center + self.radius * radial,
            self.turn * speed * _left_normal(radial),
            -(speed**2) / self.radius * radial,
        )


@dataclass(frozen=True, eq=False)
class Polyline:
    """A path through corners travelled at constant speed, each corner rounded by a circular blend.

    The blend at a corner is the arc of radius ``blend_radius_m`` tangent to both adjacent sides, so
    the reference speed is ``speed_m_s`` everywhere (v_r > 0) and ω_r = ±speed/radius on a blend
    (finite), 0 on a side. The acceleration jumps at the blend ends (curvature is piecewise constant).

    Arc length s = speed·t. A closed path starts (s = 0) where the blend of corner 0 meets the side
    corner0→corner1 and repeats with period length/speed. An open path starts at corner 0, has blends
    at the interior corners only, and holds its end points with zero velocity outside [0, length]
    (v_r = 0 there, Remark 3.2).

    Raises ValueError if a side is too short for the blends at its two ends, or a corner reverses.
    Instances compare by identity (``corners_m`` is a read-only array).
    """

    corners_m: np.ndarray  # (K, 2) [m]
    speed_m_s: float = 0.2
    blend_radius_m: float = 0.2
    closed: bool = True
    _pieces: tuple[_Line | _Arc, ...] = field(init=False, repr=False, compare=False)
    _ends: np.ndarray = field(init=False, repr=False, compare=False)  # cumulative length [m]

    def __post_init__(self) -> None:
        corners = np.array(self.corners_m, dtype=float)
        if corners.ndim != 2 or corners.shape[1] != 2 or len(corners) < (3 if self.closed else 2):
            raise ValueError(f"corners_m must be (K, 2) with K >= {3 if self.closed else 2}")
        if self.speed_m_s <= 0.0 or self.blend_radius_m <= 0.0:
            raise ValueError("speed_m_s and blend_radius_m must be positive")
        corners.setflags(write=False)
        object.__setattr__(self, "corners_m", corners)
        pieces = self._build(corners)
        object.__setattr__(self, "_pieces", pieces)
        object.__setattr__(self, "_ends", np.cumsum([p.length for p in pieces]))

    @property
    def length_m(self) -> float:
        """Total path length [m] (one lap for a closed path)."""
        return float(self._ends[-1])

    def _build(self, corners: np.ndarray) -> tuple[_Line | _Arc, ...]:
        vertices = np.vstack([corners, corners[:1]]) if self.closed else corners
        sides = np.diff(vertices, axis=0)
        lengths = np.linalg.norm(sides, axis=1)
        if np.any(lengths <= 0.0):
            raise ValueError("consecutive corners must differ")
        dirs = sides / lengths[:, None]
        n_sides = len(dirs)
        # Blend at the end of side i (corner i+1), between dirs[i] and dirs[i+1].
        blended = range(n_sides) if self.closed else range(n_sides - 1)
        arcs: dict[int, tuple[_Arc, float]] = {}
        for i in blended:
            d_in, d_out = dirs[i], dirs[(i + 1) % n_sides]
            turn_angle = np.arctan2(d_in[0] * d_out[1] - d_in[1] * d_out[0], d_in @ d_out)
            if abs(turn_angle) >= np.pi - 1e-9:
                raise ValueError(f"the path reverses at corner {(i + 1) % len(corners)}")
            if turn_angle == 0.0:
                continue
            tangent_len = self.blend_radius_m * np.tan(abs(turn_angle) / 2.0)
            entry = vertices[i + 1] - tangent_len * d_in
            turn = float(np.sign(turn_angle))
            center = entry + turn * self.blend_radius_m * _left_normal(d_in)
            start_angle = float(np.arctan2(*(entry - center)[::-1]))
            arc = _Arc(center, self.blend_radius_m, start_angle, turn, self.blend_radius_m * abs(turn_angle))
            arcs[i] = (arc, tangent_len)
        trim_start = [arcs[(i - 1) % n_sides][1] if (i - 1) % n_sides in arcs else 0.0 for i in range(n_sides)]
        trim_end = [arcs[i][1] if i in arcs else 0.0 for i in range(n_sides)]
        pieces: list[_Line | _Arc] = []
        for i in range(n_sides):
            straight = lengths[i] - trim_start[i] - trim_end[i]
            if straight < -1e-12:
                raise ValueError(f"side {i} is too short for blends of radius {self.blend_radius_m} m")
            pieces.append(_Line(vertices[i] + trim_start[i] * dirs[i], dirs[i], max(straight, 0.0)))
            if i in arcs:
                pieces.append(arcs[i][0])
        return tuple(pieces)

    def eval(self, t: float) -> TrajectorySample:
        s = self.speed_m_s * t
        moving = self.closed or 0.0 <= s < self.length_m
        s = s % self.length_m if self.closed else min(max(s, 0.0), self.length_m)
        k = min(int(np.searchsorted(self._ends, s, side="right")), len(self._pieces) - 1)
        p, dp, ddp = self._pieces[k].sample(s - (self._ends[k] - self._pieces[k].length), self.speed_m_s)
        return (p, dp, ddp) if moving else (p, np.zeros(2), np.zeros(2))
