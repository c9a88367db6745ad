"""Every call of the ground-station contract guarded: a station that raises, or answers with numbers that
are not finite, fails the run instead of crashing the process.

The loop (``twin.run.loop``) drives each robot's station through :class:`GuardedStation`, whatever built it
(a shipped station of ``controllers.station``, a plug-in behind ``controllers.station.plugin``, an external
ground station's commands under ``twin serve``). Each method of
:class:`controllers.station.contract.RobotStation` (``on_measurement``, ``on_range``, ``on_team_message``,
``broadcast``, ``step``, ``command``) that raises becomes :class:`StationFailed`, naming the robot, the
method and the simulated time, with the station's traceback; so does a ``step`` whose duty is not two
finite numbers and a ``broadcast`` with a field that is not finite (it would reach the followers' control
laws). The loop turns it into a ``run_failed`` event; the runner keeps the logs and writes ``metrics.json``
with ``status: failed`` (``twin run`` and ``twin serve`` exit 1, a ``twin sweep`` sample is an error).
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable
from typing import Any

import numpy as np

from controllers.station.contract import (
    ControlStep,
    LeaderBroadcast,
    PoseSample,
    RangeScan,
    RobotStation,
    StationCommand,
)


class StationFailed(RuntimeError):
    """A robot's station broke the contract (module docstring): the run fails."""

    def __init__(self, robot: str, what: str, details: str, method: str = "", t: float | None = None) -> None:
        where = f" in {method}" + ("" if t is None else f" at t = {t:g} s") if method else ""
        super().__init__(f"station of {robot!r} at fault{where}: {what}")
        self.robot, self.details, self.method, self.t = robot, details, method, t


class GuardedStation:
    """``station`` with each contract call checked (module docstring); ``clock()`` is the loop's time [s]."""

    def __init__(self, robot: str, station: RobotStation, clock: Callable[[], float]) -> None:
        self.robot, self.station, self.clock = robot, station, clock

    def _call(self, method: str, *args: Any) -> Any:
        try:
            return getattr(self.station, method)(*args)
        except Exception as e:  # the station's bug ends the run as a failure, with its traceback in the log
            raise StationFailed(
                self.robot, f"{type(e).__name__}: {e}", traceback.format_exc(), method, self.clock()
            ) from e

    def _refuse(self, method: str, what: str) -> StationFailed:
        return StationFailed(self.robot, what, "", method, self.clock())

    def on_measurement(self, sample: PoseSample) -> None:
        self._call("on_measurement", sample)

    def on_range(self, scan: RangeScan) -> None:
        self._call("on_range", scan)

    def on_team_message(self, message: LeaderBroadcast) -> None:
        self._call("on_team_message", message)

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        out = self._call("broadcast", t)
        if out is None:
            return None
        try:
            payload = np.asarray(out.as_array(), dtype=float)
        except Exception as e:
            raise self._refuse("broadcast", f"returned {out!r}, not a LeaderBroadcast ({e})") from None
        if not np.isfinite(payload).all():
            raise self._refuse("broadcast", f"{out!r} has fields that are not finite")
        return out

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        out = self._call("step", t, encoder_counts, encoder_speed)
        duty = getattr(out, "duty", None)
        try:
            pair = np.asarray(duty, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            pair = np.array([])
        if not (len(pair) == 2 and math.isfinite(pair[0]) and math.isfinite(pair[1])):
            raise self._refuse("step", f"duty {duty!r} is not two finite numbers")
        return out

    def command(self, order: StationCommand) -> None:
        self._call("command", order)
