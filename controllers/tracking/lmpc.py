"""Linear MPC on the feedback-linearised robot (thesis §3.2.2, eqs. 3.21–3.27), solved with OSQP.

Problem (condensed over the control moves). With the error z_e = z − z_ref and the input deviation
δu = u − ü_ref (the reference acceleration is fed forward), the error obeys z_e(k+1) = A z_e(k) + B δu(k)
(eq. 3.21 with (A, B) from ``discrete_double_integrator``). The cost is

    J = Σ_{i=1}^{N_p} z_e(k+i)ᵀ Q_i z_e(k+i) + Σ_{i=0}^{N_p−1} δu(k+i)ᵀ R δu(k+i)     (eqs. 3.22, 3.24)

with Q_i = Q, except Q_{N_p} = Ω (the DARE solution) for the terminal-cost variant of eq. 3.27.

Horizons (Table 3.1: p = 5, c = 2; docs/decisions.md, "horizons"). p is the prediction horizon N_p; c is the
control horizon N_c, read as move blocking: the decision variables are the N_c moves δu(k), …, δu(k+N_c−1), and
the last is held for the rest of the prediction horizon, δu(k+i) = δu(k+N_c−1) for i ≥ N_c. Every input that acts
inside the prediction horizon is penalised by R (R̂ of eq. 3.24 has N_p blocks). With the predictions
ẑ = Φ z_e + Γ M U (eq. 3.25; M the blocking matrix, U the moves), J = ½UᵀHU + fᵀU + c with
H = 2(MᵀΓᵀQ̂ΓM + MᵀR̂M), f = 2MᵀΓᵀQ̂Φ z_e (eq. 3.26) and c = z_eᵀΦᵀQ̂Φ z_e, which ``MPCSolution.cost`` includes so
that J → 0 as the error vanishes (Fig. 3.9). No terminal set constraint (the thesis gives no 𝒵); with move
blocking, Ω does not by itself give Theorem 3.3's guarantee. Constraints: every move in the box
δu ∈ [u_min − ü_ref(k), u_max − ü_ref(k)] (bounds on the total input, the current ü_ref over the whole horizon).

Solver. The Hessian and the constraint matrix (identity) are constant: OSQP is set up once in the constructor;
each ``solve`` updates q (and l, u when bounds are passed) in three arrays refilled in place, warm-starts from
the previous solution and calls OSQP's compiled solver object (``OSQP._solver``, what ``osqp.OSQP.update`` /
``solve`` wrap) directly, with one numpy product (f = F z_e and W z_e) and Python floats otherwise; J is OSQP's
objective ½UᵀHU + fᵀU plus z_eᵀ W z_e (why: docs/decisions.md, "the LMPC's solver call").

Only the status ``"solved"`` is accepted. Any other (``"solved inaccurate"``, ``"maximum iterations reached"``,
infeasible, …) returns the fallback: the unconstrained optimum U = −H⁻¹f clipped to the bounds, with
``fallback=True`` (the caller logs ``solver_fallback``), and re-seeds the warm start with it.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from operator import gt, mul
from typing import Any, NamedTuple

import numpy as np
import osqp
import scipy.linalg
import scipy.sparse as sp

DEFAULT_OSQP_SETTINGS: Mapping[str, Any] = {
    "verbose": False,
    "warm_starting": True,
    "polishing": False,
    "eps_abs": 1e-6,
    "eps_rel": 1e-6,
    "check_termination": 5,
    "max_iter": 4000,
}
"""OSQP settings. With 2·N_c = 4 variables and a warm start, ADMM needs about 15 iterations
(≈ 3 µs inside OSQP) at eps = 1e-6, so tight tolerances cost nothing (the per-step wall time, ≈ 6 µs
with the direct calls of the module docstring, is mostly the call overhead). Polishing is off (no gain
for a box QP at this eps); checking termination every 5 iterations instead of 25 stops as soon as
converged."""


class MPCSolution(NamedTuple):
    """Result of one MPC step."""

    u: tuple[float, ...]
    """First move δu(k|k), (m,) [m/s²]."""
    cost: float
    """J at the returned moves, including the constant term (eq. 3.22); units of the weighted squares."""
    status: str
    """OSQP status string."""
    solve_time_s: float
    """Wall time of the OSQP update and solve [s]."""
    fallback: bool
    """True when the status was not "solved" and the clipped unconstrained optimum was returned."""


def _prediction_matrices(A: np.ndarray, B: np.ndarray, n_pred: int) -> tuple[np.ndarray, np.ndarray]:
    """Φ = [A; A²; …; A^{N_p}] and the lower block-triangular Γ with blocks A^{i−j}B (eq. 3.25)."""
    n, m = B.shape
    powers = [np.eye(n)]
    for _ in range(n_pred):
        powers.append(A @ powers[-1])
    phi = np.vstack(powers[1:])
    gamma = np.zeros((n * n_pred, m * n_pred))
    for i in range(n_pred):
        for j in range(i + 1):
            gamma[i * n : (i + 1) * n, j * m : (j + 1) * m] = powers[i - j] @ B
    return phi, gamma


def _blocking_matrix(m: int, n_pred: int, n_ctrl: int) -> np.ndarray:
    """M with û = M U: move j acts at steps j (j < N_c − 1) and N_c − 1 … N_p − 1 (the last, held)."""
    blocks = np.zeros((n_pred, n_ctrl))
    blocks[np.arange(n_pred), np.minimum(np.arange(n_pred), n_ctrl - 1)] = 1.0
    return np.kron(blocks, np.eye(m))


class LinearMPC:
    """Condensed linear MPC of eqs. 3.21–3.27 (see the module docstring for the formulation).

    A (n, n), B (n, m): discrete model. Q (n, n) ≻ 0, R (m, m) ≻ 0: weights. horizon_pred N_p ≥ 1,
    horizon_ctrl 1 ≤ N_c ≤ N_p. u_min, u_max (m,): default bounds on each move δu. terminal_cost:
    weight the last predicted state by the DARE solution Ω (eq. 3.27). osqp_settings: overrides of
    ``DEFAULT_OSQP_SETTINGS``.
    """

    def __init__(
        self,
        A: np.ndarray,
        B: np.ndarray,
        Q: np.ndarray,
        R: np.ndarray,
        horizon_pred: int,
        horizon_ctrl: int,
        u_min: np.ndarray,
        u_max: np.ndarray,
        terminal_cost: bool = False,
        osqp_settings: Mapping[str, Any] | None = None,
    ) -> None:
        if not 1 <= horizon_ctrl <= horizon_pred:
            raise ValueError(f"need 1 <= horizon_ctrl <= horizon_pred, got {horizon_ctrl}, {horizon_pred}")
        A, B, Q, R = (np.asarray(M_, dtype=float) for M_ in (A, B, Q, R))
        m = B.shape[1]
        self.terminal_weight = scipy.linalg.solve_discrete_are(A, B, Q, R) if terminal_cost else Q
        """Weight of z_e(k+N_p|k): Ω from the DARE when terminal_cost (eq. 3.27), else Q."""

        phi, gamma = _prediction_matrices(A, B, horizon_pred)
        blocking = _blocking_matrix(m, horizon_pred, horizon_ctrl)
        q_hat = scipy.linalg.block_diag(*([Q] * (horizon_pred - 1) + [self.terminal_weight]))
        r_hat = np.kron(np.eye(horizon_pred), R)
        g = gamma @ blocking
        self.hessian = 2.0 * (g.T @ q_hat @ g + blocking.T @ r_hat @ blocking)
        """H of eq. 3.26 over the N_c moves, dense (m·N_c, m·N_c)."""
        self._f_gain = 2.0 * g.T @ q_hat @ phi  # f = F z_e
        self._const_gain = phi.T @ q_hat @ phi  # c = z_eᵀ W z_e
        self._unconstrained_gain = -np.linalg.solve(self.hessian, self._f_gain)  # U* = K z_e

        self._m = m
        self._n_ctrl = horizon_ctrl
        self._lo = list(map(float, u_min)) * horizon_ctrl  # bounds of the decision variables (every move)
        self._hi = list(map(float, u_max)) * horizon_ctrl
        if any(lo > hi for lo, hi in zip(self._lo, self._hi)):
            raise ValueError(f"u_min {u_min} exceeds u_max {u_max}")
        # the same matrices as rows of Python floats for ``solve`` (module docstring, "Per-step arithmetic")
        self._fw = np.vstack([self._f_gain, self._const_gain])  # [F; W]: f = F z_e and W z_e in one product
        self._h_rows = self.hessian.tolist()
        self.solver = osqp.OSQP()
        """The OSQP problem, set up once here; ``solve`` only updates its vectors."""
        self.solver.setup(
            sp.triu(self.hessian, format="csc"),
            np.zeros(m * horizon_ctrl),
            sp.identity(m * horizon_ctrl, format="csc"),
            np.array(self._lo),
            np.array(self._hi),
            **{**DEFAULT_OSQP_SETTINGS, **(osqp_settings or {})},
        )
        self._compiled = self.solver._solver
        """OSQP's compiled solver object, called directly by ``solve`` (module docstring)."""
        self._vectors = (np.zeros(len(self._lo)), np.zeros(len(self._lo)), np.zeros(len(self._lo)))
        """q, l, u handed to OSQP's update, refilled by each ``solve`` (numpy arrays: OSQP takes them whole)."""

    def linear_term(self, z_err: np.ndarray) -> np.ndarray:
        """f(k) of eq. 3.26 for the error z_e = z − z_ref, shape (m·N_c,)."""
        return self._f_gain @ np.asarray(z_err, dtype=float)

    def solve(
        self, z_err: Sequence[float], u_lo: Sequence[float] | None = None, u_hi: Sequence[float] | None = None
    ) -> MPCSolution:
        """Optimal first move δu(k|k) for the error z_e = z − z_ref (4,) [m, m/s].

        u_lo, u_hi (m,): bounds on every move for this step [m/s²] (e.g. u_min − ü_ref); the
        constructor's u_min, u_max when omitted. Raises ValueError if u_lo > u_hi anywhere.
        """
        fw = self._fw.dot(z_err)
        n = len(self._lo)
        q, lo_vec, hi_vec = self._vectors
        q[:] = fw[:n]  # f (eq. 3.26), into the array OSQP reads (it converts a list element by element)
        constant = sum(map(mul, z_err, fw[n:].tolist()))  # z_eᵀ W z_e
        lo = self._lo if u_lo is None else list(map(float, u_lo)) * self._n_ctrl  # the same bounds on every move
        hi = self._hi if u_hi is None else list(map(float, u_hi)) * self._n_ctrl
        if any(map(gt, lo, hi)):  # OSQP would reject the update and silently keep the old bounds
            raise ValueError(f"u_lo {lo[: self._m]} exceeds u_hi {hi[: self._m]}")
        lo_vec[:], hi_vec[:] = lo, hi
        start = time.perf_counter()
        self._compiled.update_data_vec(q=q, l=lo_vec, u=hi_vec)  # direct calls: module docstring
        self._compiled.solve()
        solve_time = time.perf_counter() - start
        info = self._compiled.info
        status = info.status
        fallback = status != "solved"
        if fallback:
            f = q.tolist()
            moves = list(map(min, map(max, self._unconstrained_gain.dot(z_err).tolist(), lo), hi))
            self.solver.warm_start(x=np.array(moves), y=np.zeros(len(moves)))
            objective = sum(map(mul, moves, (0.5 * sum(map(mul, row, moves)) + fi for row, fi in zip(self._h_rows, f))))
        else:
            moves = list(map(min, map(max, self._compiled.solution.x.tolist(), lo), hi))
            objective = info.obj_val  # ½UᵀHU + fᵀU at OSQP's solution (the clip moves U by ≤ eps)
        return MPCSolution(tuple(moves[: self._m]), objective + constant, status, solve_time, fallback)
