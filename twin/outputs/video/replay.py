"""What a video shows, read from a run directory's logs and sampled at the frame times (no second simulation).

The run's own ``scene.xml`` is posed frame by frame from ``state.parquet`` (the whole scene's ``qpos`` and
mocap poses at 100 Hz); kinematic-plant runs, which log none, pose the robots' free joints from
``truth.parquet`` (x, y, yaw; z from the model; wheel angles integrated from the logged wheel speeds).

Time: frame k shows simulated time t_k = k / fps, k = 0 … K−1 with K = ⌊t_end·fps⌋, so the video lasts the
run's simulated duration t_end (for a killed run: the last instant every table reached). Each frame shows
the latest logged state at or before t_k: at most 10 ms old on the 10 ms motion-capture grid; at 25 or 50
fps every frame lands exactly on a logged state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml

from controllers.numerics import TIME_TOL_S
from controllers.qgv import WHEELS
from twin.outputs.runlog import read_events, table_columns
from twin.physics.scene import OBSTACLE_PREFIX, yaw_quat
from twin.scenario import FormationCfg, Scenario

#: Event types captioned, with their label (high-rate diagnostics such as mocap_dropout are not).
CAPTIONS = {
    "fault_injected": "fault injected",
    "fault_detected": "fault detected",
    "decision": "decision",
    "assignment": "assignment",
    "reassignment": "reassignment",
    "reconfiguration_executed": "planned paths executed",
    "reconfiguration_done": "reconfiguration done",
    "reconfiguration_failed": "reconfiguration failed",
    "alarm_in_contact": "alarm in contact: dismissed",
    "collision": "collision",
    "run_failed": "run failed",
    "robot_airborne": "INVALID: robot airborne",
    "robot_flipped": "INVALID: robot flipped",
    "robot_left_arena": "INVALID: robot left the arena",
    "robot_overspeed": "INVALID: robot faster than its motors",
    "uav_takeoff": "UAV takes off",
    "search_start": "UAV team searches",
    "fire_detected": "FIRE detected",
    "fire_estimate": "leader WMR's fire estimate",
    "uav_return": "UAV returns",
    "uav_landed": "UAV landed",
    "gap_alarm": "GAP ALARM: reality left the twin",
    "gap_cleared": "gap cleared",
    "model_mismatch": "the robot is not the model",
}

MAX_SEGMENTS = 200  # per polyline (reference path, trail), after simplification


class RenderInputError(ValueError):
    """Invalid render input: a missing run-directory file, an unknown camera, size, fps, codec or quality."""


def frame_times(t_end: float, fps: int) -> np.ndarray:
    """Frame times [s]: k / fps for k = 0 … ⌊t_end·fps⌋ − 1 (at least one frame)."""
    return np.arange(max(1, math.floor(t_end * fps + 1e-6))) / fps


def latest_at(t_log: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Index of the latest logged time at or before each ``t`` (the first sample before the log starts)."""
    return np.clip(np.searchsorted(t_log, np.asarray(t) + TIME_TOL_S, side="right") - 1, 0, len(t_log) - 1)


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
        rel = points[a + 1 : b] - points[a]
        length = math.hypot(*chord)
        dist = np.abs(rel[:, 0] * chord[1] - rel[:, 1] * chord[0]) / length if length > 0 else np.hypot(*rel.T)
        j = int(np.argmax(dist))
        if dist[j] > tolerance:
            m = a + 1 + j
            keep[m] = True
            stack += [(a, m), (m, b)]
    return np.flatnonzero(keep)


def path_vertices(points: np.ndarray) -> np.ndarray:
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
        follows = [
            (names.index(r.controller.leader), i)
            for i, r in enumerate(self.scenario.robots)
            if isinstance(r.controller, FormationCfg)
        ]
        return follows or [(0, i) for i in range(1, len(names))]

    @classmethod
    def load(cls, run_dir: Path, model: mujoco.MjModel, fps: int) -> Replay:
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
    keep = path_vertices(xy)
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
        paths.append(ref[path_vertices(ref)] if known_path else np.empty((0, 2)))
        finite = np.isfinite(ref).all(axis=1)
        if finite.any():
            t_ref = c["t"][finite]
            now[:, i] = ref[finite][latest_at(t_ref, t)]
            now[t < t_ref[0], i] = np.nan
    return paths, now


def _captioned_events(run_dir: Path, fps: int, frames: int) -> list[tuple[int, dict[str, Any]]]:
    """The events of :data:`CAPTIONS` with the first frame that shows each: the frame whose interval
    [t_k, t_k + 1/fps) holds the event, or the last frame for events after it (a ``run_failed``)."""
    return [
        (int(min(math.floor(float(e["t"]) * fps + 1e-6), frames - 1)), e)
        for e in read_events(run_dir)
        if e.get("type") in CAPTIONS
    ]


def _state_frames(state: dict[str, np.ndarray], model: mujoco.MjModel, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """qpos and mocap poses at the frame times from ``state.parquet`` (see docs/logs.md)."""
    columns = [f"s{j:03d}" for j in range(model.nq + 3 * model.nmocap)]
    if set(columns) != set(state) - {"t"}:
        raise RenderInputError(f"state.parquet has {len(state) - 1} state columns, scene.xml needs {len(columns)}")
    rows = np.column_stack([state[c] for c in columns])[latest_at(state["t"], t)]
    return rows[:, : model.nq], rows[:, model.nq :].reshape(len(t), model.nmocap, 3)


def _kinematic_frames(
    scn: Scenario, model: mujoco.MjModel, t: np.ndarray, truth: list[dict[str, np.ndarray]], idx: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """qpos and mocap poses without ``state.parquet``: robots' free joints from truth (x, y, yaw; z from the
    model), wheel angles integrated from the logged wheel speeds, moving obstacles at center + velocity·t."""
    qpos = np.tile(model.qpos0, (len(t), 1))
    for name, tr, i in zip(scn.robot_names, truth, idx):
        a = int(model.joint(f"{name}/root").qposadr[0])
        qpos[:, a] = tr["x"][i]
        qpos[:, a + 1] = tr["y"][i]
        qpos[:, a + 3 : a + 7] = np.array([yaw_quat(y) for y in tr["yaw"][i]])
        for wheel in WHEELS:
            speed = tr[f"wheel_speed_{wheel}"]
            angle = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(tr["t"]))])
            qpos[:, int(model.joint(f"{name}/{wheel}_wheel").qposadr[0])] = angle[i]
    mocap_pos = np.tile(mujoco.MjData(model).mocap_pos, (len(t), 1, 1))  # the bodies' model poses
    for o in scn.obstacles:
        if o.moving:
            m = int(model.body(f"{OBSTACLE_PREFIX}{o.name}").mocapid[0])
            mocap_pos[:, m, :2] = np.array(o.center_m) + np.outer(t, o.velocity_m_s)
    return qpos, mocap_pos
