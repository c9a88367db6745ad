"""Nonlinear leader–follower formation controller (thesis §5.1, eqs. 5.1–5.27).

Formation errors. Eqs. 5.1–5.2 are the follower's position in the leader's frame (x forward, y left),
l = R(φ_l)ᵀ(p_f − p_l), as in ``controllers.formation.leader_follower``; the slot is l^d = l_d(cos φ_d, sin φ_d)
(eqs. 5.3–5.4). With v_f, ω_f the follower's inputs and φ_e = φ_f − φ_l, eqs. 5.11–5.12 are
l̇_x = ω_l l_y − v_l + v_f cos φ_e, l̇_y = −ω_l l_x + v_f sin φ_e, and the errors e = (x_e, y_e) = l^d − l
obey (eqs. 5.18–5.24)

    ẋ_e =  ω_l y_e − v_f cos φ_e + f1,   f1 = v_l − ω_l l_y^d      (eq. 5.21)
    ẏ_e = −ω_l x_e − v_f sin φ_e + f2,   f2 = ω_l l_x^d            (eq. 5.22)

with (f1, f2) the slot's velocity in the leader's frame.

Control law. With A = k1 x_e + ω_l y_e + f1, B = k2 y_e − ω_l x_e + f2 and the errors measured at the
point c = q_f + d(cos φ_f, sin φ_f) a distance d (``lookahead_m``) ahead of the axle,

    v_f = A cos φ_e + B sin φ_e,    ω_f = (−A sin φ_e + B cos φ_e)/d            (eqs. 5.26–5.27)

gives ė = −diag(k1, k2) e exactly: both errors decay at rates k1, k2 [1/s] while the inputs are not
saturated (the thesis prints d = 1 m). The heading is the internal dynamics, stable in forward motion.
c aims at the slot shifted by d along the slot's direction of motion û = (f1, f2)/‖(f1, f2)‖ (the
leader's heading when the slot is at rest): l* = l^d + d û, used in place of l^d in e, f1, f2, so that
the axle ends on the slot (why, and the error when v_l, ω_l vary: ``docs/decisions.md``, "offset point").

Saturation: v_f ∈ [0, v_max] (Table 5.1, forward driving) and |ω_f| ≤ ω_max; the (v_c, ω_c) correction
of obstacle avoidance is added as in ``controllers.tracking.tracker`` (step 5 there). One control period
(``step``): the estimator (``PoseEstimator``, latency compensated) gives the follower's pose at t;
``FormationTrajectory.leader_at(t)`` the leader's pose, speed v_l (along its heading) and ω_l; the law
above; wheel speeds (eqs. 2.5–2.6) and duty. Before the first leader message the follower stands still.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controllers.drive.low_level import InverseMotorMap
from controllers.formation.leader_follower import FormationTrajectory
from controllers.qgv import HALF_AXLE_M, WHEEL_RADIUS_M
from controllers.tracking.command import CorrectedCommand, TrackerOutput, clip
from controllers.tracking.estimator import EstimatorParams
from controllers.tracking.trajectory import Trajectory

_MIN_SLOT_SPEED_M_S = 1e-6
"""Below this slot speed [m/s] the aim direction û is the leader's heading."""


@dataclass(frozen=True)
class NonlinearFormationParams:
    """Parameters of the §5.1 follower controller."""

    k1: float = 1.0
    """Gain on x_e [1/s] (eq. 5.26). Assumption: a 1 s time constant, 20 control periods, slow
    enough that a 0.3 m error asks for less than v_max beyond the slot's own speed."""
    k2: float = 1.0
    """Gain on y_e [1/s] (eq. 5.27). Assumption: as k1 (isotropic error decay)."""
    lookahead_m: float = 0.2
    """d: distance of the controlled point ahead of the axle [m] (module docstring). Assumption:
    the half axle h; smaller d turns harder for the same lateral error (ω_f ∝ 1/d)."""
    Ts_s: float = 0.05
    """Control period [s] (Table 3.1)."""
    v_max_m_s: float = 0.5
    """v_f ∈ [0, v_max] (Table 5.1)."""
    w_max_rad_s: float = 2.0
    """|ω_f| ≤ ω_max, as ``TrackerParams.w_max_rad_s``."""
    half_axle_m: float = HALF_AXLE_M
    """h of eq. 2.5."""
    wheel_radius_m: float = WHEEL_RADIUS_M
    """r of eq. 2.6."""
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    """Mocap filter (``controllers.tracking.estimator``)."""


