"""Reactive obstacle avoidance by mechanical impedance (thesis §3.4, eqs. 3.41–3.43, after Rampinelli
et al. 2010; Table 3.1).

Each robot turns the closest obstacle on its left and on its right (distance d [m] from its reference
point q, angle α [rad]) into virtual repulsive forces F_L, F_R (eq. 3.41), and those into the
velocity corrections (v_c [m/s], ω_c [rad/s]) added to its tracking commands (Fig. 3.5) through the
mechanical impedance Z(s) = I s² + B s + K of the robot–environment interaction (eq. 3.43).

Conventions and reading of eq. 3.43 (why: ``docs/decisions.md``, "impedance avoidance"):

- α is measured at q from the robot's forward axis, positive to the left (counter-clockwise, REP 103):
  a left obstacle has α_L ∈ (0, π], a right one α_R ∈ [−π, 0), straight ahead is α = 0. ω > 0 turns
  left, so ω_c = Z⁻¹(F_R − F_L) turns the robot away from the nearer side.
- v_c is the projection of the repulsive forces, each −F(cos α, sin α), on the forward axis (the
  printed F sin α with the thesis's angle taken from the lateral axis): a frontal obstacle slows the
  robot most, a lateral one not at all, one behind pushes it forward. A frontal pair (closest points
  just left and right of the axis) also turns the robot, by F_front = 2·min(F_R cos α_R, F_L cos α_L)⁺,
  zero unless both sides see something ahead of the axle:

      v_c = Z⁻¹(−F_R cos α_R − F_L cos α_L),   ω_c = Z⁻¹(F_R − F_L + σ·F_front).

- σ = ±1 is chosen when F_front becomes non-zero and held until it vanishes: the sign of F_R − F_L,
  unless the forces are within ``tie_fraction`` of each other; a tie turns to ``tie_turn`` (left by
  default: the obstacle is passed on its right-hand side).

Impedance: Z is a transfer function in the Laplace variable s (not the exponent s of eq. 3.42): each
channel is the second-order low-pass G(s) = 1/(I s² + B s + K), DC gain 1/K, its outputs read directly
as m/s and rad/s, realised as ẋ = [[0, 1], [−K/I, −B/I]] x + [0, 1/I] u, y = x₁ and discretised exactly
for an input held over each control period (ZOH): the outputs equal the continuous filter's at the
sample instants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ImpedanceParams:
    """Virtual force (eqs. 3.41–3.42) and mechanical impedance (eq. 3.43) of Table 3.1."""

    force_max: float = 1.5
    """F_max: the force at d_min (Table 3.1; the thesis gives no unit)."""
    d_max_m: float = 1.5
    """Obstacles at d ≥ d_max exert no force (Table 3.1)."""
    d_min_m: float = 0.5
    """Minimum acceptable robot–obstacle distance; F = F_max at and below it (Table 3.1)."""
    exponent: int = 3
    """s of eq. 3.42 (Table 3.1), also the H of eq. 3.41: F(d_min) = F_max requires H = s."""
    inertia_n_s2_rad: float = 0.15
    """I of Z (Table 3.1)."""
    damping_n_s_rad: float = 1.3
    """B of Z (Table 3.1)."""
    stiffness_n_m: float = 1.2
    """K of Z (Table 3.1)."""
    tie_fraction: float = 0.1
    """A frontal encounter is a tie when |F_R − F_L| ≤ tie_fraction·max(F_R, F_L) (module docstring)."""
    tie_turn: float = 1.0
    """σ of a tie: +1 turns left (passes the obstacle on its right-hand side), −1 turns right."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.d_min_m < self.d_max_m:
            raise ValueError(f"need 0 <= d_min_m < d_max_m, got {self.d_min_m}, {self.d_max_m}")
        if self.exponent < 1 or self.force_max <= 0.0:
            raise ValueError("exponent must be >= 1 and force_max positive")
        if min(self.inertia_n_s2_rad, self.damping_n_s_rad, self.stiffness_n_m) <= 0.0:
            raise ValueError("I, B and K must be positive")
        if not 0.0 <= self.tie_fraction < 1.0 or self.tie_turn not in (-1.0, 1.0):
            raise ValueError("need 0 <= tie_fraction < 1 and tie_turn = ±1")

    @property
    def gain_c(self) -> float:
        """C = F_max/(d_max − d_min)^s from eq. 3.42 (1.5 for Table 3.1)."""
        return self.force_max / (self.d_max_m - self.d_min_m) ** self.exponent


def repulsive_force(d: float | np.ndarray, params: ImpedanceParams) -> float | np.ndarray:
    """Virtual force of an obstacle at distance d [m] (eq. 3.41): C(d_max − d)^H for d < d_max, else 0.

    Saturated below d_min: F = F_max for d ≤ d_min (eq. 3.41 would keep growing; F_max is the
    calibration point of eq. 3.42). d = inf (nothing seen) gives 0. Same shape as d.
    """
    d_arr = np.asarray(d, dtype=float)
    gap = params.d_max_m - np.maximum(d_arr, params.d_min_m)
    force = np.where(d_arr < params.d_max_m, params.gain_c * np.maximum(gap, 0.0) ** params.exponent, 0.0)
    return float(force) if force.ndim == 0 else force


