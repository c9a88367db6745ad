"""``twin export RUN --motive-csv FILE`` and ``--quarc-mat FILE``: a run written in the lab's own formats,
as Motive and QUARC write them, so the sim-to-real commands can be rehearsed on files like the lab's.

- **Motive CSV**, the layout of Motive 2.x's format version 1.23 (the real exports of
  ``tests/data/real/README.md`` are the reference): the metadata line (``Format Version``, ``Take Name``,
  ``Take Notes``, ``Capture Frame Rate``, ``Export Frame Rate``, ``Capture Start Time``, ``Capture Start
  Frame``, ``Total Frames in Take``, ``Total Exported Frames``, ``Rotation Type``, ``Length Units``,
  ``Coordinate Space``), a blank line, the ``,Type`` / ``,Name`` / ``,ID`` rows, the component row
  (Rotation ×4, Position ×3, Mean Marker Error per rigid body) and the axis row ``Frame,Time
  (Seconds),X,Y,Z,W,…``, then one row per exposure: frame k from 0, its ``Time`` truncated to whole
  milliseconds as Motive 2.x writes it, Y-up millimetres (the twin's (x, y, z) → (x, z, −y) × 1000,
  a heading ψ → q = (0, sin ψ/2, 0, cos ψ/2)), blank cells where the body was lost. The frame rate is the
  run's capture rate; the exposures must be evenly spaced.
- **QUARC MAT**: what a To Host File block writes, one matrix ``data`` with time in row 0 and a signal per
  row, one column per 10 ms sample (MAT v5, ``scipy.io.savemat``): per robot with a drive log, the held
  duties and terminal volts (QUARC holds a sample from its time on: one sample earlier than the twin's
  ``motors.parquet``, which logs the value held over the period that ends at it), then the armature
  currents and wheel speeds. The rows each robot's signals are in are returned (``twin import --rows``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import scipy.io

from twin.outputs.runlog import table_columns, table_robots

HELD = ("duty_left", "duty_right", "volts_left", "volts_right")
INSTANT = ("current_left", "current_right", "wheel_speed_left", "wheel_speed_right")


class LabExportError(ValueError):
    """A run that cannot be written in a lab format (the message names it and why)."""


def _robots(run_dir: Path, table: str) -> list[str]:
    robots = table_robots(run_dir, table)
    if not robots:
        raise LabExportError(f"{run_dir}: no {table}.parquet to export")
    return robots


def write_motive_csv(run_dir: Path, path: Path, bodies: dict[str, str] | None = None) -> dict[str, str]:
    """``path`` from the run's ``mocap.parquet``; ``bodies``: robot → rigid-body name (default: the robot's
    name in upper case, ``leader`` → ``LEADER``). Returns the robot → body map (``twin import --map``)."""
    robots = _robots(run_dir, "mocap")
    bodies = {r: r.upper() for r in robots} | (bodies or {})
    unknown = sorted(set(bodies) - set(robots))
    if unknown:
        raise LabExportError(f"{run_dir}: --body: {unknown[0]!r} is not a robot of the run ({robots})")
    cols = {r: table_columns(run_dir, "mocap", r) for r in robots}
    t = cols[robots[0]]["t_capture"]
    for r in robots[1:]:
        _same_times(run_dir, "mocap", r, robots[0], cols[r]["t_capture"], t)
    steps = np.diff(t)
    if len(t) < 2 or np.ptp(steps) > 1e-6 * float(np.mean(steps)):
        raise LabExportError(f"{run_dir}: mocap.parquet: exposures are not evenly spaced; a take needs a frame rate")
    rate = 1.0 / float(np.mean(steps))
    meta = [
        ("Format Version", "1.23"),
        ("Take Name", run_dir.name),
        ("Take Notes", ""),
        ("Capture Frame Rate", f"{rate:.6f}"),
        ("Export Frame Rate", f"{rate:.6f}"),
        ("Capture Start Time", "2026-01-01 12.00.00.000 PM"),
        ("Capture Start Frame", "0"),
        ("Total Frames in Take", str(len(t))),
        ("Total Exported Frames", str(len(t))),
        ("Rotation Type", "Quaternion"),
        ("Length Units", "Millimeters"),
        ("Coordinate Space", "Global"),
    ]
    header = [["", "Type"], ["", "Name"], ["", "ID"], ["", ""], ["Frame", "Time (Seconds)"]]
    for k, robot in enumerate(cols):
        for comp, axis in (
            [("Rotation", a) for a in "XYZW"] + [("Position", a) for a in "XYZ"] + [("Mean Marker Error", "")]
        ):
            for row, cell in zip(header, ("Rigid Body", bodies[robot], str(k + 1), comp, axis)):
                row.append(cell)
    lines = [",".join(x for kv in meta for x in kv), "", *(",".join(r) for r in header)]
    for i in range(len(t)):
        row = [str(i), f"{math.floor(i / rate * 1000 + 1e-6) / 1000:.6f}"]  # Motive 2.x: truncated to ms
        for c in cols.values():
            if not c["valid"][i]:
                row += [""] * 8
                continue
            x, y, z, yaw = (float(c[k][i]) for k in ("x", "y", "z", "yaw"))
            row += [f"{v:.6f}" for v in (0.0, math.sin(yaw / 2), 0.0, math.cos(yaw / 2))]
            row += [f"{1000 * v:.6f}" for v in (x, z, -y)]
            row.append(f"{1000 * float(c['mean_error_m'][i]):.6f}")
        lines.append(",".join(row))
    path.write_text("\r\n".join(lines) + "\r\n")
    return {r: bodies[r] for r in robots}


def _same_times(run_dir: Path, table: str, robot: str, first: str, t: np.ndarray, t_first: np.ndarray) -> None:
    """A take's or a To Host File's rows are one time for every robot: refuse a robot logged at other times."""
    if len(t) != len(t_first) or np.abs(t - t_first).max() > 1e-9:
        raise LabExportError(f"{run_dir}: {table}.parquet: robot {robot!r} is logged at other times than {first!r}")


def quarc_matrix(run_dir: Path, robot: str) -> tuple[np.ndarray, list[str]]:
    """The robot's To Host File matrix (time, then one signal per row) and the rows' fields, in order."""
    m = table_columns(run_dir, "motors", robot)
    fields = [f for f in (*HELD, *INSTANT) if f in m and np.isfinite(m[f]).any()]
    rows = [m["t"][:-1]] + [m[f][1:] if f in HELD else m[f][:-1] for f in fields]
    return np.vstack(rows), fields


def write_quarc_mat(run_dir: Path, path: Path) -> dict[str, dict[str, int]]:
    """``path`` with one matrix ``data`` of every robot with a drive log; returns robot → {field: row}."""
    robots = _robots(run_dir, "motors")
    blocks, rows, time = [], {}, None
    for robot in robots:
        matrix, fields = quarc_matrix(run_dir, robot)
        if time is None:
            time = matrix[0]
            blocks.append(time[None, :])
        else:
            _same_times(run_dir, "motors", robot, robots[0], matrix[0], time)
        first = sum(len(b) for b in blocks)
        rows[robot] = {f: first + j for j, f in enumerate(fields)}
        blocks.append(matrix[1:])
    scipy.io.savemat(path, {"data": np.vstack(blocks)}, format="5", do_compression=True)
    return rows
