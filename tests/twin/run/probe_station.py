"""A plug-in ground station that implements every method of the contract and breaks it where asked: it
raises in ``raise_in`` (its param, else the ``PROBE_RAISE_IN`` environment variable) from t = 0.3 s on, or
with ``step_nan`` / ``broadcast_nan`` answers NaN there. It leads ``f1`` of ``probe_station.yaml`` and
says it stands on f1's start, so that the contact watch sends it orders (``command``)."""

import math
import os

from controllers.station.contract import ControlStep, LeaderBroadcast

FAIL_FROM_S = 0.3


class Probe:
    def __init__(self, params):
        self.fail = params.get("raise_in") or os.environ.get("PROBE_RAISE_IN", "")
        self.beside = tuple(params["beside"])
        self.t, self.pose = 0.0, None

    def _maybe(self, method):
        if method == self.fail and self.t >= FAIL_FROM_S - 1e-9:
            raise RuntimeError(f"the probe raised in {method}")

    def on_measurement(self, sample):
        self._maybe("on_measurement")
        if sample.valid:
            self.pose = (sample.x, sample.y, sample.yaw)

    def on_range(self, scan):
        self._maybe("on_range")

    def on_team_message(self, message):
        self._maybe("on_team_message")

    def broadcast(self, t):
        self._maybe("broadcast")
        if self.pose is None:
            return None
        x = math.nan if self.fail == "broadcast_nan" and t >= FAIL_FROM_S - 1e-9 else self.pose[0]
        return LeaderBroadcast(t, x, self.pose[1], self.pose[2], 0.1, 0.0, 0.0, 0.0, 0.0)

    def step(self, t, counts, speed):
        self.t = t
        self._maybe("step")
        duty = math.nan if self.fail == "step_nan" and t >= FAIL_FROM_S - 1e-9 else 0.15
        return ControlStep([duty, 0.15], estimate=self.beside)

    def command(self, order):
        self._maybe("command")


def make(params):
    return Probe(params)
