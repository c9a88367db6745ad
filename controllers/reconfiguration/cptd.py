"""Control parametrisation and time discretisation, CPTD (thesis §5.2.3, eqs. 5.40–5.47).

The reconfiguration time T = n·Δt (eq. 5.40) is split into n intervals of equal length Δt [s]; on
interval j each robot i holds a constant input σ_j^i = (v, ω) (eqs. 5.41–5.43, m = 2 inputs), with
v [m/s] and ω [rad/s]. For a constant input the unicycle of eq. 2.4 (ẋ = v cos φ, ẏ = v sin φ,
φ̇ = ω) integrates exactly: over an interval of length τ, with θ = ωτ,

    φ⁺ = φ + θ,   (x⁺, y⁺) = (x, y) + vτ · sinc(θ/2) · (cos(φ + θ/2), sin(φ + θ/2)),

sinc(a) = sin(a)/a (the chord of the arc). The form is the arc formula (sin φ⁺ − sin φ)/ω rewritten
without the division by ω, so the straight line (ω → 0, sinc → 1) needs no branch and loses no
precision for small |ωτ|. Everything is vectorised over arbitrary leading axes
(particles × robots) and over the intervals.

Design vector (§5.2.4, Step 1): x = [Ω_1 … Ω_F, Δt] with Ω_i = [v_1 ω_1 v_2 ω_2 … v_n ω_n] of robot
i, length F·n·2 + 1 (``pack`` / ``unpack``; ``design_bounds`` gives the box of eqs. 5.46–5.47).

Time scaling (``time_scaled``): dividing every σ by λ > 0 and multiplying Δt by λ leaves every
path, and every robot's position as a function of t/T, unchanged (eq. 2.4 is driftless: the arc of an
interval depends only on vΔt and ωΔt), so the terminal slots, the headings and every pairwise
distance profile of eqs. 5.48–5.49 are those of the unscaled design, and only T = n·Δt changes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from controllers.numerics import wrap_angles

N_INPUTS = 2
"""m of eq. 5.41: the inputs (v, ω) per robot and interval."""

V_BOUNDS_M_S = (0.0, 0.5)
"""v bounds of eq. 5.35 / Table 5.1 [m/s]."""
W_BOUNDS_RAD_S = (-0.5, 0.5)
"""ω bounds of eq. 5.35 / Table 5.1 [rad/s]."""


def integrate(pose0: ArrayLike, v: ArrayLike, w: ArrayLike, dt: ArrayLike) -> np.ndarray:
    """Poses at the interval ends under piecewise-constant inputs, exact (eq. 2.4, module docstring).

    pose0 (..., 3): initial (x [m], y [m], φ [rad]); v (..., n) [m/s], w (..., n) [rad/s]: the inputs
    held on each interval; dt (...) or scalar: the interval length Δt [s]. Returns (..., n+1, 3),
    index 0 being pose0. φ is not wrapped (continuous).
    """
    pose0 = np.asarray(pose0, dtype=float)
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    tau = np.asarray(dt, dtype=float)[..., None]
    theta = w * tau
    phi_start = pose0[..., 2:3] + np.concatenate([np.zeros_like(theta[..., :1]), np.cumsum(theta, axis=-1)], -1)
    chord = v * tau * sinc(0.5 * theta)
    mid = phi_start[..., :-1] + 0.5 * theta
    steps = np.stack([chord * np.cos(mid), chord * np.sin(mid)], axis=-1)  # (..., n, 2) [m]
    xy = pose0[..., None, :2] + np.concatenate([np.zeros_like(steps[..., :1, :]), np.cumsum(steps, axis=-2)], -2)
    return np.concatenate([xy, phi_start[..., None]], axis=-1)


@dataclass(frozen=True, eq=False)
class PiecewiseArcs:
    """The path of piecewise-constant (v, ω) from ``pose0`` = (x, y, φ), intervals of ``dt_s`` from ``t0``
    [s], as a reference trajectory (``controllers.tracking.trajectory.Trajectory``): the CPTD inputs of §5.2.3
    executed by a tracker, with p from ``integrate`` (exact), ṗ = v_k (cos φ, sin φ) and
    p̈ = v_k ω_k (−sin φ, cos φ) on interval k. Before t0 it holds the start, after the last interval
    the end (zero velocity, eq. 5.43).
    """

    pose0: tuple[float, float, float]
    v: tuple[float, ...]
    w: tuple[float, ...]
    dt_s: float
    t0: float = 0.0
    _starts: np.ndarray = field(init=False, repr=False)  # (n+1, 3) poses at the interval ends

    def __post_init__(self) -> None:
        object.__setattr__(self, "_starts", integrate(np.asarray(self.pose0, dtype=float), self.v, self.w, self.dt_s))

    @property
    def end_s(self) -> float:
        """When the last interval ends [s]."""
        return self.t0 + len(self.v) * self.dt_s

    def moving(self, t: float) -> bool:
        """True on an interval with v ≠ 0 or ω ≠ 0 (``controllers.tracking.trajectory.Trajectory``)."""
        if t < self.t0 or t >= self.end_s:
            return False
        k = min(int((t - self.t0) / self.dt_s), len(self.v) - 1)
        return self.v[k] != 0.0 or self.w[k] != 0.0

    def eval(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (2,) [m], velocity (2,) [m/s] and acceleration (2,) [m/s²] at t [s]."""
        if t < self.t0 or t >= self.end_s:
            return self._starts[0 if t < self.t0 else -1, :2].copy(), np.zeros(2), np.zeros(2)
        k = min(int((t - self.t0) / self.dt_s), len(self.v) - 1)
        x, y, phi = integrate(self._starts[k], self.v[k : k + 1], self.w[k : k + 1], t - self.t0 - k * self.dt_s)[-1]
        heading = np.array([np.cos(phi), np.sin(phi)])
        return np.array([x, y]), self.v[k] * heading, self.v[k] * self.w[k] * np.array([-heading[1], heading[0]])


