"""The thesis's fault estimators and detector (§4.1, eqs. 4.3–4.33), on a motor model of eq. 4.6 form.

Motor model (eqs. 4.3–4.6). Per motor the state is (ω, i): ω the **motor-shaft** speed [rad/s]
(the rotor of Table 4.1, before the gearbox) and i the armature current [A]; the input is the
armature voltage E [V] and the output is ω. Encoders measure the wheel, so the caller feeds
y = N·ω_wheel with N = ``MotorModel.gear_ratio``. Motors are stacked block-diagonally in the wheel
order of the project, (left, right); eq. 4.6 prints (right, left), a relabelling only.

Discretisation. L_a/R_a = 0.238 mH / 2.06 Ω ≈ 0.12 ms and the electromechanical time constant
I_m R_a / K_c² ≈ 0.4 ms are far below any filter period (Ts = 0.05 s in §4.3), so forward Euler
(A = I + A_c Ts) would be violently unstable. ``discretise`` uses the exact zero-order hold, which is
exact at any Ts for a voltage held over the period: at Ts = 0.05 s, A ≈ 0 and B is the DC gain.

Fault model (eqs. 4.9–4.11). Loss of effectiveness u_F = (1 − γ) u per motor, so
x(k+1) = A x(k) + B u(k) − B U(k) γ(k) + w, U = diag(u), γ a random walk (eq. 4.12).

Two estimators of (x, γ) with the same model and step interface: the thesis's optimal two-stage filter
(:class:`TwoStageKalmanFilter`, eqs. 4.16–4.33) and the classic augmented-state filter on [x; γ]
(:class:`AugmentedStateFilter`, §4.1.2), which is filterpy's ``KalmanFilter``; with uncorrelated noises
and the same prior they give the same estimates to round-off, at different cost. :class:`FaultDetector`
turns γ̂ into detections (the robot-level monitor, ``controllers.fault.fdd.monitor``, gates what it sees).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.linalg import block_diag, expm

from controllers.qgv import MotorModel

DETECTION_THRESHOLD = 0.1
"""γ̂ above which a motor counts as faulty (assumption: ≫ the 0.0065 steady error of §4.3.2)."""
DETECTION_PERSISTENCE_STEPS = 5
"""Consecutive samples above the threshold before a detection (assumption: 0.25 s at Ts = 0.05 s; in
``DriveFaultMonitor`` consecutive *observable* samples, see ``DriveFaultMonitor.step``)."""


def motor_model(
    motor: MotorModel, n_motors: int = 2, load_inertia_kg_m2: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous (A_c, B_c, C_c) of eq. 4.5 for one motor, stacked block-diagonally (eq. 4.6).

    State (ω_1, i_1, ω_2, i_2, ...) in rad/s (motor shaft) and A; input E [V] per motor; output the
    motor-shaft speeds [rad/s]. K_c = k_t (the thesis sets k_t = k_e = K_c; Table 4.1 has equal values).

    Reflected load: on the robot the motor also accelerates the robot's mass through the gearbox and
    the wheel, so the inertia in eq. 4.3 is I = I_m + J_load/N², with J_load [kg·m²] the load's
    inertia as seen at the wheel (e.g. m r²/2 per wheel for a straight-line share of the robot mass m).
    ``load_inertia_kg_m2`` = 0 gives the bare rotor of Table 4.1.
    """
    inertia = motor.rotor_inertia_kg_m2 + load_inertia_kg_m2 / motor.gear_ratio**2
    kc, b = motor.torque_const_nm_a, motor.viscous_friction_nm_s
    ra, la = motor.resistance_ohm, motor.inductance_h
    a1 = np.array([[-b / inertia, kc / inertia], [-kc / la, -ra / la]])
    b1 = np.array([[0.0], [1.0 / la]])
    c1 = np.array([[1.0, 0.0]])
    return (block_diag(*[a1] * n_motors), block_diag(*[b1] * n_motors), block_diag(*[c1] * n_motors))


