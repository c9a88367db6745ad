"""Time-optimal formation reconfiguration as a penalised CPTD problem (thesis §5.2.2–5.2.4).

Design vector x = [Ω_1 … Ω_m, Δt] (``controllers.reconfiguration.cptd``); the cost of eq. 5.51 with the
constraints of eqs. 5.47–5.49 written as exact (non-squared) penalties:

    J = n·Δt                                                       (eq. 5.45) [s]
      + ρ_p Σ_i max(0, ‖p_i(T) − s_i‖ − tol_p)                      (terminal slot, eq. 5.48)
      + ρ_φ Σ_i max(0, |wrap(φ_i(T) − φ_i*)| − tol_φ)               (terminal heading, optional)
      + ρ_c Σ_{i<j} max(0, D − d̲_ij)                                (collisions, eqs. 5.38–5.39, 5.51)
      + ρ_c Σ_{i,o} max(0, D_o − d̲_io)                              (fixed obstacles, e.g. a stopped robot)

evaluated at the fastest time scaling of x (``cptd.time_scaled``: same paths and distance profiles, σ/λ and λ·Δt
with some input at its bound; same minimisers, ``docs/decisions.md``, "time scaling"). The penalty is exactly zero
when every constraint holds, so a feasible particle costs T = n·Δt of its scaling. Before the scaling each robot's
v is replaced by the nearest v ending exactly on its slot for the particle's ω and Δt (``cptd.reaching``;
``docs/decisions.md``, "terminal slots"); one that would need v < 0 misses, priced by the terminal penalty. The
slots s_i are absolute world positions (the leader's: its own end point), as the assignment of §4.2.2 hands them
over; eq. 5.48 fixes them relative to the leader. tol_p makes "at the slot" attainable by a stochastic search;
ρ_p must exceed 1/v_max = 2 s/m, the time a metre of terminal error would save, to prefer zero error.

Distance along the whole trajectory (eq. 5.39; ``docs/decisions.md``, "collision constraint"): each interval is
cut into s = ``samples_per_interval`` sub-steps of δ = Δt/s; with |r̈| ≤ a = v_i|ω_i| + v_j|ω_j| for
r = p_i − p_j, d̲_ij = min over sub-steps of (closest approach to 0 of the chord between its end samples) − a·δ²/8
is a lower bound of min_t d_ij(t), exact for straight motion and low by at most a·δ²/4: a zero penalty proves
d_ij(t) ≥ D for all t ∈ [0, T].

Implementation: one batched call per swarm, particles on the last (contiguous) axis, headings by rotation
recurrences (two trigonometric calls per robot and interval, none per sample); work arrays reused per swarm size
(``docs/decisions.md``, "planner work arrays") make the objective unsafe to call from two threads at once; it
never modifies its argument and returns a new array.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.numerics import wrap_angles
from controllers.reconfiguration.cptd import (
    arc_particles,
    design_bounds,
    integrate,
    reaching,
    sample_along,
    time_scaled,
    unpack,
)
from controllers.reconfiguration.pso import PSOParams, PSOResult, minimise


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
    solve_terminal_v: bool = True
    """Each robot's v solved for its slot before the cost is evaluated (``cptd.reaching``, module
    docstring); False: the slot is reached only through the terminal penalty (the thesis's eq. 5.51)."""
    samples_per_interval: int = 4
    """s: sub-steps per interval of the distance bound (module docstring). Assumption: s = 4 keeps the
    conservatism a·δ²/8 ≤ 2.4 cm for δ = 5.5 s/4 at a = 0.1 m/s². Measured on ch5_sim (n = 2, 300
    particles, one core): 0.48 / 0.67 / 1.10 ms per swarm evaluation for s = 2 / 4 / 8, and the same
    T (±0.2 %, 6 seeds) because no distance constraint is active there (≥ 1.03 m); on ch5_exp it is."""


class ReconfigurationObjective:
    """The batched cost of the module docstring; ``make_objective`` builds it."""

    def __init__(
        self,
        pose0: np.ndarray,
        targets: np.ndarray,
        n_intervals: int,
        D: float,
        weights: ReconfigurationWeights,
        target_yaw: np.ndarray | None,
        obstacles: np.ndarray,
        bounds: tuple[np.ndarray, np.ndarray],
        body_offset_m: float = 0.0,
        obstacle_distance_m: np.ndarray | None = None,
    ) -> None:
        self.pose0, self.targets, self.n, self.D, self.w8 = pose0, targets, int(n_intervals), float(D), weights
        self.yaw_star, self.obstacles = target_yaw, obstacles
        self.lower, self.upper = bounds
        self.m = len(pose0)
        self.s = int(weights.samples_per_interval)
        if self.s < 1:
            raise ValueError("samples_per_interval must be >= 1")
        i, j = np.triu_indices(self.m, 1)
        self.pairs = [(int(a), int(b)) for a, b in zip(i, j)]
        self.q = len(self.pairs) + self.m * len(obstacles)
        self.cos0, self.sin0 = np.cos(pose0[:, 2])[:, None], np.sin(pose0[:, 2])[:, None]
        self.b = float(body_offset_m)
        d_obst = np.full(len(obstacles), self.D) if obstacle_distance_m is None else obstacle_distance_m
        self.d_obst = d_obst
        self.required = np.concatenate([np.full(len(self.pairs), self.D), np.tile(d_obst, self.m)])[:, None]
        self._work: dict[int, dict[str, np.ndarray]] = {}

    def _buffers(self, p: int) -> dict[str, np.ndarray]:
        """Work arrays for a swarm of p particles, allocated on first use (module docstring)."""
        work = self._work.get(p)
        if work is None:
            k = self.n * self.s + 1
            work = {
                "x": np.empty((self.m, k, p)),
                "y": np.empty((self.m, k, p)),
                "rx": np.empty((self.q, k, p)),
                "ry": np.empty((self.q, k, p)),
            }
            for name in ("ux", "uy", "t1", "t2", "t3"):
                work[name] = np.empty((self.q, k - 1, p))
            work["x"][:, 0], work["y"][:, 0] = self.pose0[:, 0:1], self.pose0[:, 1:2]
            if self.b:  # the body centres the distance constraint is on, b behind q along the heading
                work["bx"], work["by"] = np.empty((self.m, k, p)), np.empty((self.m, k, p))
                work["bx"][:, 0] = self.pose0[:, 0:1] - self.b * self.cos0
                work["by"][:, 0] = self.pose0[:, 1:2] - self.b * self.sin0
            self._work[p] = work
        return work

    def design(self, x: np.ndarray) -> np.ndarray:
        """The design the cost of particles x (P, m·n·2 + 1) is evaluated at: v solved for the slots
        (``ReconfigurationWeights.solve_terminal_v``), then the fastest time scaling."""
        x = np.asarray(x, dtype=float).reshape(-1, self.lower.size)
        if self.w8.solve_terminal_v:
            x = reaching(x, self.pose0, self.targets, self.lower, self.upper)
        return time_scaled(x, self.lower, self.upper)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        m, n, s, w8 = self.m, self.n, self.s, self.w8
        x = self.design(x)
        p = len(x)
        work = self._buffers(p)
        sigma = x[:, :-1].reshape(p, m, n, 2)
        dt = x[:, -1]
        v = np.ascontiguousarray(sigma[..., 0].transpose(1, 2, 0))  # (m, n, P) [m/s]
        w = np.ascontiguousarray(sigma[..., 1].transpose(1, 2, 0))  # (m, n, P) [rad/s]
        delta = dt / s  # sub-step [s]
        beta = w * (0.5 * delta)  # half the turn of a sub-step [rad]
        sb, cb = np.sin(beta), np.cos(beta)
        sinc = np.ones_like(beta)
        np.divide(sb, beta, out=sinc, where=beta != 0.0)
        chord = v * delta * sinc  # sub-step chord (cptd.integrate) [m]
        c2, s2 = 1.0 - 2.0 * sb * sb, 2.0 * sb * cb  # rotation by 2β
        px, py = work["x"], work["y"]
        b = self.b
        c, sn = np.broadcast_to(self.cos0, (m, p)), np.broadcast_to(self.sin0, (m, p))
        col = 0
        for j in range(n):  # heading φ_j → first chord direction φ_j + β → … → φ_{j+1}
            c, sn = c * cb[:, j] - sn * sb[:, j], sn * cb[:, j] + c * sb[:, j]
            for k in range(s):
                np.add(px[:, col], chord[:, j] * c, out=px[:, col + 1])
                np.add(py[:, col], chord[:, j] * sn, out=py[:, col + 1])
                if b:  # the heading at the sample: the chord's direction turned on by β
                    work["bx"][:, col + 1] = px[:, col + 1] - b * (c * cb[:, j] - sn * sb[:, j])
                    work["by"][:, col + 1] = py[:, col + 1] - b * (sn * cb[:, j] + c * sb[:, j])
                col += 1
                if k + 1 < s:
                    c, sn = c * c2[:, j] - sn * s2[:, j], sn * c2[:, j] + c * s2[:, j]
            c, sn = c * cb[:, j] - sn * sb[:, j], sn * cb[:, j] + c * sb[:, j]
        ex, ey = px[:, -1] - self.targets[:, 0:1], py[:, -1] - self.targets[:, 1:2]
        miss = np.sqrt(ex * ex + ey * ey)
        total = n * dt + w8.terminal_s_per_m * np.maximum(miss - w8.position_tol_m, 0.0).sum(0)
        if self.yaw_star is not None:
            yaw_end = self.pose0[:, 2:3] + (w * dt).sum(1)
            err = np.abs(wrap_angles(yaw_end - self.yaw_star[:, None]))
            total += w8.heading_s_per_rad * np.maximum(err - w8.heading_tol_rad, 0.0).sum(0)
        if self.q and b:  # body centres: |c̈| ≤ v|ω| + b·ω² on an interval of constant inputs
            total += w8.collision_s_per_m * self._intrusion(
                work, work["bx"], work["by"], v * np.abs(w) + b * w * w, delta
            )
        elif self.q:
            total += w8.collision_s_per_m * self._intrusion(work, px, py, v * np.abs(w), delta)
        return total

    def _intrusion(
        self, work: dict[str, np.ndarray], px: np.ndarray, py: np.ndarray, acc: np.ndarray, delta: np.ndarray
    ) -> np.ndarray:
        """Σ over pairs and obstacles of max(0, D − d̲) (D_o for an obstacle) (P,) [m] (module docstring).

        px, py (m, K, P): sampled positions; acc (m, n, P): v·|ω| [m/s²]; delta (P,): sub-step [s].
        """
        rx, ry, ux, uy, t1, t2, t3 = (work[k] for k in ("rx", "ry", "ux", "uy", "t1", "t2", "t3"))
        n, s, p = self.n, self.s, px.shape[-1]
        curv = np.empty((self.q, n, p))  # a of each pair and interval [m/s²]
        q = 0
        for i, j in self.pairs:
            np.subtract(px[i], px[j], out=rx[q])
            np.subtract(py[i], py[j], out=ry[q])
            np.add(acc[i], acc[j], out=curv[q])
            q += 1
        for i in range(self.m):
            for ox, oy in self.obstacles:
                np.subtract(px[i], ox, out=rx[q])
                np.subtract(py[i], oy, out=ry[q])
                curv[q] = acc[i]
                q += 1
        ax, ay = rx[:, :-1], ry[:, :-1]  # segment starts A, segment vectors U = B − A
        np.subtract(rx[:, 1:], ax, out=ux)
        np.subtract(ry[:, 1:], ay, out=uy)
        np.multiply(ux, ux, out=t1)
        np.multiply(uy, uy, out=t2)
        np.add(t1, t2, out=t1)  # |U|²
        np.multiply(ax, ux, out=t2)
        np.multiply(ay, uy, out=t3)
        np.add(t2, t3, out=t2)  # A·U
        np.divide(t2, t1, out=t2, where=t1 > 0.0)  # −τ of the closest point A + τU (A·U = 0 where U = 0)
        np.clip(t2, -1.0, 0.0, out=t2)
        np.multiply(t2, ux, out=t3)
        np.subtract(ax, t3, out=t3)
        np.multiply(t3, t3, out=t3)
        np.multiply(t2, uy, out=t1)
        np.subtract(ay, t1, out=t1)
        np.multiply(t1, t1, out=t1)
        np.add(t1, t3, out=t1)  # squared closest approach per sub-step
        closest = np.sqrt(t1.reshape(self.q, n, s, p).min(2))  # (Q, n, P) [m]
        curv *= delta * delta / 8.0
        lowest = (closest - curv).min(1)  # d̲ (Q, P) [m]
        return np.maximum(self.required - lowest, 0.0).sum(0)


def make_objective(
    pose0: np.ndarray,
    targets: np.ndarray,
    n_intervals: int,
    D: float,
    weights: ReconfigurationWeights | None = None,
    target_yaw: np.ndarray | None = None,
    obstacles: np.ndarray | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
    body_offset_m: float = 0.0,
    obstacle_distance_m: np.ndarray | None = None,
) -> ReconfigurationObjective:
    """The batched cost (P, m·n·2 + 1) → (P,) [s] of the module docstring.

    pose0 (m, 3): start poses (x [m], y [m], φ [rad]); targets (m, 2): slots [m]; n_intervals: n;
    D: safety distance [m] (Table 5.1: 0.5 m); target_yaw (m,) [rad] or None (heading free);
    obstacles (k, 2) [m] or None: fixed points every robot keeps D from; bounds: the box of the
    time scaling (default ``cptd.design_bounds(m, n_intervals)``); body_offset_m b [m]: the distance
    constraint holds between the points b behind each robot's q along its heading (its body centre,
    ``controllers.reconfiguration.footprint``) instead of between the q (b = 0, the thesis's point robots); the bound on
    the relative acceleration becomes v|ω| + b·ω² per robot; obstacle_distance_m (k,) [m] or None: D_o, the
    distance each obstacle is kept at (default D; e.g. a box's circumradius plus a robot's body radius).
    """
    pose0 = np.asarray(pose0, dtype=float)
    targets = np.asarray(targets, dtype=float)
    m = len(pose0)
    if targets.shape != (m, 2):
        raise ValueError(f"targets must be ({m}, 2), got {targets.shape}")
    yaw_star = None if target_yaw is None else np.asarray(target_yaw, dtype=float)
    obst = np.zeros((0, 2)) if obstacles is None else np.asarray(obstacles, dtype=float).reshape(-1, 2)
    box = bounds if bounds is not None else design_bounds(m, n_intervals)
    d_obst = None if obstacle_distance_m is None else np.asarray(obstacle_distance_m, dtype=float).reshape(len(obst))
    w8 = weights or ReconfigurationWeights()
    return ReconfigurationObjective(pose0, targets, n_intervals, D, w8, yaw_star, obst, box, body_offset_m, d_obst)


TRAJECTORY_PERIOD_S = 0.01
"""Time step of ``ReconfigurationPlan.trajectory``: a robot at v_max moves 5 mm per step, so the
sampled ``min_distance_m`` is within 1 cm of the continuous minimum."""


@dataclass(frozen=True)
class ReconfigurationPlan:
    """The optimised piecewise-constant inputs (eqs. 5.41–5.43) and what they do, per robot.

    To execute: robot i holds (v[i, j], w[i, j]) during [j·Δt, (j+1)·Δt), j = 0 … n−1, then stops
    (eq. 5.43). ``pso.history`` is the best cost after each iteration (Fig. 5.10).
    """

    v: np.ndarray
    """(m, n) linear velocities [m/s], interval by interval."""
    w: np.ndarray
    """(m, n) turn rates [rad/s]."""
    dt_s: float
    """Δt [s]; T = n·Δt."""
    poses: np.ndarray
    """(m, n+1, 3) poses at the interval ends (``cptd.integrate``) [m, m, rad]."""
    t_s: np.ndarray
    """(K,) times of ``trajectory`` [s], 0 … T, ``TRAJECTORY_PERIOD_S`` apart or less (every interval
    end included)."""
    trajectory: np.ndarray
    """(m, K, 3) planned poses at ``t_s`` (exact, ``cptd.integrate``) [m, m, rad]."""
    min_distance_m: float
    """Smallest distance over ``trajectory`` between two robots or a robot and an obstacle [m] (between
    body centres with ``body_offset_m``; an obstacle's less D_o − D; inf when there is no pair); ≥ D when
    ``feasible`` (the objective's bound guarantees it)."""
    feasible: bool
    """True when the penalty is zero (cost equals n·Δt)."""
    pso: PSOResult
    """The optimiser's result of the kept run (cost history, iterations); its x is the design before
    time scaling (``cptd.time_scaled``), v, w and dt_s are after."""

    @property
    def duration_s(self) -> float:
        """T = n·Δt [s] (eq. 5.40)."""
        return self.v.shape[1] * self.dt_s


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
    body_offset_m: float = 0.0,
    obstacle_distance_m: np.ndarray | None = None,
) -> ReconfigurationPlan:
    """Minimise ``make_objective`` with ``pso.minimise`` (default box: ``cptd.design_bounds``).

    The swarm is uniform in the box (eq. 5.50) except its first particle, ``cptd.arc_particles``
    (feasible-first seed: the swarm starts from a plan that reaches every slot; measured effect in
    ``controllers/reconfiguration/pso.py``). restarts: when a run ends infeasible or stopped without improving on its
    initial swarm (the stall rule can end a run at the seed before the contracted swarm finds a better
    plan), run again at most this many times from a fresh swarm and keep the cheapest feasible result
    (else the cheapest). Run r ≥ 1 draws from
    ``default_rng([seed, r])`` (seed = ``pso_params.seed``), so the call is a function of its
    arguments.
    """
    pose0 = np.asarray(pose0, dtype=float)
    m = len(pose0)
    params = pso_params or PSOParams()
    lower, upper = bounds if bounds is not None else design_bounds(m, n_intervals)
    cost = make_objective(
        pose0,
        targets,
        n_intervals,
        D,
        weights,
        target_yaw,
        obstacles,
        (lower, upper),
        body_offset_m,
        obstacle_distance_m,
    )
    seed = arc_particles(pose0, targets, n_intervals, lower, upper)
    best: PSOResult | None = None
    for attempt in range(max(int(restarts), 0) + 1):
        gen = rng if attempt == 0 else np.random.default_rng([params.seed, attempt])
        res = minimise(cost, lower, upper, params, gen, initial=seed)
        feasible = _is_feasible(res, cost)
        if best is None or (feasible, -res.cost) > (_is_feasible(best, cost), -best.cost):
            best = res
        if feasible and res.cost < res.history[0]:
            break
    assert best is not None
    v, w, dt_scaled = unpack(cost.design(best.x)[0], m, n_intervals)
    dt = float(dt_scaled)
    t, trajectory, body = _sampled(pose0, v, w, dt, n_intervals, body_offset_m)
    return ReconfigurationPlan(
        v,
        w,
        dt,
        integrate(pose0, v, w, np.full(m, dt)),
        t,
        trajectory,
        _constraint_distance(body, obstacles, obstacle_distance_m, D),
        _is_feasible(best, cost),
        best,
    )


