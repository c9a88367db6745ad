"""OptiTrack Motive's CSV export (format versions 1.2x: Motive 1.9–3.x) → the rigid bodies' pose tracks.

The layout (Motive's "Data Export: CSV" page; the real exports of ``tests/data/real/README.md``):

- line 1, metadata as key/value pairs: ``Format Version,1.24,Take Name,…,Export Frame Rate,120.000000,…,
  Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global``;
- header rows, found by their labels wherever they stand: ``Type`` (``Rigid Body``, ``Rigid Body
  Marker``, ``Marker``, ``Bone``, …), ``Name``, ``ID`` and, in some versions, ``Parent``, the label in
  the first or second cell; 1.21 writes them with two empty cells and no label, in that order, so an
  unlabelled header is read by its order above the component row; then the component row (``Rotation``,
  ``Position``, the mean error, ``Marker Quality``) and the axis row ``Frame,Time (Seconds)`` (1.21:
  ``Frame,Time``) naming ``X, Y, Z, W`` per column;
- one row per frame; a body not tracked in a frame has blank cells (Motive 3 writes position and rotation
  all exactly 0 before a body is first tracked, read as not tracked too).

Frame times are t = frame / ``Export Frame Rate`` [s]: Motive 2.x writes the ``Time`` column truncated to
whole milliseconds (at 120 Hz its steps alternate 8 and 9 ms), so it is only a check, refused when it
strays from the frame time by ``TIME_COLUMN_TOLERANCE_S`` or more. The mean-error column goes by
``MEAN_ERROR_COMPONENTS``. Rigid bodies are read; a bone is read as one only where ``names`` maps it and
it carries rigid-body columns (rotation and position); markers are skipped. Rotations are quaternions (X,
Y, Z, W) or, when ``Rotation Type`` names an axis order such as ``XYZ``, Euler angles in degrees about
the moving axes in that order (scipy's intrinsic sequence). Lengths are scaled from ``Length Units`` to
metres, the mean error with them. Motive's frame is Y-up unless the export was set to Z-up (``up``);
only ``Coordinate Space`` Global is accepted.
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
HEADER_LABELS = ("Type", "Name", "ID", "Parent")
MEAN_ERROR_COMPONENTS = ("Mean Marker Error", "Error Per Marker")
"""The rigid body's mean marker error column: ``Error Per Marker`` in 1.21, ``Mean Marker Error`` after."""
TIME_COLUMN_TOLERANCE_S = 0.001
"""How far the ``Time`` column may stray from frame / rate [s]: Motive 2.x truncates it to whole ms."""
ASSET_TYPES = {"Rigid Body", "Rigid Body Marker", "Marker", "Bone", "Bone Marker", "Skeleton", "Force Plate"}


def is_motive_csv(path: Path) -> bool:
    """Whether the file starts like a Motive export (its first cell is ``Format Version``)."""
    with open(path, newline="", encoding="utf-8-sig", errors="replace") as f:
        return f.readline().startswith("Format Version,")


def read_motive_csv(path: Path, names: dict[str, str], up: Up = "y") -> list[PoseTrack]:
    """The rigid bodies of a Motive CSV as pose tracks; ``names`` maps a rigid body's (or bone's) name to a
    robot (a rigid body not named there keeps its own name, which must then be a valid robot name)."""
    with open(path, newline="", encoding="utf-8-sig", errors="replace") as f:
        rows = list(csv.reader(f))
    meta = _metadata(path, rows)
    axis_row = next(
        (i for i, r in enumerate(rows[:30]) if len(r) > 1 and r[0] == "Frame" and r[1].startswith("Time")), -1
    )
    if axis_row < 0:
        raise LogFormatError(path, "header", "no 'Frame,Time (Seconds),…' axis row in the first 30 lines")
    header = _header_rows(path, rows, axis_row)
    components, axes = rows[axis_row - 1], rows[axis_row]
    bodies = _body_columns(path, header, components, axes, names)
    data = [r for r in rows[axis_row + 1 :] if any(c.strip() for c in r)]
    first_line = axis_row + 2
    t = _frame_times(path, data, first_line, meta["rate"])
    tracks = []
    for name, cols in bodies.items():
        robot = _robot_name(path, name, names)
        pos = np.column_stack(
            [_numbers(path, data, _column(path, name, cols, f"Position.{a}"), first_line, name) for a in "XYZ"]
        )
        rot = _rotation(path, name, cols, data, first_line, meta["rotation"])
        never_tracked = np.all(pos == 0.0, axis=1) & np.all(np.nan_to_num(rot, nan=1.0)[:, :3] == 0.0, axis=1)
        pos[never_tracked] = np.nan
        err_col = next((cols[c] for c in MEAN_ERROR_COMPONENTS if c in cols), None)
        err = np.full(len(t), np.nan) if err_col is None else _numbers(path, data, err_col, first_line, name)
        scale = meta["scale"]
        tracks.append(pose_track(robot, t, pos * scale, rot, up, err * scale, f"{path.name}: rigid body {name!r}"))
    return tracks


