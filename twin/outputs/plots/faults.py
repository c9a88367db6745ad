"""Chapter-4 plots of a run with faults or an FTCC supervisor, drawn from its logs into ``plots/``.

- ``fdd.png``: γ̂ against the true γ per motor of every robot with an injected fault, with the detection
  and decision times (Figs. 4.12, 4.17, 4.20, 4.25);
- ``fault_motor.png``: terminal volts and wheel speed of the faulty robot's motors (Figs. 4.13, 4.18, 4.21, 4.26);
- ``ftcc_snapshots.png``: the robots' paths with the formation drawn before the fault, at the decision
  and at the end, the leaving robot's parking spot marked (Figs. 4.9–4.10, 4.15–4.16, 4.19, 4.22, 4.24);
- ``ftcc_formation.png``: each follower's distance and angle to its leader (the leader in force) against
  the desired ones, which change at a re-assignment (Fig. 4.23);
- ``velocities.png``: every robot's linear speed, the decision marked (Fig. 4.28).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from controllers.qgv import WHEELS
from twin.outputs.metrics import formation_errors, position_at
from twin.outputs.plots.reconfiguration import make_reconfiguration_plots
from twin.outputs.plots.style import finish_map, finish_stack, plt, save
from twin.outputs.runlog import read_events, table_columns
from twin.scenario import FormationCfg, Scenario


def make_fault_plots(run_dir: Path, scn: Scenario, truth: dict[str, dict[str, np.ndarray]]) -> list[Path]:
    """Every chapter-4 plot the run's logs support (module docstring); returns the files written."""
    out_dir = Path(run_dir) / "plots"
    events = read_events(run_dir)
    injected = [e for e in events if e["type"] == "fault_injected" and not e.get("virtual")]  # with logs
    decisions = [e for e in events if e["type"] == "decision" and e["decision"] != "none"]
    written = []
    faulty = sorted({e["robot"] for e in injected})
    control = {r: table_columns(run_dir, "control", r) for r in faulty}
    with_fdd = [r for r in faulty if control[r] and np.isfinite(control[r]["gamma_hat_left"]).any()]
    marks = [
        (float(e["t"]), f"{e['type'].replace('_', ' ')} ({e['robot']})")
        for e in events
        if e["type"] in ("fault_injected", "fault_detected") or e in decisions
    ]
    if with_fdd:
        written.append(_fdd(out_dir, {r: (control[r], table_columns(run_dir, "motors", r)) for r in with_fdd}, marks))
    if faulty:
        written.append(_fault_motor(out_dir, {r: table_columns(run_dir, "motors", r) for r in faulty}, marks))
    if scn.ftcc is not None and decisions:
        written.append(_snapshots(out_dir, scn, truth, events, decisions))
        written.append(_formation_through(out_dir, scn, truth, events))
        written.append(_velocities(out_dir, truth, decisions))
        written += make_reconfiguration_plots(run_dir, truth, events, scn.ftcc.pso_safety_distance_m)
    return written


def _mark(axes: np.ndarray, marks: list[tuple[float, str]]) -> None:
    """Vertical lines at the fault, detection and decision times, labelled (in the legend) on the top axes."""
    for k, (t, label) in enumerate(marks):
        for j, ax in enumerate(axes):
            ax.axvline(t, color=f"C{(k + 3) % 10}", lw=0.8, ls=":", label=f"{label} {t:.2f} s" if j == 0 else None)


def _fdd(out_dir: Path, rows: dict[str, tuple[dict, dict]], marks: list[tuple[float, str]]) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for name, (control, motors) in rows.items():
        for ax, side in zip(axes, WHEELS):
            (line,) = ax.plot(control["t"], control[f"gamma_hat_{side}"], lw=1.3, label=f"{name} γ̂ (diagnosis)")
            if f"gamma_tskf_{side}" in control:
                ax.plot(
                    control["t"],
                    control[f"gamma_tskf_{side}"],
                    color=line.get_color(),
                    lw=0.5,
                    alpha=0.4,
                    label=f"{name} γ̂ filter (eq. 4.18)",
                )
            ax.plot(
                motors["t"], motors[f"gamma_true_{side}"], "--", color=line.get_color(), lw=1.0, label=f"{name} γ true"
            )
    from controllers.fault.fdd.monitor import MonitorParams  # here: it imports scipy.linalg (the FDD's filters)

    margin = MonitorParams().gamma_margin
    for ax in axes:  # γ ∈ [0, 1] (eq. 4.9); the filter's start-up excursions would squash the plot
        ax.set_ylim(-margin, 1.0 + margin)
    _mark(axes, marks)
    return finish_stack(fig, axes, ("γ left motor", "γ right motor"), out_dir / "fdd.png")


