"""A user's controller behind the ground-station contract (``docs/plugins.md``).

A plug-in controller is any object with a ``step(t, encoder_counts, encoder_speed)`` method; the other
methods of :class:`controllers.station.contract.RobotStation` are optional. :class:`PluginStation` makes
it a full station: what the object lacks is a no-op (``on_measurement``, ``on_range``,
``on_team_message``), ``None`` (``broadcast``: it tells no follower anything) or a refusal (``command``:
``TypeError`` for every order but :class:`HoldDiagnosis`, which asks nothing of a controller without a
diagnosis). ``step`` may return a :class:`ControlStep` or just the duty pair ``(left, right)``.

Nothing here imports the simulator: a lab's I/O layer can drive the same object.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from controllers.station.contract import (
    ControlStep,
    HoldDiagnosis,
    LeaderBroadcast,
    PoseSample,
    RangeScan,
    StationCommand,
)

OPTIONAL_METHODS = ("on_measurement", "on_range", "on_team_message", "broadcast", "command")
"""What a plug-in may implement besides ``step``."""


class PluginStation:
    """A plug-in controller as a :class:`controllers.station.contract.RobotStation` (module docstring)."""

    def __init__(self, controller: Any) -> None:
        if not callable(getattr(controller, "step", None)):
            raise TypeError(
                f"{type(controller).__name__} has no step(t, encoder_counts, encoder_speed) method: a plug-in "
                "controller must return a duty each control period"
            )
        self.controller = controller
        self._methods = {name: getattr(controller, name) for name in OPTIONAL_METHODS if hasattr(controller, name)}

    def on_measurement(self, s: PoseSample) -> None:
        if (f := self._methods.get("on_measurement")) is not None:
            f(s)

    def on_range(self, scan: RangeScan) -> None:
        if (f := self._methods.get("on_range")) is not None:
            f(scan)

    def on_team_message(self, message: LeaderBroadcast) -> None:
        if (f := self._methods.get("on_team_message")) is not None:
            f(message)

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        f = self._methods.get("broadcast")
        return None if f is None else f(t)

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        out = self.controller.step(t, encoder_counts, encoder_speed)
        if isinstance(out, ControlStep):
            return out
        return ControlStep(np.asarray(out, dtype=float).reshape(-1))

    def command(self, order: StationCommand) -> None:
        if (f := self._methods.get("command")) is not None:
            f(order)
        elif not isinstance(order, HoldDiagnosis):
            raise TypeError(f"the plug-in {type(self.controller).__name__} has no command() to follow {order!r}")
