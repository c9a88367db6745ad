"""Global-best particle swarm optimisation (thesis §5.2.4, eqs. 5.50–5.54, Table 5.1, Remark 5.2).

Written here rather than taken from pyswarms, which ``twin bench`` runs side by side on the same objective
(``docs/decisions.md``, "own swarm"). The run is a pure function of (objective, bounds, params, Generator):
a seed reproduces it bit for bit. No side effects (no logging, reporters, progress bars or stored
per-iteration swarms).

Algorithm (one iteration k = 1 … k_max, the swarm evaluated in one batched call):

    v ← w_k v + c1 r1 (x_p − x) + c2 r2 (x_G − x)            (eq. 5.52, r1, r2 ~ U(0, 1) per entry)
    v ← clip(v, −v_clamp, v_clamp)                             (velocity clamping, per coordinate)
    x ← x + v                                                  (eq. 5.54)
    x ← clip(x, lower, upper), v ← 0 where x was clipped       (bound handling: absorbing walls)

Initial positions are uniform in the box (eq. 5.50), except the rows of ``initial`` (a
feasible-first seed, e.g. ``cptd.arc_particles``), initial velocities zero (§5.2.4, Step 2).

Inertia: eq. 5.53 as printed, (w_max − (w_max − w_min)/k_max)·k, grows with k; the usual linear decrease
from 0.9 to 0.4 is used, w_k = w_start − (w_start − w_end)·min((k − 1)/(K − 1), 1), over
K = ``inertia_iterations`` = 50 rather than k_max = 2000 (``docs/decisions.md``, "inertia weight").

Stopping (Remark 5.2): the best cost "has not changed" in an iteration when it improved by at most
ftol_abs + ftol_rel·|best| (defaults 1 ms and 0, for a cost in seconds); the run stops after
``stall_iterations`` = 20 such consecutive iterations, counted from the end of the inertia ramp, or at
k_max = 2000 (Table 5.1) (``docs/decisions.md``, "stall tolerance").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

BatchedCost = Callable[[np.ndarray], np.ndarray]
"""Cost of a swarm: positions (P, dim) → costs (P,)."""


@dataclass(frozen=True)
class PSOParams:
    """Swarm parameters; defaults from Table 5.1 and Remark 5.2 unless marked otherwise."""

    n_particles: int = 300
    """N_p (Table 5.1)."""
    c1: float = 2.0
    """Cognitive coefficient (Table 5.1)."""
    c2: float = 2.0
    """Social coefficient (Table 5.1)."""
    max_iterations: int = 2000
    """k_max (Table 5.1)."""
    inertia_start: float = 0.9
    """w at k = 1 (§5.2.4, w_max)."""
    inertia_end: float = 0.4
    """w from k = ``inertia_iterations`` on (§5.2.4, w_min)."""
    inertia_iterations: int = 50
    """Length K of the linear 0.9 → 0.4 ramp; assumption, measured against K = k_max (``docs/decisions.md``,
    "inertia weight")."""
    stall_iterations: int = 20
    """Stop after this many consecutive iterations without change of the best cost (Remark 5.2),
    counted after the inertia ramp."""
    ftol_abs: float = 1e-3
    """Absolute part of "no change" (Remark 5.2; ``docs/decisions.md``, "stall tolerance"), in the cost's unit
    (1 ms for a cost in s)."""
    ftol_rel: float = 0.0
    """Relative part of "no change" (``docs/decisions.md``, "stall tolerance")."""
    velocity_clamp: float = 0.5
    """|v| per coordinate ≤ this fraction of (upper − lower). Assumption: the common choice of a
    fraction of the range; it keeps the w ≈ 0.9 phase, where c1 = c2 = 2 is not second-order
    stable, from flinging particles from wall to wall."""
    seed: int = 0
    """Seed of the Generator ``minimise`` creates when it is given none."""


@dataclass(frozen=True)
class PSOResult:
    """Outcome of ``minimise``."""

    x: np.ndarray
    """Best position found x_G (dim,)."""
    cost: float
    """Its cost."""
    iterations: int
    """Iterations run (k at the stop)."""
    history: np.ndarray
    """Best cost after initialisation and after each iteration (iterations + 1,) (Fig. 5.10)."""
    converged: bool
    """True when the stall rule stopped the run, False when k_max did."""


def minimise(
    cost_fn_batched: BatchedCost,
    lower: np.ndarray,
    upper: np.ndarray,
    params: PSOParams | None = None,
    rng: np.random.Generator | None = None,
    initial: np.ndarray | None = None,
) -> PSOResult:
    """Minimise ``cost_fn_batched`` over the box [lower, upper] (module docstring).

    cost_fn_batched maps (P, dim) → (P,) and must not modify its argument. rng: the Generator to draw
    from (default ``np.random.default_rng(params.seed)``); the result is a function of it alone.
    initial (k, dim) or None: positions that replace the first k uniform particles (clipped to the
    box; at most N_p are used).
    """
    p = params or PSOParams()
    rng = rng if rng is not None else np.random.default_rng(p.seed)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(upper < lower):
        raise ValueError("lower and upper must be 1-D of equal shape with lower <= upper")
    shape = (p.n_particles, lower.size)
    v_clamp = p.velocity_clamp * (upper - lower)

    x = lower + rng.random(shape) * (upper - lower)  # eq. 5.50
    if initial is not None:
        seeds = np.clip(np.asarray(initial, dtype=float).reshape(-1, lower.size), lower, upper)
        x[: len(seeds)] = seeds[: p.n_particles]
    vel = np.zeros(shape)
    cost = np.asarray(cost_fn_batched(x), dtype=float)
    x_p, cost_p = x.copy(), cost.copy()
    g = int(np.argmin(cost_p))
    history = [cost_p[g]]
    ramp = max(p.inertia_iterations - 1, 1)
    stall, k = 0, 0
    for k in range(1, p.max_iterations + 1):
        inertia = p.inertia_start - (p.inertia_start - p.inertia_end) * min((k - 1) / ramp, 1.0)
        r1, r2 = rng.random(shape), rng.random(shape)
        vel *= inertia
        vel += p.c1 * r1 * (x_p - x)
        vel += p.c2 * r2 * (x_p[g] - x)  # eq. 5.52
        np.clip(vel, -v_clamp, v_clamp, out=vel)
        x = x + vel  # eq. 5.54
        outside = (x < lower) | (x > upper)
        np.clip(x, lower, upper, out=x)
        vel[outside] = 0.0
        cost = np.asarray(cost_fn_batched(x), dtype=float)
        better = cost < cost_p
        x_p[better], cost_p[better] = x[better], cost[better]
        best_before = history[-1]
        g = int(np.argmin(cost_p))
        history.append(cost_p[g])
        unchanged = best_before - cost_p[g] <= p.ftol_abs + p.ftol_rel * abs(cost_p[g])
        stall = stall + 1 if unchanged and k >= p.inertia_iterations else 0
        if stall >= p.stall_iterations:
            break
    return PSOResult(x_p[g].copy(), float(cost_p[g]), k, np.array(history), stall >= p.stall_iterations)
