"""Metrics of a run, computed from its logs (so they can be recomputed for any run directory).

Keys are flat, with SI units in the name where ambiguous; every key is listed in ``docs/metrics.md``.
Per-robot keys are ``<key>.<robot>``; the leader's (row 0) tracking metrics also appear unsuffixed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from controllers.trajectory import Trajectory
from twin.runlog import read_events, table_columns


def reference_positions(t: np.ndarray, traj: Trajectory) -> np.ndarray:
    """(K, 2) reference positions (m) at the times t (s)."""
    return np.array([traj.eval(float(ti))[0] for ti in t]).reshape(-1, 2)


def tracking_errors(t: np.ndarray, x: np.ndarray, y: np.ndarray, traj: Trajectory) -> np.ndarray:
    """Euclidean distance (m) between the true reference point and the reference at each time."""
    ref = reference_positions(t, traj)
    return np.hypot(x - ref[:, 0], y - ref[:, 1])


def compute_metrics(
    run_dir: Path,
    robot_names: list[str],
    trajectories: dict[str, Trajectory],
    tracking_from_s: float,
) -> dict[str, Any]:
    """Tracking, safety, sensing and solver metrics from the tables and events of ``run_dir``."""
    out: dict[str, Any] = {}
    for i, name in enumerate(robot_names):
        traj = trajectories.get(name)
        truth = table_columns(run_dir, "truth", name)
        if traj is None or not truth:
            continue
        keep = truth["t"] >= tracking_from_s - 1e-9
        if not keep.any():
            continue
        err = tracking_errors(truth["t"][keep], truth["x"][keep], truth["y"][keep], traj)
        rmse, emax = float(np.sqrt(np.mean(err**2))), float(err.max())
        out[f"tracking_rmse_m.{name}"] = rmse
        out[f"max_tracking_error_m.{name}"] = emax
        if i == 0:
            out["tracking_rmse_m"], out["max_tracking_error_m"] = rmse, emax
    counts: dict[str, int] = {}
    for e in read_events(run_dir):
        counts[e["type"]] = counts.get(e["type"], 0) + 1
    out["collisions"] = counts.get("collision", 0)
    out["mocap_dropouts"] = counts.get("mocap_dropout", 0)
    out["solver_fallbacks"] = counts.get("solver_fallback", 0)
    mocap = table_columns(run_dir, "mocap")
    if mocap:
        out["mocap_invalid_fraction"] = float(1.0 - mocap["valid"].mean())
    control = table_columns(run_dir, "control")
    if control:
        out["radio_lost_packets"] = int(control["radio_lost"].sum())
    return out
