"""A plain CSV log → pose and drive tracks: the simplest way to bring any logger's data to the twin.

One header line naming the columns, one row per sample, SI units (``docs/sim_to_real.md``): ``t`` [s];
``robot`` (optional: without it every row is the robot ``robot``); a pose as ``x``, ``y`` [m] and ``yaw``
[rad] or ``yaw_deg`` [°], ``z`` [m] optional, in the twin's Z-up frame; ``valid`` (0/1, optional: a
blank or NaN pose is invalid anyway); any of the drive fields (``duty_left``, ``encoder_left``,
``wheel_speed_left``, ``volts_left``, ``current_left`` and their ``_right``). A file may hold poses, drive
signals or both.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from twin.real.formats.tracks import DRIVE_FIELDS, DriveTrack, LogFormatError, PoseTrack

POSE_COLUMNS = ("x", "y", "z", "yaw", "yaw_deg", "valid")


def read_plain_csv(path: Path, robot: str = "leader") -> tuple[list[PoseTrack], list[DriveTrack]]:
    """The file's pose tracks and drive tracks, one of each per robot that has such columns."""
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader, [])]
        rows = [r for r in reader if any(c.strip() for c in r)]
    known = {"t", "robot", *POSE_COLUMNS, *DRIVE_FIELDS}
    unknown = [h for h in header if h not in known]
    if "t" not in header or unknown:
        what = f"unknown column {unknown[0]!r}" if unknown else "no 't' column"
        raise LogFormatError(
            path, "line 1 (header)", f"{what}: expected t, robot, {', '.join(POSE_COLUMNS)}, drive fields"
        )
    col = {h: j for j, h in enumerate(header)}
    values: dict[str, np.ndarray] = {}
    for h, j in col.items():
        if h == "robot":
            continue
        out = np.full(len(rows), np.nan)
        for i, r in enumerate(rows):
            cell = r[j].strip() if j < len(r) else ""
            try:
                out[i] = float(cell) if cell else math.nan
            except ValueError:
                raise LogFormatError(path, f"line {i + 2}, column {h!r}", f"value {cell!r} is not a number") from None
        values[h] = out
    names = np.array([r[col["robot"]].strip() for r in rows]) if "robot" in col else np.full(len(rows), robot)
    poses, drives = [], []
    for name in dict.fromkeys(names):
        sel = names == name
        t = values["t"][sel]
        if np.isnan(t).any() or (np.diff(t) <= 0).any():
            i = int(np.flatnonzero(sel)[np.argmax(np.isnan(t) | (np.diff(t, prepend=-np.inf) <= 0))])
            raise LogFormatError(path, f"line {i + 2}, column 't'", f"value {rows[i][col['t']]!r}: times must increase")
        if "x" in values:
            if "yaw" in values:
                yaw = values["yaw"][sel]
            elif "yaw_deg" in values:
                yaw = np.radians(values["yaw_deg"][sel])
            else:
                raise LogFormatError(path, "line 1 (header)", "a pose needs 'yaw' [rad] or 'yaw_deg' [deg]")
            x, y = values["x"][sel], values["y"][sel]
            z = values["z"][sel] if "z" in values else np.zeros(len(t))
            valid = np.isfinite(x) & np.isfinite(y) & np.isfinite(yaw)
            if "valid" in values:
                valid &= values["valid"][sel] > 0.5
            nan = np.where(valid, 1.0, np.nan)
            poses.append(
                PoseTrack(str(name), t, x * nan, y * nan, z * nan, yaw * nan, valid, np.full(len(t), np.nan), path.name)
            )
        drive = {h: values[h][sel] for h in DRIVE_FIELDS if h in values}
        if drive:
            drives.append(DriveTrack(str(name), t, drive, path.name))
    return poses, drives
