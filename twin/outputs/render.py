"""Videos of runs, rendered off-screen from their logs (no second simulation).

``twin render RUN_DIR`` and ``twin run ... --video`` write ``RUN_DIR/video.mp4``: the run's own
``scene.xml`` posed frame by frame from ``state.parquet`` (the whole scene's ``qpos`` and mocap poses at
100 Hz; kinematic-plant runs, which log none, pose the robots' free joints from ``truth.parquet``: x, y,
yaw, z from the model, wheel angles integrated from the logged wheel speeds), drawn by
``mujoco.Renderer``. Decorations are user geoms appended to the ``mjvScene`` after ``update_scene``
(reference paths, trails, formation links, obstacle influence circles, role halos); text is drawn with
OpenCV (legend, event captions, robot names). Frames are encoded by ffmpeg in a second process
(:mod:`twin.outputs.encoding`), so rendering and encoding overlap on two cores. ``docs/video.md`` has the user's
view and the measured speeds.

Time: frame k shows simulated time t_k = k / fps, k = 0 … K−1 with K = ⌊t_end·fps⌋, so the video lasts
the run's simulated duration t_end (for a killed run: the last instant every table reached). Each frame
shows the latest logged state at or before t_k. The logs are on the 10 ms motion-capture grid (every 10th
1 ms physics tick), so at the default 30 fps, which does not divide 100 Hz, a frame's state is at most
10 ms old (a third of a frame); at 25 or 50 fps every frame lands exactly on a logged state.

Off-screen OpenGL: MuJoCo binds its OpenGL back end (``MUJOCO_GL``) when it is first imported, which in a
``twin`` process has already happened by the time a video is wanted. So frames are drawn in a worker
process (``python -m twin.outputs.render``) started with the back end chosen by :func:`gl_backend`: an explicit
``MUJOCO_GL`` wins; otherwise EGL, else OSMesa, each probed in a throw-away process; when none works,
:class:`GLBackendError` names the system package to install. The worker closes its renderer explicitly.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path
from typing import Any, Iterator

import cv2
import mujoco
import numpy as np
import yaml

from controllers.avoidance import ImpedanceParams
from twin.outputs.runlog import read_events, table_columns
from twin.scenario import FormationCfg, Scenario
from twin.physics.scene import OBSTACLE_PREFIX, yaw_quat
from twin.outputs.encoding import CODECS, VideoEncoder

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

#: Obstacle-avoidance influence distance d_max [m] drawn around each obstacle (Table 3.1).
D_MAX_M = ImpedanceParams().d_max_m
#: Seconds an event caption stays on screen (``run_failed`` stays to the end).
CAPTION_HOLD_S = 4.0
#: Event types captioned, with their label (high-rate diagnostics such as mocap_dropout are not).
CAPTIONS = {
    "fault_injected": "fault injected", "fault_detected": "fault detected", "decision": "decision",
    "assignment": "assignment", "reassignment": "reassignment",
    "reconfiguration_done": "reconfiguration done", "collision": "collision", "run_failed": "run failed",
}

# Colours, RGB in [0, 1].
LEADER = (0.10, 0.45, 0.95)
FOLLOWER = (0.15, 0.75, 0.30)
FAULTY = (0.95, 0.15, 0.10)
REFERENCE = (1.00, 0.80, 0.10)
LINK = (1.00, 1.00, 1.00)
INFLUENCE = (1.00, 0.45, 0.15)
_CAPTION_RGB = {"fault_injected": FAULTY, "run_failed": FAULTY, "collision": (1.0, 0.85, 0.2),
                "fault_detected": (1.0, 0.6, 0.2)}

MAX_SEGMENTS = 200  # per polyline (reference path, trail), after simplification
RING_SEGMENTS = 36  # per influence circle
HALO_RADIUS_M = 0.32  # disc under each robot, in its role colour (the QGV is 0.48 m long)


# ============================================================================== options, errors, API
class RenderError(RuntimeError):
    """A video could not be rendered (the worker's own messages are on stderr)."""


class RenderInputError(ValueError):
    """Invalid render input: a missing run-directory file, an unknown camera, size, fps, codec or quality."""


class GLBackendError(RenderError):
    """No off-screen OpenGL back end works; the message names the system package to install."""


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
        named = [c.get("name") for c in ET.parse(run_dir / "scene.xml").iter("camera") if c.get("name")]
        if options.camera not in named:
            raise RenderInputError(
                f"camera {options.camera!r}: expected {', '.join(TRACKING_CAMERAS)}, chase:<robot> or a "
                f"camera of {run_dir / 'scene.xml'} ({', '.join(named) or 'none'})"
            )


def render_run(run_dir: Path, options: RenderOptions = RenderOptions(), out: Path | None = None) -> RenderResult:
    """Render the run in ``run_dir`` (finished or killed) into ``out`` (default ``run_dir/video.mp4``)."""
    run_dir = Path(run_dir)
    check_render_input(run_dir, options)
    out = Path(out) if out is not None else run_dir / "video.mp4"
    payload = {"run_dir": str(run_dir), "options": asdict(options), "out": str(out)}
    result = _run_worker("render", payload, f"rendering {run_dir}")
    return RenderResult(Path(result["path"]), result["frames"], result["wall_s"], result["backend"])


def measure_fps(run_dir: Path, sizes: tuple[str, ...] = ("640x480", "1280x720"),
                frames: int = 150) -> dict[str, float]:
    """Frames per wall second of rendering alone, encoding alone and both together, at each size.

    Keys ``render_fps_<size>``, ``encode_fps_<size>``, ``render_encode_fps_<size>``; ``frames`` frames of
    the run in ``run_dir`` with the default options otherwise (team camera, 30 fps, h264, standard quality).
    """
    check_render_input(run_dir, RenderOptions())
    payload = {"run_dir": str(run_dir), "sizes": list(sizes), "frames": frames}
    return _run_worker("bench", payload, f"measuring render speed on {run_dir}")


# ================================================================================= OpenGL back end
_PROBE = "import mujoco; c = mujoco.GLContext(64, 64); c.make_current(); c.free()"
_INSTALL_HINT = {
    "egl": "EGL needs libEGL with a Mesa or GPU driver (Debian: apt-get install libegl1 libgl1-mesa-dri)",
    "osmesa": "OSMesa needs libOSMesa (Debian: apt-get install libosmesa6)",
}


def gl_backend() -> str:
    """The ``MUJOCO_GL`` value the render worker runs with (probed once per process and setting)."""
    return _probe_backends(os.environ.get("MUJOCO_GL") or None)


@cache
def _probe_backends(explicit: str | None) -> str:
    candidates = [explicit] if explicit else ["egl", "osmesa"]
    failures = []
    for backend in candidates:
        error = _probe(backend)
        if error is None:
            return backend
        hint = _INSTALL_HINT.get(backend, "unset MUJOCO_GL to let twin choose EGL or OSMesa")
        failures.append(f"MUJOCO_GL={backend}: {error}. {hint}")
    raise GLBackendError("no off-screen OpenGL for rendering videos:\n  " + "\n  ".join(failures))


def _probe(backend: str) -> str | None:
    """None if MuJoCo can make an OpenGL context with ``backend`` in a fresh process, else the error."""
    proc = subprocess.run([sys.executable, "-c", _PROBE], env=_worker_env(backend), capture_output=True,
                          text=True, timeout=120)
    if proc.returncode == 0:
        return None
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def _worker_env(backend: str) -> dict[str, str]:
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)  # MuJoCo's EGL / OSMesa modules set the matching one
    return env