def sinc(a: np.ndarray) -> np.ndarray:
    """sin(a)/a, 1 at a = 0. Same values as ``np.sinc(a/π)`` to rounding, faster (np.sinc
    scales by π and back and replaces zeros with 1e-20 in extra passes); sin(a)/a loses no precision
    for small |a| since sin is correctly rounded there."""
    zero = a == 0.0
    return np.where(zero, 1.0, np.sin(a) / np.where(zero, 1.0, a))


def sample_along(
    pose0: np.ndarray, v: np.ndarray, w: np.ndarray, dt: np.ndarray | float, samples_per_interval: int
) -> np.ndarray:
    """Positions at s = ``samples_per_interval`` equally spaced times per interval, exact.

    Same arguments as ``integrate``. Returns (..., n·s + 1, 2) [m]: the start and then s points per
    interval, the last of each being its end (so every ``integrate`` pose is among them). Between
    two samples, δ = Δt/s apart, a robot moves at most v_max·δ, so a pair's distance can dip below
    the smallest sampled one by at most v_max·Δt/s (each robot is within v_max·δ/2 of its nearest
    sample): this bounds what a check at the samples can miss (docs/decisions.md, "collision constraint"; eq. 5.49).
    """
    s = int(samples_per_interval)
    if s < 1:
        raise ValueError("samples_per_interval must be >= 1")
    v_fine = np.repeat(np.asarray(v, dtype=float), s, axis=-1)
    w_fine = np.repeat(np.asarray(w, dtype=float), s, axis=-1)
    return integrate(pose0, v_fine, w_fine, np.asarray(dt, dtype=float) / s)[..., :2]