class NonlinearFormationController(CorrectedCommand):
    """A follower's §5.1 controller, with the I/O of ``controllers.tracking.tracker.TrajectoryTracker``."""

    def __init__(
        self, formation: FormationTrajectory, params: NonlinearFormationParams, motor_map: InverseMotorMap
    ) -> None:
        if params.k1 <= 0.0 or params.k2 <= 0.0 or params.lookahead_m <= 0.0:
            raise ValueError("k1, k2 and lookahead_m must be positive")
        super().__init__(params, motor_map)
        self.formation = formation

    @property
    def trajectory(self) -> FormationTrajectory:
        """The reference this law follows: its slot in the leader's frame."""
        return self.formation

    @trajectory.setter
    def trajectory(self, value: Trajectory) -> None:
        raise TypeError("the chapter-5 law follows its leader's broadcast: it cannot be given another reference")

    def start(self, t0: float, x: float, y: float, yaw: float) -> None:
        """Begin at time t0 [s] from the measured pose (position [m], yaw [rad]), robot at rest."""
        self.estimator.reset(t0, x, y, yaw)

    def control_law(
        self, follower_pose: tuple[float, float, float], leader_pose: tuple[float, float, float], v_l: float, w_l: float
    ) -> tuple[float, float, np.ndarray]:
        """Unsaturated (v_f [m/s], ω_f [rad/s]) of eqs. 5.26–5.27 and the aim point l* [m] (leader frame).

        follower_pose, leader_pose: (x [m], y [m], φ [rad]) of the axle midpoints; v_l [m/s] and
        ω_l [rad/s]: the leader's speed along its heading and turn rate.
        """
        p, slot = self.params, self.formation.slot
        d = p.lookahead_m
        xf, yf, phi_f = follower_pose
        xl, yl, phi_l = leader_pose
        ld = slot.offset_m  # eqs. 5.3–5.4
        slot_vel = np.array([v_l - w_l * ld[1], w_l * ld[0]])  # (f1, f2) of eqs. 5.21–5.22 at l^d
        speed = float(np.hypot(*slot_vel))
        aim_dir = slot_vel / speed if speed > _MIN_SLOT_SPEED_M_S else np.array([1.0, 0.0])
        l_star = ld + d * aim_dir
        f1, f2 = v_l - w_l * l_star[1], w_l * l_star[0]  # eqs. 5.21–5.22 at l*
        cx, cy = xf + d * math.cos(phi_f), yf + d * math.sin(phi_f)
        c, s = math.cos(phi_l), math.sin(phi_l)
        lx = (cx - xl) * c + (cy - yl) * s  # eq. 5.1
        ly = -(cx - xl) * s + (cy - yl) * c  # eq. 5.2
        xe, ye = l_star[0] - lx, l_star[1] - ly
        a = p.k1 * xe + w_l * ye + f1
        b = p.k2 * ye - w_l * xe + f2
        phi_e = phi_f - phi_l
        ce, se = math.cos(phi_e), math.sin(phi_e)
        return a * ce + b * se, (-a * se + b * ce) / d, l_star  # eqs. 5.26–5.27

    def step(self, t: float) -> TrackerOutput:
        """Commands for the control period starting at t [s] (module docstring)."""
        p = self.params
        est = self.estimator.estimate(t)
        if self.formation.last_message is None:
            v_f = w_f = 0.0
            ref_pos, ref_vel, ref_heading, v_ref, w_ref = np.array([est.x, est.y]), np.zeros(2), est.yaw, 0.0, 0.0
        else:
            leader = self.formation.leader_at(t)
            phi_l = leader.yaw_rad
            v_l = (leader.velocity_m_s * complex(math.cos(phi_l), -math.sin(phi_l))).real
            w_l = leader.yaw_rate_rad_s
            v_f, w_f, _ = self.control_law(
                (est.x, est.y, est.yaw), (leader.position_m.real, leader.position_m.imag, phi_l), v_l, w_l
            )
            ref_pos, ref_vel, _ = self.formation.eval(t)
            ref_heading = math.atan2(ref_vel[1], ref_vel[0]) if np.hypot(*ref_vel) > _MIN_SLOT_SPEED_M_S else phi_l
            v_ref, w_ref = float(np.hypot(*ref_vel)), w_l
        v, w = self._corrected(min(max(v_f, 0.0), p.v_max_m_s), clip(w_f, p.w_max_rad_s))
        c, s = math.cos(est.yaw), math.sin(est.yaw)
        accel = np.array([-v * w * s, v * w * c])  # normal acceleration of the held (v, ω)
        self.estimator.set_acceleration(t, accel)
        return self._output(
            v,
            w,
            saturated=self._uncorrected(v, w, v_f, w_f),
            accel_cmd=accel,
            xi=v,
            ref_position=ref_pos,
            ref_velocity=ref_vel,
            ref_heading=ref_heading,
            v_ref=v_ref,
            w_ref=w_ref,
            estimate=est,
        )
