"""The shadow's run directory: what came in, what was predicted, what it concluded (``docs/shadow.md``).

Written as it comes (``twin.outputs.runlog``: a killed shadow keeps everything up to its last flush), every
time on the capture's clock:

- ``mocap.parquet``: every rigid body of every frame (``t`` its arrival, ``t_capture`` its exposure,
  ``frame``, ``valid``, ``mean_error_m``); ``commands.parquet`` and ``telemetry.parquet``: the well-formed
  datagrams through the proxy, decoded (``t`` their arrival at the proxy); ``proxy.parquet``: every
  datagram through it, as it was (``payload`` bytes, ``direction``, ``malformed``, ``forwarded``,
  ``delay_us``, ``t_wall_ns`` its kernel arrival time);
- ``shadow.parquet``: one row per prediction (``twin.real.shadow.engine.SHADOW_COLUMNS``), ``t`` the
  horizon's end; ``events.jsonl``: ``shadow_start``, ``shadow_bound`` (per robot: how the bound is set),
  ``gap_alarm``, ``gap_cleared``, ``model_mismatch``;
- at the end, as ``twin import`` writes a real run: ``truth.parquet`` from the valid frames, and
  ``control.parquet`` from the commands sent since the first exposure (with the newest telemetry's
  encoders at each), so that ``twin compare``, ``plot``, ``render`` and ``export`` read it;
  ``scenario.yaml`` (the scenario as the shadow predicted it: calibration applied) and ``scene.xml`` come
  first; ``metrics.json`` last.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from controllers.station.contract import CONTROL_COLUMNS, ControlFields
from twin.outputs.runlog import RunLog, table_columns
from twin.physics.scene import build_scene, save_scene
from twin.real.importer import truth_of_poses
from twin.real.serve.command_link import TELEMETRY_FIELDS
from twin.real.shadow.links import Copy
from twin.real.shadow.natnet_client import Frame
from twin.real.shadow.proxy import DIRECTIONS, TO_ROBOT
from twin.scenario import Scenario
from twin.scenario.resolved import scenario_yaml


class ShadowLog:
    """The run directory's tables and events (module docstring)."""

    def __init__(self, run_dir: Path, scn: Scenario, scenario_file: Path, header: str) -> None:
        self.run_dir, self.names = run_dir, scn.robot_names
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "scenario.yaml").write_text(scenario_yaml(scn, scenario_file, header))
        save_scene(build_scene(scn), run_dir / "scene.xml")
        self.log = RunLog(run_dir, scn.robot_names, {})

    def frame(self, t_arrival: float, frame: Frame) -> None:
        if not frame.bodies:
            return
        b = frame.bodies
        self.log.append(
            "mocap",
            {
                "t": t_arrival,
                "t_capture": frame.timestamp,
                "frame": frame.number,
                "robot": [self.names[x.robot] for x in b],
                "x": [x.x for x in b],
                "y": [x.y for x in b],
                "z": [x.z for x in b],
                "yaw": [x.yaw for x in b],
                "valid": [x.valid for x in b],
                "mean_error_m": [x.mean_error_m for x in b],
            },
        )

    def copy(self, t: float, robot: str, c: Copy, values: tuple[float, ...] | None) -> None:
        """One datagram through the proxy, and its decoded command or telemetry."""
        self.log.append(
            "proxy",
            {
                "t": [t],
                "t_wall_ns": [c.arrival_ns],
                "robot": [robot],
                "direction": [DIRECTIONS[c.direction]],
                "bytes": [len(c.payload)],
                "payload": np.array([c.payload], dtype=object),  # bytes as they were (no NUL stripped)
                "malformed": [values is None and not c.is_end],
                "forwarded": [c.sent_ns != 0],
                "delay_us": [c.delay_us],
            },
        )
        if values is None:
            return
        if c.direction == TO_ROBOT:
            self.log.append(
                "commands", {"t": [t], "robot": [robot], "duty_left": [values[0]], "duty_right": [values[1]]}
            )
        else:
            self.log.append(
                "telemetry", {"t": [t], "robot": [robot], **{k: [v] for k, v in zip(TELEMETRY_FIELDS, values)}}
            )

    def prediction(self, row: dict[str, Any]) -> None:
        self.log.append("shadow", {k: [v] for k, v in row.items()})

    def event(self, t: float, type_: str, **fields: Any) -> None:
        self.log.event(t, type_, **fields)

    def finish(self, metrics: dict[str, Any]) -> None:
        """The derived tables and ``metrics.json`` (module docstring); closes the log."""
        self.log.flush()
        mocap = table_columns(self.run_dir, "mocap")
        for robot in self.names:
            if not mocap:
                break
            mine = mocap["robot"] == robot
            m = {k: v[mine] for k, v in mocap.items()}
            block = truth_of_poses(robot, m["t_capture"], m["x"], m["y"], m["z"], m["yaw"], m["valid"])
            if block is not None:
                self.log.append("truth", block)
        self._control(float(mocap["t_capture"].min()) if mocap else 0.0)
        self.log.close()
        (self.run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")

    def _control(self, t_first: float) -> None:
        """``control.parquet``: each command sent from the first exposure ``t_first`` on (a ground station's
        hello comes before anything is captured), with the encoders of the newest telemetry before it."""
        defaults = ControlFields()
        for robot in self.names:
            cmd = table_columns(self.run_dir, "commands", robot)
            if cmd:
                cmd = {k: v[cmd["t"] >= t_first] for k, v in cmd.items()}
            if not cmd or not len(cmd["t"]):
                continue
            tel = table_columns(self.run_dir, "telemetry", robot)
            n = len(cmd["t"])
            k = np.searchsorted(tel["t"], cmd["t"], side="right") - 1 if tel else np.full(n, -1)

            def newest(field: str, k: np.ndarray = k, tel: dict = tel, n: int = n) -> np.ndarray:
                return np.where(k >= 0, tel[field][np.maximum(k, 0)], np.nan) if tel else np.full(n, np.nan)

            block = {
                "t": cmd["t"],
                "robot": robot,
                "duty_left": cmd["duty_left"],
                "duty_right": cmd["duty_right"],
                "sent": np.ones(n, bool),
                "radio_lost": np.zeros(n, bool),
                "encoder_left": newest("encoder_left_counts"),
                "encoder_right": newest("encoder_right_counts"),
                "encoder_speed_left": newest("wheel_speed_left_rad_s"),
                "encoder_speed_right": newest("wheel_speed_right_rad_s"),
            }
            self.log.append("control", block | {c: getattr(defaults, c) for c in CONTROL_COLUMNS})
