"""Time-optimal formation reconfiguration as a penalised CPTD problem (thesis §5.2.2–5.2.4).

Design vector x = [Ω_1 … Ω_m, Δt] (``controllers.cptd``); the cost of eq. 5.51 with the
constraints of eqs. 5.47–5.49 written as exact (non-squared) penalties:

    J = n·Δt                                                       (eq. 5.45) [s]
      + ρ_p Σ_i max(0, ‖p_i(T) − s_i‖ − tol_p)                      (terminal slot, eq. 5.48)
      + ρ_φ Σ_i max(0, |wrap(φ_i(T) − φ_i*)| − tol_φ)               (terminal heading, optional)
      + ρ_c Σ_{i<j} max(0, D − min_t d_ij(t))                       (collisions, eqs. 5.38–5.39, 5.51)
      + ρ_c Σ_{i,o} max(0, D − min_t ‖p_i(t) − o‖)                  (fixed obstacles, e.g. a stopped robot)

The penalty is exactly zero when every constraint holds, so a feasible particle costs T = n·Δt.
Eq. 5.48 fixes each robot's final position relative to the leader; here the slots s_i are absolute
world positions (the leader's slot is its own end point), which is what the assignment of §4.2.2
hands over. A tolerance tol_p makes "at the slot" attainable by a stochastic search; ρ_p must exceed
1/v_max = 2 s/m, the time a metre of terminal error would save, for the exact penalty to prefer
zero error. min_t is taken over ``samples_per_interval`` points per interval (``cptd.sample_along``),
which may miss at most v_max·Δt/s of a dip between samples (0.1 m for 2 s intervals and s = 10).
The box of eqs. 5.46–5.47 is the PSO's bound (``cptd.design_bounds``), not a penalty.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.cptd import design_bounds, integrate, sample_along, unpack
from controllers.pso import BatchedCost, PSOParams, PSOResult, minimise


@dataclass(frozen=True)
class ReconfigurationWeights:
    """Penalty coefficients ρ of eq. 5.51 and the tolerances of the constraints (module docstring).

    Assumptions (the thesis gives no values): ρ_p = 20 s/m, ten times the 1/v_max threshold;
    ρ_c = 50 s/m so that 1 cm of intrusion costs more than any realistic time saving; tol_p = 1 cm
    and tol_φ = 3°, below what the drive chain reproduces anyway.
    """

    terminal_s_per_m: float = 20.0
    """ρ_p [s/m]."""
    heading_s_per_rad: float = 5.0
    """ρ_φ [s/rad] (used only when target headings are given)."""
    collision_s_per_m: float = 50.0
    """ρ_c = ρ_ij [s/m]."""
    position_tol_m: float = 0.01
    """tol_p [m]."""
    heading_tol_rad: float = 0.05
    """tol_φ [rad]."""
    samples_per_interval: int = 10
    """Points per interval at which d_ij is checked (``cptd.sample_along``)."""


def make_objective(
    pose0: np.ndarray,
    targets: np.ndarray,
    n_intervals: int,
    D: float,
    weights: ReconfigurationWeights | None = None,
    target_yaw: np.ndarray | None = None,
    obstacles: np.ndarray | None = None,
) -> BatchedCost:
    """The batched cost (P, m·n·2 + 1) → (P,) [s] of the module docstring.

    pose0 (m, 3): start poses (x [m], y [m], φ [rad]); targets (m, 2): slots [m]; n_intervals: n;
    D: safety distance [m] (Table 5.1: 0.5 m); target_yaw (m,) [rad] or None (heading free);
    obstacles (k, 2) [m] or None: fixed points every robot keeps D from.
    """
    w8 = weights or ReconfigurationWeights()
    pose0 = np.asarray(pose0, dtype=float)
    targets = np.asarray(targets, dtype=float)
    m = len(pose0)
    if targets.shape != (m, 2):
        raise ValueError(f"targets must be ({m}, 2), got {targets.shape}")
    yaw_star = None if target_yaw is None else np.asarray(target_yaw, dtype=float)
    obst = np.zeros((0, 2)) if obstacles is None else np.asarray(obstacles, dtype=float).reshape(-1, 2)
    pair_i, pair_j = np.triu_indices(m, 1)

    def cost(x: np.ndarray) -> np.ndarray:
        v, w, dt = unpack(x, m, n_intervals)  # (P, m, n), (P, m, n), (P,)
        pos = sample_along(pose0, v, w, dt[:, None], w8.samples_per_interval)  # (P, m, K, 2)
        miss = np.linalg.norm(pos[:, :, -1] - targets, axis=-1)
        total = n_intervals * dt + w8.terminal_s_per_m * np.maximum(miss - w8.position_tol_m, 0.0).sum(-1)
        if yaw_star is not None:
            yaw_end = pose0[:, 2] + (w * dt[:, None, None]).sum(-1)
            err = np.abs((yaw_end - yaw_star + np.pi) % (2.0 * np.pi) - np.pi)
            total += w8.heading_s_per_rad * np.maximum(err - w8.heading_tol_rad, 0.0).sum(-1)
        if len(pair_i):
            gap = np.sqrt(((pos[:, pair_i] - pos[:, pair_j]) ** 2).sum(-1).min(-1))  # (P, pairs)
            total += w8.collision_s_per_m * np.maximum(D - gap, 0.0).sum(-1)
        if len(obst):
            gap = np.sqrt(((pos[:, :, :, None] - obst) ** 2).sum(-1).min(-2))  # (P, m, k)
            total += w8.collision_s_per_m * np.maximum(D - gap, 0.0).sum((-1, -2))
        return total

    return cost


@dataclass(frozen=True)
class ReconfigurationPlan:
    """The optimised piecewise-constant inputs and what they do."""

    v: np.ndarray
    """(m, n) linear velocities [m/s], interval by interval."""
    w: np.ndarray
    """(m, n) turn rates [rad/s]."""
    dt_s: float
    """Δt [s]; T = n·Δt."""
    poses: np.ndarray
    """(m, n+1, 3) poses at the interval ends (``cptd.integrate``)."""
    feasible: bool
    """True when the penalty is zero (cost equals n·Δt)."""
    pso: PSOResult
    """The optimiser's result (cost history, iterations)."""


def plan(
    pose0: np.ndarray,
    targets: np.ndarray,
    n_intervals: int,
    D: float,
    weights: ReconfigurationWeights | None = None,
    pso_params: PSOParams | None = None,
    rng: np.random.Generator | None = None,
    target_yaw: np.ndarray | None = None,
    obstacles: np.ndarray | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> ReconfigurationPlan:
    """Minimise ``make_objective`` with ``pso.minimise`` (default box: ``cptd.design_bounds``)."""
    m = len(pose0)
    cost = make_objective(pose0, targets, n_intervals, D, weights, target_yaw, obstacles)
    lower, upper = bounds if bounds is not None else design_bounds(m, n_intervals)
    res = minimise(cost, lower, upper, pso_params, rng)
    v, w, dt = unpack(res.x, m, n_intervals)
    poses = integrate(np.asarray(pose0, dtype=float), v, w, np.full(m, dt))
    return ReconfigurationPlan(v, w, float(dt), poses, bool(res.cost <= n_intervals * dt * (1 + 1e-12)), res)