class ImpedanceAvoidance:
    """The obstacle-avoidance correction (v_c [m/s], ω_c [rad/s]) of one robot (module docstring).

    params: Table 3.1 by default. Ts: the control period [s] (Table 3.1: 0.05 s).
    ``step`` must be called every Ts seconds (the control period the filter is discretised at).
    It returns the filter's outputs at the call's instant, then advances the state with the forces
    from this call's readings held over the coming period (ZOH). The filter is strictly proper, so a
    new obstacle changes the output from the next call on (exactly the continuous filter sampled).

    Exactly zero without obstacles. From rest (zero state) and with nothing within d_max the forces
    are exactly 0, and so are the state and the outputs. After an obstacle has gone the state decays
    (slowest time constant 0.95 s); once nothing is within d_max and every state component is below
    ``SETTLED`` it is set to exactly zero (≈ 14 s after the largest output, v_c = −2.5 m/s with F_max
    straight ahead on both sides).
    """

    SETTLED = 1e-6
    """Magnitude [m/s, m/s², rad/s, rad/s²] below which a force-free filter state is zeroed."""

    def __init__(self, params: ImpedanceParams | None = None, Ts: float = 0.05) -> None:
        self.params = p = params or ImpedanceParams()
        self.Ts = Ts
        a = np.array([[0.0, 1.0], [-p.stiffness_n_m / p.inertia_n_s2_rad, -p.damping_n_s_rad / p.inertia_n_s2_rad]])
        b = np.array([[0.0], [1.0 / p.inertia_n_s2_rad]])
        # imported here: scipy.signal costs ~1.4 s to import (-X importtime), most runs need none
        from scipy.signal import cont2discrete

        ad, bd, _, _, _ = cont2discrete((a, b, np.array([[1.0, 0.0]]), np.zeros((1, 1))), Ts, method="zoh")
        self.A_d: np.ndarray = ad
        """Discrete state matrix (2, 2), exact ZOH."""
        self.B_d: np.ndarray = bd[:, 0]
        """Discrete input vector (2,), exact ZOH."""
        self._x = np.zeros((2, 2))  # rows: the v and ω channels; columns: output y and its rate ẏ
        self._turn = 0.0  # σ: the side a frontal obstacle is passed on (+1 turn left, −1 right, 0 none)
        self.authority = 0.0
        """λ = (d_max − d)/(d_max − d_min) ∈ [0, 1] for the nearest side of the last ``step``'s reading:
        the share of the robot's turn rate the correction takes over
        (``controllers.tracking.tracker.TrajectoryTracker.set_velocity_correction``)."""

    def reset(self) -> None:
        """Zero the filter state and the frontal turn direction σ (no obstacle history)."""
        self._x = np.zeros((2, 2))
        self._turn = 0.0
        self.authority = 0.0

    def forces(self, d_left: float, d_right: float) -> tuple[float, float]:
        """(F_L, F_R) of eq. 3.41 for the closest left and right distances [m] (inf: nothing seen)."""
        return float(repulsive_force(d_left, self.params)), float(repulsive_force(d_right, self.params))

    def step(self, d_left: float, alpha_left: float, d_right: float, alpha_right: float) -> tuple[float, float]:
        """(v_c [m/s], ω_c [rad/s]) for the closest left and right obstacles: distance [m] from q, angle
        [rad] from the forward axis, positive to the left (inf distance: nothing seen, angle ignored)."""
        f_left, f_right = self.forces(d_left, d_right)
        # the angle of an unseen side (inf distance, zero force) may be nan: leave it out
        ahead_right = f_right * math.cos(alpha_right) if f_right else 0.0
        ahead_left = f_left * math.cos(alpha_left) if f_left else 0.0
        u_v = -ahead_right - ahead_left
        frontal = 2.0 * max(min(ahead_right, ahead_left), 0.0)
        if frontal == 0.0:
            self._turn = 0.0
        elif self._turn == 0.0:
            imbalance = f_right - f_left
            tied = abs(imbalance) <= self.params.tie_fraction * max(f_right, f_left)
            self._turn = self.params.tie_turn if tied else math.copysign(1.0, imbalance)
        u_w = f_right - f_left + self._turn * frontal
        p = self.params
        self.authority = min(max((p.d_max_m - min(d_left, d_right)) / (p.d_max_m - p.d_min_m), 0.0), 1.0)
        v_c, w_c = float(self._x[0, 0]), float(self._x[1, 0])
        self._x = self._x @ self.A_d.T + np.outer((u_v, u_w), self.B_d)
        if f_left == 0.0 and f_right == 0.0 and np.max(np.abs(self._x)) < self.SETTLED:
            self._x[:] = 0.0
        return v_c, w_c
