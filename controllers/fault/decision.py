"""Fault decision and motion re-coordination (thesis §4.2, §4.2.3, Algorithm 4.1).

Decision (§4.2, Remark 4.6). With γ̄ = 0.65: any estimated loss of effectiveness γ ≥ γ̄ is severe —
the faulty robot leaves the formation and the task is re-assigned; a fault above the detection
threshold but below γ̄ is non-severe — the team re-coordinates its motion at reduced speed.

Re-coordination (§4.2.3). Eq. 4.38 multiplies the reference *state* by (1 − γ),
z̃_r = (1 − γ)[x_r, y_r, ẋ_r, ẏ_r]: taken literally it also scales the positions, so at the switch
the reference jumps from p_r toward the origin by γ·p_r (metres, far from the origin). The thesis's
results (every robot at about (1 − γ) of its speed, a shorter distance travelled, no jump) read as a
time-scaling of the leader's reference instead (docs/decisions.md, "re-coordination"): s(t) runs at
the rate (1 − γ) after the switch, p̃_r(t) = p_r(s(t)), so the path is unchanged, the position is
continuous and the velocity is scaled by (1 − γ) — the same velocity scaling as eq. 4.38, without its position scaling.
``TimeScaledTrajectory`` implements that.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from controllers.fault.fdd.kalman import DETECTION_THRESHOLD
from controllers.tracking.trajectory import Trajectory, TrajectorySample

GAMMA_BAR = 0.65
"""γ̄, the critical loss of effectiveness (Remark 4.6): γ ≥ γ̄ is a severe fault."""

Decision = Literal["reassign", "recoordinate", "none"]


def decide(gamma_hat: np.ndarray, detection_threshold: float = DETECTION_THRESHOLD) -> Decision:
    """The FTCC action of Algorithm 4.1 for the estimated losses of effectiveness γ̂ (any shape).

    "reassign" if any γ̂ ≥ γ̄ (severe); otherwise "recoordinate" if any γ̂ > detection_threshold
    (a non-severe fault, 0 < γ < γ̄, told apart from estimation noise by the threshold); else "none".
    """
    g = np.asarray(gamma_hat, dtype=float)
    if np.any(g >= GAMMA_BAR):
        return "reassign"
    if np.any(g > detection_threshold):
        return "recoordinate"
    return "none"


def recoordination_speed_factor(gamma: float) -> float:
    """Speed factor 1 − γ of the re-coordinated team (§4.2.3, eq. 4.38), clipped to [0, 1]."""
    return float(np.clip(1.0 - gamma, 0.0, 1.0))


@dataclass(frozen=True)
class _Recoordinated:
    """``base`` re-coordinated by ``factor`` = 1 − γ ∈ [0, 1] from ``t_switch`` [s] on (subclasses say how)."""

    base: Trajectory
    t_switch: float
    factor: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.factor <= 1.0:
            raise ValueError(f"factor must lie in [0, 1], not {self.factor}")


@dataclass(frozen=True)
class TimeScaledTrajectory(_Recoordinated):
    """The reference ``base`` slowed by ``factor`` from ``t_switch`` [s] on (§4.2.3, time-scaling).

    s(t) = t for t < t_switch, t_switch + factor·(t − t_switch) after;
    p = p_b(s), ṗ = ṗ_b(s)·factor, p̈ = p̈_b(s)·factor² (after the switch; unscaled before).
    The position is continuous at t_switch; the velocity steps to factor × its value there.
    """

    def eval(self, t: float) -> TrajectorySample:
        if t < self.t_switch:
            return self.base.eval(t)
        p, dp, ddp = self.base.eval(self.t_switch + self.factor * (t - self.t_switch))
        return p, dp * self.factor, ddp * self.factor**2


@dataclass(frozen=True)
class StateScaledTrajectory(_Recoordinated):
    """Eq. 4.38 as printed: z̃_r = (1 − γ)[x_r, y_r, ẋ_r, ẏ_r] from ``t_switch`` [s] on (the other variant).

    p = factor·p_b(t), ṗ = factor·ṗ_b(t), p̈ = factor·p̈_b(t) after the switch (unscaled before). The
    reference jumps at t_switch by (factor − 1)·p_b(t_switch) (module docstring): selectable for
    comparison with ``TimeScaledTrajectory``, not the default.
    """

    def eval(self, t: float) -> TrajectorySample:
        p, dp, ddp = self.base.eval(t)
        if t < self.t_switch:
            return p, dp, ddp
        return p * self.factor, dp * self.factor, ddp * self.factor


Recoordination = Literal["time_scaling", "state_scaling"]


def recoordinated(
    base: Trajectory, t_switch: float, gamma: float, variant: Recoordination = "time_scaling"
) -> Trajectory:
    """The leader's re-coordinated reference for a loss of effectiveness γ from t_switch [s] (§4.2.3)."""
    factor = recoordination_speed_factor(gamma)
    cls = TimeScaledTrajectory if variant == "time_scaling" else StateScaledTrajectory
    return cls(base, t_switch, factor)
