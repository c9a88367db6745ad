"""What the video of a fire mission adds (``twin render`` of a run with ``fire`` and ``aerial``): the fire
posed from its spread model at each frame (``twin.physics.fire``), a team camera that keeps the QGVs, the
UAVs and the fire in view, and an inset of one UAV's downward camera (the UAV that first saw the fire, else
the UAV leader) in the picture's upper right corner, as its detector saw the world, and a translucent
marker around each UAV (at the video's scale a UAV is a few pixels).
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.aerial.fire_spread import FireSpread
from twin.outputs.video.overlay import UserGeoms
from twin.outputs.video.replay import Replay
from twin.physics.fire import fire_geoms, fire_of

INSET_FRACTION = 0.3
"""The inset's width over the picture's."""
BORDER_PX = 2
MARKER_RADIUS_M = 0.6
MARKER_RGBA = np.array([0.2, 0.8, 1.0, 0.35])


class FireScene:
    """The fire and the UAVs of a replayed run (module docstring); close it to free the inset's renderer."""

    def __init__(self, model: mujoco.MjModel, replay: Replay, width: int) -> None:
        """``width``: the picture's [px] (the inset is ``INSET_FRACTION`` of it, at the camera's 4:3)."""
        scn = replay.scenario
        assert scn.fire is not None
        self.model, self.replay = model, replay
        self.fire: FireSpread = fire_of(scn)
        self.front_m = scn.fire.front_width_m
        aerial = scn.aerial
        uavs = [] if aerial is None else [u.name for u in aerial.uavs]
        self._uav_qpos = [model.joint(f"{u}/root").qposadr[0] for u in uavs]
        self.inset_camera: str | None = None
        self._inset: mujoco.Renderer | None = None
        if aerial is not None:
            seen = next((e["uav"] for _, e in replay.events if e.get("type") == "fire_detected"), None)
            self.inset_camera = f"{seen or aerial.leader.name}/down"
            w = int(width * INSET_FRACTION) // 2 * 2
            self._inset = mujoco.Renderer(model, int(w * 3 / 4), w)

    @classmethod
    def of(cls, model: mujoco.MjModel, replay: Replay, width: int) -> FireScene | None:
        return cls(model, replay, width) if replay.scenario.fire is not None else None

    def pose(self, k: int) -> None:
        """Draw the fire as it is at frame k (before the scene is updated)."""
        fire_geoms(self.fire, float(self.replay.t[k]), self.front_m).apply(self.model)

    def framing_points(self) -> np.ndarray:
        """(K, M, 2) [m]: the UAVs' positions and the fire's perimeter at every frame, for the team camera."""
        r = self.replay
        uav = np.stack([r.qpos[:, [j, j + 1]] for j in self._uav_qpos], axis=1) if self._uav_qpos else None
        fire = np.stack([self.fire.perimeter(float(t), 8) for t in r.t])
        return fire if uav is None else np.concatenate([uav, fire], axis=1)

    def mark_uavs(self, k: int, geoms: UserGeoms) -> None:
        """A translucent sphere around each UAV at frame k."""
        for j in self._uav_qpos:
            geoms.sphere(self.replay.qpos[k, j : j + 3], MARKER_RADIUS_M, MARKER_RGBA)

    def draw_inset(self, img: np.ndarray, data: mujoco.MjData) -> None:
        """Paste the inset camera's picture, for the state in ``data``, into ``img``'s lower right corner."""
        if self._inset is None or self.inset_camera is None:
            return
        self._inset.update_scene(data, camera=self.inset_camera)
        small = self._inset.render()
        h, w = small.shape[:2]
        y0, x0 = 3 * BORDER_PX, img.shape[1] - w - 3 * BORDER_PX
        img[y0 - BORDER_PX : y0 + h + BORDER_PX, x0 - BORDER_PX : x0 + w + BORDER_PX] = 255
        img[y0 : y0 + h, x0 : x0 + w] = small

    def close(self) -> None:
        if self._inset is not None:
            self._inset.close()
