"""Videos of runs, rendered off-screen from their logs (``twin render RUN_DIR``, ``twin run ... --video``).

``render_run`` writes ``RUN_DIR/video.mp4``: the run's ``scene.xml`` posed from the logs
(``twin.outputs.video.replay``), drawn by ``mujoco.Renderer`` from a camera of ``twin.outputs.video.cameras`` with the
decorations and text of ``twin.outputs.video.overlay``, and encoded by ffmpeg in a second process
(``twin.outputs.video.encoding``), so rendering and encoding overlap on two cores. The frames are drawn in a worker
process (``python -m twin.outputs.video.render``) started with the OpenGL back end of ``twin.outputs.video.gl``; the
worker closes its renderer explicitly. ``docs/video.md`` has the user's view and the measured speeds.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from controllers.numerics import TIME_TOL_S
from twin.outputs.fire.video import FireScene
from twin.outputs.progress import Progress, phase
from twin.outputs.video.cameras import CameraTrack, chase_camera, team_camera
from twin.outputs.video.encoding import CODECS, VideoEncoder
from twin.outputs.video.ghost import GHOST, Ghost
from twin.outputs.video.gl import GLBackendError, RenderError, gl_backend, worker_env
from twin.outputs.video.overlay import (
    D_MAX_M,
    FAULTY,
    FOLLOWER,
    HALO_RADIUS_M,
    INFLUENCE,
    LEADER,
    LINK,
    REFERENCE,
    RING,
    RING_SEGMENTS,
    Overlay,
    UserGeoms,
    halo,
    rgba,
)
from twin.outputs.video.replay import MAX_SEGMENTS, RenderInputError, Replay
from twin.physics.scene import OBSTACLE_PREFIX

__all__ = [
    "GLBackendError",
    "RenderError",
    "RenderInputError",
    "RenderOptions",
    "RenderResult",
    "check_render_input",
    "gl_backend",
    "render_run",
]

#: Selectable frame sizes, "WIDTHxHEIGHT" → (width, height) [px].
SIZES: dict[str, tuple[int, int]] = {"640x480": (640, 480), "1280x720": (1280, 720), "1920x1080": (1920, 1080)}
#: Tracking cameras; any camera named in scene.xml (e.g. ``overview``) can be given instead.
TRACKING_CAMERAS = ("team", "top", "chase")
MAX_FPS = 100  # the logs' rate: more frames per second would only repeat states


@dataclass(frozen=True)
class QualityPreset:
    """Anti-aliasing and shadows: what software rendering (Mesa llvmpipe) pays for (docs/video.md)."""

    msaa_samples: int  # multisample anti-aliasing of the off-screen buffer (0: none)
    shadow_map_px: int  # side of the lights' shadow map [px] (0: no shadows)


#: ``standard``: no anti-aliasing, no shadows (about 90–100 frames/s rendered + encoded at 640×480 on
#: 2 cores without GPU); ``high``: 4× MSAA and soft shadows (3–4× slower in software, free on a GPU).
QUALITY = {"standard": QualityPreset(0, 0), "high": QualityPreset(4, 1024)}


@dataclass(frozen=True)
class RenderOptions:
    """How a run is filmed.

    ``camera``: ``team`` (oblique, keeps the whole team in view), ``top`` (the same from straight above),
    ``chase`` or ``chase:<robot>`` (behind the leader or the named robot), or a camera of ``scene.xml``.
    ``size``: a key of :data:`SIZES`. ``fps``: frames per second of simulated time. ``codec``: ``h264``
    or ``vp9``. ``quality``: a key of :data:`QUALITY` (``high`` costs 3–4× the render time in software
    rendering, see ``docs/video.md``).
    """

    camera: str = "team"
    size: str = "1280x720"
    fps: int = 30
    codec: str = "h264"
    quality: str = "standard"

    def __post_init__(self) -> None:
        if self.size not in SIZES:
            raise RenderInputError(f"size {self.size!r}: expected one of {', '.join(SIZES)}")
        if not 1 <= self.fps <= MAX_FPS:
            raise RenderInputError(f"fps {self.fps}: expected 1 … {MAX_FPS} (the logs are at 100 Hz)")
        if self.codec not in CODECS:
            raise RenderInputError(f"codec {self.codec!r}: expected one of {', '.join(CODECS)}")
        if self.quality not in QUALITY:
            raise RenderInputError(f"quality {self.quality!r}: expected one of {', '.join(QUALITY)}")

    @property
    def width(self) -> int:
        return SIZES[self.size][0]

    @property
    def height(self) -> int:
        return SIZES[self.size][1]


@dataclass(frozen=True)
class RenderResult:
    """A rendered video: its path, frame count, wall time of rendering + encoding [s], GL back end."""

    path: Path
    frames: int
    wall_s: float
    backend: str

    @property
    def fps(self) -> float:
        """Frames rendered and encoded per wall second."""
        return self.frames / self.wall_s if self.wall_s > 0 else math.inf


def check_render_input(run_dir: Path, options: RenderOptions) -> None:
    """Raise :class:`RenderInputError` unless ``run_dir`` can be rendered with ``options``."""
    run_dir = Path(run_dir)
    for name in ("scene.xml", "scenario.yaml"):
        if not (run_dir / name).is_file():
            raise RenderInputError(f"{run_dir / name}: no such file (not a run directory?)")
    if not any((run_dir / "truth.parquet").glob("part-*.parquet")):
        raise RenderInputError(f"{run_dir / 'truth.parquet'}: no logged rows to render")
    kind, _, robot = options.camera.partition(":")
    if kind == "chase" and robot:
        robots = [r["name"] for r in yaml.safe_load((run_dir / "scenario.yaml").read_text())["robots"]]
        if robot not in robots:
            raise RenderInputError(f"camera {options.camera!r}: no robot {robot!r} (robots: {', '.join(robots)})")
    elif options.camera not in TRACKING_CAMERAS:
        named = [str(c.get("name")) for c in ET.parse(run_dir / "scene.xml").iter("camera") if c.get("name")]
        if options.camera not in named:
            raise RenderInputError(
                f"camera {options.camera!r}: expected {', '.join(TRACKING_CAMERAS)}, chase:<robot> or a "
                f"camera of {run_dir / 'scene.xml'} ({', '.join(named) or 'none'})"
            )


def render_run(
    run_dir: Path, options: RenderOptions = RenderOptions(), out: Path | None = None, progress: str | None = None
) -> RenderResult:
    """Render the run in ``run_dir`` (finished or killed) into ``out`` (default ``run_dir/video.mp4``); with
    ``progress`` (a label), its phases (video frames, encode) are shown on stderr (``twin.outputs.progress``)."""
    run_dir = Path(run_dir)
    check_render_input(run_dir, options)
    out = Path(out) if out is not None else run_dir / "video.mp4"
    payload = {"run_dir": str(run_dir), "options": asdict(options), "out": str(out), "progress": progress}
    result = run_worker(__name__, ["render", json.dumps(payload)], f"rendering {run_dir}")
    return RenderResult(Path(result["path"]), result["frames"], result["wall_s"], result["backend"])


def run_worker(module: str, args: list[str], what: str) -> dict[str, Any]:
    """Run ``python -m MODULE ARGS…`` (the render worker, or ``twin.bench.video``'s) with the chosen OpenGL back
    end; its last stdout line is JSON."""
    backend = gl_backend()
    command = [sys.executable, "-m", module, *args]
    proc = subprocess.run(command, env=worker_env(backend), stdout=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RenderError(f"{what} failed (render worker exit status {proc.returncode}, MUJOCO_GL={backend})")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def tune_for_rendering(model: mujoco.MjModel, width: int, height: int, quality: str) -> None:
    """Rendering-only changes to the loaded scene.xml (the file is not touched): an off-screen buffer large
    enough, a coarse rendering grid on planes (their lights are directional, so per-vertex lighting looks
    the same, and the arenas' 5 cm grid costs llvmpipe ~3 ms a frame), and the :data:`QUALITY` preset."""
    model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
    model.vis.global_.offheight = max(height, model.vis.global_.offheight)
    planes = model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
    half = model.geom_size[planes, :2].max(axis=1)
    model.geom_size[planes, 2] = np.maximum(model.geom_size[planes, 2], half / 4)
    preset = QUALITY[quality]
    model.vis.quality.offsamples = preset.msaa_samples
    model.vis.quality.shadowsize = preset.shadow_map_px


class FrameSource:
    """Draws the frames of a run's video (RGB arrays) with one ``mujoco.Renderer``; needs an OpenGL context,
    so it runs in the render worker. Use as a context manager: the renderer is closed on exit."""

    def __init__(self, run_dir: Path, options: RenderOptions) -> None:
        self.options = options
        self.model = mujoco.MjModel.from_xml_path(str(Path(run_dir) / "scene.xml"))
        tune_for_rendering(self.model, options.width, options.height, options.quality)
        self.data = mujoco.MjData(self.model)
        self.replay = Replay.load(run_dir, self.model, options.fps)
        n, n_obstacles = len(self.replay.robots), len(self.replay.scenario.obstacles)
        self.ghost = Ghost.load(run_dir, self.replay)  # a shadow run's predictions (twin.outputs.video.ghost)
        user_geoms = n * (2 * MAX_SEGMENTS + 5) + len(self.replay.links) + n_obstacles * (RING_SEGMENTS + 1)
        user_geoms += FireScene.user_geoms(self.replay)
        self.renderer = mujoco.Renderer(
            self.model, options.height, options.width, max_geom=2 * self.model.ngeom + user_geoms
        )
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = QUALITY[options.quality].shadow_map_px > 0
        self.geoms = UserGeoms(self.renderer.scene, options.height / 720)
        self.overlay = _overlay(self.replay, options, self.ghost)
        self.fire = FireScene.of(self.model, self.replay, options.width)
        self.camera, self.track = self._camera(options.camera)
        self._chassis = [self.model.material(f"{name}/chassis").id for name in self.replay.robots]
        self._obstacles = [self.model.geom(f"{OBSTACLE_PREFIX}{o.name}").id for o in self.replay.scenario.obstacles]
        self._role = [LEADER] + [FOLLOWER] * (n - 1)
        self._links = self.replay.links

    def _camera(self, spec: str) -> tuple[mujoco.MjvCamera, CameraTrack | None]:
        cam = mujoco.MjvCamera()
        track = _track(spec, self.model, self.replay, self.options, self.overlay, self.fire)
        if track is None:
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = self.model.camera(spec).id
        else:
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        return cam, track

    def __len__(self) -> int:
        return len(self.replay.t)

    def frames(self, limit: int | None = None) -> Iterator[np.ndarray]:
        """The frames in order (each a new (height, width, 3) uint8 RGB array)."""
        for k in range(len(self) if limit is None else min(limit, len(self))):
            yield self.frame(k)

    def frame(self, k: int) -> np.ndarray:
        r, m, d = self.replay, self.model, self.data
        d.qpos[:] = r.qpos[k]
        d.mocap_pos[:] = r.mocap_pos[k]
        if self.fire is not None:
            self.fire.pose(k)
        mujoco.mj_forward(m, d)
        faulty = [k >= r.faulty_from.get(name, len(r.t)) for name in r.robots]
        for i, mat in enumerate(self._chassis):
            m.mat_rgba[mat, :3] = FAULTY if faulty[i] else self._role[i]
        self.aim(self.camera, k)
        self.renderer.update_scene(d, camera=self.camera)
        self._decorate(k, faulty)
        if self.fire is not None:
            self.fire.mark_uavs(k, self.geoms)
        img = self.renderer.render()
        scene = self.renderer.scene
        more = self.fire.uav_labels(k) if self.fire is not None else []
        self.overlay.draw(img, k, mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1]), more)
        if self.fire is not None:
            self.fire.draw_inset(img, d)
        return img

    def aim(self, camera: mujoco.MjvCamera, k: int) -> None:
        """Point ``camera`` (of this video's kind) as the video's frame ``k`` looks."""
        camera.type, camera.fixedcamid = self.camera.type, self.camera.fixedcamid
        if self.track is not None:
            camera.lookat[:] = self.track.lookat[k]
            camera.distance = self.track.distance[k]
            camera.azimuth = self.track.azimuth[k]
            camera.elevation = self.track.elevation[k]

    def _decorate(self, k: int, faulty: list[bool]) -> None:
        r, g = self.replay, self.geoms
        for gid in self._obstacles:
            center = self.data.geom_xpos[gid, :2]
            g.disc(center, D_MAX_M, 0.004, rgba(INFLUENCE, 0.12))
            ring = np.column_stack([center + D_MAX_M * RING, np.full(len(RING), 0.006)])
            g.polyline(ring, rgba(INFLUENCE), 2.0)
        xy = r.pose[k, :, :2]
        for i, (path, (t_trail, p_trail)) in enumerate(zip(r.reference, r.trail)):
            if len(path) > 1:
                g.polyline(np.column_stack([path, np.full(len(path), 0.008)]), rgba(REFERENCE, 0.9), 2.0)
            if np.isfinite(r.reference_now[k, i]).all():
                g.sphere(np.array([*r.reference_now[k, i], 0.03]), 0.03, rgba(REFERENCE))
            past = p_trail[t_trail <= r.t[k] + TIME_TOL_S]
            trail = np.vstack([past, xy[i]])
            g.polyline(np.column_stack([trail, np.full(len(trail), 0.01)]), rgba(self._role[i]), 3.0)
            g.disc(xy[i], HALO_RADIUS_M, 0.003, halo(FAULTY if faulty[i] else self._role[i]))
        for a, b in self._links:
            g.polyline(np.array([[*xy[a], 0.02], [*xy[b], 0.02]]), rgba(LINK, 0.8), 2.0)
        if self.ghost is not None:
            self.ghost.draw(k, g, xy)

    def close(self) -> None:
        self.renderer.close()
        if self.fire is not None:
            self.fire.close()

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ========================================================================================= the worker
def camera_track(run_dir: Path, options: RenderOptions) -> CameraTrack | None:
    """The free camera of a run's video frame by frame, as :class:`FrameSource` aims it (no GL needed: for
    projecting points into its pictures); None for a camera of the scene."""
    model = mujoco.MjModel.from_xml_path(str(Path(run_dir) / "scene.xml"))
    replay = Replay.load(run_dir, model, options.fps)
    overlay = _overlay(replay, options, Ghost.load(run_dir, replay))
    return _track(options.camera, model, replay, options, overlay, FireScene.of(model, replay, options.width))