def discretise(A_c: np.ndarray, B_c: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold (A, B) of eq. 4.7 for a period Ts [s].

    exp([[A_c, B_c], [0, 0]]·Ts) = [[A, B], [0, I]]; exact for inputs held over each period.
    """
    n, m = B_c.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n], augmented[:n, n:] = A_c, B_c
    phi = expm(augmented * Ts)
    return phi[:n, :n], phi[:n, n:]


class TwoStageKalmanFilter:
    """Optimal two-stage Kalman filter of eqs. 4.16–4.33 (Keller & Darouach 1997; Zhang & Jiang 2002).

    Model: x(k+1) = A x + B u − B U γ + w^x (eq. 4.11, E_k = −B U_k of eq. 4.13), γ(k+1) = γ + w^γ
    (eq. 4.14), y(k+1) = C x(k+1) + v (eq. 4.15), with cov(w^x) = Qx, cov(w^γ) = Qγ, cov(v) = R,
    all mutually uncorrelated. The bias-free filter (x̃, P̃x) and the bias filter (γ̂, Pγ) are
    coupled through V (eqs. 4.28–4.31); x̂ = x̃ + V γ̂ (eq. 4.32).

    Equivalence. With the coupling term W Pγ Wᵀ − V Pγ Vᵀ in eq. 4.22 (the "optimal" TSKF) and
    uncorrelated noises, the filter reproduces the augmented-state Kalman filter on [x; γ]
    (:class:`AugmentedStateFilter`) exactly for any Qγ, when both start from the same prior
    (V(0) = 0, i.e. x and γ uncorrelated at k = 0); only round-off separates them.

    Initial values: x0 = 0, γ0 = 0, Px0 = Qx, Pγ0 = Qγ unless given (assumption: the thesis gives none).
    """

    def __init__(
        self,
        A: np.ndarray,
        B: np.ndarray,
        C: np.ndarray,
        Qx: np.ndarray,
        R: np.ndarray,
        Qgamma: np.ndarray,
        x0: np.ndarray | None = None,
        gamma0: np.ndarray | None = None,
        Px0: np.ndarray | None = None,
        Pgamma0: np.ndarray | None = None,
    ) -> None:
        self.A, self.B, self.C = (np.asarray(M, dtype=float) for M in (A, B, C))
        self.Qx, self.R, self.Qgamma = (np.asarray(M, dtype=float) for M in (Qx, R, Qgamma))
        n, m = self.B.shape
        self.x_tilde = np.zeros(n) if x0 is None else np.array(x0, dtype=float)
        self.gamma = np.zeros(m) if gamma0 is None else np.array(gamma0, dtype=float)
        self.Px_tilde = self.Qx.copy() if Px0 is None else np.array(Px0, dtype=float)
        self.Pgamma = self.Qgamma.copy() if Pgamma0 is None else np.array(Pgamma0, dtype=float)
        self.V = np.zeros((n, m))

    @property
    def x_hat(self) -> np.ndarray:
        """Compensated state estimate x̂ = x̃ + V γ̂ (eq. 4.32): (ω [rad/s], i [A]) per motor."""
        return self.x_tilde + self.V @ self.gamma

    @property
    def P(self) -> np.ndarray:
        """Covariance of x̂, P̃x + V Pγ Vᵀ (eq. 4.33)."""
        return self.Px_tilde + self.V @ self.Pgamma @ self.V.T

    def step(
        self, u: np.ndarray, y: np.ndarray, known: np.ndarray | None = None, E: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One filter cycle: u the commanded voltages [V] held over [k, k+1], y the speeds [rad/s] at k+1.

        Optional, for a model with more inputs than u: ``known`` (state units) a known additive term of
        the state equation, x(k+1) = A x + B u + E_k γ + known + w (e.g. a modelled load through its input
        matrix; it shifts the prediction, eq. 4.21, only), and ``E`` the fault matrix E_k of eq. 4.13
        (n × m), −B diag(u) by default.

        Returns (x̂(k+1|k+1), γ̂(k+1|k+1)).
        """
        A, B, C = self.A, self.B, self.C
        u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
        # Coupling, time update (eqs. 4.28–4.30); E_k = −B U_k, U_k = diag(u_k) (eqs. 4.11, 4.13).
        W = A @ self.V + (-B @ np.diag(u) if E is None else np.asarray(E, dtype=float))  # eq. 4.28
        Pgamma_pred = self.Pgamma + self.Qgamma  # eq. 4.17
        V_pred = W @ self.Pgamma @ np.linalg.inv(Pgamma_pred)  # eq. 4.29
        H = C @ V_pred  # eq. 4.30
        # Bias-free state, time update (eqs. 4.21–4.22); γ̂(k+1|k) = γ̂(k|k) (eq. 4.16).
        x_pred = A @ self.x_tilde + B @ u + W @ self.gamma - V_pred @ self.gamma  # eq. 4.21
        if known is not None:
            x_pred = x_pred + np.asarray(known, dtype=float)
        Px_pred = A @ self.Px_tilde @ A.T + self.Qx + W @ self.Pgamma @ W.T - V_pred @ Pgamma_pred @ V_pred.T  # 4.22
        # Residual and its covariance (eqs. 4.26–4.27).
        r = y - C @ x_pred  # eq. 4.26
        S = C @ Px_pred @ C.T + self.R  # eq. 4.27
        # Bias-free state, measurement update (eqs. 4.23–4.25).
        Kx = Px_pred @ C.T @ np.linalg.inv(S)  # eq. 4.24
        self.x_tilde = x_pred + Kx @ r  # eq. 4.23
        self.Px_tilde = (np.eye(len(x_pred)) - Kx @ C) @ Px_pred  # eq. 4.25
        # Bias (fault) estimator, measurement update (eqs. 4.18–4.20).
        Kg = Pgamma_pred @ H.T @ np.linalg.inv(H @ Pgamma_pred @ H.T + S)  # eq. 4.19
        self.gamma = self.gamma + Kg @ (r - H @ self.gamma)  # eq. 4.18
        self.Pgamma = (np.eye(len(self.gamma)) - Kg @ H) @ Pgamma_pred  # eq. 4.20
        self.V = V_pred - Kx @ H  # eq. 4.31
        return self.x_hat, self.gamma.copy()  # eq. 4.32


class FaultEstimator(Protocol):
    """What the robot-level monitor needs of a filter of (x, γ) (eqs. 4.11–4.15)."""

    def step(
        self, u: np.ndarray, y: np.ndarray, known: np.ndarray | None = None, E: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]: ...


class AugmentedStateFilter:
    """The augmented-state Kalman filter (ASKF, §4.1.2) on z = [x; γ]: filterpy's ``KalmanFilter``.

    Same model, prior and ``step`` as :class:`TwoStageKalmanFilter`: x(k+1) = A x + B u + E_k γ + known
    + w^x, γ(k+1) = γ + w^γ, y = C x + v, with F = [[A, E_k], [0, I]] set each step (E_k = −B diag(u) by
    default), Q = blkdiag(Qx, Qγ), H = [C, 0]. Selectable as the diagnosis filter (``fdd_filter: askf``),
    and the independent reference the two-stage filter is tested against. Cost: one (n+m)-state update
    with an (n+m)² covariance instead of the two-stage filter's n- and m-state ones.
    """

    def __init__(
        self,
        A: np.ndarray,
        B: np.ndarray,
        C: np.ndarray,
        Qx: np.ndarray,
        R: np.ndarray,
        Qgamma: np.ndarray,
        Px0: np.ndarray | None = None,
        Pgamma0: np.ndarray | None = None,
    ) -> None:
        self.A, self.B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
        n, m = self.B.shape
        self.n = n
        from filterpy.kalman import KalmanFilter  # here: it pulls in scipy.stats (~0.8 s, -X importtime)

        kf = KalmanFilter(dim_x=n + m, dim_z=C.shape[0], dim_u=n)
        kf.x = np.zeros(n + m)
        kf.P = block_diag(Qx if Px0 is None else Px0, Qgamma if Pgamma0 is None else Pgamma0)
        kf.Q = block_diag(Qx, Qgamma)
        kf.R = np.array(R, dtype=float)
        kf.H = np.hstack([C, np.zeros((C.shape[0], m))])
        kf.B = np.vstack([np.eye(n), np.zeros((m, n))])  # the known drive term B u (+ known) as the input
        self.kf = kf

    @property
    def x_hat(self) -> np.ndarray:
        """State estimate (ω [rad/s], i [A]) per motor."""
        return self.kf.x[: self.n].copy()

    @property
    def gamma(self) -> np.ndarray:
        """γ̂ per motor."""
        return self.kf.x[self.n :].copy()

    def step(
        self, u: np.ndarray, y: np.ndarray, known: np.ndarray | None = None, E: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One cycle, as :meth:`TwoStageKalmanFilter.step`: returns (x̂(k+1|k+1), γ̂(k+1|k+1))."""
        u = np.asarray(u, dtype=float)
        n, m = self.B.shape
        E_k = -self.B @ np.diag(u) if E is None else np.asarray(E, dtype=float)
        self.kf.F = np.block([[self.A, E_k], [np.zeros((m, n)), np.eye(m)]])
        drive = self.B @ u if known is None else self.B @ u + np.asarray(known, dtype=float)
        self.kf.predict(u=drive)
        self.kf.update(np.asarray(y, dtype=float))
        return self.x_hat, self.gamma


class FaultDetector:
    """Flags motor i when γ̂_i > threshold for ``persistence_steps`` consecutive samples.

    Detection is latched: a motor is reported once, at the sample that completes the run, and its
    time t [s] is kept in ``detection_times``, until ``rearm`` (an alarm the supervisor dismissed).
    The persistence rejects single-sample spikes of γ̂. A NaN sample carries no information: it
    neither extends nor breaks the run (−inf breaks it).
    """

    def __init__(
        self, threshold: float = DETECTION_THRESHOLD, persistence_steps: int = DETECTION_PERSISTENCE_STEPS
    ) -> None:
        if persistence_steps < 1:
            raise ValueError("persistence_steps must be at least 1")
        self.threshold = threshold
        self.persistence_steps = persistence_steps
        self._run: np.ndarray | None = None
        self.detection_times: dict[int, float] = {}

    def update(self, gamma_hat: np.ndarray, t: float) -> list[int]:
        """Feed γ̂ at time t [s] (NaN: no information, the run holds); return the indices of motors newly
        detected as faulty."""
        g = np.asarray(gamma_hat, dtype=float)
        run = np.zeros(g.shape, dtype=int) if self._run is None else self._run
        self._run = np.where(np.isnan(g), run, np.where(g > self.threshold, run + 1, 0))
        new = [i for i in np.flatnonzero(self._run >= self.persistence_steps) if i not in self.detection_times]
        for i in new:
            self.detection_times[int(i)] = t
        return [int(i) for i in new]

    def run_length(self, i: int) -> int:
        """Samples in motor i's current run above the threshold (0 before the first update)."""
        return 0 if self._run is None else int(self._run[int(i)])

    def rearm(self, i: int) -> None:
        """Let motor i be detected again, from a fresh persistence run (its alarm was dismissed)."""
        self.detection_times.pop(int(i), None)
        if self._run is not None:
            self._run[int(i)] = 0
