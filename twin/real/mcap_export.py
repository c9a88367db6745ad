"""``twin export RUN --mcap FILE``: a run as an MCAP file that Foxglove, Lichtblick and PlotJuggler open.

Written with Foxglove's SDK (``foxglove-sdk``: the well-known schemas in protobuf, numeric channels in
JSON with their JSON schema), every log time the run's simulated time [ns], messages in time order:

- ``/tf`` (``foxglove.FrameTransforms``): world → each robot, at every ground-truth frame (100 Hz);
- ``/optitrack/<robot>`` (``foxglove.PoseInFrame``, frame ``world``): each valid motion-capture sample at
  its arrival at the ground station (``mocap.parquet``'s ``t``; its header stamp is the exposure);
- ``/scene`` (``foxglove.SceneUpdate``): the robots' footprints (boxes locked to their frames), the
  obstacles (moving ones again every ``OBSTACLE_PERIOD_S``) and each robot's reference path as logged in
  ``control.parquet`` (``x_ref``, ``y_ref``);
- ``/duty/<robot>``: ``{left, right}`` at each control period; ``/motors/<robot>``: terminal volts [V],
  currents [A] and wheel speeds [rad/s] at 100 Hz; ``/fdd/<robot>``: the diagnosed γ̂ where the FDD ran;
- ``/events`` (``foxglove.Log``): every event of ``events.jsonl``, its fields as JSON in the message;
- a shadow run's (``twin shadow``): ``/ghost/<robot>`` (``foxglove.PoseInFrame``), each prediction's pose at
  its horizon, and ``/shadow/<robot>``: its position and heading error, bound and drive residuals.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from controllers.reconfiguration.footprint import FOOTPRINT_HALF_WIDTH_M, FOOTPRINT_X_M
from twin.outputs.runlog import read_events, table_columns, table_robots

OBSTACLE_PERIOD_S = 0.1
WARNING_EVENTS = {"fault_injected", "sensor_fault", "link_fault", "fault_detected", "collision", "watchdog_stop"}
NUMERIC = {
    "duty": ("control", {"left": "duty_left", "right": "duty_right"}),
    "motors": (
        "motors",
        {
            "volts_left": "volts_left",
            "volts_right": "volts_right",
            "current_left": "current_left",
            "current_right": "current_right",
            "wheel_speed_left": "wheel_speed_left",
            "wheel_speed_right": "wheel_speed_right",
        },
    ),
    "fdd": ("control", {"gamma_hat_left": "gamma_hat_left", "gamma_hat_right": "gamma_hat_right"}),
    "shadow": (
        "shadow",
        {k: k for k in ("error_m", "heading_error_rad", "bound_m", "residual_left", "residual_right")},
    ),
}
"""``/<name>/<robot>`` JSON channels: (table, {field: column})."""


class ExportError(ValueError):
    """A run directory that cannot be exported (no logs), or an output that exists."""


def _ns(t: float) -> int:
    return round(t * 1e9)


def export_mcap(run_dir: Path, path: Path) -> dict[str, int]:
    """Write ``path`` (refused if it exists); returns the number of messages per topic."""
    import foxglove
    from foxglove import channels
    from foxglove import messages as m

    truth = table_columns(run_dir, "truth")
    if not truth:
        raise ExportError(f"{run_dir}: not a run directory with logs (no truth.parquet)")
    if path.exists():
        raise ExportError(f"{path}: exists; choose a new file")
    robots = table_robots(run_dir, "truth")
    scenario = yaml.safe_load((run_dir / "scenario.yaml").read_text()) if (run_dir / "scenario.yaml").exists() else {}
    queue: list[tuple[int, int, Any, Any]] = []
    counts: dict[str, int] = {}

    def put(channel: Any, t: float, msg: Any) -> None:
        """Queue ``msg`` on ``channel`` at simulated time t; written in time order at the end."""
        if t < 0:
            raise ExportError(f"{run_dir}: {channel.topic()}: time {t!r} s is before the run's start (MCAP has none)")
        queue.append((_ns(t), len(queue), channel, msg))
        counts[channel.topic()] = counts.get(channel.topic(), 0) + 1

    def stamp(t: float) -> Any:
        ns = _ns(t)
        return m.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

    def quat(yaw: float) -> Any:
        return m.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))

    ctx = foxglove.Context()
    tf = channels.FrameTransformsChannel("/tf", context=ctx)
    t_all = truth["t"]
    for t in np.unique(t_all):
        rows = np.flatnonzero(t_all == t)
        transforms = m.FrameTransforms(
            transforms=[
                m.FrameTransform(
                    timestamp=stamp(float(t)),
                    parent_frame_id="world",
                    child_frame_id=str(truth["robot"][i]),
                    translation=m.Vector3(x=float(truth["x"][i]), y=float(truth["y"][i]), z=float(truth["z"][i])),
                    rotation=quat(float(truth["yaw"][i])),
                )
                for i in rows
            ]
        )
        put(tf, float(t), transforms)
    for r in robots:
        mocap = table_columns(run_dir, "mocap", r)
        ch = channels.PoseInFrameChannel(f"/optitrack/{r}", context=ctx)
        for i in np.flatnonzero(mocap["valid"]) if mocap else []:
            pose = m.Pose(
                position=m.Vector3(x=float(mocap["x"][i]), y=float(mocap["y"][i]), z=float(mocap["z"][i])),
                orientation=quat(float(mocap["yaw"][i])),
            )
            sample = m.PoseInFrame(timestamp=stamp(float(mocap["t_capture"][i])), frame_id="world", pose=pose)
            put(ch, float(mocap["t"][i]), sample)
        ghost = table_columns(run_dir, "shadow", r)
        gch = channels.PoseInFrameChannel(f"/ghost/{r}", context=ctx) if ghost else None
        for t, x, y, yaw in zip(*(ghost.get(k, ()) for k in ("t", "x_pred", "y_pred", "yaw_pred"))):
            pose = m.Pose(position=m.Vector3(x=float(x), y=float(y), z=0.0), orientation=quat(float(yaw)))
            put(gch, float(t), m.PoseInFrame(timestamp=stamp(float(t)), frame_id="world", pose=pose))
        for name, (table, fields) in NUMERIC.items():
            cols = table_columns(run_dir, table, r)
            if not cols or not all(c in cols for c in fields.values()):
                continue
            finite = np.isfinite(np.column_stack([cols[c] for c in fields.values()])).any(axis=1)
            if not finite.any():
                continue
            properties = {k: {"type": ["number", "null"]} for k in fields}
            schema = foxglove.Schema(
                name=f"qgv.{name}",
                encoding="jsonschema",
                data=json.dumps({"type": "object", "properties": properties}).encode(),
            )
            jch = foxglove.Channel(f"/{name}/{r}", schema=schema, message_encoding="json", context=ctx)
            for i in np.flatnonzero(finite):
                body = {k: _number(cols[c][i]) for k, c in fields.items()}
                put(jch, float(cols["t"][i]), body)
    _scene(run_dir, robots, scenario, float(t_all.min()), float(t_all.max()), ctx, put, stamp)
    log_ch = channels.LogChannel("/events", context=ctx)
    for e in read_events(run_dir):
        level = (
            m.LogLevel.Error
            if e["type"] == "run_failed"
            else (m.LogLevel.Warning if e["type"] in WARNING_EVENTS else m.LogLevel.Info)
        )
        fields = {k: v for k, v in e.items() if k not in ("t", "type")}
        text = f"{e['type']} {json.dumps(fields)}"
        put(log_ch, float(e["t"]), m.Log(timestamp=stamp(e["t"]), level=level, message=text, name="twin"))
    writer = foxglove.open_mcap(path, context=ctx)
    try:
        for ns, _, channel, msg in sorted(queue, key=lambda q: (q[0], q[1])):
            channel.log(msg, log_time=ns)
    finally:
        writer.close()
    return counts


def _number(v: Any) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def _scene(
    run_dir: Path,
    robots: list[str],
    scenario: dict,
    t0: float,
    t1: float,
    ctx: Any,
    put: Callable[[Any, float, Any], None],
    stamp: Callable[[float], Any],
) -> None:
    from foxglove import channels
    from foxglove import messages as m

    ch = channels.SceneUpdateChannel("/scene", context=ctx)
    length, width = FOOTPRINT_X_M[1] - FOOTPRINT_X_M[0], 2 * FOOTPRINT_HALF_WIDTH_M
    centre = 0.5 * (FOOTPRINT_X_M[0] + FOOTPRINT_X_M[1])
    identity = m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)

    def box(x: float, y: float, z: float, sx: float, sy: float, sz: float, rgba: tuple) -> Any:
        pose = m.Pose(position=m.Vector3(x=x, y=y, z=z), orientation=identity)
        return m.CubePrimitive(
            pose=pose, size=m.Vector3(x=sx, y=sy, z=sz), color=m.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
        )

    entities = [
        m.SceneEntity(
            timestamp=stamp(t0),
            frame_id=r,
            id=f"robot/{r}",
            frame_locked=True,
            cubes=[box(centre, 0.0, 0.1, length, width, 0.2, (0.2, 0.4, 0.8, 0.8))],
        )
        for r in robots
    ]
    for r in robots:
        c = table_columns(run_dir, "control", r)
        if c and "x_ref" in c and np.isfinite(c["x_ref"]).any():
            ok = np.isfinite(c["x_ref"]) & np.isfinite(c["y_ref"])
            points = [m.Point3(x=float(x), y=float(y), z=0.01) for x, y in zip(c["x_ref"][ok], c["y_ref"][ok])]
            line = m.LinePrimitive(
                type=m.LinePrimitiveLineType.LineStrip,
                thickness=0.01,
                points=points,
                color=m.Color(r=0.9, g=0.5, b=0.1, a=1.0),
            )
            entities.append(m.SceneEntity(timestamp=stamp(t0), frame_id="world", id=f"reference/{r}", lines=[line]))
    obstacles = scenario.get("obstacles", [])

    def obstacle_entities(t: float, moving_only: bool) -> list[Any]:
        out = []
        for o in obstacles:
            v = o.get("velocity_m_s", (0.0, 0.0))
            if moving_only and not any(v):
                continue
            (cx, cy), (sx, sy) = o["center_m"], o.get("size_m", (1.0, 1.0))
            h = o.get("height_m", 0.5)
            cube = box(cx + v[0] * t, cy + v[1] * t, h / 2, sx, sy, h, (0.5, 0.5, 0.5, 0.9))
            out.append(m.SceneEntity(timestamp=stamp(t), frame_id="world", id=f"obstacle/{o['name']}", cubes=[cube]))
        return out

    first = m.SceneUpdate(entities=entities + obstacle_entities(t0, False))
    put(ch, t0, first)
    if any(any(o.get("velocity_m_s", (0.0, 0.0))) for o in obstacles):
        for t in np.arange(t0 + OBSTACLE_PERIOD_S, t1 + 1e-9, OBSTACLE_PERIOD_S):
            update = m.SceneUpdate(entities=obstacle_entities(float(t), True))
            put(ch, float(t), update)
