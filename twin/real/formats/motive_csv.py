"""OptiTrack Motive's CSV export (format version 1.2x) → the rigid bodies' pose tracks.

The layout (Motive's "Data Export: CSV" documentation):

- line 1, metadata as key/value pairs: ``Format Version,1.23,Take Name,…,Export Frame Rate,100.000000,…,
  Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global``;
- an empty line, then header rows whose second cell names them: ``Type`` (``Rigid Body``, ``Rigid Body
  Marker``, ``Marker``, ``Bone``, …), ``Name``, ``ID`` and, in some versions, ``Parent``; then the
  component row (``Rotation``, ``Position``, ``Mean Marker Error``, ``Marker Quality``) and the axis row,
  which starts with ``Frame,Time (Seconds)`` and names ``X, Y, Z, W`` per column;
- one row per frame; a body not tracked in a frame has blank cells.

Rigid bodies are read, everything else (markers, bones) is skipped. Rotations are quaternions (X, Y, Z,
W) or, when ``Rotation Type`` names an axis order such as ``XYZ``, Euler angles in degrees applied in that
order about the body's moving axes (scipy's intrinsic sequence). Lengths are scaled from ``Length Units``
(meters, centimeters, millimeters) to metres, the mean marker error with them. Motive's frame is Y-up
unless the export was set to Z-up (``up``); only ``Coordinate Space`` Global is accepted.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from twin.real.formats.tracks import LogFormatError, PoseTrack, Up, pose_track

LENGTH_SCALE = {"meters": 1.0, "centimeters": 0.01, "millimeters": 0.001}
EULER_ORDERS = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}


def is_motive_csv(path: Path) -> bool:
    """Whether the file starts like a Motive export (its first cell is ``Format Version``)."""
    with open(path, newline="", encoding="utf-8-sig", errors="replace") as f:
        return f.readline().startswith("Format Version,")


def read_motive_csv(path: Path, names: dict[str, str], up: Up = "y") -> list[PoseTrack]:
    """The rigid bodies of a Motive CSV as pose tracks; ``names`` maps a rigid body's name to a robot
    (a body not named there keeps its own name, which must then be a valid robot name)."""
    with open(path, newline="", encoding="utf-8-sig") as f:
        rows = list(csv.reader(f))
    meta = _metadata(path, rows)
    axis_row = next(
        (i for i, r in enumerate(rows[:20]) if len(r) > 1 and r[0] == "Frame" and r[1].startswith("Time")), -1
    )
    if axis_row < 0:
        raise LogFormatError(path, "header", "no 'Frame,Time (Seconds),…' axis row in the first 20 lines")
    header = {r[1]: r for r in rows[1:axis_row] if len(r) > 1 and r[1] in ("Type", "Name", "ID", "Parent")}
    for needed in ("Type", "Name"):
        if needed not in header:
            raise LogFormatError(path, "header", f"no '{needed}' row above the axis row (line {axis_row + 1})")
    components, axes = rows[axis_row - 1], rows[axis_row]
    scale = meta["scale"]
    bodies: dict[str, dict[str, int]] = {}
    for j in range(2, len(axes)):
        if _cell(header["Type"], j) != "Rigid Body":
            continue
        name = _cell(header["Name"], j)
        key = f"{_cell(components, j)}.{_cell(axes, j)}".rstrip(".")
        bodies.setdefault(name, {})[key] = j
    if not bodies:
        raise LogFormatError(path, "header row 'Type'", "no 'Rigid Body' columns (markers and bones are not read)")
    data = [r for r in rows[axis_row + 1 :] if any(c.strip() for c in r)]
    first_line = axis_row + 2
    t = _numbers(path, data, 1, first_line, "Time (Seconds)")
    if np.isnan(t).any():
        raise LogFormatError(path, f"line {first_line + int(np.argmax(np.isnan(t)))}, column 2", "no time")
    tracks = []
    for name, cols in bodies.items():
        robot = _robot_name(path, name, names)
        pos = np.column_stack(
            [_numbers(path, data, _column(path, name, cols, f"Position.{a}"), first_line, name) for a in "XYZ"]
        )
        rot = _rotation(path, name, cols, data, first_line, meta["rotation"])
        err_col = cols.get("Mean Marker Error")
        err = np.full(len(t), np.nan) if err_col is None else _numbers(path, data, err_col, first_line, name)
        tracks.append(pose_track(robot, t, pos * scale, rot, up, err * scale, f"{path.name}: rigid body {name!r}"))
    return tracks


def _metadata(path: Path, rows: list[list[str]]) -> dict:
    if not rows or not rows[0] or rows[0][0] != "Format Version":
        raise LogFormatError(path, "line 1", "not a Motive CSV export (no 'Format Version' metadata)")
    meta = dict(zip(rows[0][0::2], rows[0][1::2], strict=False))
    version = meta.get("Format Version", "")
    if not re.fullmatch(r"1\.2\d*", version):
        raise LogFormatError(path, "line 1, Format Version", f"value {version!r}: only version 1.2x is read")
    units = meta.get("Length Units", "Meters")
    if units.lower() not in LENGTH_SCALE:
        raise LogFormatError(path, "line 1, Length Units", f"value {units!r}: expected one of {sorted(LENGTH_SCALE)}")
    space = meta.get("Coordinate Space", "Global")
    if space != "Global":
        raise LogFormatError(path, "line 1, Coordinate Space", f"value {space!r}: export in Global coordinates")
    rotation = meta.get("Rotation Type", "Quaternion")
    if rotation != "Quaternion" and rotation not in EULER_ORDERS:
        raise LogFormatError(path, "line 1, Rotation Type", f"value {rotation!r}: Quaternion or an Euler order")
    return {"scale": LENGTH_SCALE[units.lower()], "rotation": rotation}


def _cell(row: list[str], j: int) -> str:
    return row[j].strip() if j < len(row) else ""


def _robot_name(path: Path, body: str, names: dict[str, str]) -> str:
    robot = names.get(body, body)
    if not re.fullmatch(r"[a-z][a-z0-9_]*", robot):
        raise LogFormatError(
            path, f"rigid body {body!r}", f"name {robot!r} is not a robot name: map it (--map ROBOT={body})"
        )
    return robot


def _column(path: Path, body: str, cols: dict[str, int], key: str) -> int:
    if key not in cols:
        raise LogFormatError(path, f"rigid body {body!r}", f"no '{key.replace('.', ' ')}' column")
    return cols[key]


def _numbers(path: Path, data: list[list[str]], j: int, first_line: int, what: str) -> np.ndarray:
    out = np.full(len(data), np.nan)
    for i, row in enumerate(data):
        cell = row[j].strip() if j < len(row) else ""
        if cell:
            try:
                out[i] = float(cell)
            except ValueError:
                raise LogFormatError(
                    path, f"line {first_line + i}, column {j + 1} ({what})", f"value {cell!r} is not a number"
                ) from None
    return out


def _rotation(
    path: Path, body: str, cols: dict[str, int], data: list[list[str]], first_line: int, kind: str
) -> np.ndarray:
    """Scalar-last quaternions (n × 4); NaN rows where the body was not tracked."""
    if kind == "Quaternion":
        return np.column_stack(
            [_numbers(path, data, _column(path, body, cols, f"Rotation.{a}"), first_line, body) for a in "XYZW"]
        )
    angles = {a: _numbers(path, data, _column(path, body, cols, f"Rotation.{a}"), first_line, body) for a in "XYZ"}
    ordered = np.column_stack([angles[a] for a in kind])
    quat = np.full((len(data), 4), np.nan)
    ok = np.isfinite(ordered).all(axis=1)
    if ok.any():
        quat[ok] = Rotation.from_euler(kind, ordered[ok], degrees=True).as_quat()
    return quat