def design_min_distance(x: np.ndarray, cost: ReconfigurationObjective) -> float:
    """``ReconfigurationPlan.min_distance_m`` of any optimiser's particle x on ``cost`` (at ``cost.design(x)``),
    sampled as ``plan`` samples its own (``twin bench`` compares optimisers on it)."""
    v, w, dt = unpack(cost.design(x)[0], cost.m, cost.n)
    body = _sampled(cost.pose0, v, w, float(dt), cost.n, cost.b)[2]
    return _constraint_distance(body, cost.obstacles, cost.d_obst, cost.D)


def _sampled(
    pose0: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float, n_intervals: int, body_offset_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A design's times (K,) [s], poses (m, K, 3) and body centres (m, K, 2) [m], ``TRAJECTORY_PERIOD_S``
    apart or less."""
    m = len(pose0)
    steps = max(1, math.ceil(dt / TRAJECTORY_PERIOD_S))
    xy = sample_along(pose0, v, w, np.full(m, dt), steps)  # (m, K, 2)
    yaw = pose0[:, 2:3] + np.concatenate([np.zeros((m, 1)), np.cumsum(np.repeat(w * (dt / steps), steps, 1), 1)], 1)
    t = np.arange(n_intervals * steps + 1) * (dt / steps)
    body = xy - body_offset_m * np.stack([np.cos(yaw), np.sin(yaw)], -1)
    return t, np.concatenate([xy, yaw[..., None]], -1), body


def _constraint_distance(
    body: np.ndarray, obstacles: np.ndarray | None, obstacle_distance_m: np.ndarray | None, D: float
) -> float:
    obst = np.zeros((0, 2)) if obstacles is None else np.asarray(obstacles, dtype=float).reshape(-1, 2)
    return _min_distance(body, obst, None if obstacle_distance_m is None else np.asarray(obstacle_distance_m) - D)


def _min_distance(xy: np.ndarray, obstacles: np.ndarray, excess_m: np.ndarray | None = None) -> float:
    """Smallest robot–robot or robot–obstacle distance over sampled positions xy (m, K, 2) [m]; an
    obstacle's less its ``excess_m`` (D_o − D), so that the result is ≥ D exactly when every constraint holds."""
    i, j = np.triu_indices(len(xy), 1)
    gaps = [np.linalg.norm(xy[i] - xy[j], axis=-1).min()] if len(i) else []
    if len(obstacles):
        excess = np.zeros(len(obstacles)) if excess_m is None else excess_m
        gaps.append((np.linalg.norm(xy[:, :, None] - obstacles, axis=-1) - excess).min())
    return float(min(gaps)) if gaps else math.inf


def _is_feasible(res: PSOResult, cost: ReconfigurationObjective) -> bool:
    """Zero penalty: the cost equals n·Δt of the design it was evaluated at (to rounding)."""
    dt = float(cost.design(res.x)[0, -1])
    return bool(res.cost <= cost.n * dt * (1 + 1e-12))