def _run_worker(task: str, payload: dict[str, Any], what: str) -> dict[str, Any]:
    """Run ``python -m twin.outputs.render TASK PAYLOAD`` with the chosen back end; its last stdout line is JSON."""
    backend = gl_backend()
    proc = subprocess.run([sys.executable, "-m", "twin.outputs.render", task, json.dumps(payload)],
                          env=_worker_env(backend), stdout=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RenderError(f"{what} failed (render worker exit status {proc.returncode}, MUJOCO_GL={backend})")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ===================================================================================== from the logs
def frame_times(t_end: float, fps: int) -> np.ndarray:
    """Frame times [s]: k / fps for k = 0 … ⌊t_end·fps⌋ − 1 (at least one frame)."""
    return np.arange(max(1, math.floor(t_end * fps + 1e-6))) / fps


def latest_at(t_log: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Index of the latest logged time at or before each ``t`` (the first sample before the log starts)."""
    return np.clip(np.searchsorted(t_log, np.asarray(t) + 1e-9, side="right") - 1, 0, len(t_log) - 1)


def simplify(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the vertices of ``points`` (n, 2) [m] that Ramer–Douglas–Peucker keeps: the polyline
    through them stays within ``tolerance`` [m] of every point (first and last always kept)."""
    n = len(points)
    if n < 3:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        chord = points[b] - points[a]
        rel = points[a + 1:b] - points[a]
        length = math.hypot(*chord)
        dist = np.abs(rel[:, 0] * chord[1] - rel[:, 1] * chord[0]) / length if length > 0 else np.hypot(*rel.T)
        j = int(np.argmax(dist))
        if dist[j] > tolerance:
            m = a + 1 + j
            keep[m] = True
            stack += [(a, m), (m, b)]
    return np.flatnonzero(keep)


def _path_vertices(points: np.ndarray) -> np.ndarray:
    """Indices of the vertices drawn for a path: simplified to within 0.2 % of its extent (at least 2 mm),
    coarser until at most MAX_SEGMENTS segments remain (every line geom costs the software renderer)."""
    finite = np.flatnonzero(np.isfinite(points).all(axis=1))
    if len(finite) == 0:
        return finite
    tolerance = 0.002 * max(1.0, float(np.ptp(points[finite], axis=0).max()))
    while len(keep := simplify(points[finite], tolerance)) > MAX_SEGMENTS + 1:
        tolerance *= 2
    return finite[keep]


@dataclass
class Replay:
    """What a video shows, from a run directory's logs, sampled at the frame times.

    Arrays are indexed by frame k (K frames) and robot i (N robots, row 0 the leader).
    """

    scenario: Scenario
    t: np.ndarray  # (K,) frame times [s]
    qpos: np.ndarray  # (K, nq) MuJoCo configuration of the scene
    mocap_pos: np.ndarray  # (K, nmocap, 3) [m] mocap bodies (moving obstacles)
    pose: np.ndarray  # (K, N, 3): x, y [m], yaw [rad] of each robot's reference point q (truth)
    trail: list[tuple[np.ndarray, np.ndarray]]  # per robot: times (M,) [s], positions (M, 2) [m]
    reference: list[np.ndarray]  # per robot: its trajectory's path (P, 2) [m] (P = 0: none, or formation)
    reference_now: np.ndarray  # (K, N, 2) [m] reference point at each frame (NaN before the first)
    events: list[tuple[int, dict[str, Any]]]  # (first frame showing it, event) for captioned events
    faulty_from: dict[str, int]  # robot → first frame showing its first fault_injected event

    @property
    def robots(self) -> list[str]:
        return self.scenario.robot_names

    @property
    def links(self) -> list[tuple[int, int]]:
        """Formation links (leader row, follower row): each formation follower to the robot it follows;
        without formation followers, row 0 to every other robot."""
        names = self.robots
        follows = [(names.index(r.controller.leader), i) for i, r in enumerate(self.scenario.robots)
                   if isinstance(r.controller, FormationCfg)]
        return follows or [(0, i) for i in range(1, len(names))]

    @classmethod
    def load(cls, run_dir: Path, model: mujoco.MjModel, fps: int) -> "Replay":
        """Read the logs of a finished or killed run (only complete Parquet parts are read)."""
        run_dir = Path(run_dir)
        scn = Scenario.model_validate(yaml.safe_load((run_dir / "scenario.yaml").read_text()))
        truth = [table_columns(run_dir, "truth", name) for name in scn.robot_names]
        if any(len(tr.get("t", ())) == 0 for tr in truth):
            raise RenderInputError(f"{run_dir / 'truth.parquet'}: a robot has no logged rows")
        state = table_columns(run_dir, "state")
        t_end = min(float(tr["t"][-1]) for tr in truth)
        if state:
            t_end = min(t_end, float(state["t"][-1]))
        t = frame_times(t_end, fps)
        idx = [latest_at(tr["t"], t) for tr in truth]
        pose = np.stack([np.column_stack([tr["x"][i], tr["y"][i], tr["yaw"][i]]) for tr, i in zip(truth, idx)], 1)
        if state:
            qpos, mocap_pos = _state_frames(state, model, t)
        else:
            qpos, mocap_pos = _kinematic_frames(scn, model, t, truth, idx)
        trail = [_trail(tr) for tr in truth]
        reference, reference_now = _references(run_dir, scn, t)
        events = _captioned_events(run_dir, fps, len(t))
        faulty_from: dict[str, int] = {}
        for k, e in events:
            if e["type"] == "fault_injected":
                faulty_from.setdefault(str(e.get("robot")), k)
        return cls(scn, t, qpos, mocap_pos, pose, trail, reference, reference_now, events, faulty_from)


def _trail(truth: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A robot's whole logged path, simplified: vertex times (M,) [s] and positions (M, 2) [m]."""
    xy = np.column_stack([truth["x"], truth["y"]])
    keep = _path_vertices(xy)
    return truth["t"][keep], xy[keep]


def _references(run_dir: Path, scn: Scenario, t: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Per robot the path of its trajectory (P, 2) [m] (empty for formation followers, whose slot moves
    with the leader, and robots without reference), and the reference point at each frame (K, N, 2) [m]
    (NaN before the first control period), from ``control.parquet``'s ``x_ref``, ``y_ref``."""
    paths, now = [], np.full((len(t), len(scn.robots), 2), np.nan)
    for i, robot in enumerate(scn.robots):
        c = table_columns(run_dir, "control", robot.name)
        ref = np.column_stack([c.get("x_ref", []), c.get("y_ref", [])])
        known_path = robot.controller.type == "trajectory_tracking"
        paths.append(ref[_path_vertices(ref)] if known_path else np.empty((0, 2)))
        finite = np.isfinite(ref).all(axis=1)
        if finite.any():
            t_ref = c["t"][finite]
            now[:, i] = ref[finite][latest_at(t_ref, t)]
            now[t < t_ref[0], i] = np.nan
    return paths, now


def _captioned_events(run_dir: Path, fps: int, frames: int) -> list[tuple[int, dict[str, Any]]]:
    """The events of :data:`CAPTIONS` with the first frame that shows each: the frame whose interval
    [t_k, t_k + 1/fps) holds the event, or the last frame for events after it (a ``run_failed``)."""
    return [(int(min(math.floor(float(e["t"]) * fps + 1e-6), frames - 1)), e)
            for e in read_events(run_dir) if e.get("type") in CAPTIONS]


def _state_frames(state: dict[str, np.ndarray], model: mujoco.MjModel,
                  t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """qpos and mocap poses at the frame times from ``state.parquet`` (see docs/logs.md)."""
    columns = [f"s{j:03d}" for j in range(model.nq + 3 * model.nmocap)]
    if set(columns) != set(state) - {"t"}:
        raise RenderInputError(f"state.parquet has {len(state) - 1} state columns, scene.xml needs {len(columns)}")
    rows = np.column_stack([state[c] for c in columns])[latest_at(state["t"], t)]
    return rows[:, : model.nq], rows[:, model.nq:].reshape(len(t), model.nmocap, 3)


def _kinematic_frames(scn: Scenario, model: mujoco.MjModel, t: np.ndarray, truth: list[dict[str, np.ndarray]],
                      idx: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """qpos and mocap poses without ``state.parquet``: robots' free joints from truth (x, y, yaw; z from the
    model), wheel angles integrated from the logged wheel speeds, moving obstacles at center + velocity·t."""
    qpos = np.tile(model.qpos0, (len(t), 1))
    for name, tr, i in zip(scn.robot_names, truth, idx):
        a = int(model.joint(f"{name}/root").qposadr[0])
        qpos[:, a] = tr["x"][i]
        qpos[:, a + 1] = tr["y"][i]
        qpos[:, a + 3:a + 7] = np.array([yaw_quat(y) for y in tr["yaw"][i]])
        for wheel in ("left", "right"):
            speed = tr[f"wheel_speed_{wheel}"]
            angle = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(tr["t"]))])
            qpos[:, int(model.joint(f"{name}/{wheel}_wheel").qposadr[0])] = angle[i]
    mocap_pos = np.tile(mujoco.MjData(model).mocap_pos, (len(t), 1, 1))  # the bodies' model poses
    for o in scn.obstacles:
        if o.moving:
            m = int(model.body(f"{OBSTACLE_PREFIX}{o.name}").mocapid[0])
            mocap_pos[:, m, :2] = np.array(o.center_m) + np.outer(t, o.velocity_m_s)
    return qpos, mocap_pos


# ========================================================================================== cameras
@dataclass(frozen=True)
class CameraTrack:
    """A free camera per frame, as MuJoCo's ``mjvCamera``: it looks at ``lookat`` (K, 3) [m] from
    ``distance`` (K,) [m], along azimuth (K,) [deg] (0 = looking along +x, 90 = along +y) and elevation
    (K,) [deg] (negative: looking down). The vertical field of view is the model's ``visual/global/fovy``."""

    lookat: np.ndarray
    distance: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray


def critically_damped(target: np.ndarray, dt: float, omega: float) -> np.ndarray:
    """Follow ``target`` (K, D) with x'' = ω²(u − x) − 2ω·x' (critically damped: no overshoot, no jitter).

    Exact for a target held over each step ``dt`` [s]; ``omega`` [rad/s] sets the lag (2/ω seconds behind a
    ramp). Starts on the first target at rest.
    """
    target = np.asarray(target, dtype=float)
    out = np.empty_like(target)
    x, v = target[0].copy(), np.zeros_like(target[0])
    decay = math.exp(-omega * dt)
    for k, u in enumerate(target):
        e = x - u
        c = v + omega * e
        x = u + (e + c * dt) * decay
        v = (v - omega * c * dt) * decay
        out[k] = x
    return out


TEAM_MARGIN_M = 0.6  # around the team's bounding box (a robot and its halo)
TEAM_MIN_RADIUS_M = 1.5  # smallest half-extent framed: a single robot keeps its surroundings in view
TEAM_OMEGA = 1.5  # rad/s: the team camera lags 1.3 s behind a steady drift
TEAM_ELEVATION_DEG = -55.0
CHASE_DISTANCE_M, CHASE_ELEVATION_DEG, CHASE_OMEGA = 1.8, -22.0, 3.0  # m, deg, rad/s


def _frame_step(t: np.ndarray) -> float:
    """Seconds between frames (1 for a single frame: nothing to smooth)."""
    return float(t[1] - t[0]) if len(t) > 1 else 1.0


def team_camera(t: np.ndarray, xy: np.ndarray, fovy_deg: float, top: bool = False) -> CameraTrack:
    """A camera that keeps every robot in view: it looks at the centre of the team's bounding box (robot
    positions ``xy`` (K, N, 2) [m]) from far enough that a circle of the box's half-diagonal plus a margin
    fills the vertical field of view ``fovy_deg``, both smoothed by :func:`critically_damped`. Oblique
    (elevation −55°) or, with ``top``, straight down; +x to the right of the picture, +y up."""
    lo, hi = xy.min(axis=1), xy.max(axis=1)
    radius = np.maximum(0.5 * np.linalg.norm(hi - lo, axis=1) + TEAM_MARGIN_M, TEAM_MIN_RADIUS_M)
    smooth = critically_damped(np.column_stack([0.5 * (lo + hi), radius]), _frame_step(t), TEAM_OMEGA)
    k = len(t)
    return CameraTrack(
        lookat=np.column_stack([smooth[:, :2], np.zeros(k)]),
        distance=smooth[:, 2] / math.tan(math.radians(fovy_deg) / 2),
        azimuth=np.full(k, 90.0),
        elevation=np.full(k, -90.0 if top else TEAM_ELEVATION_DEG),
    )


def chase_camera(t: np.ndarray, pose: np.ndarray) -> CameraTrack:
    """Behind and above one robot (``pose`` (K, 3): x, y [m], yaw [rad]), looking along its smoothed heading."""
    heading = np.column_stack([pose[:, :2], np.unwrap(pose[:, 2])])
    smooth = critically_damped(heading, _frame_step(t), CHASE_OMEGA)
    k = len(t)
    return CameraTrack(
        lookat=np.column_stack([smooth[:, :2], np.full(k, 0.15)]),
        distance=np.full(k, CHASE_DISTANCE_M),
        azimuth=np.degrees(smooth[:, 2]),
        elevation=np.full(k, CHASE_ELEVATION_DEG),
    )


def project(cam: mujoco.MjvGLCamera, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (n, 2) (x right, y down) of world points (n, 3) [m] seen by an OpenGL camera of
    the scene (``mjvScene.camera``) in a ``width`` × ``height`` picture; NaN for points behind it. As in
    ``mjr_render``, the frustum's left and right edges follow the picture's aspect ratio."""
    forward, up = np.asarray(cam.forward), np.asarray(cam.up)
    rel = np.atleast_2d(points) - np.asarray(cam.pos)
    depth = rel @ forward
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rel @ np.cross(forward, up)) / depth * cam.frustum_near
        y = (rel @ up) / depth * cam.frustum_near
    frustum_h = cam.frustum_top - cam.frustum_bottom
    left = cam.frustum_center - 0.5 * frustum_h * width / height
    px = np.column_stack([(x - left) / frustum_h * height, (cam.frustum_top - y) / frustum_h * height])
    px[~(depth > 0)] = np.nan
    return px


# ==================================================================================== drawing frames
def _rgba(rgb: tuple[float, float, float], alpha: float = 1.0) -> np.ndarray:
    return np.array([*rgb, alpha], dtype=np.float32)


def _halo(rgb: tuple[float, float, float]) -> np.ndarray:
    """A role colour paled towards the floor's grey, opaque (a transparent disc costs llvmpipe ~10 %)."""
    return _rgba(tuple(0.55 * c + 0.45 * 0.75 for c in rgb))  # type: ignore[arg-type]


def _bgr255(rgb: tuple[float, float, float]) -> tuple[int, int, int]:
    """An OpenCV colour for the renderer's RGB frames (channel order as stored: R, G, B)."""
    return tuple(int(round(255 * c)) for c in rgb)  # type: ignore[return-value]


_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()


class _UserGeoms:
    """Appends decoration geoms to an ``mjvScene`` (after ``update_scene``, before ``render``)."""

    def __init__(self, scene: mujoco.MjvScene, line_scale: float) -> None:
        self.scene, self.line_scale = scene, line_scale

    def _next(self, type_: int, size: np.ndarray, pos: np.ndarray, rgba: np.ndarray) -> mujoco.MjvGeom:
        if self.scene.ngeom >= self.scene.maxgeom:
            raise RenderError(f"mjvScene full ({self.scene.maxgeom} geoms)")
        g = self.scene.geoms[self.scene.ngeom]
        self.scene.ngeom += 1
        mujoco.mjv_initGeom(g, type_, size, pos, _EYE9, rgba)
        return g

    def polyline(self, points: np.ndarray, rgba: np.ndarray, width_px: float) -> None:
        """Line segments through ``points`` (n, 3) [m], ``width_px`` wide at 720 px picture height."""
        width = max(1.0, width_px * self.line_scale)
        for a, b in zip(points[:-1], points[1:]):
            g = self._next(mujoco.mjtGeom.mjGEOM_LINE, _ZERO3, a, rgba)
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, width, a, b)

    def disc(self, center_xy: np.ndarray, radius: float, z: float, rgba: np.ndarray) -> None:
        """A flat disc of ``radius`` [m] on the floor, its top at height ``z`` [m] (sizes as in MJCF:
        radius, half-height)."""
        self._next(mujoco.mjtGeom.mjGEOM_CYLINDER, np.array([radius, 0.001, 0.0]),
                   np.array([center_xy[0], center_xy[1], z - 0.001]), rgba)

    def sphere(self, center: np.ndarray, radius: float, rgba: np.ndarray) -> None:
        self._next(mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0.0, 0.0]), center, rgba)


_RING = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, RING_SEGMENTS + 1)),
                         np.sin(np.linspace(0, 2 * np.pi, RING_SEGMENTS + 1))])


