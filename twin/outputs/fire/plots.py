"""Figures of the fire mission (``ch3_sim5_fire``): the team's paths with the fire (thesis Fig. 3.19), and
the leader WMR's estimate against the true fire over time. The QGVs' formation distances and angles
(Figs. 3.20–3.21) are ``formation.png`` of ``twin.outputs.plots.figures``.

- ``fire_mission.png``: each QGV's path (solid) and each UAV's ground track (thin), the drop point (◇, where
  the UAVs take off), where the UAV team starts on its perimeter path (◀), the true perimeter at the first
  detection, at the first plan and at the end (red), and the last estimate at the end (dashed);
- ``fire_estimate.png``: burnt area, estimated at each plan (``fire_estimate`` events) and true, and each
  UAV's horizontal distance to the true perimeter grown by the path's standoff while on the path.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from controllers.aerial.fire_spread import FireSpread
from twin.outputs.fire.metrics import standoff_distance_m
from twin.outputs.plots.style import finish_map, finish_stack, plt
from twin.outputs.runlog import read_events, table_columns
from twin.scenario import Scenario

UAV_COLOURS = ("tab:cyan", "tab:pink", "tab:olive", "tab:gray", "tab:purple", "tab:brown") * 2


def make_fire_plots(run_dir: Path, scn: Scenario, truth: FireSpread) -> list[Path]:
    a = scn.aerial
    if a is None:
        return []
    out_dir = Path(run_dir) / "plots"
    events = read_events(run_dir)
    uav = table_columns(run_dir, "uav")
    if not len(uav.get("t", [])):
        return []
    return [_map(out_dir, run_dir, scn, truth, events, uav), _estimate(out_dir, scn, truth, events, uav)]


def _event_time(events: list[dict], kind: str) -> float | None:
    return next((e["t"] for e in events if e["type"] == kind), None)


def _map(out_dir: Path, run_dir: Path, scn: Scenario, truth: FireSpread, events: list[dict], uav: dict) -> Path:
    fig, ax = plt.subplots(figsize=(7.0, 7.0))
    for r in scn.robot_names:
        c = table_columns(run_dir, "truth", r)
        (line,) = ax.plot(c["x"], c["y"], lw=1.8, label=f"{r} (WMR)")
        ax.plot(c["x"][0], c["y"][0], "o", color=line.get_color())
        at = np.searchsorted(c["t"], scn.aerial.takeoff_s if scn.aerial else 0.0).clip(max=len(c["t"]) - 1)
        ax.plot(c["x"][at], c["y"][at], "D", color=line.get_color(), mfc="none", ms=8)
    for name, colour in zip(dict.fromkeys(uav["uav"]), UAV_COLOURS):
        rows = uav["uav"] == name
        ax.plot(uav["x"][rows], uav["y"][rows], lw=0.8, color=colour, label=f"{name} (UAV)")
    t_perimeter = next((t for t, p in zip(uav["t"], uav["phase"]) if p == "perimeter"), None)
    if t_perimeter is not None:
        rows = (uav["t"] == t_perimeter) & (uav["phase"] == "perimeter")
        ax.plot(uav["x"][rows], uav["y"][rows], "<", color="k", ms=8, label="onto the perimeter path")
    t_end = float(uav["t"][-1])
    for t, style in (
        (_event_time(events, "fire_detected"), ":"),
        (_event_time(events, "fire_estimate"), "-."),
        (t_end, "-"),
    ):
        if t is not None:
            p = truth.perimeter(t, 180)
            ax.plot(*np.vstack([p, p[:1]]).T, style, color="tab:red", lw=1.4, label=f"fire at {t:.0f} s (true)")
    last = [e for e in events if e["type"] == "fire_estimate"]
    if last:
        e = last[-1]
        est = FireSpread(
            tuple(e["ignition_m"]),
            e["head_rate_m_s"],
            e["wind_m_s"],
            math.radians(e["wind_dir_deg"]),
            e["t_ignition_s"],
        )
        p = est.perimeter(t_end, 180)
        ax.plot(*np.vstack([p, p[:1]]).T, "--", color="k", lw=1.0, label=f"fire at {t_end:.0f} s (estimated)")
    return finish_map(fig, ax, f"{scn.id}: WMRs, UAVs and the fire", out_dir / "fire_mission.png")


def _estimate(out_dir: Path, scn: Scenario, truth: FireSpread, events: list[dict], uav: dict) -> Path:
    assert scn.aerial is not None
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    t = np.linspace(float(uav["t"][0]), float(uav["t"][-1]), 200)
    axes[0].plot(t, [truth.burnt_area_m2(x) for x in t], color="tab:red", label="true")
    est = [e for e in events if e["type"] == "fire_estimate"]
    axes[0].plot([e["t"] for e in est], [e["burnt_area_m2"] for e in est], "ko", ms=4, label="leader WMR's estimate")
    for name, colour in zip(dict.fromkeys(uav["uav"]), UAV_COLOURS):
        rows = (uav["uav"] == name) & (uav["phase"] == "perimeter")
        d = [
            standoff_distance_m(truth, float(ti), scn.aerial.perimeter_standoff_m, np.array([x, y]))
            for ti, x, y in zip(uav["t"][rows], uav["x"][rows], uav["y"][rows])
        ]
        axes[1].plot(uav["t"][rows], d, lw=0.9, color=colour, label=name)
    axes[1].legend(fontsize=8)
    return finish_stack(
        fig, axes, ("burnt area [m²]", "distance to the true\nperimeter path [m]"), out_dir / "fire_estimate.png"
    )
