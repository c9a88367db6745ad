"""The live view of a served run (``twin serve --foxglove``): a Foxglove WebSocket server on loopback
(``foxglove-sdk``) that Foxglove, Lichtblick or any Foxglove WebSocket client
connects to.

Channels, every message stamped with simulated time (log time and header stamp, ns):

- ``/tf`` (``foxglove.FrameTransforms``): world → each robot, from its newest valid OptiTrack sample;
- ``/optitrack/<robot>`` (``foxglove.PoseInFrame``, frame ``world``): every valid sample, at its arrival;
- ``/duty/<robot>`` (JSON ``{"left", "right"}``): each command an external robot accepted;
- ``/telemetry/<robot>`` (JSON, the command link's telemetry fields): each control period.

``twin export RUN --mcap FILE`` (``twin.real.mcap_export``) writes the same robot channels, and more, from
a finished run's logs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from controllers.station.contract import PoseSample
from twin.real.serve.command_link import TELEMETRY_FIELDS


def _ns(t: float) -> int:
    return round(t * 1e9)


class LiveView:
    """The Foxglove server and its channels (module docstring); ``port`` 0 takes a free one."""

    def __init__(self, names: Sequence[str], host: str, port: int) -> None:
        import foxglove
        from foxglove import channels, messages

        self._m = messages
        self.server = foxglove.start_server(name="QGV digital twin", host=host, port=port)
        self.port = int(self.server.port)
        self.names = list(names)
        self._tf = channels.FrameTransformsChannel("/tf")
        self._poses = {n: channels.PoseInFrameChannel(f"/optitrack/{n}") for n in names}
        self._duty = {n: foxglove.Channel(f"/duty/{n}", message_encoding="json") for n in names}
        self._telemetry = {n: foxglove.Channel(f"/telemetry/{n}", message_encoding="json") for n in names}

    def _stamp(self, t: float) -> Any:
        ns = _ns(t)
        return self._m.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

    def _rotation(self, s: PoseSample) -> Any:
        return self._m.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * s.yaw), w=math.cos(0.5 * s.yaw))

    def _pose(self, s: PoseSample) -> Any:
        return self._m.Pose(position=self._m.Vector3(x=s.x, y=s.y, z=s.z), orientation=self._rotation(s))

    def samples(self, samples: Sequence[PoseSample]) -> None:
        m = self._m
        valid = [s for s in samples if s.valid]
        for s in valid:
            pose = m.PoseInFrame(timestamp=self._stamp(s.t_arrival), frame_id="world", pose=self._pose(s))
            self._poses[self.names[s.robot]].log(pose, log_time=_ns(s.t_arrival))
        if valid:
            transforms = [
                m.FrameTransform(
                    timestamp=self._stamp(s.t_arrival),
                    parent_frame_id="world",
                    child_frame_id=self.names[s.robot],
                    translation=m.Vector3(x=s.x, y=s.y, z=s.z),
                    rotation=self._rotation(s),
                )
                for s in valid
            ]
            self._tf.log(m.FrameTransforms(transforms=transforms), log_time=_ns(valid[-1].t_arrival))

    def duty(self, t: float, row: int, duty: np.ndarray) -> None:
        self._duty[self.names[row]].log({"left": float(duty[0]), "right": float(duty[1])}, log_time=_ns(t))

    def telemetry(self, t: float, row: int, values: np.ndarray) -> None:
        fields = dict(zip(TELEMETRY_FIELDS, map(float, values)))
        self._telemetry[self.names[row]].log(fields, log_time=_ns(t))

    def close(self) -> None:
        self.server.stop()
