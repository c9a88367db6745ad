"""Fault detection and diagnosis with a two-stage Kalman filter (thesis §4.1, eqs. 4.1–4.33).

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

On the robot (``DriveFaultMonitor``) the filter runs on ``robot_drive_model`` with a known wheel load
(``wheel_load_torque`` + ``caster_load_torque``); its γ̂ feeds the detector, and the monitor's output
is a diagnosis: the median of the filter's observable γ̂, restarted at a detection.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np
from filterpy.kalman import KalmanFilter
from scipy.linalg import block_diag, expm

from controllers.caster import CASTER_AXIS_BEHIND_Q_M, CASTER_TRAIL_M, CasterModel
from controllers.low_level import HALF_AXLE_M, WHEEL_RADIUS_M, MotorModel, body_velocity

DETECTION_THRESHOLD = 0.1
"""γ̂ above which a motor counts as faulty (assumption: ≫ the 0.0065 steady error of §4.3.2)."""
DETECTION_PERSISTENCE_STEPS = 5
"""Consecutive samples above the threshold before a detection (assumption: 0.25 s at Ts = 0.05 s; in
``DriveFaultMonitor`` consecutive *observable* samples, see ``DriveFaultMonitor.step``)."""
QX_DEFAULT = 0.01
R_DEFAULT = 0.01
QGAMMA_DEFAULT = 0.001
MIN_VOLTS = 1.5
"""Observability gate [V] of ``DriveFaultMonitor`` (assumption, sized by the load-model spread)."""
INPUT_DELAY_S = 0.02
"""Command → motor latency [s] the robot-level filter models: the lab radio's 20 ms (``twin.radio``,
an identifiable link property); with the ideal (0 ms) link the estimates are as accurate (measured)."""
STARTUP_S = 1.0
"""Detection off for this long [s] after a robot's first command (assumption: caster swing-round)."""
SLIP_M_S = 0.2
"""Odometry–pose disagreement [m/s] taken as slip or contact (fault-free runs: 99th percentile 0.1)."""
SLIP_HOLD_S = 1.0
"""Detection off for this long [s] after slip or a misaligned caster (assumption: the transient of a
collision)."""
CASTER_MISALIGNMENT_RAD = math.pi / 2
"""Caster gate [rad] (90°): the misalignment of ``controllers.caster.CasterModel`` above which the caster
points more than sideways to its travel, i.e. swings round (a reversal: 160°; lab chatter: below 64°)."""
GAMMA_MARGIN = 0.3
"""Physical-range gate: γ̂ outside (−0.3, 1.3) on any motor means the model does not hold (assumption)."""
DIAGNOSIS_SAMPLES = 60
"""Observable samples (3 s of driven motor at Ts = 0.05 s) whose median γ̂ is the diagnosis output of
``DriveFaultMonitor``. After a detection the window restarts from the 5 samples of the detecting run, so
its length sets only the noise of the settled estimate, not the response to the fault. Measured on
ch4_exp2_degraded (lab; filter replayed on the logs of seeds 0–7): 10 samples leave excursions beyond
0.02 up to 5 s after the fault, 20 or more none; the steady error (``twin.metrics.fdd_metrics``) is at
most 0.0060 / 0.0064 / 0.0060 / 0.0032 / 0.0032 for 20 / 30 / 40 / 60 / 80 samples: the per-period
γ̂ errors are correlated over seconds (the follower's motion), so shorter windows follow them."""
RANGE_HOLD_S = 0.5
"""Detection off for this long [s] after γ̂ left the physical range: the filter's estimate carries the
excursion for a few periods (ch3_exp3_cluttered, lab, seed 0: after −0.79 on a wheel reversing at
2 rad/s, γ̂ decayed 0.22, 0.17, 0.13, 0.10 over 0.2 s, enough for a false alarm)."""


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
    (``augmented_reference_filter``) exactly for any Qγ, when both start from the same prior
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

    def step(self, u: np.ndarray, y: np.ndarray, known: np.ndarray | None = None,
             E: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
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


def augmented_reference_filter(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    Qx: np.ndarray,
    R: np.ndarray,
    Qgamma: np.ndarray,
    Px0: np.ndarray | None = None,
    Pgamma0: np.ndarray | None = None,
) -> KalmanFilter:
    """The augmented-state Kalman filter (ASKF, §4.1.2) on z = [x; γ], as a ``filterpy`` filter.

    F depends on u (F = [[A, −B diag(u)], [0, I]]), so call ``set_augmented_transition(kf, A, B, u)``
    before each ``predict(u=u)``, then ``update(y)``. Q = blkdiag(Qx, Qγ), H = [C, 0], same default
    prior as ``TwoStageKalmanFilter``. An independent reference for testing the two-stage filter.
    """
    n, m = B.shape
    kf = KalmanFilter(dim_x=n + m, dim_z=C.shape[0], dim_u=m)
    kf.x = np.zeros(n + m)
    kf.P = block_diag(Qx if Px0 is None else Px0, Qgamma if Pgamma0 is None else Pgamma0)
    kf.Q = block_diag(Qx, Qgamma)
    kf.R = np.array(R, dtype=float)
    kf.H = np.hstack([C, np.zeros((C.shape[0], m))])
    kf.B = np.vstack([B, np.zeros((m, m))])
    set_augmented_transition(kf, A, B, np.zeros(m))
    return kf


def set_augmented_transition(kf: KalmanFilter, A: np.ndarray, B: np.ndarray, u: np.ndarray) -> None:
    """Set the ASKF's F = [[A, −B diag(u)], [0, I]] for the input u [V] of this step (eq. 4.13)."""
    n, m = B.shape
    kf.F = np.block([[A, -B @ np.diag(u)], [np.zeros((m, n)), np.eye(m)]])


class FaultDetector:
    """Flags motor i when γ̂_i > threshold for ``persistence_steps`` consecutive samples.

    Detection is latched: a motor is reported once, at the sample that completes the run, and its
    time t [s] is kept in ``detection_times``, until ``rearm`` (an alarm the supervisor dismissed).
    The persistence rejects single-sample spikes of γ̂. A NaN sample carries no information: it
    neither extends nor breaks the run (−inf breaks it).
    """

    def __init__(self, threshold: float = DETECTION_THRESHOLD,
                 persistence_steps: int = DETECTION_PERSISTENCE_STEPS) -> None:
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


# ------------------------------------------------------------------------------- robot-level FDD
# The QGV of models/qgv/README.md (mass properties computed by trimesh): 11.4 kg; centre of mass 0.110 m
# behind the axle midpoint q; yaw inertia 0.315 kg·m² about the centre of mass; each drive wheel
# 1.209e-3 kg·m² about its axle.
QGV_MASS_KG = 11.4
QGV_YAW_INERTIA_Q_KG_M2 = 0.315 + 11.4 * 0.110**2
"""Yaw inertia about q (parallel axis): the robot turns about q, its lateral velocity being zero there."""
QGV_WHEEL_INERTIA_KG_M2 = 1.209e-3
QGV_COM_BEHIND_Q_M = 0.110
TURN_RESISTANCE_NM = 0.52
"""T_c of ``wheel_load_torque``: yaw torque [N·m] of tyre and caster scrub at |ω| ≫ ω_s (identified)."""
TURN_RESISTANCE_RATE_RAD_S = 0.12
"""ω_s of ``wheel_load_torque`` [rad/s]: yaw rate at which the scrub torque reaches tanh(1) of T_c."""


def wheel_inertia_matrix(
    mass_kg: float = QGV_MASS_KG,
    yaw_inertia_kg_m2: float = QGV_YAW_INERTIA_Q_KG_M2,
    wheel_inertia_kg_m2: float = QGV_WHEEL_INERTIA_KG_M2,
    half_axle_m: float = 0.20,
    wheel_radius_m: float = 0.078,
) -> np.ndarray:
    """The robot's inertia as seen by the two wheels [kg·m²], (left, right), from its kinetic energy.

    With v = r(ω_L + ω_R)/2 and ω = r(ω_R − ω_L)/(2h) (eqs. 2.5–2.6), ½ m v² + ½ I_q ω² + ½ J_w Σω_i²
    = ½ ω_wᵀ M ω_w with M = m r²/4 [[1, 1], [1, 1]] + I_q r²/(4h²) [[1, −1], [−1, 1]] + J_w I.
    For the QGV the two couplings nearly cancel (m r²/4 = 0.0173, I_q r²/4h² = 0.0172 kg·m²), so the
    wheels are almost decoupled, each with ≈ 0.036 kg·m² (the bare wheel and rotor: 1.4e-3).
    """
    r2 = wheel_radius_m**2
    lin = mass_kg * r2 / 4.0
    rot = yaw_inertia_kg_m2 * r2 / (4.0 * half_axle_m**2)
    return np.array([[lin + rot, lin - rot], [lin - rot, lin + rot]]) + wheel_inertia_kg_m2 * np.eye(2)


def wheel_load_torque(
    wheel_speed_rad_s: np.ndarray,
    mass_kg: float = QGV_MASS_KG,
    com_behind_q_m: float = QGV_COM_BEHIND_Q_M,
    turn_resistance_nm: float = TURN_RESISTANCE_NM,
    turn_resistance_rate_rad_s: float = TURN_RESISTANCE_RATE_RAD_S,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> np.ndarray:
    """Load torque [N·m] on each wheel (left, right) beyond the inertia M of ``wheel_inertia_matrix``.

    Positive opposes forward rotation: M ω̇_w = N K_c i − N² b ω_w − τ_load. From the wheel speeds
    ω_w [rad/s] (v, ω by eqs. 2.5–2.6):

    * centre of mass e behind q (rigid-body terms of the nonholonomic model, absent from M): the
      forward force m e ω² [N] that keeps the centre of mass on its circle, and the yaw torque
      −m e v ω [N·m] (the wheels then need less yaw torque in a forward turn);
    * turning resistance T_c tanh(ω/ω_s) [N·m]: tyre and caster scrub on the floor, a smooth Coulomb
      torque against the yaw rate, identified on the physics twin (fault-free ch3 runs and
      ``spin_in_place``, truth currents and speeds): T_c = 0.52 N·m, ω_s = 0.12 rad/s, no dependence
      on v; 0 on straight lines (``openloop_step``).

    Split between the wheels: force F → r F/2 each, yaw torque T → ∓ r T/(2h) (left, right).
    """
    w = np.asarray(wheel_speed_rad_s, dtype=float)
    v, om = body_velocity(w[0], w[1], half_axle_m, wheel_radius_m)
    force = mass_kg * com_behind_q_m * om**2
    yaw = -mass_kg * com_behind_q_m * v * om + turn_resistance_nm * np.tanh(om / turn_resistance_rate_rad_s)
    return _on_wheels(force, yaw, half_axle_m, wheel_radius_m)


def _on_wheels(force: float, yaw: float, half_axle_m: float, wheel_radius_m: float) -> np.ndarray:
    """Load torque [N·m] on each wheel (left, right) of a forward force F [N] and a yaw torque T [N·m]
    opposing the drive: r F/2 each, ∓ r T/(2h)."""
    r, h = wheel_radius_m, half_axle_m
    return np.array([r * force / 2.0 - r * yaw / (2.0 * h), r * force / 2.0 + r * yaw / (2.0 * h)])


CASTER_SWIVEL_DAMPING_NM_S = 0.01
"""c_s: viscous damping of the caster's swivel [N·m·s/rad] (models/qgv/README.md; assumption there: it damps
shimmy)."""


def caster_load_torque(
    swivel_rad: float,
    swivel_rate_rad_s: float,
    damping_nm_s: float = CASTER_SWIVEL_DAMPING_NM_S,
    axis_behind_q_m: float = CASTER_AXIS_BEHIND_Q_M,
    trail_m: float = CASTER_TRAIL_M,
    half_axle_m: float = HALF_AXLE_M,
    wheel_radius_m: float = WHEEL_RADIUS_M,
) -> np.ndarray:
    """Load torque [N·m] on each wheel (left, right) from the caster swinging round its swivel.

    The swivel (angle δ [rad] to the body's axis, 0 trailing straight behind, rate δ̇ [rad/s]) is
    damped, c_s δ̇ [N·m]; the only force that can turn it is the floor's lateral force on the caster
    wheel, a trail e behind the axis: F_n = −c_s δ̇ / e along n = (−sin δ, cos δ) (body axes; the
    swivel's inertia, ≈ 2e-4 kg·m², is neglected). Applied at the contact c = (−d − e cos δ, −e sin δ)
    (d: axis behind q), it loads the drive with

        F = −c_s δ̇ sin δ / e   [N]   (forward),   T = −c_s δ̇ (d cos δ + e) / e   [N·m]   (yaw),

    split between the wheels as in ``wheel_load_torque``. With the chatter of a slow lab follower
    (ω ±0.5 rad/s period to period; ch4_exp2_degraded, F2 after the fault, MuJoCo's swivel joint: |δ|
    95th percentile 56–60°, |δ̇| 99th percentile 4.2–4.4 rad/s, seeds 0–2) T reaches ±0.4 N·m, as much
    as the whole scrub torque T_c. Measured on the physics twin (ch4_exp2_degraded, seeds 0–2, all
    robots, truth currents, speeds and swivel angles, 50 ms periods): the yaw-load residual of
    ``wheel_load_torque`` regresses on T with slope 0.98 (correlation 0.60), and subtracting T cuts its
    std by 20 % (0.139 → 0.111 N·m; the rest is white from period to period).
    """
    f_n = -damping_nm_s * swivel_rate_rad_s / trail_m
    force = f_n * math.sin(swivel_rad)
    yaw = f_n * (axis_behind_q_m * math.cos(swivel_rad) + trail_m)
    return _on_wheels(force, yaw, half_axle_m, wheel_radius_m)


class DriveModel(NamedTuple):
    """Discrete drive model of ``robot_drive_model``: x(k+1) = A x + B u(k) + B_prev u(k−1) + G τ_load,
    y = C x, with u the motor volts [V] and τ_load the wheel loads [N·m] (left, right)."""

    A: np.ndarray
    B: np.ndarray
    B_prev: np.ndarray
    C: np.ndarray
    G: np.ndarray


def robot_drive_model(
    motor: MotorModel, Ts: float, load_inertia: np.ndarray | None = None, input_delay_s: float = 0.0
) -> DriveModel:
    """Discrete model of the two drive motors of a robot, for the period-averaged encoder speed.

    Continuous model: eqs. 4.3–4.5 per motor, I ω̇ = K_c i − b ω − τ_load/N and L_a i̇ = E − K_c ω − R_a i,
    with ω the **motor-shaft** speed, where the inertia is the 2×2 matrix I_m I + M/N² (M the robot's
    inertia at the wheels, ``wheel_inertia_matrix``) instead of the bare rotor: on the robot the motors
    accelerate 11.4 kg, which makes the mechanical time constant ≈ 84 ms instead of 0.4 ms. τ_load [N·m]
    is the wheel-side load (``wheel_load_torque``), reaching the motor through the ideal N:1 gear.

    Measurement: the encoder speed of period k is the count difference over the period divided by Ts,
    i.e. the **mean** speed over the period, not the speed at its end (at Ts = 0.05 s < 84 ms the two
    differ by up to 30 % after a step). The state is therefore augmented with that mean:
    x = (ω_L, ω_R, i_L, i_R, ω̄_L, ω̄_R), ω̄(k+1) = (1/Ts)∫_k^{k+1} ω dt, which is an exact linear
    function of (ω(k), i(k), E(k)) under a zero-order hold (``discretise`` on the model with the
    integrals z = ∫ω appended, reset each period). y = N·(encoder speed) = ω̄.

    Input delay d = ``input_delay_s`` (0 ≤ d < Ts): the volts commanded at k reach the motors d later
    (the radio link), so over [k, k + 1] the motors see u(k − 1) for d, then u(k): exactly
    B_prev = Φ(Ts − d) Γ(d) and B = Γ(Ts − d), with Φ, Γ the ZOH matrices of the continuous model.
    τ_load is held over the whole period (G = Γ_τ(Ts)).
    """
    if not 0.0 <= input_delay_s < Ts:
        raise ValueError(f"input_delay_s must be in [0, Ts), got {input_delay_s!r}")
    M = wheel_inertia_matrix() if load_inertia is None else np.asarray(load_inertia, dtype=float)
    n = motor.gear_ratio
    J = motor.rotor_inertia_kg_m2 * np.eye(2) + M / n**2
    Jinv = np.linalg.inv(J)
    kc, b = motor.torque_const_nm_a, motor.viscous_friction_nm_s
    ra, la = motor.resistance_ohm, motor.inductance_h
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    # continuous states (ω, i, z = ∫ω); inputs (E, τ_load)
    A_c = np.block([[-b * Jinv, kc * Jinv, Z2], [-kc / la * I2, -ra / la * I2, Z2], [I2, Z2, Z2]])
    B_c = np.block([[Z2, -Jinv / n], [I2 / la, Z2], [Z2, Z2]])
    phi, gam = discretise(A_c, B_c, Ts)
    phi_late, gam_late = discretise(A_c, B_c, Ts - input_delay_s)
    gam_early = discretise(A_c, B_c, input_delay_s)[1] if input_delay_s > 0.0 else np.zeros_like(gam)
    scale = np.diag([1.0, 1.0, 1.0, 1.0, 1.0 / Ts, 1.0 / Ts])  # z(k+1)/Ts = ω̄; z(k) = 0 each period
    A = scale @ phi
    A[:, 4:] = 0.0
    return DriveModel(A=A, B=scale @ gam_late[:, :2], B_prev=scale @ phi_late @ gam_early[:, :2],
                      C=np.hstack([np.zeros((2, 4)), I2]), G=scale @ gam[:, 2:])


class DriveFaultMonitor:
    """Per-robot FDD on the ground station: the two-stage filter on ``robot_drive_model`` + a detector.

    Each control period ``step(u, wheel_speed, t, pose)`` takes the terminal volts the ground station
    believes it commanded over the period that just ended (``DriverModel.voltage`` of its duty), the
    encoder speeds (wheel side, rad/s, mean over that period) and, optionally, the robot's own pose
    estimate of the previous control instant, and returns (the diagnosis γ̂, newly detected wheels).

    Model (beyond the thesis's eq. 4.6): the robot's inertia reflected to the motors, the period-mean
    encoder speed, the radio latency ``input_delay_s`` between command and motor, and a known wheel load
    G τ_load over the period: ``wheel_load_torque`` at the period's measured mean wheel speeds plus
    ``caster_load_torque`` of the caster's swing over the period (``controllers.caster.CasterModel``
    driven by the same odometry). Qx, R, Qγ are the thesis's values (§4.3).

    Why the load is evaluated over the period that was measured, not at the filter's speed estimate at
    its start (until issue 5): a slow lab follower's yaw rate jumps by ~0.3 rad/s from one period to the
    next (ω commands chattering under mocap noise), so the scrub torque T_c tanh(ω/ω_s), which saturates
    at 0.2 rad/s, is often of the wrong sign at the start of the period; the encoders measure the
    period's mean speeds to 7.7e-4 rad/s, so evaluating the load there adds no noise worth the name.
    Measured on ch4_exp2_degraded (lab, seeds 0, 1, 2; F2's left motor at γ = 0.38, replaying the
    filter on the runs' logs): over F2's driven periods (≥ 1.5 V) of the last 10 s, mean γ̂ 0.400 /
    0.408 / 0.401 → 0.374 / 0.384 / 0.382 with both changes (caster term alone: 0.381 / 0.389 / 0.387;
    measured speeds alone: 0.395 / 0.405 / 0.398), and the fraction of samples within 0.02 of the
    truth from 15 s on 0.28 / 0.27 / 0.30 → 0.72 / 0.70 / 0.69. With the load of the physics twin
    itself (truth currents and accelerations) and the truth volts the residual std of γ̂ is 0.010;
    what remains here is mostly the 1 % radio loss: the driver then holds the last duty while the
    filter believes the new one (up to 1 V for a period), a spike of γ̂ that decays over ~0.2 s.

    Detection gates: motor i's γ̂ is passed to the ``FaultDetector`` only while all hold:

    * observability: |E_i| ≥ ``min_volts`` this and the previous period. γ enters only through
      B·diag(u)·γ, so a load-model error δτ moves γ̂ by δτ/(k|E|) (k = N K_c/R_a = 0.456 N·m/V at the
      wheel): at 1.5 V the 0.1 N·m spread of the identified scrub torque stays below half the threshold.
      A period below it carries no information on γ: the persistence run *holds* (neither counts
      nor breaks), unless the motor's command changed sign since the run's last observable sample or
      is zero; then it breaks. A reversal passes through zero speed, where the scrub and the caster
      reverse (see ``RANGE_HOLD_S``): held across one, a healthy motor's run in the fault-free lab
      sweep reached 4 of the 5 samples (ch5_exp_pso, seed 2, F3's left motor). Until issue 5
      every such period broke the run, so a slow motor chattering about the gate was detected late
      (ch4_exp2_degraded, seeds 0, 1, 2: 0.90 / 1.60 / 0.25 s → 0.50 / 1.05 / 0.25 s, replayed;
      fault-free lab sweep of ``tests/twin/test_fdd_loop.py``: longest run of a healthy motor 3 samples
      either way);
    * start-up: at least ``startup_s`` since the first non-zero command (the caster swings round and
      the robots may start touching; neither is in the model);
    * no slip: odometry and the pose estimate agree within ``slip_m_s`` (forward and lateral speed of
      q, h × yaw rate); after a disagreement detection stays off for ``hold_s``. A collision or a robot
      pushed along a wall stalls or drags its wheels like a large γ would, but moves the body unlike
      the wheels; a loss of effectiveness leaves the wheels rolling;
    * caster aligned: the caster of ``controllers.caster.CasterModel``, driven by odometry, within
      ``caster_rad`` of its direction of travel; after a misalignment detection stays off for
      ``hold_s``. A caster swinging round drags sideways, a torque the motor model does not have;
    * physical range: every γ̂ of the robot within (−``gamma_margin``, 1 + ``gamma_margin``); γ ∈ [0, 1]
      by definition (eq. 4.9), so an estimate far outside says the model does not hold this period;
      detection stays off for ``range_hold_s`` after it.

    The gates other than observability break the run: the model does not hold there.

    Diagnosis output. The filter's own γ̂ (eq. 4.18; ``gamma_tskf``) is what the detector sees; ``step``
    returns the *diagnosis*: per motor, the median of the filter's γ̂ over its last
    ``diagnosis_samples`` observable samples (all gates open), held while there are none, and restarted
    at a detection from the samples of the run that completed it (a loss of effectiveness is a step,
    eq. 4.9: the estimate after the change uses only data after it). Why: γ is constant after the
    fault, while the per-period γ̂ carries (i) the model error of low-volt periods, where γ is barely
    observable and γ̂ wanders (±0.1 on F2's left motor in ch4_exp2_degraded, driven ≥ 1.5 V only a
    third of the time), (ii) the spikes of lost radio packets, (iii) white residuals of the contact
    forces; the observable samples reject (i), the median (ii), the window averages (iii). The
    supervisor's decision and the run's metrics use the diagnosis; detection is unchanged by it.
    ``diagnosis_samples`` = 0 returns the filter's γ̂.
    """

    def __init__(self, motor: MotorModel, Ts: float, Qx: float = QX_DEFAULT, R: float = R_DEFAULT,
                 Qgamma: float = QGAMMA_DEFAULT, min_volts: float = MIN_VOLTS,
                 detector: FaultDetector | None = None, input_delay_s: float = INPUT_DELAY_S,
                 startup_s: float = STARTUP_S, slip_m_s: float = SLIP_M_S, hold_s: float = SLIP_HOLD_S,
                 gamma_margin: float = GAMMA_MARGIN, caster_rad: float = CASTER_MISALIGNMENT_RAD,
                 range_hold_s: float = RANGE_HOLD_S, diagnosis_samples: int = DIAGNOSIS_SAMPLES) -> None:
        if diagnosis_samples < 0:
            raise ValueError("diagnosis_samples must be >= 0")
        self.gear, self.Ts = motor.gear_ratio, Ts
        self.model = m = robot_drive_model(motor, Ts, input_delay_s=input_delay_s)
        self.filter = TwoStageKalmanFilter(m.A, m.B, m.C, Qx * np.eye(6), R * np.eye(2), Qgamma * np.eye(2))
        self.detector = FaultDetector() if detector is None else detector
        self.min_volts, self.startup_s, self.gamma_margin = min_volts, startup_s, gamma_margin
        self.range_hold_s = range_hold_s
        self._t_out_of_range = -np.inf
        self.slip_m_s, self.hold_s = slip_m_s, hold_s
        self.caster, self.caster_rad = CasterModel(Ts), caster_rad
        self.slip = 0.0
        """Odometry–estimate disagreement of the last step [m/s] (0 without a pose)."""
        self.gamma_tskf = np.zeros(2)
        """The two-stage filter's γ̂ of the last step (eq. 4.18), what the detector sees."""
        self.observable = np.zeros(2, dtype=bool)
        """Per motor: every detection gate was open in the last step."""
        self.diagnosis_samples = diagnosis_samples
        self._diagnosis = np.zeros(2)
        self._window: list[deque[float]] = [deque(maxlen=max(diagnosis_samples, 1)) for _ in range(2)]
        self._run: list[list[float]] = [[], []]  # filter γ̂ of each motor's current persistence run
        self._run_sign = np.zeros(2)  # sign of the command at each motor's last observable sample
        self._u_prev = np.zeros(2)
        self._speed_prev = np.zeros(2)
        self._yaw_prev: float | None = None
        self._t_moving: float | None = None
        self._t_unmodelled = -np.inf  # last slip or caster misalignment [s]

    def step(self, u: np.ndarray, wheel_speed: np.ndarray, t: float,
             pose: tuple[float, float, float] | None = None) -> tuple[np.ndarray, list[int]]:
        """One period: u [V] (left, right), wheel_speed [rad/s], t [s]; ``pose`` = (ẋ, ẏ [m/s], yaw [rad])
        of q from the robot's own estimate at t − Ts. Returns (diagnosis γ̂, indices of newly detected
        motors)."""
        u = np.asarray(u, dtype=float)
        wheel_speed = np.asarray(wheel_speed, dtype=float)
        m = self.model
        swivel = self.caster.swivel_rad
        misaligned = self.caster.step(*(float(c) for c in body_velocity(*wheel_speed))) > self.caster_rad
        swing = math.remainder(self.caster.swivel_rad - swivel, 2.0 * math.pi) / self.Ts  # δ̇ [rad/s]
        load = wheel_load_torque(wheel_speed) + caster_load_torque(swivel + swing * self.Ts / 2.0, swing)
        known = m.B_prev @ self._u_prev + m.G @ load
        E = -(m.B @ np.diag(u) + m.B_prev @ np.diag(self._u_prev))  # eq. 4.13 with the delayed input
        _, gamma = self.filter.step(u, self.gear * wheel_speed, known, E)
        self.gamma_tskf = gamma.copy()
        self.slip = self._slip(wheel_speed, pose)
        if self.slip > self.slip_m_s or misaligned:
            self._t_unmodelled = t
        if self._t_moving is None and np.any(u != 0.0):
            self._t_moving = t
        driven = (np.abs(u) >= self.min_volts) & (np.abs(self._u_prev) >= self.min_volts)
        valid = np.full(2, self._t_moving is not None and t - self._t_moving >= self.startup_s)
        valid &= t - self._t_unmodelled >= self.hold_s
        if not np.all((gamma > -self.gamma_margin) & (gamma < 1.0 + self.gamma_margin)):
            self._t_out_of_range = t
        valid &= t - self._t_out_of_range >= self.range_hold_s
        self.observable = gate = driven & valid
        sign = np.sign(u)
        hold = valid & (sign != 0) & ((self._run_sign == 0) | (sign == self._run_sign))
        self._run_sign = np.where(gate, sign, self._run_sign)
        self._u_prev = u
        new = self.detector.update(np.where(gate, gamma, np.where(hold, np.nan, -np.inf)), t)
        if self.diagnosis_samples == 0:
            return gamma, new
        for i in range(2):
            if gate[i]:
                self._run[i].append(float(gamma[i]))
            n = self.detector.run_length(i)
            self._run[i] = self._run[i][-n:] if n else []
            if i in new:  # restart after the change, from the samples of the run that detected it
                self._window[i] = deque(self._run[i], maxlen=self.diagnosis_samples)
            elif gate[i]:
                self._window[i].append(float(gamma[i]))
            if self._window[i]:
                self._diagnosis[i] = float(np.median(self._window[i]))
        return self._diagnosis.copy(), new

    def _slip(self, wheel_speed: np.ndarray, pose: tuple[float, float, float] | None) -> float:
        """Largest disagreement [m/s] between wheel odometry (eqs. 2.5–2.6) and the pose estimate at t − Ts.

        The estimate's velocity at t − Ts is compared with the mean of the two encoder periods around
        that instant, its yaw rate (yaw difference of two estimates) with the odometry of the period
        between them, scaled by h; the lateral velocity of q is zero for rolling wheels.
        """
        odo_prev, self._speed_prev = self._speed_prev, wheel_speed
        if pose is None:
            return 0.0
        vx, vy, yaw = pose
        yaw_prev, self._yaw_prev = self._yaw_prev, yaw
        v_odo, _ = body_velocity(*((odo_prev + wheel_speed) / 2.0))
        c, s = np.cos(yaw), np.sin(yaw)
        slip = max(abs(vx * c + vy * s - v_odo), abs(-vx * s + vy * c))
        if yaw_prev is not None:
            w_est = float(np.angle(np.exp(1j * (yaw - yaw_prev)))) / self.Ts
            slip = max(slip, HALF_AXLE_M * abs(w_est - float(body_velocity(*odo_prev)[1])))
        return float(slip)