def _overlay(replay: Replay, options: RenderOptions, ghost: Ghost | None) -> Overlay:
    keys = () if ghost is None else (("predicted ghost", GHOST, "box"),)
    return Overlay(replay, options.width, options.height, options.fps, keys)


def _track(
    spec: str, model: mujoco.MjModel, replay: Replay, options: RenderOptions, overlay: Overlay, fire: FireScene | None
) -> CameraTrack | None:
    """``team``, ``top`` and ``chase[:ROBOT]`` as free-camera tracks; None for a camera of the scene."""
    kind, _, robot = spec.partition(":")
    r = replay
    if kind == "chase":
        return chase_camera(r.t, r.pose[:, r.robots.index(robot or r.robots[0])])
    if kind not in ("team", "top"):
        return None
    points = np.concatenate([r.pose[:, :, :2], np.zeros((*r.pose.shape[:2], 1))], axis=2)  # on the floor
    if fire is not None:  # the UAVs in the air and the fire in view too
        points = np.concatenate([points, fire.framing_points()], axis=1)
    panels = max(overlay.legend_bottom_px, 0 if fire is None else fire.inset_bottom_px)  # kept clear
    aspect, fovy = options.width / options.height, float(model.vis.global_.fovy)
    return team_camera(r.t, points, fovy, aspect, top=kind == "top", reserved_top=panels / options.height)


def _render_task(p: dict[str, Any]) -> dict[str, Any]:
    options, out = RenderOptions(**p["options"]), Path(p["out"])
    start = time.perf_counter()
    progress = Progress(p["progress"]) if p.get("progress") else None
    with FrameSource(Path(p["run_dir"]), options) as src:
        enc = VideoEncoder(out, options.width, options.height, options.fps, options.codec)
        try:
            with phase(progress, "video frames", len(src), "frames") as bar:
                for img in src.frames():
                    enc.write(img)
                    bar.update()
        except BaseException:
            enc.abort()
            raise
        with phase(progress, "encode"):
            enc.close()
    return {
        "path": str(out),
        "frames": enc.frames,
        "wall_s": time.perf_counter() - start,
        "backend": os.environ.get("MUJOCO_GL", ""),
    }


def _worker(argv: list[str]) -> int:
    """``python -m twin.outputs.video.render render PAYLOAD_JSON``: prints one JSON line with the result."""
    print(json.dumps(_render_task(json.loads(argv[1]))))
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1:]))
