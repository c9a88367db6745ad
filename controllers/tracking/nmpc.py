"""Nonlinear MPC of the unicycle with CasADi + IPOPT: the peer of FL + LMPC for ``twin bench`` (thesis §6.1).

The controller a user would pick instead of the thesis's feedback linearisation + linear MPC: the unicycle of
eq. 2.4 itself, state (x, y, φ), input (v, ω), optimised over a horizon of N control periods with the input
bounds of the tracker, and the same I/O as ``TrajectoryTracker`` (``start``, ``on_measurement``,
``set_velocity_correction``, ``step`` → ``TrackerOutput``), so the loop can swap one for the other.

Problem (multiple shooting; nonlinear program solved by IPOPT each period):

    min  Σ_{k=1}^{N} w_k [q_p ‖p_k − p_r(t_k)‖² + q_φ·2(1 − cos(φ_k − φ_r(t_k)))]
       + Σ_{k=0}^{N−1} [r_v (v_k − v_r(t_k))² + r_ω (ω_k − ω_r(t_k))²]
    s.t. s_0 = measured pose,  s_{k+1} = f(s_k, u_k),  |v_k| ≤ v_max,  |ω_k| ≤ ω_max

with t_k = t + k·Ts, w_k = 1 except w_N (terminal weight), p_r from the trajectory and v_r, ω_r,
φ_r its feedforward (eqs. 3.18–3.20). The heading error enters as 2(1 − cos e_φ) ≈ e_φ², which has
no wrap-around. f is the exact arc of the unicycle for (v, ω) held over Ts (zero-order hold):
chord v·Ts·sinc(ωTs/2) along the mid-period heading φ + ωTs/2, with sinc expanded to a⁶ (a smooth
polynomial; relative error below 1e-16 for |ωTs/2| ≤ 0.05, the bound at ω_max = 2 rad/s).
Horizon: N = 10 periods (0.5 s) by default; weights are assumptions, position errors dominating like the
LMPC's Q (why, and the RMSE and solve time at N = 5, 10, 20: docs/decisions.md, "NMPC horizon").

Warm start: the previous solution shifted by one period (last input and state repeated); at ``start`` the
guess is the measured pose held with the feedforward inputs. IPOPT status ``Solve_Succeeded`` or
``Solved_To_Acceptable_Level`` is accepted; otherwise the step applies the warm start's first input (the
previous plan's next input; the feedforward (v_r, ω_r) right after ``start``) with ``fallback=True`` (the
caller logs ``solver_fallback``), and shifts that plan again. State: position from the ``PoseEstimator``
(latency-compensated prediction to t, Remark 3.1), yaw from the latest measurement (as ``TrajectoryTracker``).
The estimator's known input is the normal acceleration v·ω of the commanded motion (at the mid-period heading);
the speed steps between periods are not representable as a held acceleration and are left to the filter.
CasADi, an optional dependency (the ``bench`` extra), is imported when a controller is built, not with this module.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from controllers.drive.low_level import InverseMotorMap
from controllers.qgv import HALF_AXLE_M, WHEEL_RADIUS_M
from controllers.tracking.command import CorrectedCommand, TrackerOutput
from controllers.tracking.estimator import EstimatorParams
from controllers.tracking.feedforward import feedforward
from controllers.tracking.trajectory import Trajectory

_ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT return statuses whose solution is applied."""
_AT_BOUND = 1e-6
"""``TrackerOutput.saturated`` when |v| or |ω| is within this of its bound [m/s, rad/s]: the NLP's
input bound is active (IPOPT meets it to its tolerance) or the correction was clipped."""


def _import_casadi() -> ModuleType:
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "controllers.tracking.nmpc needs CasADi: pip install casadi "
            "(or install the 'bench' extra: pip install -e '.[bench]')"
        ) from exc
    return casadi


