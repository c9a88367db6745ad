"""Will a re-assignment touch anyone? The team's references forecast to the run's end, footprints compared.

Before the team executive (``controllers.station.team``) commits a re-assignment on the move, it forecasts
where every robot's *reference* will be from the decision on — the leader's mission, each healthy
follower's slot reached along its ramp (``controllers.formation.leader_follower.SlotTransition``) in the leader's frame,
the faulty robot's way to its parking place, the robots parked before where they stand — and computes the
clearance between the footprints (``controllers.reconfiguration.footprint.clearance_m``) of every pair at every sample.
A robot's heading is its reference's direction of travel (held while the reference rests). The plan is
accepted when every pair keeps ``margin_m`` (pairs with the leaving robot ``exit_margin_m``) at every
sample: the references are what the trackers follow, and the margins stand for the tracking error (an
assumption tuned on the lab triangle, docs/decisions.md, "transition check").

The forecast is a check, not a guarantee: the robots track their references within a few centimetres in
steady state, more while the leaving robot brakes on its weak motor.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from controllers.formation.leader_follower import FormationSlot, SlotTransition
from controllers.reconfiguration.footprint import clearance_m
from controllers.tracking.trajectory import Trajectory

FORECAST_STEP_S = 0.1
"""Sampling of the forecast [s]: at the team's 0.6 m/s at most 6 cm between samples."""
MIN_MARGIN_M = 0.005
"""The least clearance any pair keeps in an accepted forecast [m]."""
_MOVING_M = 1e-4
"""Below this displacement per sample [m] a reference rests and keeps its heading."""


@dataclass(frozen=True)
class Clearance:
    """The tightest moment of a forecast."""

    margin_m: float
    """min over pairs and samples of clearance − the pair's margin [m] (≥ 0: accepted)."""
    clearance_m: float
    """The footprints' clearance at that moment [m]."""
    pair: tuple[str, str]
    t_s: float

    @property
    def ok(self) -> bool:
        return self.margin_m >= 0.0

    def as_dict(self) -> dict[str, object]:
        return {
            "margin_m": self.margin_m,
            "clearance_m": self.clearance_m,
            "pair": list(self.pair),
            "t_s": self.t_s,
        }


def forecast_times(t0: float, end_s: float) -> np.ndarray:
    """The forecast's samples from t0 to end_s [s] (at least t0 itself)."""
    n = max(int(math.ceil((end_s - t0) / FORECAST_STEP_S)), 0)
    return t0 + FORECAST_STEP_S * np.arange(n + 1)


def headings(xy: np.ndarray, yaw0: float) -> np.ndarray:
    """Poses (K, 3) of positions (K, 2) [m]: the heading of each step's displacement, held where it rests."""
    step = np.diff(xy, axis=0)
    moving = np.hypot(step[:, 0], step[:, 1]) > _MOVING_M
    yaw = np.empty(len(xy))
    yaw[0] = yaw0
    direction = np.arctan2(step[:, 1], step[:, 0])
    for k in range(1, len(xy)):  # the heading a sample is reached with (the first: the robot's own)
        yaw[k] = direction[k - 1] if moving[k - 1] else yaw[k - 1]
    return np.column_stack([xy, yaw])


def trajectory_xy(trajectory: Trajectory, times: np.ndarray) -> np.ndarray:
    """Reference positions (K, 2) [m] of ``trajectory`` at ``times``."""
    return np.array([trajectory.eval(float(t))[0] for t in times], dtype=float).reshape(-1, 2)


def slot_xy(
    leader: np.ndarray, slot: FormationSlot, transition: SlotTransition | None, times: np.ndarray
) -> np.ndarray:
    """A follower's reference positions (K, 2) [m]: leader poses (K, 3) ⊕ its (ramping) offset."""
    if transition is None:
        offsets = np.tile(slot.offset_m, (len(times), 1))
    else:
        values = [transition.offset(slot, float(t))[0] for t in times]
        offsets = np.array([[v.real, v.imag] for v in values])
    c, s = np.cos(leader[:, 2]), np.sin(leader[:, 2])
    return leader[:, :2] + np.column_stack(
        [c * offsets[:, 0] - s * offsets[:, 1], s * offsets[:, 0] + c * offsets[:, 1]]
    )


def margins(
    poses: Mapping[str, np.ndarray], pairs: list[tuple[str, str]], margin_m: float
) -> dict[tuple[str, str], float]:
    """``margin_m`` for each pair, lowered to the pair's clearance at the first sample less 1 cm (a pair
    that starts tighter, a formation of 0.75 m on a curve, passes as long as it gets no tighter), but never
    below ``MIN_MARGIN_M``: a pair that starts touching fails."""
    start = {(a, b): float(clearance_m(poses[a][0], poses[b][0])) for a, b in pairs}
    return {pair: max(min(margin_m, c - 0.01), MIN_MARGIN_M) for pair, c in start.items()}


def tightest(poses: Mapping[str, np.ndarray], times: np.ndarray, need: Mapping[tuple[str, str], float]) -> Clearance:
    """The smallest clearance − margin over the pairs of ``need`` (pair → margin [m]) of ``poses``
    (name → (K, 3)) at ``times``."""
    best = Clearance(math.inf, math.inf, ("", ""), math.nan)
    for (a, b), margin in need.items():
        gap = clearance_m(poses[a], poses[b])
        k = int(np.argmin(gap - margin))
        if gap[k] - margin < best.margin_m:
            best = Clearance(float(gap[k] - margin), float(gap[k]), (a, b), float(times[k]))
    return best
