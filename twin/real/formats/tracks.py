"""What every real-log reader returns: pose tracks and drive tracks, in the twin's frame and SI units.

A reader turns one file into :class:`PoseTrack` (one rigid body = one robot, at the capture times) and
:class:`DriveTrack` (what the robot's side logged: duties, encoder counts, wheel speeds, volts, currents),
or raises :class:`LogFormatError` naming the file, the row or field and the value. Frames follow the
twin's conventions (``docs/conventions.md``): Z up, x forward, yaw about z in (−π, π], metres, seconds.

Motive and NatNet are Y-up by default. The twin maps its own (x, y, z) to Motive's (X, Y, Z) = (x, z, −y)
when it serves NatNet (``twin.real.serve.natnet``); a Motive pose is read back through the inverse,
(x, y, z) = (X, −Z, Y), and its rotation R_M becomes R = P R_M Pᵀ with P that same axis map, the yaw
being atan2(R₁₀, R₀₀).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

Up = Literal["y", "z"]

Y_UP_TO_TWIN = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""P: Motive's Y-up (X, Y, Z) → the twin's Z-up (x, y, z) = (X, −Z, Y)."""

DRIVE_FIELDS = (
    "duty_left",
    "duty_right",
    "encoder_left",
    "encoder_right",
    "wheel_speed_left",
    "wheel_speed_right",
    "volts_left",
    "volts_right",
    "current_left",
    "current_right",
)
"""What a drive log may hold, with the twin's log names and units (–, counts, rad/s, V, A)."""


class LogFormatError(ValueError):
    """A real log the twin cannot read: the message names the file, where in it, and the value, on one line
    (a reader library's own message, which may quote the damaged bytes, is made printable and cut at
    :data:`MAX_PROBLEM_CHARS`)."""

    def __init__(self, path: Path | str, where: str, problem: str) -> None:
        text = " ".join(problem.split())
        text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
        if len(text) > MAX_PROBLEM_CHARS:
            text = text[: MAX_PROBLEM_CHARS - 1] + "…"
        super().__init__(f"{path}: {where}: {text}")


MAX_PROBLEM_CHARS = 300
"""The longest explanation a :class:`LogFormatError` gives (characters): enough for a file's own message."""


@dataclass
class PoseTrack:
    """One robot's poses at the capture times ``t`` [s]; NaN pose where ``valid`` is false (occluded)."""

    robot: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    yaw: np.ndarray
    valid: np.ndarray
    mean_error_m: np.ndarray
    source: str = ""
    clock: str = "capture"
    """What ``t`` is: the capture's own time, a message's header stamp, or its log time (a fallback)."""


@dataclass
class DriveTrack:
    """One robot's drive signals at the logger's times ``t`` [s] (``DRIVE_FIELDS`` present in the file)."""

    robot: str
    t: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = ""


def to_twin_frame(position: np.ndarray, rotation: Rotation, up: Up) -> tuple[np.ndarray, np.ndarray]:
    """Positions (n × 3) [m] and rotations of the capture system → the twin's positions and yaw [rad]."""
    if up == "z":
        matrices = rotation.as_matrix()
        pos = position
    else:
        matrices = Y_UP_TO_TWIN @ rotation.as_matrix() @ Y_UP_TO_TWIN.T
        pos = position @ Y_UP_TO_TWIN.T
    return pos, np.arctan2(matrices[:, 1, 0], matrices[:, 0, 0])


def pose_track(
    robot: str, t: np.ndarray, position: np.ndarray, quat_xyzw: np.ndarray, up: Up, mean_error: np.ndarray, source: str
) -> PoseTrack:
    """A :class:`PoseTrack` from capture-frame positions and scalar-last quaternions (NaN rows: not tracked)."""
    valid = np.isfinite(position).all(axis=1) & np.isfinite(quat_xyzw).all(axis=1)
    valid &= np.linalg.norm(np.where(np.isfinite(quat_xyzw), quat_xyzw, 0.0), axis=1) > 0.5
    pos = np.full((len(t), 3), np.nan)
    yaw = np.full(len(t), np.nan)
    if valid.any():
        p, psi = to_twin_frame(position[valid], Rotation.from_quat(quat_xyzw[valid]), up)
        pos[valid], yaw[valid] = p, psi
    err = np.where(valid, mean_error, np.nan)
    return PoseTrack(robot, t, pos[:, 0], pos[:, 1], pos[:, 2], yaw, valid, err, source)
