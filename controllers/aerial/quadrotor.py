"""Flight control of the mission's quadrotor (``models/uav``): a geometric position controller on SE(3) and
the rotor mixer with its thrust limits.

The thesis flies its UAVs in its own formation law (eqs. 3.32–3.40) but leaves their flight control to the
companion work; this module is the inner loop under that law. It is Lee, Leok and McClamroch's geometric
tracking controller ("Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010, eqs. 15–16 there),
with the desired angular velocity taken as zero (the references here are slow: formation slots and
perimeter points, not aggressive trajectories):

- collective thrust f = (−k_x e_x − k_v e_v + m g e₃ + m ẍ_d) · R e₃ [N] (e_v = v − ẋ_d), with the
  position error e_x clipped to ``max_position_error_m`` (a far set-point flies at a bounded speed) and
  the demanded horizontal acceleration clipped to ``max_tilt_rad`` of tilt;
- desired attitude R_d = [b₂ × b₃, b₂, b₃], b₃ along the demanded force, b₂ = b₃ × (cos ψ_d, sin ψ_d, 0)
  normalised (ψ_d the yaw reference);
- body torques M = −k_R e_R − k_Ω Ω + Ω × JΩ, e_R = ½ (R_dᵀR − RᵀR_d)^∨.

The mixer inverts [f, M] = A·t for the four rotor thrusts t (rotor i at (x_i, y_i) with drag sign s_i:
f = Σt, M_x = Σ y_i t_i, M_y = −Σ x_i t_i, M_z = κ Σ s_i t_i) and keeps them in [0, t_max]: when a thrust
would leave its range the yaw torque is scaled down to what fits (to none), then the collective thrust
moves so the rest fits, and what still leaves the range is clipped: roll and pitch, which keep the vehicle
upright, come first. (κ = 0.016 m makes yaw authority small: at most ≈ 0.22 N·m in hover.)

Gains follow from the loop bandwidths (``QuadrotorGains``): k_x = m ω_p², k_v = 2ζ_p ω_p m, k_R = J ω_a²,
k_Ω = 2ζ_a ω_a J, with ω_a below the motors' 15 rad/s lag.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class QuadrotorParams:
    """The vehicle as its flight controller knows it (``models/uav/README.md`` for the sources)."""

    mass_kg: float = 1.4
    inertia_kg_m2: tuple[float, float, float] = (0.03, 0.03, 0.04)
    rotor_xy_m: tuple[tuple[float, float], ...] = (
        (0.141421, -0.141421),
        (-0.141421, -0.141421),
        (-0.141421, 0.141421),
        (0.141421, 0.141421),
    )
    """Rotor 1 front-right, 2 rear-right, 3 rear-left, 4 front-left, body frame [m]."""
    drag_sign: tuple[int, ...] = (-1, 1, -1, 1)
    """Sign of each rotor's reaction torque about body z (−1: spins counter-clockwise seen from above)."""
    torque_per_thrust_m: float = 0.016
    """κ: rotor drag torque over thrust [N·m/N]."""
    max_thrust_n: float = 7.0
    """Per rotor [N]."""

    @property
    def hover_thrust_n(self) -> float:
        """Per rotor, in hover [N]."""
        return self.mass_kg * GRAVITY_M_S2 / len(self.rotor_xy_m)

    def mixer(self) -> np.ndarray:
        """A (4 × 4): [f, M_x, M_y, M_z] = A · rotor thrusts."""
        x = np.array([p[0] for p in self.rotor_xy_m])
        y = np.array([p[1] for p in self.rotor_xy_m])
        return np.vstack([np.ones(4), y, -x, self.torque_per_thrust_m * np.array(self.drag_sign, dtype=float)])


@dataclass(frozen=True)
class QuadrotorGains:
    """Loop bandwidths [rad/s] and damping ratios; the limits of the outer loop."""

    position_rad_s: float = 1.2
    position_damping: float = 1.0
    attitude_rad_s: float = 8.0
    attitude_damping: float = 0.9
    max_position_error_m: float = 2.0
    """With the gains above: ≈ 1.2 m/s toward a far set-point."""
    max_tilt_rad: float = 0.35


@dataclass(frozen=True)
class FlightState:
    """Position [m] and velocity [m/s] in the world, rotation body → world, body angular velocity [rad/s]."""

    position: np.ndarray
    velocity: np.ndarray
    rotation: np.ndarray
    angular_velocity: np.ndarray