def caption_text(event: dict[str, Any]) -> str:
    """One caption line for an event: ``t = 12.30 s  fault injected: f2 right wheel, ...`` (ASCII only,
    for OpenCV's fonts)."""
    f = {k: v for k, v in event.items() if k not in ("t", "type") and v is not None}
    kind = event["type"]
    if kind == "fault_injected":
        detail = f"{f.get('robot')} {f.get('wheel')} wheel, {f.get('kind')}"
        if f.get("kind") == "loss_of_effectiveness" and "gamma" in f:
            detail += f", gamma = {f['gamma']:.3g}"
        elif f.get("kind") == "stuck" and "stuck_duty" in f:
            detail += f" at duty {f['stuck_duty']:.3g}"
    elif kind == "collision":
        detail = f"{f.get('a')} <-> {f.get('b')}"
    elif kind == "run_failed":
        detail = str(f.get("reason", ""))
    else:
        robot = f.pop("robot", None)
        items = ", ".join(f"{k} = {v:.3g}" if isinstance(v, float) else f"{k} = {v}" for k, v in f.items())
        detail = ": ".join(str(s) for s in (robot, items) if s)
    text = f"t = {float(event['t']):.2f} s  {CAPTIONS[kind]}" + (f": {detail}" if detail else "")
    return text.encode("ascii", "replace").decode()


