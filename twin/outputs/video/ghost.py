"""The predicted ghost in a shadow run's video (``twin shadow``, ``docs/shadow.md``): beside each real robot
(its motion capture, ``truth.parquet``), where the twin predicted it would be.

At frame k the ghost of a robot is its newest prediction finished by t_k (``shadow.parquet``, ``t`` the
horizon's end: the pose the twin gave for that instant from the state one horizon before): a translucent
footprint (red while the robot's ``gap_alarm`` is raised, until its ``gap_cleared``) and a line from the
real reference point to the predicted one. A run without ``shadow.parquet`` has no ghost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.reconfiguration.footprint import FOOTPRINT_HALF_WIDTH_M, FOOTPRINT_X_M
from twin.outputs.runlog import read_events, table_columns
from twin.outputs.video.overlay import FAULTY, UserGeoms, rgba
from twin.outputs.video.replay import Replay, latest_at

GHOST = (0.55, 0.80, 1.00)
GHOST_ALPHA = 0.45
BODY_HEIGHT_M = 0.2


@dataclass
class Ghost:
    """Each robot's ghost at each frame: pose (K, N, 3; NaN before its first prediction), alarm (K, N)."""

    pose: np.ndarray
    alarm: np.ndarray

    @classmethod
    def load(cls, run_dir: Path, replay: Replay) -> Ghost | None:
        shadow = table_columns(run_dir, "shadow")
        if not shadow:
            return None
        k, n = len(replay.t), len(replay.robots)
        pose, alarm = np.full((k, n, 3), np.nan), np.zeros((k, n), dtype=bool)
        events = read_events(run_dir)
        for i, robot in enumerate(replay.robots):
            mine = shadow["robot"] == robot
            if not mine.any():
                continue
            t = shadow["t"][mine]
            rows = np.column_stack([shadow["x_pred"][mine], shadow["y_pred"][mine], shadow["yaw_pred"][mine]])
            pose[:, i] = rows[latest_at(t, replay.t)]
            pose[replay.t < t[0], i] = np.nan
            for e in (e for e in events if e.get("robot") == robot and e["type"] in ("gap_alarm", "gap_cleared")):
                alarm[replay.t >= float(e["t"]), i] = e["type"] == "gap_alarm"
        return cls(pose, alarm)

    def draw(self, k: int, geoms: UserGeoms, real_xy: np.ndarray) -> None:
        """The ghosts of frame ``k`` beside the real robots at ``real_xy`` (N × 2) [m]."""
        half = np.array([(FOOTPRINT_X_M[1] - FOOTPRINT_X_M[0]) / 2, FOOTPRINT_HALF_WIDTH_M, BODY_HEIGHT_M / 2])
        centre = 0.5 * (FOOTPRINT_X_M[0] + FOOTPRINT_X_M[1])
        for i, (x, y, yaw) in enumerate(self.pose[k]):
            if not math.isfinite(x):
                continue
            colour = rgba(FAULTY if self.alarm[k, i] else GHOST, GHOST_ALPHA)
            c, s = math.cos(yaw), math.sin(yaw)
            geoms.box(np.array([x + centre * c, y + centre * s, half[2]]), half, yaw, colour)
            geoms.polyline(np.array([[*real_xy[i], 0.25], [x, y, 0.25]]), rgba(GHOST), 2.0)
