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
which may miss at most v_max·Δt/s of a dip between samples (0.1 m for 2 s intervals and s = 10,
0.3 m for the ≈ 6 s intervals of ``ch5_sim_problem``); ``guaranteed_clearance`` replaces the sampled
minimum with a Lipschitz lower bound between samples, so that a zero penalty proves the clearance in
continuous time. Distances are compared squared; a square root is taken only of a minimum below D.
The box of eqs. 5.46–5.47 is the PSO's bound (``cptd.design_bounds``), not a penalty.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.cptd import design_bounds, integrate, sinc, unpack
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
    guaranteed_clearance: bool = False
    """False: the distance constraint is checked at the samples only (a dip between two samples of
    up to v_max·Δt/s goes unseen). True: between consecutive samples d_k, d_{k+1} (δ = Δt/s apart)
    the distance is bounded below by (d_k + d_{k+1} − Lδ)/2, L = v_i + v_j (v_i for a fixed obstacle)
    on that interval, which holds because d is L-Lipschitz (|ḋ| ≤ |ṗ_i − ṗ_j| ≤ v_i + v_j); a zero
    penalty then proves d ≥ D in continuous time, at the price of up to Lδ/2 of conservatism."""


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
        px, py = _sampled_xy(pose0, v, w, dt, w8.samples_per_interval)  # (P, m, K) each [m]
        ex, ey = px[:, :, -1] - targets[:, 0], py[:, :, -1] - targets[:, 1]
        miss = np.sqrt(ex * ex + ey * ey)
        total = n_intervals * dt + w8.terminal_s_per_m * np.maximum(miss - w8.position_tol_m, 0.0).sum(-1)
        if yaw_star is not None:
            yaw_end = pose0[:, 2] + (w * dt[:, None, None]).sum(-1)
            err = np.abs((yaw_end - yaw_star + np.pi) % (2.0 * np.pi) - np.pi)
            total += w8.heading_s_per_rad * np.maximum(err - w8.heading_tol_rad, 0.0).sum(-1)
        s = w8.samples_per_interval
        if len(pair_i):
            dx, dy = px[:, pair_i] - px[:, pair_j], py[:, pair_i] - py[:, pair_j]  # (P, pairs, K) [m]
            d2 = dx * dx + dy * dy
            if w8.guaranteed_clearance:
                d2 = _lipschitz_floor(d2, (v[:, pair_i] + v[:, pair_j]) * (dt / s)[:, None, None], s, D)
            total += w8.collision_s_per_m * _intrusion(d2, D)
        for ox, oy in obst:
            dx, dy = px - ox, py - oy  # (P, m, K) [m]
            d2 = dx * dx + dy * dy
            if w8.guaranteed_clearance:
                d2 = _lipschitz_floor(d2, v * (dt / s)[:, None, None], s, D)
            total += w8.collision_s_per_m * _intrusion(d2, D)
        return total

    return cost


def _sampled_xy(
    pose0: np.ndarray, v: np.ndarray, w: np.ndarray, dt: np.ndarray, s: int
) -> tuple[np.ndarray, np.ndarray]:
    """x and y (P, m, n·s + 1) of ``cptd.sample_along(pose0, v, w, dt[:, None], s)``, same values to
    rounding (≈ 1e-15 m), about 3× faster: trigonometry only once per interval, not per sample.

    On an interval starting at (x_j, y_j, φ_j) with constant (v, ω), the k-th of s samples, τ = kδ,
    δ = Δt/s, β = ωδ/2, lies at (x_j, y_j) + vτ·sinc(kβ)·(cos(φ_j + kβ), sin(φ_j + kβ)) (exact arc,
    ``cptd``), and vτ·sinc(kβ) = vδ·sinc(β)·U_{k−1}(cos β) with U the Chebyshev polynomials of the
    second kind (sin kβ / sin β, no division by ω); U_k and the rotation by kβ follow by recurrence.
    Components are kept apart because (…, 2)-shaped reductions cost numpy ten times more.
    """
    s = int(s)
    if s < 1:
        raise ValueError("samples_per_interval must be >= 1")
    ends = integrate(pose0, v, w, dt[:, None])  # (P, m, n+1, 3): interval starts, exact
    delta = (dt / s)[:, None, None]
    beta = 0.5 * w * delta  # (P, m, n)
    cb, sb = np.cos(beta), np.sin(beta)
    base = v * delta * sinc(beta)  # chord of one sub-step
    x0, y0, phi = ends[..., :-1, 0], ends[..., :-1, 1], ends[..., :-1, 2]
    c, sn = np.cos(phi), np.sin(phi)
    px = np.empty((*v.shape, s))
    py = np.empty((*v.shape, s))
    u_prev, u = np.zeros_like(cb), np.ones_like(cb)  # U_{−1}, U_0
    two_cb = 2.0 * cb
    for k in range(s):
        c, sn = c * cb - sn * sb, sn * cb + c * sb  # direction φ_j + (k+1)β
        chord = base * u  # v·τ_{k+1}·sinc((k+1)β)
        px[..., k] = x0 + chord * c
        py[..., k] = y0 + chord * sn
        u_prev, u = u, two_cb * u - u_prev
    lead = v.shape[:-1]
    start_x = np.broadcast_to(np.asarray(pose0, dtype=float)[:, 0:1], (*lead, 1))
    start_y = np.broadcast_to(np.asarray(pose0, dtype=float)[:, 1:2], (*lead, 1))
    return (np.concatenate([start_x, px.reshape(*lead, -1)], -1),
            np.concatenate([start_y, py.reshape(*lead, -1)], -1))


