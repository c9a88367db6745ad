"""The ground station's contact watch: which robots are touching, or about to, by their pose estimates.

A contact load is not in the FDD's drive model (``controllers.fault.fdd.drive_model``): a robot pushed by another,
or pushing it, reads as a change of its motors' effectiveness, and one contact then cascades into wrong
diagnoses of the whole team (docs/decisions.md, "contact gate"). Every control period the watch compares
the footprints (``controllers.reconfiguration.footprint.clearance_m``) of every pair of robots at the ground station's
pose estimates; a robot within ``distance_m`` of another is held (``HoldDiagnosis``): its FDD takes no
evidence for ``hold_s`` from then on. :attr:`ContactWatch.last_near_s` tells the team executive when each
robot was last near another, so that it does not decide on an alarm raised in that window.

What it cannot see: contact with the walls or obstacles (the FDD's slip gate catches a robot that slides
against them), and a contact the estimates miss by more than ``distance_m`` (mocap latency × speed).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from controllers.numerics import TIME_TOL_S
from controllers.reconfiguration.footprint import REACH_M, clearance_m
from controllers.station.contract import ControlStep, HoldDiagnosis


@dataclass(frozen=True)
class ContactWatchParams:
    distance_m: float = 0.05
    """Footprints this close [m] count as contact. Assumption: at the team's 0.6 m/s at most, the lab's 10 ms
    mocap latency is 6 mm and a 50 ms control period 3 cm between two looks; the rest is margin for the
    estimate's error."""
    hold_s: float = 1.0
    """No FDD evidence for this long [s] after the last period near contact (the FDD's slip hold); the team
    executive decides on no alarm raised within it either."""


class ContactWatch:
    """The watch of the module docstring over the robots ``names``."""

    def __init__(self, names: list[str], params: ContactWatchParams = ContactWatchParams()) -> None:
        self.names, self.params = list(names), params
        i, j = np.triu_indices(len(self.names), 1)
        self._pairs = (i, j)
        self.last_near_s: dict[str, float] = {}
        """Robot → the last control time [s] it was near contact."""

    def after_control(self, t: float, steps: Mapping[str, ControlStep]) -> list[tuple[str, HoldDiagnosis]]:
        """This period's estimates → the holds to send (one per robot near contact)."""
        poses = np.full((len(self.names), 3), np.nan)
        for k, name in enumerate(self.names):
            step = steps.get(name)
            if step is not None and step.estimate is not None:
                poses[k] = step.estimate
        i, j = self._pairs
        known = np.isfinite(poses).all(1)
        keep = known[i] & known[j]
        # q within REACH_M of every footprint point: farther apart than this, no pair can be near
        keep[keep] = np.hypot(*(poses[i[keep], :2] - poses[j[keep], :2]).T) <= 2 * REACH_M + self.params.distance_m
        near = np.zeros(len(self.names), dtype=bool)
        if keep.any():
            close = clearance_m(poses[i[keep]], poses[j[keep]]) < self.params.distance_m
            near[i[keep][close]] = True
            near[j[keep][close]] = True
        orders = []
        for index in np.flatnonzero(near):
            name = self.names[int(index)]
            self.last_near_s[name] = t
            orders.append((name, HoldDiagnosis(t + self.params.hold_s)))
        return orders

    def near_since(self, name: str, t: float) -> bool:
        """Whether ``name`` was near contact within ``hold_s`` before t [s]."""
        return t - self.last_near_s.get(name, -math.inf) <= self.params.hold_s + TIME_TOL_S