@dataclass
class QuadrotorController:
    """Geometric position control of one quadrotor (module docstring); stateless between calls."""

    params: QuadrotorParams = field(default_factory=QuadrotorParams)
    gains: QuadrotorGains = field(default_factory=QuadrotorGains)

    def __post_init__(self) -> None:
        g, m = self.gains, self.params.mass_kg
        j = np.array(self.params.inertia_kg_m2)
        self._kx, self._kv = m * g.position_rad_s**2, 2 * g.position_damping * g.position_rad_s * m
        self._kr, self._kw = j * g.attitude_rad_s**2, 2 * g.attitude_damping * g.attitude_rad_s * j
        self._j = j
        self._mix_inv = np.linalg.inv(self.params.mixer())

    def wrench(
        self,
        s: FlightState,
        position_ref: np.ndarray,
        yaw_ref: float,
        velocity_ref: np.ndarray | None = None,
        accel_ref: np.ndarray | None = None,
    ) -> np.ndarray:
        """[f, M_x, M_y, M_z]: collective thrust [N] and body torques [N·m] toward the references (position
        [m], yaw [rad], and where given velocity [m/s] and acceleration [m/s²] feed-forward)."""
        m = self.params.mass_kg
        e_x = s.position - position_ref
        norm = np.linalg.norm(e_x)
        if norm > self.gains.max_position_error_m:
            e_x = e_x * (self.gains.max_position_error_m / norm)
        e_v = s.velocity - (0.0 if velocity_ref is None else velocity_ref)
        acc = -(self._kx * e_x + self._kv * e_v) / m + (0.0 if accel_ref is None else accel_ref)
        acc_z = max(acc[2] + GRAVITY_M_S2, 0.2 * GRAVITY_M_S2)  # never demand a free fall
        horizontal = np.hypot(acc[0], acc[1])
        limit = acc_z * np.tan(self.gains.max_tilt_rad)
        scale = 1.0 if horizontal <= limit else limit / horizontal
        force = m * np.array([acc[0] * scale, acc[1] * scale, acc_z])
        b3 = force / np.linalg.norm(force)
        heading = np.array([np.cos(yaw_ref), np.sin(yaw_ref), 0.0])
        b2 = np.cross(b3, heading)
        b2 /= np.linalg.norm(b2)
        r_d = np.column_stack([np.cross(b2, b3), b2, b3])
        r = s.rotation
        e_r_mat = 0.5 * (r_d.T @ r - r.T @ r_d)
        e_r = np.array([e_r_mat[2, 1], e_r_mat[0, 2], e_r_mat[1, 0]])
        w = s.angular_velocity
        torque = -self._kr * e_r - self._kw * w + np.cross(w, self._j * w)
        return np.concatenate([[float(force @ r[:, 2])], torque])

    def rotor_thrusts(self, wrench: np.ndarray) -> np.ndarray:
        """Four rotor thrusts [N] in [0, max_thrust_n] realising ``wrench`` (priorities: module docstring)."""
        top = self.params.max_thrust_n
        t = self._mix_inv @ np.array([wrench[0], wrench[1], wrench[2], 0.0])
        t_yaw = self._mix_inv[:, 3] * wrench[3]
        if t.min() >= 0.0 and t.max() <= top:  # as much of the yaw torque as the range leaves room for
            room = np.where(t_yaw > 0, (top - t) / np.where(t_yaw > 0, t_yaw, 1.0), np.inf)
            room = np.minimum(room, np.where(t_yaw < 0, t / np.where(t_yaw < 0, -t_yaw, 1.0), np.inf))
            return np.clip(t + min(1.0, float(room.min())) * t_yaw, 0.0, top)  # clip: rounding at the edge
        if np.ptp(t) <= top:  # without yaw: move the collective so the spread fits
            spread = t - t.mean()
            t = spread + np.clip(t.mean(), -spread.min(), top - spread.max())
        return np.clip(t, 0.0, top)

    def __call__(
        self,
        s: FlightState,
        position_ref: np.ndarray,
        yaw_ref: float = 0.0,
        velocity_ref: np.ndarray | None = None,
        accel_ref: np.ndarray | None = None,
    ) -> np.ndarray:
        """Rotor thrust commands [N] (the actuators' ctrl) for one control period."""
        ref = np.asarray(position_ref, dtype=float)
        return self.rotor_thrusts(self.wrench(s, ref, yaw_ref, velocity_ref, accel_ref))
