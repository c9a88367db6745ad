"""When reality leaves the model: ``gap_alarm``, ``gap_cleared`` and ``model_mismatch`` from a robot's series
of horizon errors.

Each finished prediction gives (t, e, b): the horizon's end on the capture's clock [s], the position error
[m] and its bound [m] (``twin.real.shadow.bound``). A robot's alarm is raised at the first t at which the
error has stayed above its bound for ``window_s``: every prediction from one at t − ``window_s`` or earlier
to this one exceeded it, at least ``min_predictions`` of them (predictions skipped in between do not break
the run: they were not made). It is cleared the same way, once the error has stayed within its bound for
``window_s``. The alarm names the wheel the drive residual points to: over the run's predictions, each
wheel's mean residual (measured − predicted wheel speed, the telemetry's encoders against the twin's over
the horizon's second half) relative to its mean predicted speed; the wheel whose relative residual is at
least ``wheel_min`` and ``wheel_ratio`` times the other's, else none (both wheels, or the chassis: a mass,
a slope, a collision).

A robot that is not the model at all (uncalibrated, or not the robot calibrated) shows in its first
seconds: ``model_mismatch`` once, at its ``mismatch_predictions``-th prediction, when the median of e/σ over
its first ``mismatch_predictions`` exceeds ``mismatch_ratio`` (a robot that is the model gives a Rayleigh
e/σ, median 1.18); and, for a robot shadowed without calibration, at a ``gap_alarm`` within
``mismatch_within_s`` of its first prediction (a fault in a robot's first seconds is rarer than a robot
that is not the nominal one).

The logic is a pure function of the series (:func:`replay` gives the events of a logged ``shadow.parquet``
for other parameters: the campaign tunes ``k`` and ``window_s`` with it, ``tools/shadow_campaign.py``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.qgv import WHEELS

SPEED_FLOOR_RAD_S = 1.0
"""Added to a wheel's mean predicted speed before dividing by it [rad/s]: a wheel at rest has no relative
residual worth naming (1 rad/s is 8 cm/s at the rim)."""


@dataclass(frozen=True)
class AlarmParams:
    """The alarm's parameters (module docstring); the defaults are the campaign's (``docs/shadow.md``)."""

    k: float = 8.0
    """The bound's multiple of the propagated σ (``twin.real.shadow.bound``): what the model does not know
    (a lost radio packet, a lab that lags the wall clock) is in it."""
    window_s: float = 0.2
    """How long the error must stay beyond its bound [s]: two predictions 0.2 s apart."""
    min_predictions: int = 2
    """A run needs at least this many predictions (two: a shadow that skips predictions to keep up still
    sees an error stay)."""
    wheel_min: float = 0.10
    wheel_ratio: float = 2.0
    mismatch_predictions: int = 15
    """The first seconds: 15 predictions, 3 s at 0.2 s."""
    mismatch_ratio: float = 5.0
    """Above the highest median e/σ of a calibrated robot's first predictions in the campaign's tuning runs
    (3.9), by 25 %."""
    mismatch_within_s: float = 10.0


@dataclass(frozen=True)
class Step:
    """One finished prediction as the alarm sees it."""

    t: float
    error_m: float
    sigma_m: float
    residual: np.ndarray
    """Mean measured − predicted wheel speed (left, right) [rad/s]."""
    speed: np.ndarray
    """Mean predicted wheel speed (left, right) [rad/s]."""


class GapAlarm:
    """One robot's alarm state (module docstring)."""

    def __init__(self, robot: str, params: AlarmParams, calibrated: bool = True) -> None:
        self.robot, self.params, self.calibrated = robot, params, calibrated
        self.raised = False
        self._run: list[Step] = []  # the newest predictions on the same side of their bound
        self._above = False
        self._first: list[Step] = []  # the first predictions
        self._mismatched = False

    def update(self, step: Step) -> list[tuple[str, dict[str, Any]]]:
        """The events this prediction gives: ``(type, fields)``, fields with ``t``."""
        if len(self._first) < self.params.mismatch_predictions:
            self._first.append(step)
        gap = self._gap(step)
        early = step.t - self._first[0].t <= self.params.mismatch_within_s
        alarmed = not self.calibrated and early and any(kind == "gap_alarm" for kind, _ in gap)
        return self._mismatch(step, alarmed) + gap

    def _mismatch(self, step: Step, alarmed: bool) -> list[tuple[str, dict[str, Any]]]:
        p = self.params
        median = float(np.median([s.error_m / s.sigma_m for s in self._first]))
        counted = len(self._first) == p.mismatch_predictions and step is self._first[-1] and median > p.mismatch_ratio
        if self._mismatched or not (counted or alarmed):
            return []
        self._mismatched = True
        fields = {"t": step.t, "robot": self.robot, "median_error_over_sigma": median, "threshold": p.mismatch_ratio}
        return [
            ("model_mismatch", fields | {"predictions": len(self._first), "by": "gap_alarm" if alarmed else "median"})
        ]

    def _gap(self, step: Step) -> list[tuple[str, dict[str, Any]]]:
        p = self.params
        above = step.error_m > p.k * step.sigma_m
        if above != self._above:
            self._run, self._above = [], above
        self._run.append(step)
        held = len(self._run) >= p.min_predictions and step.t - self._run[0].t >= p.window_s - 1e-9
        if not held or above == self.raised:
            return []
        self.raised = above
        fields = {"t": step.t, "robot": self.robot, "error_m": step.error_m, "bound_m": p.k * step.sigma_m}
        if not above:
            return [("gap_cleared", fields | {"window_s": p.window_s})]
        residual = np.mean([s.residual for s in self._run], axis=0)
        speed = np.mean([np.abs(s.speed) for s in self._run], axis=0)
        wheel = pointed_wheel(residual, speed, p)
        return [("gap_alarm", fields | {"wheel": wheel, "residual_rad_s": residual, "window_s": p.window_s})]


def pointed_wheel(residual: np.ndarray, speed: np.ndarray, params: AlarmParams) -> str | None:
    """The wheel the relative drive residual points to, or None (module docstring)."""
    relative = np.abs(residual) / (np.abs(speed) + SPEED_FLOOR_RAD_S)
    i = int(np.argmax(relative))
    if relative[i] >= params.wheel_min and relative[i] >= params.wheel_ratio * relative[1 - i]:
        return WHEELS[i]
    return None


def replay(
    rows: Iterable[dict[str, Any]], robot: str, params: AlarmParams, calibrated: bool = True
) -> list[tuple[str, dict[str, Any]]]:
    """The events of ``robot``'s logged predictions (``shadow.parquet`` rows, in time order) under ``params``."""
    alarm = GapAlarm(robot, params, calibrated)
    events = []
    for r in rows:
        if not np.isfinite(r["error_m"]):
            continue
        residual = np.array([r["residual_left"], r["residual_right"]])
        speed = np.array([r["wheel_speed_pred_left"], r["wheel_speed_pred_right"]])
        events += alarm.update(Step(r["t"], r["error_m"], r["sigma_m"], residual, speed))
    return events