@dataclass(frozen=True)
class NMPCParams:
    """Parameters of the nonlinear MPC tracker (module docstring)."""

    Ts_s: float = 0.05
    """Control period (Table 3.1), also the shooting interval."""
    horizon_steps: int = 10
    """N: prediction horizon in control periods (0.5 s; module docstring)."""
    position_weight_1_m2: float = 1.0
    """q_p on ‖p − p_r‖² [1/m²] (like Q's position entries, §3.6)."""
    heading_weight: float = 0.1
    """q_φ on 2(1 − cos e_φ) ≈ e_φ² [1/rad²]. Assumption: small, the position error steers."""
    terminal_weight: float = 10.0
    """w_N: factor on the stage weights at the horizon's end. Assumption."""
    speed_weight_s2_m2: float = 0.1
    """r_v on (v − v_r)² [s²/m²] (R = 0.1, §3.6, applied to the velocity input)."""
    turn_weight_s2: float = 0.01
    """r_ω on (ω − ω_r)² [s²/rad²]. Assumption: ω_r is 4× v_r in magnitude on the ∞ path."""
    v_max_m_s: float = 0.5
    """|v| bound (Table 5.1), as ``TrackerParams``."""
    w_max_rad_s: float = 2.0
    """|ω| bound, as ``TrackerParams``."""
    reverse: bool = False
    """Drive backwards (eqs. 3.18, 3.20 with K_d = 1)."""
    max_iter: int = 100
    """IPOPT iteration limit per step."""
    tol: float = 1e-8
    """IPOPT convergence tolerance."""
    half_axle_m: float = HALF_AXLE_M
    """h of eq. 2.5."""
    wheel_radius_m: float = WHEEL_RADIUS_M
    """r of eq. 2.6."""
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    """Mocap filter (``controllers.tracking.estimator``)."""


def _unicycle_arc(ca: ModuleType, s: Any, u: Any, Ts: float) -> Any:
    """Exact ZOH step of eq. 2.4: chord v·Ts·sinc(a) along φ + a, a = ωTs/2 (sinc to a⁶)."""
    a = u[1] * Ts / 2.0
    a2 = a * a
    chord = u[0] * Ts * (1.0 - a2 / 6.0 + a2 * a2 / 120.0 - a2 * a2 * a2 / 5040.0)
    mid = s[2] + a
    return ca.vertcat(s[0] + chord * ca.cos(mid), s[1] + chord * ca.sin(mid), s[2] + 2.0 * a)


