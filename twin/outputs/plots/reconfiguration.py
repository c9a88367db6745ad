"""Chapter-5 plots of a run with a CPTD + PSO reconfiguration (a ``reconfiguration`` event), into ``plots/``.

- ``pso_paths.png``: the planned paths (``PiecewiseArcs`` rebuilt from the event's start poses and
  inputs) beside the executed ones (truth) over the plan's span, the targets, the fixed robots with
  the safety circle of radius D (Figs. 5.4, 5.6, 5.12);
- ``pso_inputs.png``: each follower's planned v and ω (piecewise constant) against what it did (truth),
  with the bounds of Table 5.1 (Figs. 5.7–5.8, 5.14–5.15);
- ``pso_distances.png``: every pairwise distance between the robots, and from each follower to a
  virtual robot's stopping place (§5.4), over the whole run, with D
  (Figs. 5.9, 5.16);
- ``pso_cost.png``: the swarm's best cost J (eq. 5.51) after each iteration, beside T = n·Δt
  (Fig. 5.10).
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from controllers.numerics import TIME_TOL_S
from controllers.reconfiguration.cptd import V_BOUNDS_M_S, W_BOUNDS_RAD_S, PiecewiseArcs
from twin.outputs.plots.style import finish_map, finish_stack, plt, save

PLOT_PERIOD_S = 0.05
"""Time step at which the planned paths are drawn [s]."""


def make_reconfiguration_plots(
    run_dir: Path, truth: dict[str, dict[str, np.ndarray]], events: list[dict[str, Any]], D: float
) -> list[Path]:
    """The four plots of the module docstring for the run's first ``reconfiguration`` event ([] if none)."""
    rec = next((e for e in events if e["type"] == "reconfiguration"), None)
    if rec is None:
        return []
    out_dir = Path(run_dir) / "plots"
    t0, T = float(rec["t"]), float(rec["pso_T_s"])
    paths = {
        f: PiecewiseArcs(tuple(p), tuple(v), tuple(w), float(rec["pso_dt_s"]), t0)
        for f, p, v, w in zip(rec["followers"], rec["start_poses"], rec["v_m_s"], rec["w_rad_s"])
    }
    t_plan = np.arange(t0, t0 + T + PLOT_PERIOD_S, PLOT_PERIOD_S)
    return [
        _paths(out_dir, truth, rec, paths, t_plan, D),
        _inputs(out_dir, truth, rec, t0, T),
        _distances(out_dir, truth, rec, D),
        _cost(out_dir, rec),
    ]


def _span(rows: dict[str, np.ndarray], t0: float, t1: float) -> np.ndarray:
    return (rows["t"] >= t0 - TIME_TOL_S) & (rows["t"] <= t1 + TIME_TOL_S)


def _paths(
    out_dir: Path, truth: dict, rec: dict[str, Any], paths: dict[str, PiecewiseArcs], t_plan: np.ndarray, D: float
) -> Path:
    fig, ax = plt.subplots(figsize=(7.0, 5.6))
    for f, path in paths.items():
        planned = np.array([path.eval(float(t))[0] for t in t_plan])
        (line,) = ax.plot(planned[:, 0], planned[:, 1], "--", lw=1.3, label=f"{f} planned")
        keep = _span(truth[f], t_plan[0], t_plan[-1])
        ax.plot(truth[f]["x"][keep], truth[f]["y"][keep], "-", color=line.get_color(), lw=1.0, label=f"{f} executed")
        ax.plot(*path.pose0[:2], "D", color=line.get_color(), ms=5)
    targets = np.array(rec["targets_m"])
    ax.plot(targets[:, 0], targets[:, 1], "k*", ms=9, label="targets (new slots)")
    for name, (x, y) in zip(rec["obstacle_robots"], rec["obstacles_m"]):
        ax.plot(x, y, "ks", ms=6)
        ax.annotate(f"{name} (fixed)", (x, y), xytext=(6, 6), textcoords="offset points", fontsize=8)
        ax.add_patch(plt.Circle((x, y), D, fill=False, ls=":", color="k", lw=0.8))
    return finish_map(
        fig,
        ax,
        f"CPTD + PSO reconfiguration: T = {float(rec['pso_T_s']):.2f} s, "
        f"Δt = {float(rec['pso_dt_s']):.2f} s, D = {D} m (dotted)",
        out_dir / "pso_paths.png",
    )


def _inputs(out_dir: Path, truth: dict, rec: dict[str, Any], t0: float, T: float) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    dt = float(rec["pso_dt_s"])
    for f, v, w in zip(rec["followers"], rec["v_m_s"], rec["w_rad_s"]):
        edges = t0 + dt * np.arange(len(v) + 1)
        color = axes[0].stairs(v, edges, ls="--", lw=1.3, label=f"{f} planned").get_edgecolor()
        axes[1].stairs(w, edges, ls="--", lw=1.3, color=color)
        keep = _span(truth[f], t0 - 1.0, t0 + T + 1.0)
        axes[0].plot(truth[f]["t"][keep], truth[f]["v"][keep], lw=1.0, color=color, label=f"{f} executed")
        axes[1].plot(truth[f]["t"][keep], truth[f]["wz"][keep], lw=1.0, color=color)
    for ax, bounds in ((axes[0], V_BOUNDS_M_S), (axes[1], W_BOUNDS_RAD_S)):
        for b in bounds:
            ax.axhline(b, color="k", lw=0.7, ls=":")
    return finish_stack(
        fig, axes, ("linear velocity v [m/s]", "angular velocity ω [rad/s]"), out_dir / "pso_inputs.png"
    )


def _distances(out_dir: Path, truth: dict, rec: dict[str, Any], D: float) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    names = [n for n, rows in truth.items() if rows]
    for a, b in itertools.combinations(names, 2):
        n = min(len(truth[a]["t"]), len(truth[b]["t"]))
        gap = np.hypot(truth[a]["x"][:n] - truth[b]["x"][:n], truth[a]["y"][:n] - truth[b]["y"][:n])
        ax.plot(truth[a]["t"][:n], gap, lw=1.0, label=f"{a}–{b}")
    for name, (x, y) in zip(rec["obstacle_robots"], rec["obstacles_m"]):
        if truth.get(name):
            continue  # a real robot (the stopped leader, a parked one): its distances are drawn above
        for f in rec["followers"]:
            ax.plot(
                truth[f]["t"],
                np.hypot(truth[f]["x"] - x, truth[f]["y"] - y),
                ":",
                lw=1.0,
                label=f"{f}–{name} (virtual, stopped)",
            )
    ax.axhline(D, color="r", lw=1.0, ls="--", label=f"D = {D} m")
    t0 = float(rec["t"])
    ax.axvspan(t0, t0 + float(rec["pso_T_s"]), color="0.9", label="planned reconfiguration")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    return save(fig, out_dir / "pso_distances.png")


def _cost(out_dir: Path, rec: dict[str, Any]) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    history = np.asarray(rec["pso_history_s"], dtype=float)
    ax.plot(np.arange(len(history)), history, lw=1.3, label="best cost J")
    ax.axhline(float(rec["pso_T_s"]), color="k", ls=":", lw=0.9, label=f"T = n·Δt = {float(rec['pso_T_s']):.2f} s")
    ax.set_yscale("log")
    ax.set_xlabel("iteration")
    ax.set_ylabel("J [s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save(fig, out_dir / "pso_cost.png")