class _Overlay:
    """The 2-D layer drawn with OpenCV on each rendered frame: legend, captions, robot names."""

    FONT = cv2.FONT_HERSHEY_SIMPLEX

    def __init__(self, replay: Replay, width: int, height: int, fps: int) -> None:
        self.replay, self.width, self.height = replay, width, height
        self.hold = round(CAPTION_HOLD_S * fps)  # frames a caption stays
        self.s = s = height / 720  # text and line sizes are given for a 720 px high picture
        self.thick = max(1, round(1.4 * s))
        self.line_h, self.pad = round(26 * s), round(10 * s)
        scn, team = replay.scenario, len(replay.robots) > 1
        keys: list[tuple[str, tuple[float, float, float], str]] = [
            ("leader" if team else scn.robot_names[0], LEADER, "box")]
        if team:
            keys += [("follower", FOLLOWER, "box"), ("formation link", LINK, "line")]
        if replay.faulty_from:
            keys.append(("faulty", FAULTY, "box"))
        keys.append(("trail", LEADER, "line"))
        if any(len(r) for r in replay.reference):
            keys.append(("reference", REFERENCE, "line"))
        if scn.obstacles:
            keys.append((f"d_max = {D_MAX_M:g} m", INFLUENCE, "ring"))
        self.keys = keys
        self.subtitle = f"{scn.plant} plant, {scn.sensors} sensors"
        self.key_w = max(round(28 * s) + self._size(label, 0.55)[0] for label, _, _ in keys) + self.pad
        self.legend_w = max(self._size(scn.id, 0.75, 1)[0], 2 * self.key_w,
                            self._size(f"t = 9999.99 s   {self.subtitle}", 0.55)[0])

    def _size(self, text: str, scale: float, bold: int = 0) -> tuple[int, int]:
        """Width and height [px] of ``text`` at ``scale`` (for a 720 px picture)."""
        return cv2.getTextSize(text, self.FONT, scale * self.s, self.thick + bold)[0]

    def _text(self, img: np.ndarray, text: str, org: tuple[int, int], scale: float,
              rgb: tuple[float, float, float] = (1, 1, 1), thick: int | None = None) -> None:
        cv2.putText(img, text, org, self.FONT, scale * self.s, _bgr255(rgb), thick or self.thick, cv2.LINE_AA)

    def _panel(self, img: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> None:
        """Darken a rectangle (a translucent panel behind text)."""
        x0, y0, x1, y1 = max(0, x0), max(0, y0), min(self.width, x1), min(self.height, y1)
        roi = img[y0:y1, x0:x1]
        roi[:] = roi // 3

    def draw(self, img: np.ndarray, k: int, cam: mujoco.MjvGLCamera) -> None:
        self._names(img, k, cam)
        self._legend(img, k)
        self._captions(img, k)

    def _names(self, img: np.ndarray, k: int, cam: mujoco.MjvGLCamera) -> None:
        if len(self.replay.robots) < 2:
            return
        xy = self.replay.pose[k, :, :2]
        above = np.column_stack([xy, np.full(len(xy), 0.55)])
        for name, (u, v) in zip(self.replay.robots, project(cam, above, self.width, self.height)):
            if np.isfinite(u) and 0 <= u < self.width and 0 <= v < self.height:
                org = (int(u - self._size(name, 0.6)[0] / 2), int(v))
                self._text(img, name, org, 0.6, (0, 0, 0), self.thick + 2)
                self._text(img, name, org, 0.6)

    def _legend(self, img: np.ndarray, k: int) -> None:
        s, lh, pad = self.s, self.line_h, self.pad
        x, y = 2 * pad, 2 * pad
        rows = 2 + math.ceil(len(self.keys) / 2)
        self._panel(img, x - pad, y - pad, x + self.legend_w + pad, y + rows * lh + pad)
        self._text(img, self.replay.scenario.id, (x, y + round(0.8 * lh)), 0.75, thick=self.thick + 1)
        self._text(img, f"t = {self.replay.t[k]:7.2f} s   {self.subtitle}", (x, y + round(1.8 * lh)), 0.55)
        for j, (label, rgb, shape) in enumerate(self.keys):
            kx, ky = x + (j % 2) * self.key_w, y + round((2.5 + j // 2) * lh)
            c, sw = _bgr255(rgb), round(18 * s)
            if shape == "box":
                cv2.rectangle(img, (kx, ky - sw // 2), (kx + sw, ky + sw // 2), c, -1)
            elif shape == "line":
                cv2.line(img, (kx, ky), (kx + sw, ky), c, max(2, round(3 * s)), cv2.LINE_AA)
            else:
                cv2.circle(img, (kx + sw // 2, ky), sw // 2, c, max(1, round(2 * s)), cv2.LINE_AA)
            self._text(img, label, (kx + round(28 * s), ky + round(7 * s)), 0.55)

    def _captions(self, img: np.ndarray, k: int) -> None:
        """The last four events shown at frame k, newest at the bottom, cut to the picture's width."""
        shown = [e for k0, e in self.replay.events
                 if k0 <= k and (k < k0 + self.hold or e["type"] == "run_failed")][-4:]
        pad, lh = self.pad, self.line_h
        for j, e in enumerate(reversed(shown)):
            text = caption_text(e)
            while self._size(text, 0.6)[0] > self.width - 4 * pad and len(text) > 4:
                text = text[:-4] + "..."
            y = self.height - 2 * pad - j * (lh + pad // 2)
            right = 2 * pad + self._size(text, 0.6)[0] + pad // 2
            self._panel(img, 2 * pad - pad // 2, y - lh + pad // 2, right, y + pad)
            self._text(img, text, (2 * pad, y), 0.6, _CAPTION_RGB.get(e["type"], (1, 1, 1)))


def _tune_for_video(model: mujoco.MjModel, width: int, height: int, quality: str) -> None:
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
        _tune_for_video(self.model, options.width, options.height, options.quality)
        self.data = mujoco.MjData(self.model)
        self.replay = Replay.load(run_dir, self.model, options.fps)
        n, n_obstacles = len(self.replay.robots), len(self.replay.scenario.obstacles)
        user_geoms = n * (2 * MAX_SEGMENTS + 3) + len(self.replay.links) + n_obstacles * (RING_SEGMENTS + 1)
        self.renderer = mujoco.Renderer(self.model, options.height, options.width,
                                        max_geom=2 * self.model.ngeom + user_geoms)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = QUALITY[options.quality].shadow_map_px > 0
        self.geoms = _UserGeoms(self.renderer.scene, options.height / 720)
        self.overlay = _Overlay(self.replay, options.width, options.height, options.fps)
        self.camera, self.track = self._camera(options.camera)
        self._chassis = [self.model.material(f"{name}/chassis").id for name in self.replay.robots]
        self._obstacles = [self.model.geom(f"{OBSTACLE_PREFIX}{o.name}").id
                           for o in self.replay.scenario.obstacles]
        self._role = [LEADER] + [FOLLOWER] * (n - 1)
        self._links = self.replay.links

    def _camera(self, spec: str) -> tuple[mujoco.MjvCamera, CameraTrack | None]:
        cam = mujoco.MjvCamera()
        kind, _, robot = spec.partition(":")
        r = self.replay
        if kind in ("team", "top"):
            track = team_camera(r.t, r.pose[:, :, :2], float(self.model.vis.global_.fovy), top=kind == "top")
        elif kind == "chase":
            track = chase_camera(r.t, r.pose[:, r.robots.index(robot or r.robots[0])])
        else:
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = self.model.camera(spec).id
            return cam, None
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
        mujoco.mj_forward(m, d)
        faulty = [k >= r.faulty_from.get(name, len(r.t)) for name in r.robots]
        for i, mat in enumerate(self._chassis):
            m.mat_rgba[mat, :3] = FAULTY if faulty[i] else self._role[i]
        if self.track is not None:
            self.camera.lookat[:] = self.track.lookat[k]
            self.camera.distance = self.track.distance[k]
            self.camera.azimuth = self.track.azimuth[k]
            self.camera.elevation = self.track.elevation[k]
        self.renderer.update_scene(d, camera=self.camera)
        self._decorate(k, faulty)
        img = self.renderer.render()
        scene = self.renderer.scene
        self.overlay.draw(img, k, mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1]))
        return img

    def _decorate(self, k: int, faulty: list[bool]) -> None:
        r, g = self.replay, self.geoms
        for gid in self._obstacles:
            center = self.data.geom_xpos[gid, :2]
            g.disc(center, D_MAX_M, 0.004, _rgba(INFLUENCE, 0.12))
            ring = np.column_stack([center + D_MAX_M * _RING, np.full(len(_RING), 0.006)])
            g.polyline(ring, _rgba(INFLUENCE), 2.0)
        xy = r.pose[k, :, :2]
        for i, (path, (t_trail, p_trail)) in enumerate(zip(r.reference, r.trail)):
            if len(path) > 1:
                g.polyline(np.column_stack([path, np.full(len(path), 0.008)]), _rgba(REFERENCE, 0.9), 2.0)
            if np.isfinite(r.reference_now[k, i]).all():
                g.sphere(np.array([*r.reference_now[k, i], 0.03]), 0.03, _rgba(REFERENCE))
            past = p_trail[t_trail <= r.t[k] + 1e-9]
            trail = np.vstack([past, xy[i]])
            g.polyline(np.column_stack([trail, np.full(len(trail), 0.01)]), _rgba(self._role[i]), 3.0)
            g.disc(xy[i], HALO_RADIUS_M, 0.003, _halo(FAULTY if faulty[i] else self._role[i]))
        for a, b in self._links:
            g.polyline(np.array([[*xy[a], 0.02], [*xy[b], 0.02]]), _rgba(LINK, 0.8), 2.0)

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> "FrameSource":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ========================================================================================= the worker
def _render_task(p: dict[str, Any]) -> dict[str, Any]:
    options, out = RenderOptions(**p["options"]), Path(p["out"])
    start = time.perf_counter()
    with FrameSource(Path(p["run_dir"]), options) as src:
        with VideoEncoder(out, options.width, options.height, options.fps, options.codec) as enc:
            for img in src.frames():
                enc.write(img)
    return {"path": str(out), "frames": enc.frames, "wall_s": time.perf_counter() - start,
            "backend": os.environ.get("MUJOCO_GL", "")}


def _bench_task(p: dict[str, Any]) -> dict[str, float]:
    results: dict[str, float] = {}
    n = int(p["frames"])
    for size in p["sizes"]:
        options = RenderOptions(size=size)
        with FrameSource(Path(p["run_dir"]), options) as src:
            start = time.perf_counter()
            kept = [img for j, img in enumerate(src.frames(n)) if j < 30]
            frames = min(n, len(src))
            results[f"render_fps_{size}"] = frames / (time.perf_counter() - start)
            with tempfile.TemporaryDirectory() as tmp:
                start = time.perf_counter()
                with VideoEncoder(Path(tmp) / "encode.mp4", options.width, options.height, options.fps) as enc:
                    for j in range(frames):
                        enc.write(kept[j % len(kept)])
                results[f"encode_fps_{size}"] = frames / (time.perf_counter() - start)
                start = time.perf_counter()
                with VideoEncoder(Path(tmp) / "both.mp4", options.width, options.height, options.fps) as enc:
                    for img in src.frames(n):
                        enc.write(img)
                results[f"render_encode_fps_{size}"] = frames / (time.perf_counter() - start)
    return results


def _worker(argv: list[str]) -> int:
    """``python -m twin.outputs.render render|bench PAYLOAD_JSON``: prints one JSON line with the result."""
    task, payload = argv[0], json.loads(argv[1])
    result = _render_task(payload) if task == "render" else _bench_task(payload)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1:]))