def _fault_motor(out_dir: Path, motors: dict[str, dict], marks: list[tuple[float, str]]) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for name, c in motors.items():
        for side, ls in (("left", "-"), ("right", "--")):
            axes[0].plot(c["t"], c[f"volts_{side}"], ls, lw=1.0, label=f"{name} {side}")
            axes[1].plot(c["t"], c[f"wheel_speed_{side}"], ls, lw=1.0, label=f"{name} {side}")
    _mark(axes, marks)
    return finish_stack(fig, axes, ("terminal voltage [V]", "wheel speed [rad/s]"), out_dir / "fault_motor.png")


def _snapshots(
    out_dir: Path, scn: Scenario, truth: dict, events: list[dict[str, Any]], decisions: list[dict[str, Any]]
) -> Path:
    fig, ax = plt.subplots(figsize=(7.0, 5.6))
    names = [n for n in scn.robot_names if truth[n]]
    for name in names:
        ax.plot(truth[name]["x"], truth[name]["y"], lw=1.2, label=name)
    t_fault = min(float(e["t"]) for e in events if e["type"] == "fault_injected")
    t_decision, t_end = float(decisions[0]["t"]), float(truth[names[0]]["t"][-1])
    out = {e["robot"] for e in events if e["type"] == "assignment"}
    for t, style, label in (
        (0.5 * t_fault, "k-", "before the fault"),
        (t_decision, "k--", "decision"),
        (t_end, "k:", "end"),
    ):
        team = [n for n in names if t <= t_decision or n not in out]
        pts = np.array([position_at(truth[n], t) for n in team])
        ax.plot(*np.vstack([pts, pts[:1]]).T, style, lw=0.9, label=f"formation at {t:.1f} s ({label})")
        ax.plot(*pts.T, "ko", ms=3)
    for e in events:
        if e["type"] == "assignment":
            ax.plot(*e["park_goal_m"], "rx", ms=9, label=f"{e['robot']} parking goal")
    return finish_map(fig, ax, f"{scn.id}: paths and formation snapshots", out_dir / "ftcc_snapshots.png")


def _formation_through(out_dir: Path, scn: Scenario, truth: dict, events: list[dict[str, Any]]) -> Path:
    """(l, φ) of each follower to the leader in force, against (l_d, φ_d) in force, over the whole run."""
    slots = {
        r.name: [(0.0, r.controller.leader, r.controller.distance_m, r.controller.angle_deg)]
        for r in scn.robots
        if isinstance(r.controller, FormationCfg)
    }
    for e in events:
        if e["type"] == "assignment":
            slots.pop(e["robot"], None)
            for f, s in e["slots"].items():
                slots[f].append((float(e["t"]), e["leader"], s["distance_m"], s["angle_deg"]))
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for name, phases in slots.items():
        fol, color = truth[name], None
        for k, (t0, leader, distance, angle_deg) in enumerate(phases):
            t1 = phases[k + 1][0] if k + 1 < len(phases) else math.inf
            lead = truth[leader]
            n = min(len(lead["t"]), len(fol["t"]))
            keep = (fol["t"][:n] >= t0) & (fol["t"][:n] < t1)
            d_err, a_err = formation_errors(
                {c: v[:n][keep] for c, v in lead.items()},
                {c: v[:n][keep] for c, v in fol.items()},
                distance,
                math.radians(angle_deg),
            )
            t = fol["t"][:n][keep]
            (line,) = axes[0].plot(t, distance + d_err, lw=1.3, color=color, label=name if k == 0 else None)
            color = line.get_color()
            axes[0].plot(t, np.full_like(t, distance), "--", color=color, lw=0.9)
            axes[1].plot(t, np.degrees(np.unwrap(math.radians(angle_deg) + a_err)), lw=1.3, color=color)
            axes[1].plot(t, np.full_like(t, angle_deg), "--", color=color, lw=0.9)
    return finish_stack(
        fig, axes, ("distance to leader l [m]", "angle to leader φ [deg]"), out_dir / "ftcc_formation.png"
    )


def _velocities(out_dir: Path, truth: dict, decisions: list[dict[str, Any]]) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    for name, c in truth.items():
        if c:
            ax.plot(c["t"], c["v"], lw=1.0, label=name)
    for e in decisions:
        ax.axvline(float(e["t"]), color="k", ls=":", lw=0.9, label=f"{e['decision']} ({e['robot']})")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("linear speed v [m/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    return save(fig, out_dir / "velocities.png")
