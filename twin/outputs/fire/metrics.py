"""Metrics of the fire mission (``ch3_sim5_fire``, ``docs/metrics.md``), from its ``uav`` table, its events
and the scenario's true fire:

- ``fire_detected_s``, ``fire_detected_by``: the first detection (``fire_detected`` event);
- ``uav_takeoff_s.<uav>``, ``uav_landed_s.<uav>``; ``uavs_landed``: how many UAVs ended the run landed on
  their own carrier's pad (their centre within ``PAD_HALF_SIZE_M`` of the pad in the carrier's frame, at
  foot height);
- ``perimeter_rms_m.<uav>``, ``perimeter_rms_m``: while following the perimeter, the RMS of each UAV's
  horizontal distance to the *true* perimeter grown by the path's standoff (the path it should fly if the
  leader WMR's estimate were exact), taken from ``perimeter_from_s`` after it joined the path;
- ``burnt_area_error``: at each ``fire_estimate`` the estimate's burnt area over the true one, minus one
  (the last; ``burnt_area_error_max`` the largest magnitude after the first re-plan);
- ``fire_wind_m_s_est``, ``fire_wind_dir_deg_est``, ``fire_head_rate_m_s_est``, ``fire_t_ignition_s_est``:
  the last estimate's spread model, beside the scenario's.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from controllers.aerial.fire_spread import FireSpread
from controllers.aerial.uav_carrier import FOOT_DROP_M
from twin.outputs.runlog import read_events, table_columns
from twin.physics.scene import PAD_HALF_SIZE_M, pad_top_offset_m
from twin.scenario import Scenario

PERIMETER_JOIN_S = 15.0
"""Seconds after a UAV's first perimeter sample before its tracking error counts (it flies onto the path)."""


def standoff_distance_m(spread: FireSpread, t: float, standoff_m: float, xy: np.ndarray) -> float:
    """Horizontal distance [m] from ``xy`` to the perimeter at t grown by ``standoff_m`` on both semi-axes."""
    centre, a, b = spread.ellipse(t)
    u = np.array([math.cos(spread.wind_dir_rad), math.sin(spread.wind_dir_rad)])
    v = np.array([-u[1], u[0]])
    phi = np.linspace(0.0, 2 * math.pi, 1440, endpoint=False)
    ring = centre + np.outer((a + standoff_m) * np.cos(phi), u) + np.outer((b + standoff_m) * np.sin(phi), v)
    return float(np.hypot(*(ring - xy).T).min())


def fire_metrics(run_dir: Path, scn: Scenario, truth: FireSpread) -> dict[str, Any]:
    a = scn.aerial
    assert a is not None
    out: dict[str, Any] = {}
    events = read_events(run_dir)
    first = next((e for e in events if e["type"] == "fire_detected"), None)
    out["fire_detected_s"] = None if first is None else first["t"]
    out["fire_detected_by"] = None if first is None else first["uav"]
    for e in events:
        if e["type"] in ("uav_takeoff", "uav_landed"):
            out.setdefault(f"{e['type']}_s.{e['uav']}", e["t"])
    uav = table_columns(run_dir, "uav")
    if not len(uav.get("t", [])):
        return out
    errors_all = []
    for u in a.uavs:
        rows = (uav["uav"] == u.name) & (uav["phase"] == "perimeter")
        t = uav["t"][rows]
        keep = t >= (t.min() + PERIMETER_JOIN_S if len(t) else 0.0)
        xy = np.column_stack([uav["x"][rows], uav["y"][rows]])[keep]
        errors = [standoff_distance_m(truth, float(ti), a.perimeter_standoff_m, p) for ti, p in zip(t[keep], xy)]
        if errors:
            out[f"perimeter_rms_m.{u.name}"] = float(np.sqrt(np.mean(np.square(errors))))
            errors_all += errors
    if errors_all:
        out["perimeter_rms_m"] = float(np.sqrt(np.mean(np.square(errors_all))))
    out["uavs_landed"] = _landed_on_carriers(uav, table_columns(run_dir, "truth"), scn)
    estimates = [e for e in events if e["type"] == "fire_estimate"]
    if estimates:
        ratio = [e["burnt_area_m2"] / truth.burnt_area_m2(e["t"]) - 1.0 for e in estimates]
        out["burnt_area_error"] = ratio[-1]
        out["burnt_area_error_max"] = float(np.max(np.abs(ratio[1:]))) if len(ratio) > 1 else abs(ratio[0])
        last = estimates[-1]
        out["fire_wind_m_s_est"] = last["wind_m_s"]
        out["fire_wind_dir_deg_est"] = last["wind_dir_deg"]
        out["fire_head_rate_m_s_est"] = last["head_rate_m_s"]
        out["fire_t_ignition_s_est"] = last["t_ignition_s"]
    return out


def _landed_on_carriers(uav: dict[str, np.ndarray], truth: dict[str, np.ndarray], scn: Scenario) -> int:
    """UAVs whose last logged pose (``uav`` table) rests on their own carrier's pad (``truth`` table)."""
    a = scn.aerial
    assert a is not None
    landed = 0
    for u in a.uavs:
        rows = np.flatnonzero(uav["uav"] == u.name)
        if not len(rows) or uav["phase"][rows[-1]] != "landed":
            continue
        k = rows[-1]
        carrier = np.flatnonzero(truth["robot"] == u.carrier)
        c = carrier[np.searchsorted(truth["t"][carrier], uav["t"][k]).clip(max=len(carrier) - 1)]
        yaw = float(truth["yaw"][c])
        rot = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        base = np.array([truth["x"][c], truth["y"][c], truth["z"][c]])
        rel = rot.T @ (np.array([uav["x"][k], uav["y"][k], uav["z"][k]]) - base) - pad_top_offset_m()
        on = abs(rel[0]) <= PAD_HALF_SIZE_M[0] and abs(rel[1]) <= PAD_HALF_SIZE_M[1]
        landed += int(on and abs(rel[2] - FOOT_DROP_M) < 0.01)
    return landed