def pack(v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """Design vector (F·n·2 + 1,) from v (F, n) [m/s], ω (F, n) [rad/s] and Δt [s] (§5.2.4, Step 1)."""
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    return np.concatenate([np.stack([v, w], axis=-1).reshape(-1), [float(dt)]])


def unpack(x: np.ndarray, n_robots: int, n_intervals: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of ``pack``, vectorised: x (..., F·n·2 + 1) → v (..., F, n), ω (..., F, n), Δt (...)."""
    x = np.asarray(x, dtype=float)
    dim = n_robots * n_intervals * N_INPUTS + 1
    if x.shape[-1] != dim:
        raise ValueError(f"design vector has {x.shape[-1]} entries, expected {dim}")
    sigma = x[..., :-1].reshape(*x.shape[:-1], n_robots, n_intervals, N_INPUTS)
    return sigma[..., 0], sigma[..., 1], x[..., -1]


def time_scaled(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The fastest time scaling of each design vector that stays in the box (module docstring).

    x (..., F·n·2 + 1) inside [lower, upper] (``design_bounds``, which must contain σ = 0 and put
    the Δt bound last). Returns x with σ/λ and Δt·λ, λ = max(max_c σ_c/upper_c over σ_c > 0,
    max_c σ_c/lower_c over σ_c < 0, Δt_min/Δt) ≤ 1: the smallest λ keeping every input within its
    bound and Δt ≥ Δt_min, so that some input is at its bound (or Δt at Δt_min). Same paths, T
    smaller or equal: a time-optimal design is a fixed point (λ = 1).
    """
    x = np.asarray(x, dtype=float)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if np.any(lower[:-1] > 0.0) or np.any(upper[:-1] < 0.0) or not lower[-1] > 0.0:
        raise ValueError("time scaling needs an input box containing sigma = 0 and a positive dt_min")
    sigma, dt = x[..., :-1], x[..., -1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(sigma > 0.0, sigma / upper[:-1], np.where(sigma < 0.0, sigma / lower[:-1], 0.0))
    lam = np.maximum(ratio.max(-1), lower[-1] / dt)
    out = np.empty_like(x)
    np.divide(sigma, lam[..., None], out=out[..., :-1])
    out[..., -1] = dt * lam
    return out


def design_bounds(
    n_robots: int,
    n_intervals: int,
    v_bounds_m_s: tuple[float, float] = V_BOUNDS_M_S,
    w_bounds_rad_s: tuple[float, float] = W_BOUNDS_RAD_S,
    dt_bounds_s: tuple[float, float] = (0.05, 10.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (F·n·2 + 1,) of the design vector (eqs. 5.46–5.47).

    Defaults: v ∈ [0, 0.5] m/s and ω ∈ [−0.5, 0.5] rad/s (Table 5.1). Δt > 0 (eq. 5.46) becomes
    Δt ∈ [0.05, 10] s. Assumption: 0.05 s is one control period (Table 3.1), and 10 s per interval
    is far above the thesis's 2.75 s (§5.3).
    """
    lo = pack(
        np.full((n_robots, n_intervals), v_bounds_m_s[0]),
        np.full((n_robots, n_intervals), w_bounds_rad_s[0]),
        dt_bounds_s[0],
    )
    hi = pack(
        np.full((n_robots, n_intervals), v_bounds_m_s[1]),
        np.full((n_robots, n_intervals), w_bounds_rad_s[1]),
        dt_bounds_s[1],
    )
    return lo, hi


def reaching(x: np.ndarray, pose0: np.ndarray, targets: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Design vectors x (P, F·n·2 + 1) with every robot's v replaced by the nearest v that ends on its target.

    For given ω and Δt the end position is linear in the interval speeds (``integrate``): p(T) = p(0) + A v,
    A = [a_1 … a_n] (2, n), a_j = Δt·sinc(θ_j/2)·(cos φ̄_j, sin φ̄_j), θ_j = ω_jΔt, φ̄_j the chord's heading.
    The v closest to the particle's own that satisfies A v = s − p(0) (eq. 5.48 as an equality) is
    v + Aᵀ(AAᵀ)⁻¹(s − p(0) − A v): for n = 2 the unique solution, for n > 2 the projection onto the
    solutions. It is clipped to [v_min, v_max·Δt_max/Δt] (a speed above v_max is fine before
    ``time_scaled`` as long as its scaling keeps Δt ≤ Δt_max); a clipped robot misses its target and the
    objective's terminal penalty prices it. AAᵀ is regularised by 10⁻¹⁴ of its trace (singular only when
    every chord is parallel; a robot whose AAᵀ is 0 keeps its v). pose0 (F, 3) [m, m, rad], targets (F, 2)
    [m]; lower, upper: ``design_bounds``.
    """
    x = np.asarray(x, dtype=float)
    f, n = len(pose0), (x.shape[-1] - 1) // (N_INPUTS * len(pose0))
    v, w, dt = unpack(x, f, n)  # (P, F, n), (P, F, n), (P,)
    tau = dt[:, None, None]
    theta = w * tau
    heading = pose0[:, 2:3] + np.cumsum(theta, -1) - 0.5 * theta
    chord = tau * sinc(0.5 * theta)
    ax, ay = chord * np.cos(heading), chord * np.sin(heading)  # A's rows (P, F, n)
    rx = targets[:, 0] - pose0[:, 0] - (ax * v).sum(-1)  # residual s − p(0) − A v (P, F) [m]
    ry = targets[:, 1] - pose0[:, 1] - (ay * v).sum(-1)
    gxx, gxy, gyy = (ax * ax).sum(-1), (ax * ay).sum(-1), (ay * ay).sum(-1)
    ridge = 1e-14 * (gxx + gyy)
    gxx, gyy = gxx + ridge, gyy + ridge
    det = gxx * gyy - gxy * gxy
    lx = np.divide(gyy * rx - gxy * ry, det, out=np.zeros_like(det), where=det > 0.0)
    ly = np.divide(gxx * ry - gxy * rx, det, out=np.zeros_like(det), where=det > 0.0)
    v_lo, v_hi = unpack(lower, f, n)[0], unpack(upper, f, n)[0]
    speed = np.clip(v + ax * lx[..., None] + ay * ly[..., None], v_lo, v_hi * (upper[-1] / tau))
    out = x.copy()
    out[:, :-1:2] = speed.reshape(len(x), -1)
    return out


def arc_particles(
    pose0: np.ndarray, targets: np.ndarray, n_intervals: int, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """The "one arc per robot" design (1, m·n·2 + 1): feasible-first seed of the swarm (``reconfiguration.plan``).

    From (x, y, φ) the circular arc tangent to φ through the slot s, at distance L and bearing α
    relative to φ, turns by 2α over the length L·α/sin α (L when α = 0); robot i holds
    v = (its length)/T, ω = 2α/T on all n intervals, so every robot reaches its slot exactly and at
    the same T, the smallest for which every v ≤ v_max and |ω| ≤ ω_max (upper bounds of the box;
    a design below Δt_min is scaled up). Collisions are not considered: the objective's penalty
    tells whether this seed is feasible (on ch5_sim it is, at T = 11.59 s).
    """
    pose0, targets = np.asarray(pose0, dtype=float), np.asarray(targets, dtype=float)
    d = targets - pose0[:, :2]
    dist = np.hypot(d[:, 0], d[:, 1])
    alpha = wrap_angles(np.arctan2(d[:, 1], d[:, 0]) - pose0[:, 2])
    length = dist * np.where(alpha == 0.0, 1.0, alpha / np.where(alpha == 0.0, 1.0, np.sin(alpha)))
    v_max = float(upper[:-1:2].min())
    w_max = min(float(upper[1:-1:2].min()), -float(lower[1:-1:2].max()))
    total = max(float(length.max()) / v_max, 2.0 * float(np.abs(alpha).max()) / w_max, n_intervals * float(lower[-1]))
    sigma = np.repeat(np.stack([length / total, 2.0 * alpha / total], -1)[:, None], n_intervals, 1)
    return np.concatenate([sigma.reshape(-1), [total / n_intervals]])[None]
