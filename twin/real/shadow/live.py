"""The shadow's live view (``twin shadow --foxglove``): ``twin serve``'s channels (``twin.real.serve.live``:
``/tf``, ``/optitrack/<robot>``, ``/duty/<robot>``, ``/telemetry/<robot>``) and the predicted ghost beside
the real robot, every message stamped with the capture's clock:

- ``/tf``: also world → ``<robot>_ghost``, the prediction's pose at its horizon, as each finishes;
- ``/ghost/<robot>`` (``foxglove.PoseInFrame``): the same pose;
- ``/shadow/<robot>`` (JSON): the prediction's position and heading error, its bound, the drive residuals
  and whether the robot's alarm is raised;
- ``/scene`` (``foxglove.SceneUpdate``): each robot's footprint locked to its frame (opaque) and to its
  ghost's (translucent, red while the alarm is raised).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from controllers.reconfiguration.footprint import FOOTPRINT_HALF_WIDTH_M, FOOTPRINT_X_M
from twin.real.serve.live import LiveView

REAL_RGBA = (0.2, 0.4, 0.8, 0.9)
GHOST_RGBA = (0.6, 0.8, 1.0, 0.35)
ALARM_RGBA = (0.95, 0.15, 0.1, 0.5)


class ShadowView(LiveView):
    """The live view (module docstring); ``port`` 0 takes a free one."""

    def __init__(self, names: Sequence[str], host: str, port: int) -> None:
        super().__init__(names, host, port)
        import foxglove
        from foxglove import channels

        self._ghost = {n: channels.PoseInFrameChannel(f"/ghost/{n}") for n in names}
        self._error = {n: foxglove.Channel(f"/shadow/{n}", message_encoding="json") for n in names}
        self._scene = channels.SceneUpdateChannel("/scene")

    def _footprint(self, frame: str, rgba: tuple[float, ...], t: float) -> Any:
        m = self._m
        length, width = FOOTPRINT_X_M[1] - FOOTPRINT_X_M[0], 2 * FOOTPRINT_HALF_WIDTH_M
        pose = m.Pose(
            position=m.Vector3(x=0.5 * (FOOTPRINT_X_M[0] + FOOTPRINT_X_M[1]), y=0.0, z=0.1),
            orientation=m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        )
        cube = m.CubePrimitive(
            pose=pose,
            size=m.Vector3(x=length, y=width, z=0.2),
            color=m.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
        )
        return m.SceneEntity(timestamp=self._stamp(t), frame_id=frame, id=frame, frame_locked=True, cubes=[cube])

    def prediction(self, row: dict[str, Any], alarm: bool) -> None:
        """A finished prediction of ``row["robot"]`` (a ``shadow.parquet`` row) and its robot's alarm state."""
        m, name, t = self._m, str(row["robot"]), float(row["t"])
        yaw = float(row["yaw_pred"])
        rotation = m.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))
        position = m.Vector3(x=float(row["x_pred"]), y=float(row["y_pred"]), z=0.0)
        pose = m.PoseInFrame(
            timestamp=self._stamp(t), frame_id="world", pose=m.Pose(position=position, orientation=rotation)
        )
        self._ghost[name].log(pose, log_time=_ns(t))
        ghost = m.FrameTransform(
            timestamp=self._stamp(t),
            parent_frame_id="world",
            child_frame_id=f"{name}_ghost",
            translation=position,
            rotation=rotation,
        )
        self._tf.log(m.FrameTransforms(transforms=[ghost]), log_time=_ns(t))
        keys = ("error_m", "heading_error_rad", "bound_m", "residual_left", "residual_right")
        self._error[name].log({k: _finite(row[k]) for k in keys} | {"alarm": alarm}, log_time=_ns(t))
        entities = [
            self._footprint(name, REAL_RGBA, t),
            self._footprint(f"{name}_ghost", ALARM_RGBA if alarm else GHOST_RGBA, t),
        ]
        self._scene.log(m.SceneUpdate(entities=entities), log_time=_ns(t))


def _ns(t: float) -> int:
    return round(t * 1e9)


def _finite(v: Any) -> float | None:
    f = float(v)
    return f if math.isfinite(f) else None