def _lipschitz_floor(d2: np.ndarray, reach: np.ndarray, s: int, D: float) -> np.ndarray:
    """Squared lower bounds (…, K − 1) of the distance on each sub-interval (``guaranteed_clearance``).

    d2 (…, K = n·s + 1): squared sampled distances; reach (…, n): L·δ per interval [m]. Each bound
    max(0, (d_k + d_{k+1} − Lδ)/2) is returned squared, so ``_intrusion`` applies unchanged; where
    every sampled d² exceeds (D + Lδ)² no bound can fall below D and the square roots are skipped.
    """
    worst = (D + reach.max(-1)) ** 2  # (…,)
    if np.all(d2.min(-1) >= worst):
        return d2
    d = np.sqrt(d2)
    step = np.repeat(reach, s, axis=-1)  # (…, K − 1)
    floor = np.maximum(0.5 * (d[..., :-1] + d[..., 1:] - step), 0.0)
    return floor * floor


def _intrusion(d2: np.ndarray, D: float) -> np.ndarray:
    """Σ max(0, D − min_t d) over all but the first axis, from squared sampled distances d2 (P, ..., K).

    Squared distances are compared with D², and the square root is taken only of the minimum over
    the samples, so a feasible swarm costs one comparison per sample and its penalty is exactly 0.
    """
    lowest = d2.min(-1)
    gap = np.sqrt(np.minimum(lowest, D * D))  # = min_t d where it is below D, D otherwise
    return (D - gap).reshape(len(d2), -1).sum(-1)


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
    restarts: int = 2,
) -> ReconfigurationPlan:
    """Minimise ``make_objective`` with ``pso.minimise`` (default box: ``cptd.design_bounds``).

    restarts: when a run ends infeasible (penalty > 0, a swarm stuck in a colliding or short basin),
    run again at most this many times from a fresh swarm and keep the first feasible result (else
    the cheapest). Run r ≥ 1 draws from ``default_rng([seed, r])`` (seed = ``pso_params.seed``), so
    the whole call stays a function of its arguments; ``ReconfigurationPlan.pso`` is the kept run.
    """
    m = len(pose0)
    params = pso_params or PSOParams()
    cost = make_objective(pose0, targets, n_intervals, D, weights, target_yaw, obstacles)
    lower, upper = bounds if bounds is not None else design_bounds(m, n_intervals)
    best: PSOResult | None = None
    for attempt in range(max(int(restarts), 0) + 1):
        gen = rng if attempt == 0 else np.random.default_rng([params.seed, attempt])
        res = minimise(cost, lower, upper, params, gen)
        if best is None or res.cost < best.cost:
            best = res
        if _is_feasible(res, m, n_intervals):
            best = res
            break
    assert best is not None
    v, w, dt = unpack(best.x, m, n_intervals)
    poses = integrate(np.asarray(pose0, dtype=float), v, w, np.full(m, dt))
    return ReconfigurationPlan(v, w, float(dt), poses, _is_feasible(best, m, n_intervals), best)


def _is_feasible(res: PSOResult, m: int, n_intervals: int) -> bool:
    """Zero penalty: the cost equals n·Δt (to rounding)."""
    dt = float(unpack(res.x, m, n_intervals)[2])
    return bool(res.cost <= n_intervals * dt * (1 + 1e-12))


CH5_SIM_N_INTERVALS = 2
"""n for the ch5_sim problem. Assumption: with n = 3–4 about a third of the seeds ended infeasible
(penalty > 0) and compute grew to 0.6–11 s; n = 2 (2·4·2 + 1 = 17 design variables) is feasible from
every seed tried and still lets each robot bend its path once around the others."""


def ch5_sim_problem(
    n_intervals: int = CH5_SIM_N_INTERVALS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The thesis's ch5_sim reconfiguration (§5.3): ``(pose0, targets, obstacles, n_intervals, D)``.

    Four robots, all heading +x (φ = 0): the leader at the origin and the healthy followers F1
    (−2, −2), F3 (−4, −4), F4 (−4, 4). After F2's severe fault the followers take the diamond
    slots {(−2, −2), (−4, 0), (−2, 2)} in the leader's frame (``assignment.assign_slots`` on the
    followers' formation positions: F1 → (−2, −2), F3 → (−4, 0), F4 → (−2, 2)) while the leader
    drives 3 m ahead, so the world targets are those slots shifted by (3, 0): leader (3, 0),
    F1 (1, −2), F3 (−1, 0), F4 (1, 2). The faulty F2 stays at (−2, 2) as a fixed obstacle.
    D = 0.5 m (Table 5.1). Straight-line lower bound on T: max_i ‖s_i − p_i‖ / v_max = √29 / 0.5
    ≈ 10.77 s (F4).
    """
    from controllers.assignment import assign_slots

    leader_shift = np.array([3.0, 0.0])
    followers = np.array([[-2.0, -2.0], [-4.0, -4.0], [-4.0, 4.0]])  # F1, F3, F4
    diamond = np.array([[-2.0, -2.0], [-4.0, 0.0], [-2.0, 2.0]])  # leader frame (heading +x)
    slots = diamond[assign_slots(followers, diamond)]
    starts = np.vstack([[0.0, 0.0], followers])
    pose0 = np.column_stack([starts, np.zeros(len(starts))])
    targets = np.vstack([leader_shift, slots + leader_shift])
    obstacles = np.array([[-2.0, 2.0]])  # F2, stopped
    return pose0, targets, obstacles, int(n_intervals), 0.5
