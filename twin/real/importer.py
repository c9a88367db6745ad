"""``twin import``: real lab logs → a run directory in the twin's own format (``docs/sim_to_real.md``).

Every file is read first (``twin.real.formats``); only when all of them parse is anything written, into a
hidden folder renamed to ``--out`` at the end, so bad input leaves nothing behind. The run directory:

- ``mocap.parquet``: every capture frame of every rigid body, ``valid`` false (pose NaN) where it was not
  tracked; ``t`` = ``t_capture`` (the log's own time, from its first frame; a real log has no arrival time);
- ``truth.parquet``: the valid frames with velocities by a local quadratic fit and the wheel speeds that
  motion implies without slip. A real run has no ground truth: the motion capture is the best estimate of
  the robot's pose, so every command that reads a run's truth (``plot``, ``render``, ``compare``) reads it;
- ``control.parquet``: the drive log's duties and encoder counts (``encoder_speed_*`` from the counts, or
  the logged wheel speed), the station's columns NaN; ``motors.parquet`` when volts, currents or wheel
  speeds were logged (held outputs moved to the twin's convention, ``HELD_OUTPUTS``);
- ``scenario.yaml``: a replay of the imported PWM from each robot's first valid pose (``twin run
  DIR/scenario.yaml`` is the open-loop replay through the twin) and its ``scene.xml`` (for ``twin render``),
  ``source.json``: the files (with their
  SHA-256), formats, mappings, the clock offset of each drive log and how it was found.

A drive log has its own clock. Its offset to the motion capture's is found by cross-correlating the
forward speed both imply (encoders: v = r(ω_l + ω_r)/2, eq. 2.6; capture: the position's derivative on
the heading) with ``twin.real.timing.clock_offset``, unless given (``clock_offset_s``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import yaml

from controllers.qgv import ENCODER_COUNTS_PER_WHEEL_REV, HALF_AXLE_M, WHEEL_RADIUS_M
from controllers.station.contract import CONTROL_COLUMNS, ControlFields
from twin.outputs.runlog import FRAME_COLUMNS, Table
from twin.physics.scene import build_scene, save_scene
from twin.real.formats.mcap_poses import read_mcap_poses
from twin.real.formats.motive_csv import is_motive_csv, read_motive_csv
from twin.real.formats.plain_csv import read_plain_csv
from twin.real.formats.quarc_mat import read_quarc_mat
from twin.real.formats.tracks import DriveTrack, LogFormatError, PoseTrack, Up
from twin.real.timing import clock_offset, smoothed_derivative
from twin.scenario import load_scenario

HELD_OUTPUTS = ("duty_left", "duty_right", "volts_left", "volts_right")
"""Outputs held between samples: a logger (QUARC) writes the value applied from the sample on, the twin's
``motors.parquet`` the value applied over the period that ends at the sample, so they move one sample."""

Format = Literal["motive-csv", "quarc-mat", "csv", "mcap"]
FORMATS: tuple[Format, ...] = ("motive-csv", "quarc-mat", "csv", "mcap")
ROBOT_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass
class ImportOptions:
    """How to read the files (``twin import``'s options)."""

    formats: list[Format | None] = field(default_factory=list)
    """One per file, or none to infer from the name and content."""
    names: dict[str, str] = field(default_factory=dict)
    """Rigid body / topic name → robot (``--map ROBOT=NAME``)."""
    rows: dict[str, dict[str, int]] = field(default_factory=dict)
    """QUARC MAT: robot → {drive field: row} (``--rows ROBOT.FIELD=ROW``)."""
    mat_variable: str | None = None
    up: Up | None = None
    """The capture frame's up axis; default Y for Motive (its default), Z for MCAP and plain CSV."""
    tf_parent: str | None = None
    """MCAP ``/tf``: the parent frame of the robots' transforms (default: the one they share)."""
    robot: str = "leader"
    """The robot of a plain CSV without a ``robot`` column."""
    clock_offset_s: float | None = None
    """Drive log time + this = capture time [s]; none: found by cross-correlation."""
    counts_per_rev: float = ENCODER_COUNTS_PER_WHEEL_REV
    """Encoder counts per wheel revolution of the real robot."""


def infer_format(path: Path) -> Format:
    suffix = path.suffix.lower()
    if suffix == ".mat":
        return "quarc-mat"
    if suffix == ".mcap":
        return "mcap"
    if suffix == ".csv":
        return "motive-csv" if is_motive_csv(path) else "csv"
    raise LogFormatError(path, "name", f"suffix {suffix!r}: say which format it is (--format {'|'.join(FORMATS)})")


def read_logs(files: list[Path], options: ImportOptions) -> tuple[list[PoseTrack], list[DriveTrack]]:
    """Every file read into tracks (``LogFormatError`` for the first that cannot be)."""
    if options.formats and len(options.formats) not in (1, len(files)):
        raise LogFormatError("--format", "count", f"{len(options.formats)} formats for {len(files)} files")
    poses: list[PoseTrack] = []
    drives: list[DriveTrack] = []
    for i, path in enumerate(files):
        if not path.is_file():
            raise LogFormatError(path, "file", "does not exist")
        given = options.formats[min(i, len(options.formats) - 1)] if options.formats else None
        fmt = given or infer_format(path)
        if fmt == "motive-csv":
            poses += read_motive_csv(path, options.names, options.up or "y")
        elif fmt == "mcap":
            poses += read_mcap_poses(path, options.names, options.up or "z", options.tf_parent)
        elif fmt == "quarc-mat":
            drives += read_quarc_mat(path, options.rows, options.mat_variable)
        else:
            p, d = read_plain_csv(path, options.robot)
            poses, drives = poses + p, drives + d
    for kind, tracks in (("pose", poses), ("drive", drives)):
        seen: set[str] = set()
        for tr in tracks:
            if not ROBOT_NAME.match(tr.robot):
                raise LogFormatError(tr.source, "robot", f"name {tr.robot!r} is not a robot name (--map ROBOT=NAME)")
            if tr.robot in seen:
                raise LogFormatError(tr.source, "robot", f"a second {kind} log of robot {tr.robot!r}")
            seen.add(tr.robot)
    if not poses:
        raise LogFormatError(", ".join(map(str, files)), "content", "no pose of any robot (a Motive take, MCAP or CSV)")
    return poses, drives


def forward_speed_of_poses(tr: PoseTrack) -> tuple[np.ndarray, np.ndarray]:
    """(t, v) [s, m/s] at the valid frames: the position's derivative (``smoothed_derivative``'s local cubic
    fit) along the heading."""
    ok = tr.valid
    t, x, y, yaw = tr.t[ok], tr.x[ok], tr.y[ok], tr.yaw[ok]
    if len(t) < 3:
        return t, np.zeros(len(t))
    vx, vy = smoothed_derivative(t, x), smoothed_derivative(t, y)
    return t, vx * np.cos(yaw) + vy * np.sin(yaw)


def wheel_speeds(tr: DriveTrack, counts_per_rev: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(t, n × 2 wheel speeds [rad/s]): logged, or the encoder counts' difference over each sample period,
    placed at the period's midpoint (where a difference quotient is centred); None if neither is logged."""
    s = tr.signals
    if "wheel_speed_left" in s and "wheel_speed_right" in s:
        return tr.t, np.column_stack([s["wheel_speed_left"], s["wheel_speed_right"]])
    if "encoder_left" in s and "encoder_right" in s:
        counts = np.column_stack([s["encoder_left"], s["encoder_right"]])
        w = np.diff(counts, axis=0) / np.diff(tr.t)[:, None] * (2 * math.pi / counts_per_rev)
        return 0.5 * (tr.t[1:] + tr.t[:-1]), w
    return None


def drive_offsets(poses: list[PoseTrack], drives: list[DriveTrack], options: ImportOptions) -> dict[str, dict]:
    """Per drive source file: the clock offset to the capture and how it was found."""
    by_robot = {p.robot: p for p in poses}
    out: dict[str, dict] = {}
    for source in dict.fromkeys(d.source for d in drives):
        if options.clock_offset_s is not None:
            out[source] = {"offset_s": options.clock_offset_s, "method": "given"}
            continue
        found = []
        for d in (d for d in drives if d.source == source and d.robot in by_robot):
            speeds = wheel_speeds(d, options.counts_per_rev)
            if speeds is None:
                continue
            tp, vp = forward_speed_of_poses(by_robot[d.robot])
            try:
                found.append(clock_offset(tp, vp, speeds[0], WHEEL_RADIUS_M * speeds[1].mean(axis=1)))
            except ValueError:
                continue
        if found:
            best = max(found, key=lambda o: o.correlation)
            out[source] = {"offset_s": best.offset_s, "method": "cross-correlation", "correlation": best.correlation}
        else:
            out[source] = {"offset_s": 0.0, "method": "none: no wheel speeds beside a pose; clocks taken as equal"}
    return out


def import_run(files: list[Path], out: Path, options: ImportOptions) -> dict:
    """Read ``files`` and write the run directory ``out`` (refused if it exists and is not empty);
    returns what ``source.json`` holds."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise LogFormatError(out, "--out", "exists and is not empty: choose a new run directory")
    poses, drives = read_logs(files, options)
    offsets = drive_offsets(poses, drives, options)
    # the run's time 0: the first sample of any log, on the capture's clock (no negative times)
    t0 = min([float(p.t[0]) for p in poses] + [float(d.t[0]) + offsets[d.source]["offset_s"] for d in drives])
    source = {
        "files": [{"path": str(p.resolve()), "sha256": hashlib.sha256(p.read_bytes()).hexdigest()} for p in files],
        "formats": [str(f) for f in options.formats] or "inferred",
        "names": options.names,
        "rows": options.rows,
        "up": options.up,
        "time_origin_s": t0,
        "poses": {
            p.robot: {"source": p.source, "frames": len(p.t), "valid": int(p.valid.sum()), "clock": p.clock}
            for p in poses
        },
        "drives": {d.robot: {"source": d.source, "samples": len(d.t), "fields": sorted(d.signals)} for d in drives},
        "clock_offsets": offsets,
        "truth": "the motion capture's valid frames (a real run has no ground truth)",
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        _write(tmp, poses, drives, offsets, t0, options)
        (tmp / "source.json").write_text(json.dumps(source, indent=2) + "\n")
        (tmp / "events.jsonl").write_text("")
        (tmp / "scenario.yaml").write_text(yaml.safe_dump(_replay_scenario(out, poses, drives, t0), sort_keys=False))
        scn, _ = load_scenario(str(tmp / "scenario.yaml"))
        save_scene(build_scene(scn), tmp / "scene.xml")  # what twin render poses from truth.parquet
        if out.exists():
            out.rmdir()
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return source


def _write(
    run: Path, poses: list[PoseTrack], drives: list[DriveTrack], offsets: dict, t0: float, options: ImportOptions
) -> None:
    mocap, truth = Table(run / "mocap.parquet"), Table(run / "truth.parquet")
    for p in poses:
        t = p.t - t0
        mocap.append(
            {"t": t, "t_capture": t, "robot": p.robot, "x": p.x, "y": p.y, "z": p.z, "yaw": p.yaw}
            | {"valid": p.valid, "mean_error_m": p.mean_error_m}
        )
        block = truth_of_poses(p.robot, t, p.x, p.y, p.z, p.yaw, p.valid)
        if block is not None:
            truth.append(block)
    control, motors = Table(run / "control.parquet"), Table(run / "motors.parquet")
    defaults = ControlFields()
    for d in drives:
        t = d.t + offsets[d.source]["offset_s"] - t0
        n, s = len(t), d.signals
        nan = np.full(n, np.nan)
        w = _backward_speeds(d, options.counts_per_rev)
        block = {
            "t": t,
            "robot": d.robot,
            "duty_left": s.get("duty_left", nan),
            "duty_right": s.get("duty_right", nan),
            "sent": np.isfinite(s.get("duty_left", nan)),
            "radio_lost": np.zeros(n, bool),
            "encoder_left": s.get("encoder_left", nan),
            "encoder_right": s.get("encoder_right", nan),
            "encoder_speed_left": nan if w is None else w[:, 0],
            "encoder_speed_right": nan if w is None else w[:, 1],
        }
        control.append(block | {c: getattr(defaults, c) for c in CONTROL_COLUMNS})
        if any(k in s for k in ("volts_left", "current_left", "wheel_speed_left")):
            held = {c: s.get(c, nan) for c in FRAME_COLUMNS["motors"] if not c.startswith("gamma_true")}
            for c in HELD_OUTPUTS:  # a logger's sample holds from its time on; the twin logs what was held until t
                held[c] = np.concatenate([[np.nan], held[c][:-1]])
            motors.append({"t": t, "robot": d.robot} | held | {"gamma_true_left": nan, "gamma_true_right": nan})
    for table in (mocap, truth, control, motors):
        table.flush()


def truth_of_poses(
    robot: str, t: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray, yaw: np.ndarray, valid: np.ndarray
) -> dict[str, object] | None:
    """``truth.parquet``'s rows of a real run from its motion capture: the valid frames, velocities by a local
    cubic fit (``smoothed_derivative``) and the wheel speeds that motion implies without slip (eqs. 2.5–2.6
    inverted); None with fewer than three valid frames."""
    ok = np.asarray(valid, dtype=bool)
    if ok.sum() < 3:
        return None
    tv, yaw_ok = t[ok], yaw[ok]
    vx, vy = smoothed_derivative(tv, x[ok]), smoothed_derivative(tv, y[ok])
    wz = smoothed_derivative(tv, np.unwrap(yaw_ok))
    v = vx * np.cos(yaw_ok) + vy * np.sin(yaw_ok)
    wheels = [(v - HALF_AXLE_M * wz) / WHEEL_RADIUS_M, (v + HALF_AXLE_M * wz) / WHEEL_RADIUS_M]
    cols = [x[ok], y[ok], z[ok], yaw_ok, vx, vy, v, wz, *wheels]
    return {"t": tv, "robot": robot} | dict(zip(FRAME_COLUMNS["truth"], cols))


def _backward_speeds(d: DriveTrack, counts_per_rev: float) -> np.ndarray | None:
    """Wheel speeds as the twin logs ``encoder_speed_*``: at each sample, over the period before it."""
    speeds = wheel_speeds(d, counts_per_rev)
    if speeds is None or len(speeds[0]) == len(d.t):
        return None if speeds is None else speeds[1]
    return np.vstack([np.zeros((1, 2)), speeds[1]])


def _replay_scenario(out: Path, poses: list[PoseTrack], drives: list[DriveTrack], t0: float) -> dict:
    """The imported run as a scenario: each robot replays its PWM open-loop from its first valid pose."""
    with_pwm = {d.robot for d in drives if "duty_left" in d.signals and "duty_right" in d.signals}
    robots = []
    for p in poses:
        i = int(np.argmax(p.valid))
        controller: dict = {"type": "replay", "source": "."} if p.robot in with_pwm else {"type": "openloop"}
        start = {"x_m": float(p.x[i]), "y_m": float(p.y[i]), "heading_deg": math.degrees(float(p.yaw[i]))}
        robots.append({"name": p.robot, "start": start, "controller": controller})
    end = max(float(p.t[-1]) for p in poses) - t0
    slug = re.sub(r"[^a-z0-9_]+", "_", out.name.lower()).strip("_") or "imported"
    return {
        "id": slug if slug[0].isalpha() else f"run_{slug}",
        "description": f"Imported real run {out.name}: its PWM replayed open-loop from the first measured poses",
        "duration_s": round(max(end, 0.01), 3),
        "sensors": "lab",
        "arena": "lab",
        "robots": robots,
    }