def _metadata(path: Path, rows: list[list[str]]) -> dict:
    if not rows or not rows[0] or rows[0][0] != "Format Version":
        raise LogFormatError(path, "line 1", "not a Motive CSV export (no 'Format Version' metadata)")
    meta = dict(zip(rows[0][0::2], rows[0][1::2], strict=False))
    version = meta.get("Format Version", "")
    if not re.fullmatch(r"1\.2\d*", version):
        raise LogFormatError(path, "line 1, Format Version", f"value {version!r}: only versions 1.2x are read")
    units = meta.get("Length Units", "Meters")
    if units.lower() not in LENGTH_SCALE:
        raise LogFormatError(path, "line 1, Length Units", f"value {units!r}: expected one of {sorted(LENGTH_SCALE)}")
    space = meta.get("Coordinate Space", "Global")
    if space != "Global":
        raise LogFormatError(path, "line 1, Coordinate Space", f"value {space!r}: export in Global coordinates")
    rotation = meta.get("Rotation Type", "Quaternion")
    if rotation != "Quaternion" and rotation not in EULER_ORDERS:
        raise LogFormatError(path, "line 1, Rotation Type", f"value {rotation!r}: Quaternion or an Euler order")
    rate_text = meta.get("Export Frame Rate", meta.get("Capture Frame Rate", ""))
    try:
        rate = float(rate_text)
    except ValueError:
        rate = float("nan")
    if not rate > 0:
        raise LogFormatError(path, "line 1, Export Frame Rate", f"value {rate_text!r}: not a frame rate")
    return {"scale": LENGTH_SCALE[units.lower()], "rotation": rotation, "rate": rate}


def _label(row: list[str]) -> str:
    return next((c.strip() for c in row[:2] if c.strip()), "")


def _header_rows(path: Path, rows: list[list[str]], axis_row: int) -> dict[str, list[str]]:
    """The Type / Name / ID (/ Parent) rows between the metadata and the component row, by their labels,
    or by their order where they carry none (1.21)."""
    above = [r for r in rows[1 : axis_row - 1] if any(c.strip() for c in r)]
    header = {_label(r): r for r in above if _label(r) in HEADER_LABELS}
    if "Type" not in header:
        typed = [i for i, r in enumerate(above) if not _label(r) and _is_type_row(r)]
        if typed:
            for label, r in zip(HEADER_LABELS, above[typed[0] :]):
                if _label(r):
                    break
                header[label] = r
    for needed in ("Type", "Name"):
        if needed not in header:
            raise LogFormatError(path, "header", f"no '{needed}' row above the axis row (line {axis_row + 1})")
    return header


def _is_type_row(row: list[str]) -> bool:
    cells = [c.strip() for c in row[2:] if c.strip()]
    return bool(cells) and all(c in ASSET_TYPES for c in cells)


def _body_columns(
    path: Path, header: dict[str, list[str]], components: list[str], axes: list[str], names: dict[str, str]
) -> dict[str, dict[str, int]]:
    """Each rigid body's (and mapped bone's) columns, keyed ``Component.Axis`` (the mean error by its name)."""
    bodies: dict[str, dict[str, int]] = {}
    for j in range(2, len(axes)):
        kind, name = _cell(header["Type"], j), _cell(header["Name"], j)
        if kind == "Rigid Body" or (kind == "Bone" and name in names):
            key = f"{_cell(components, j)}.{_cell(axes, j)}".rstrip(".")
            bodies.setdefault(name, {})[key] = j
    if not bodies:
        types = sorted({_cell(header["Type"], j) for j in range(2, len(axes))} - {""})
        raise LogFormatError(
            path, "header row 'Type'", f"no 'Rigid Body' columns (the take has {types or 'none'}; markers are not read)"
        )
    for name, cols in bodies.items():
        if not any(k.startswith("Rotation.") for k in cols):
            raise LogFormatError(path, f"{name!r}", "no rotation columns: only assets with a pose can be read")
    return bodies


def _frame_times(path: Path, data: list[list[str]], first_line: int, rate: float) -> np.ndarray:
    """t = frame / rate [s], checked against the ``Time`` column."""
    frames = _numbers(path, data, 0, first_line, "Frame")
    stamps = _numbers(path, data, 1, first_line, "Time")
    for what, column in (("frame", frames), ("time", stamps)):
        if np.isnan(column).any():
            i = int(np.argmax(np.isnan(column)))
            raise LogFormatError(path, f"line {first_line + i}, column {1 + (what == 'time')}", f"no {what}")
    bad = np.flatnonzero(np.diff(frames, prepend=-np.inf) <= 0)
    if bad.size:
        i = int(bad[0])
        raise LogFormatError(
            path, f"line {first_line + i}, column 1 (Frame)", f"value {data[i][0]!r}: frames must increase"
        )
    t = frames / rate
    off = np.flatnonzero(np.abs(stamps - t) >= TIME_COLUMN_TOLERANCE_S + 1e-9)
    if off.size:
        i = int(off[0])
        raise LogFormatError(
            path,
            f"line {first_line + i}, column 2 (Time)",
            f"value {data[i][1]!r}: frame {data[i][0]} at {rate:g} Hz is at {t[i]:.6f} s (the export frame rate "
            "and the frame numbers disagree with the Time column by more than its rounding)",
        )
    return t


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