class NonlinearMPCTracker(CorrectedCommand):
    """Single-robot trajectory tracking by nonlinear MPC (module docstring); ``TrajectoryTracker``'s I/O.

    ``step`` must be called every ``Ts_s`` seconds. Raises ImportError without CasADi.
    ``TrackerOutput`` fields without a compensator or linearised input: ``xi`` is v_cmd,
    ``accel_cmd`` the acceleration given to the estimator (v·ω normal to the heading), ``mpc_cost``
    the NLP objective, ``mpc_status`` IPOPT's return status, ``solve_time_s`` the IPOPT call.
    """

    def __init__(self, trajectory: Trajectory, params: NMPCParams, motor_map: InverseMotorMap) -> None:
        super().__init__(params, motor_map)
        self.trajectory = trajectory
        self._build(_import_casadi())
        self._guess = np.zeros(self._n_var)

    def _build(self, ca: ModuleType) -> None:
        """Set up the NLP and IPOPT once; each step only changes its parameters and initial guess."""
        p, n = self.params, self.params.horizon_steps
        states = ca.SX.sym("s", 3, n + 1)
        inputs = ca.SX.sym("u", 2, n)
        pose0 = ca.SX.sym("s0", 3)
        ref_pose = ca.SX.sym("ref_s", 3, n + 1)  # x_r, y_r, φ_r at t_k
        ref_input = ca.SX.sym("ref_u", 2, n)  # v_r, ω_r at t_k
        cost = 0
        constraints = [states[:, 0] - pose0]
        for k in range(n):
            constraints.append(states[:, k + 1] - _unicycle_arc(ca, states[:, k], inputs[:, k], p.Ts_s))
            du = inputs[:, k] - ref_input[:, k]
            cost += p.speed_weight_s2_m2 * du[0] ** 2 + p.turn_weight_s2 * du[1] ** 2
            e = states[:, k + 1] - ref_pose[:, k + 1]
            stage = p.position_weight_1_m2 * (e[0] ** 2 + e[1] ** 2) + p.heading_weight * 2.0 * (1.0 - ca.cos(e[2]))
            cost += (p.terminal_weight if k == n - 1 else 1.0) * stage
        variables = ca.vertcat(ca.vec(states), ca.vec(inputs))
        parameters = ca.vertcat(pose0, ca.vec(ref_pose), ca.vec(ref_input))
        options = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": p.max_iter,
            "ipopt.tol": p.tol,
        }
        nlp = {"x": variables, "p": parameters, "f": cost, "g": ca.vertcat(*constraints)}
        self._solver = ca.nlpsol("nmpc", "ipopt", nlp, options)
        self._n_state = 3 * (n + 1)
        self._n_var = self._n_state + 2 * n
        bound = np.full(self._n_var, np.inf)
        bound[self._n_state :] = np.tile([p.v_max_m_s, p.w_max_rad_s], n)
        self._lbx, self._ubx = -bound, bound

    def _split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Decision vector → states (N+1, 3) and inputs (N, 2) (CasADi stores columns)."""
        n = self.params.horizon_steps
        return w[: self._n_state].reshape(n + 1, 3), w[self._n_state :].reshape(n, 2)

    def _references(self, t: float) -> tuple[np.ndarray, np.ndarray, tuple[Any, ...]]:
        """Reference poses (N+1, 3) and feedforward inputs (N, 2) over the horizon from t [s], and
        (p_r, ṗ_r, φ_r, v_r, ω_r) at t."""
        p, n = self.params, self.params.horizon_steps
        poses, inputs = np.empty((n + 1, 3)), np.empty((n + 1, 2))
        samples = []
        for k in range(n + 1):
            p_r, dp_r, ddp_r = self.trajectory.eval(t + k * p.Ts_s)
            v_r, w_r, phi_r = feedforward(dp_r, ddp_r, p.reverse)
            poses[k], inputs[k] = (p_r[0], p_r[1], phi_r), (v_r, w_r)
            samples.append((p_r, dp_r, phi_r, v_r, w_r))
        return poses, inputs[:n], samples[0]

    def start(self, t0: float, x: float, y: float, yaw: float) -> None:
        """Begin at time t0 [s] from the measured pose (robot at rest); the warm start holds the pose."""
        self.estimator.reset(t0, x, y, yaw)
        _, inputs, _ = self._references(t0)
        states = np.tile([x, y, yaw], (self.params.horizon_steps + 1, 1))
        self._guess = np.concatenate([states.ravel(), inputs.ravel()])

    def step(self, t: float) -> TrackerOutput:
        """Commands for the control period starting at t [s]."""
        p = self.params
        est = self.estimator.estimate(t)
        ref_poses, ref_inputs, (p_r, dp_r, phi_r, v_r, w_r) = self._references(t)
        pose0 = np.array([est.x, est.y, est.yaw])
        guess = self._guess.copy()
        guess[:3] = pose0
        params = np.concatenate([pose0, ref_poses.ravel(), ref_inputs.ravel()])
        start = time.perf_counter()
        sol = self._solver(x0=guess, p=params, lbx=self._lbx, ubx=self._ubx, lbg=0.0, ubg=0.0)
        solve_time = time.perf_counter() - start
        status = str(self._solver.stats()["return_status"])
        fallback = status not in _ACCEPTED
        states, inputs = self._split(self._guess if fallback else sol["x"].full().ravel())
        v_mpc, w_mpc = (float(u) for u in inputs[0])
        shift = np.vstack([states[1:], states[-1:]]), np.vstack([inputs[1:], inputs[-1:]])
        self._guess = np.concatenate([shift[0].ravel(), shift[1].ravel()])

        v, w = self._corrected(v_mpc, w_mpc)
        heading = est.yaw + 0.5 * w * p.Ts_s
        accel = v * w * np.array([-math.sin(heading), math.cos(heading)])
        self.estimator.set_acceleration(t, accel)
        return self._output(
            v,
            w,
            saturated=abs(v) >= p.v_max_m_s - _AT_BOUND or abs(w) >= p.w_max_rad_s - _AT_BOUND,
            accel_cmd=accel,
            xi=v,
            ref_position=p_r,
            ref_velocity=dp_r,
            ref_heading=phi_r,
            v_ref=v_r,
            w_ref=w_r,
            mpc_cost=float(sol["f"].full()[0, 0]),
            mpc_status=status,
            solve_time_s=solve_time,
            fallback=fallback,
            estimate=est,
        )
