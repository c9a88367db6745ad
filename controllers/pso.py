"""Global-best particle swarm optimisation (thesis §5.2.4, eqs. 5.50–5.54, Table 5.1, Remark 5.2).

Why here and not pyswarms: the reconfiguration objective (``controllers.reconfiguration``) is
evaluated for the whole swarm in one batched numpy call (P particles × robots × samples), one call
per iteration instead of P Python-level calls; the thesis's
stopping rule (Remark 5.2: the best cost has not changed for 20 consecutive iterations) is not one of
pyswarms' termination criteria; the run is a pure function of (objective, bounds, params, Generator),
so a seed reproduces it bit for bit; and it has no side effects (no logging, reporters or progress
bars) in the controller's loop. About 60 lines: no dependency is worth that.

Algorithm (one iteration k = 1 … k_max):

    v ← w_k v + c1 r1 (x_p − x) + c2 r2 (x_G − x)            (eq. 5.52, r1, r2 ~ U(0, 1) per entry)
    v ← clip(v, −v_clamp, v_clamp)                             (velocity clamping)
    x ← x + v                                                  (eq. 5.54)
    x ← clip(x, lower, upper), v ← 0 where x was clipped       (bound handling)

Initial positions are uniform in the box (eq. 5.50), initial velocities zero (§5.2.4, Step 2).
Inertia: eq. 5.53 as printed, (w_max − (w_max − w_min)/k_max)·k, grows with k; the usual linear
decrease from 0.9 to 0.4 is used (SPEC §3), w_k = w_start − (w_start − w_end)·min((k − 1)/(K − 1), 1),
over K = ``inertia_iterations`` = 100 rather than k_max = 2000 (see that field: with the stall rule of
Remark 5.2 a ramp over k_max would stop the swarm in its exploratory phase).
Velocity clamp: v_clamp = ``velocity_clamp`` · (upper − lower) per coordinate (0.5 by default;
assumption: the common choice of a fraction of the range; it keeps the w ≈ 0.9 phase, where
c1 = c2 = 2 is not second-order stable, from flinging particles from wall to wall).
Bound handling: an "absorbing wall": a coordinate that leaves the box is put on the bound and its
velocity set to zero, so the box of eqs. 5.46–5.47 holds for every evaluated particle and the
optimum may lie on a bound (v = v_max is the time-optimal input).
Stopping (Remark 5.2): the best cost "has not changed" in an iteration when it improved by at most
ftol_abs + ftol_rel·|best| (defaults 1e-9 and 1e-6: changes below a millionth are numerical noise
for a cost in seconds); the run stops after ``stall_iterations`` = 20 such consecutive iterations, or
at k_max = 2000 (Table 5.1).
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
    inertia_iterations: int = 100
    """Length of the linear 0.9 → 0.4 ramp (module docstring). Assumption: k_max = 2000 would keep
    w ≈ 0.9 for hundreds of iterations, where the swarm with c1 = c2 = 2 does not settle and the
    20-iteration stall rule stops it while still exploring (measured: cost 0.3–1.3 instead of < 1e-5
    on the bowl of the tests)."""
    stall_iterations: int = 20
    """Stop after this many consecutive iterations without change of the best cost (Remark 5.2)."""
    ftol_abs: float = 1e-9
    """Absolute part of "no change" (module docstring), in the cost's unit."""
    ftol_rel: float = 1e-6
    """Relative part of "no change" (module docstring)."""
    velocity_clamp: float = 0.5
    """|v| per coordinate ≤ this fraction of (upper − lower). Assumption (module docstring)."""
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
    """Best cost after initialisation and after each iteration (iterations + 1,)."""
    converged: bool
    """True when the stall rule stopped the run, False when k_max did."""


def minimise(
    cost_fn_batched: BatchedCost,
    lower: np.ndarray,
    upper: np.ndarray,
    params: PSOParams | None = None,
    rng: np.random.Generator | None = None,
) -> PSOResult:
    """Minimise ``cost_fn_batched`` over the box [lower, upper] (module docstring).

    cost_fn_batched maps (P, dim) → (P,) and must not modify its argument. rng: the Generator to draw
    from (default ``np.random.default_rng(params.seed)``); the result is a function of it alone.
    """
    p = params or PSOParams()
    rng = rng if rng is not None else np.random.default_rng(p.seed)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(upper < lower):
        raise ValueError("lower and upper must be 1-D of equal shape with lower <= upper")
    shape = (p.n_particles, lower.size)
    v_clamp = p.velocity_clamp * (upper - lower)

    x = lower + rng.random(shape) * (upper - lower)  # eq. 5.50
    vel = np.zeros(shape)
    cost = np.asarray(cost_fn_batched(x), dtype=float)
    x_p, cost_p = x.copy(), cost.copy()
    g = int(np.argmin(cost_p))
    history = [cost_p[g]]
    stall, k = 0, 0
    for k in range(1, p.max_iterations + 1):
        inertia = p.inertia_start - (p.inertia_start - p.inertia_end) * min((k - 1) / max(p.inertia_iterations - 1, 1), 1.0)
        r1, r2 = rng.random(shape), rng.random(shape)
        vel = inertia * vel + p.c1 * r1 * (x_p - x) + p.c2 * r2 * (x_p[g] - x)  # eq. 5.52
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
        stall = stall + 1 if unchanged else 0
        if stall >= p.stall_iterations:
            break
    return PSOResult(x_p[g].copy(), float(cost_p[g]), k, np.array(history), stall >= p.stall_iterations)
