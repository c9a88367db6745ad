"""What the video of a fire mission adds (``twin render`` of a run with ``fire`` and ``aerial``): the fire
posed from its spread model at each frame (``twin.physics.fire``), a team camera that keeps the QGVs, the
UAVs in the air and the fire in view, an inset of one UAV's downward camera (the UAV that first saw the
fire, else the UAV leader) in the picture's upper right corner, as its detector saw the world, and each UAV
drawn to be found at a glance (at the video's scale a UAV is a few pixels): a ring around it in
``UAV``, a line down to the floor under it, its name, and its path over the last ``TRAIL_S`` seconds,
which on the perimeter is the path it circles.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.aerial.fire_spread import FireSpread
from twin.outputs.video.overlay import RING, RING_SEGMENTS, UAV, UserGeoms, rgba
from twin.outputs.video.replay import Replay
from twin.physics.fire import fire_geoms, fire_of

INSET_FRACTION = 0.3
"""The inset's width over the picture's."""
BORDER_PX = 2
RING_RADIUS_M = 0.8
TRAIL_S = 30.0
"""The UAV's path drawn behind it [s]: about a lap of the perimeter at the mission's speeds."""
TRAIL_POINTS = 60
GEOMS_PER_UAV = TRAIL_POINTS + RING_SEGMENTS + 1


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
        self.uav_names = uavs
        self._uav_qpos = [model.joint(f"{u}/root").qposadr[0] for u in uavs]
        self._trail_frames = max(1, round(TRAIL_S / (replay.t[1] - replay.t[0]))) if len(replay.t) > 1 else 1
        self.inset_camera: str | None = None
        self._inset: mujoco.Renderer | None = None  # made at the first frame: a scene is built without GL
        self._inset_size = (0, 0)  # (height, width) [px]
        if aerial is not None:
            seen = next((e["uav"] for _, e in replay.events if e.get("type") == "fire_detected"), None)
            self.inset_camera = f"{seen or aerial.leader.name}/down"
            w = int(width * INSET_FRACTION) // 2 * 2
            self._inset_size = (int(w * 3 / 4), w)

    @classmethod
    def of(cls, model: mujoco.MjModel, replay: Replay, width: int) -> FireScene | None:
        return cls(model, replay, width) if replay.scenario.fire is not None else None

    def pose(self, k: int) -> None:
        """Draw the fire as it is at frame k (before the scene is updated)."""
        fire_geoms(self.fire, float(self.replay.t[k]), self.front_m).apply(self.model)

    @staticmethod
    def user_geoms(replay: Replay) -> int:
        """The decoration geoms :meth:`mark_uavs` adds to a frame, for the renderer's scene."""
        aerial = replay.scenario.aerial
        return 0 if aerial is None else GEOMS_PER_UAV * len(aerial.uavs)

    def uav_labels(self, k: int) -> list[tuple[str, np.ndarray]]:
        """(name, position (3,) [m]) of each UAV at frame k, for the overlay's labels."""
        return [(name, self.replay.qpos[k, j : j + 3]) for name, j in zip(self.uav_names, self._uav_qpos)]

    def framing_points(self) -> np.ndarray:
        """(K, M, 3) [m]: the UAVs' positions, in the air, and the fire's perimeter on the floor at every
        frame, for the team camera."""
        r = self.replay
        fire = np.stack([self.fire.perimeter(float(t), 8) for t in r.t])
        fire = np.concatenate([fire, np.zeros((*fire.shape[:2], 1))], axis=2)
        if not self._uav_qpos:
            return fire
        uav = np.stack([r.qpos[:, j : j + 3] for j in self._uav_qpos], axis=1)
        return np.concatenate([uav, fire], axis=1)

    def mark_uavs(self, k: int, geoms: UserGeoms) -> None:
        """Each UAV at frame k: a ring around it, a line down to the floor, its path of the last ``TRAIL_S``
        seconds (``TRAIL_POINTS`` points at most)."""
        colour = rgba(UAV)
        first = max(0, k - self._trail_frames)
        frames = np.unique(np.linspace(first, k, TRAIL_POINTS).round().astype(int))
        for j in self._uav_qpos:
            here = self.replay.qpos[k, j : j + 3]
            geoms.polyline(self.replay.qpos[frames, j : j + 3], rgba(UAV, 0.8), 3.0)
            geoms.polyline(np.column_stack([here[:2] + RING_RADIUS_M * RING, np.full(len(RING), here[2])]), colour, 3.0)
            geoms.polyline(np.array([here, [here[0], here[1], 0.02]]), rgba(UAV, 0.5), 1.5)

    @property
    def inset_bottom_px(self) -> int:
        """The inset's lower edge, border included [px from the top]; 0 without an inset."""
        return 0 if self.inset_camera is None else 4 * BORDER_PX + self._inset_size[0]

    def draw_inset(self, img: np.ndarray, data: mujoco.MjData) -> None:
        """Paste the inset camera's picture, for the state in ``data``, into ``img``'s lower right corner."""
        if self.inset_camera is None:
            return
        if self._inset is None:
            self._inset = mujoco.Renderer(self.model, *self._inset_size)
        self._inset.update_scene(data, camera=self.inset_camera)
        small = self._inset.render()
        h, w = small.shape[:2]
        y0, x0 = 3 * BORDER_PX, img.shape[1] - w - 3 * BORDER_PX
        img[y0 - BORDER_PX : y0 + h + BORDER_PX, x0 - BORDER_PX : x0 + w + BORDER_PX] = 255
        img[y0 : y0 + h, x0 : x0 + w] = small

    def close(self) -> None:
        if self._inset is not None:
            self._inset.close()
