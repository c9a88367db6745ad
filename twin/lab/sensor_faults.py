"""Sensor and link faults of one robot: what a real lab has every day besides a failing motor.

The thesis treats actuator faults only and names sensor and communication faults as future work (§6.2).
Each fault acts on what the ground station receives or sends, never on the robot's physics:

- ``encoder_dropout`` (a wheel): each reading in the window is lost with probability ``prob``; the DAQ
  then reports the previous count (the speed over that period reads 0, the next one catches up);
- ``encoder_freeze`` (a wheel): the count stays at its value at the onset until the end (a stuck counter;
  at the end it jumps to the true count);
- ``marker_occlusion``: every sample of the rigid body in the window is lost (valid bit cleared, NaN pose),
  as when markers are covered;
- ``pose_bias``: every valid sample is offset by ``offset_m`` (world frame) and ``offset_yaw_rad`` (a
  rigid body re-fitted to the wrong markers; without an end it is a jump);
- ``radio_outage``: every command packet in the window is lost (the robot holds its last command, and its
  firmware watchdog, if armed, stops it);
- ``station_delay``: the ground station stalls: commands sent in the window leave ``delay_s`` late.

Randomness (``encoder_dropout`` only) comes from the robot's own ``sensor_faults/<robot>`` stream, drawn
once per control period whether a fault is active or not, so a fault's window does not shift other draws.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from controllers.numerics import TIME_TOL_S, wrap_angles
from controllers.station.contract import PoseSample


@dataclass(frozen=True)
class SensorFault:
    """One sensor or link fault (module docstring); ``wheel`` 0 left, 1 right, for encoder faults."""

    kind: str
    t_start_s: float
    t_end_s: float | None = None
    wheel: int | None = None
    prob: float = 1.0
    offset_m: tuple[float, float] = (0.0, 0.0)
    offset_yaw_rad: float = 0.0
    delay_s: float = 0.0

    def active(self, t: float) -> bool:
        return self.t_start_s - TIME_TOL_S <= t and (self.t_end_s is None or t < self.t_end_s - TIME_TOL_S)


class RobotFaults:
    """The sensor and link faults of one robot, applied where the ground station's data passes."""

    def __init__(self, faults: Sequence[SensorFault], rng: np.random.Generator) -> None:
        self.faults = tuple(sorted(faults, key=lambda f: f.t_start_s))
        self._rng = rng
        self._reported: np.ndarray | None = None  # the counts the ground station last got
        self._frozen: dict[int, int] = {}

    def times(self) -> list[float]:
        """Onsets and ends (s): the ticks the loop must hit to report them."""
        out = {f.t_start_s for f in self.faults} | {f.t_end_s for f in self.faults if f.t_end_s is not None}
        return sorted(out)

    def onsets(self, t_prev: float, t: float) -> list[SensorFault]:
        """Faults whose onset lies in (t_prev, t] (s)."""
        return [f for f in self.faults if t_prev + TIME_TOL_S < f.t_start_s <= t + TIME_TOL_S]

    def encoders(self, t: float, counts: np.ndarray) -> np.ndarray:
        """The counts the ground station receives at the control tick t for the true ``counts``."""
        u = self._rng.random(2)
        out = np.asarray(counts, dtype=np.int64).copy()
        for i, f in enumerate(self.faults):
            if f.wheel is None or not f.kind.startswith("encoder_"):
                continue
            w = f.wheel
            if not f.active(t):
                self._frozen.pop(i, None)
                continue
            if f.kind == "encoder_freeze":
                out[w] = self._frozen.setdefault(i, int(out[w]))
            elif u[w] < f.prob and self._reported is not None:  # encoder_dropout: the previous count
                out[w] = self._reported[w]
        self._reported = out.copy()
        return out

    def corrupt(self, s: PoseSample) -> None:
        """Apply occlusion and pose bias to a sample of this robot (in place, before it is queued)."""
        for f in self.faults:
            if not f.active(s.t_capture):
                continue
            if f.kind == "marker_occlusion":
                s.valid = False
                s.x = s.y = s.z = s.yaw = s.mean_error_m = math.nan
            elif f.kind == "pose_bias" and s.valid:
                s.x += f.offset_m[0]
                s.y += f.offset_m[1]
                s.yaw = float(wrap_angles(np.array([s.yaw + f.offset_yaw_rad]))[0])

    def radio(self, t: float) -> tuple[bool, float]:
        """(the command packet sent at t is lost, its extra delay [s])."""
        lost = any(f.kind == "radio_outage" and f.active(t) for f in self.faults)
        delay = sum(f.delay_s for f in self.faults if f.kind == "station_delay" and f.active(t))
        return lost, delay
