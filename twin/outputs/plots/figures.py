"""Plots of a run, drawn from its logs into ``plots/`` (thesis Figs. 3.7–3.9 and the motor chain).

- ``trajectory.png``: each robot's true path and its reference, obstacles as boxes (Fig. 3.7);
- ``states.png``: x, y and heading against their references over time (Fig. 3.8);
- ``mpc_cost.png``: the LMPC objective J(k) over time (Fig. 3.9);
- ``tracking_error.png``: distance to the reference over time;
- ``motors.png``: PWM duty, terminal volts, armature current and wheel speed per wheel;
- ``formation.png``: each follower's achieved distance l and angle φ to its leader against the slot
  (l_d, φ_d) over time (Figs. 3.11–3.12, 3.27–3.28);
- ``avoidance.png``: v and ω commanded, with the avoidance corrections v_c and ω_c (Figs. 3.14, 3.17, 3.30);
- ``obstacle_distance.png``: each robot's distance to its nearest obstacle, with d_min and d_max (Fig. 3.18);
- with faults or an FTCC supervisor, the chapter-4 plots of ``twin.outputs.plots.faults``;
- of a shadow run, ``shadow.png`` (``twin.outputs.plots.shadow``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controllers.formation.avoidance import ImpedanceParams
from controllers.tracking.trajectory import Trajectory
from twin.outputs.metrics import formation_errors, obstacle_distance, reference_positions
from twin.outputs.plots.faults import make_fault_plots
from twin.outputs.plots.shadow import make_shadow_plots
from twin.outputs.plots.style import finish_map, finish_stack, legend, plt, save
from twin.outputs.runlog import table_columns
from twin.scenario import FormationCfg, Scenario


def _reference_heading(t: np.ndarray, traj: Trajectory) -> np.ndarray:
    vel = np.array([traj.eval(float(ti))[1] for ti in t]).reshape(-1, 2)
    return np.arctan2(vel[:, 1], vel[:, 0])


def make_plots(run_dir: Path, scn: Scenario, trajectories: dict[str, Trajectory]) -> list[Path]:
    """Draw every plot that the run's logs support; returns the files written."""
    out_dir = Path(run_dir) / "plots"
    out_dir.mkdir(exist_ok=True)
    truth = {r: table_columns(run_dir, "truth", r) for r in scn.robot_names}
    if not any(truth.values()):
        return []
    refs = {
        r: reference_positions(truth[r]["t"], trajectories[r])
        for r in scn.robot_names
        if r in trajectories and truth[r]
    }
    written = [_trajectory(out_dir, scn, truth, refs)]
    if refs:
        written.append(_states(out_dir, truth, refs, trajectories))
        errors = {
            r: (truth[r]["t"], 1000 * np.hypot(truth[r]["x"] - ref[:, 0], truth[r]["y"] - ref[:, 1]))
            for r, ref in refs.items()
        }
        written.append(
            _log_series(
                out_dir / "tracking_error.png",
                errors,
                "tracking error [mm]",
                vline=(scn.metrics.tracking_from_s, "RMSE window starts"),
            )
        )
        control = {r: table_columns(run_dir, "control", r) for r in refs}
        cost = {r: (c["t"], c["mpc_cost"]) for r, c in control.items() if c and np.isfinite(c["mpc_cost"]).any()}
        if cost:
            written.append(_log_series(out_dir / "mpc_cost.png", cost, "LMPC cost J(k)"))
    motors = {r: table_columns(run_dir, "motors", r) for r in scn.robot_names}
    if any(motors.values()):
        written.append(_motors(out_dir, motors))
    slots = {r.name: r.controller for r in scn.robots if isinstance(r.controller, FormationCfg)}
    if slots and scn.ftcc is None:  # with a supervisor the slots change: ftcc_formation.png instead
        written.append(_formation(out_dir, truth, slots))
    avoiding = [r.name for r in scn.robots if getattr(r.controller, "avoidance", False)]
    if avoiding:
        written.append(_avoidance(out_dir, {r: table_columns(run_dir, "control", r) for r in avoiding}))
    if scn.obstacles:
        written.append(_obstacle_distance(out_dir, scn, truth))
    if scn.aerial is not None:
        from twin.outputs.fire.plots import make_fire_plots
        from twin.physics.fire import fire_of

        written += make_fire_plots(run_dir, scn, fire_of(scn))
    return written + make_fault_plots(run_dir, scn, truth) + make_shadow_plots(run_dir, scn.robot_names)


def _trajectory(out_dir: Path, scn: Scenario, truth: dict, refs: dict) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    for o in scn.obstacles:
        cx, cy = o.center_m
        ax.add_patch(
            plt.Rectangle((cx - o.size_m[0] / 2, cy - o.size_m[1] / 2), *o.size_m, color="tab:brown", alpha=0.5)
        )
    for name, cols in truth.items():
        if not cols:
            continue
        (line,) = ax.plot(cols["x"], cols["y"], lw=1.6, label=f"{name} (actual)")
        ax.plot(cols["x"][0], cols["y"][0], "o", color=line.get_color())
        if name in refs:
            ax.plot(
                refs[name][:, 0], refs[name][:, 1], "--", color=line.get_color(), lw=1.0, label=f"{name} (reference)"
            )
    return finish_map(fig, ax, f"{scn.id}: trajectory vs reference", out_dir / "trajectory.png")


def _states(out_dir: Path, truth: dict, refs: dict, trajectories: dict) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7), sharex=True)
    for name, ref in refs.items():
        c = truth[name]
        for ax, actual, reference in (
            (axes[0], c["x"], ref[:, 0]),
            (axes[1], c["y"], ref[:, 1]),
            (axes[2], np.unwrap(c["yaw"]), np.unwrap(_reference_heading(c["t"], trajectories[name]))),
        ):
            (line,) = ax.plot(c["t"], actual, lw=1.4, label=f"{name}")
            ax.plot(c["t"], reference, "--", color=line.get_color(), lw=1.0, label=f"{name} reference")
    return finish_stack(fig, axes, ("x [m]", "y [m]", "heading [rad]"), out_dir / "states.png", ncol=1)


def _log_series(
    path: Path, series: dict[str, tuple[np.ndarray, np.ndarray]], ylabel: str, vline: tuple[float, str] | None = None
) -> Path:
    """One log-scale time series per robot (tracking error, MPC cost)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    for name, (t, y) in series.items():
        ax.plot(t, y, label=name)
    if vline is not None:
        ax.axvline(vline[0], color="k", lw=0.8, ls=":", label=vline[1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    legend(ax, fontsize=8)
    return save(fig, path)


def _motors(out_dir: Path, motors: dict) -> Path:
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 8.5), sharex=True)
    for name, c in motors.items():
        if not c:
            continue
        for wheel, ls in (("left", "-"), ("right", "--")):
            for ax, key in zip(axes, ("duty", "volts", "current", "wheel_speed")):
                ax.plot(c["t"], c[f"{key}_{wheel}"], ls, lw=1.0, label=f"{name} {wheel}")
    return finish_stack(
        fig,
        axes,
        ("PWM duty [-]", "terminal voltage [V]", "armature current [A]", "wheel speed [rad/s]"),
        out_dir / "motors.png",
    )


def _formation(out_dir: Path, truth: dict, slots: dict[str, FormationCfg]) -> Path:
    """Achieved (l, φ) of each follower in its leader's frame (eqs. 3.32–3.33) against (l_d, φ_d)."""
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for name, cfg in slots.items():
        lead, fol = truth[cfg.leader], truth[name]
        if not lead or not fol:
            continue
        n = min(len(lead["t"]), len(fol["t"]))
        d_err, a_err = formation_errors(
            {k: v[:n] for k, v in lead.items()},
            {k: v[:n] for k, v in fol.items()},
            cfg.distance_m,
            np.radians(cfg.angle_deg),
        )
        for ax, actual, desired in (
            (axes[0], cfg.distance_m + d_err, cfg.distance_m),
            (axes[1], cfg.angle_deg + np.degrees(a_err), cfg.angle_deg),
        ):
            (line,) = ax.plot(fol["t"][:n], actual, lw=1.4, label=name)
            ax.axhline(desired, color=line.get_color(), ls="--", lw=1.0, label=f"{name} desired")
    return finish_stack(fig, axes, ("distance to leader l [m]", "angle to leader φ [deg]"), out_dir / "formation.png")


def _avoidance(out_dir: Path, control: dict) -> Path:
    """Commanded v, ω (after correction and saturation) and the corrections v_c, ω_c (eq. 3.43)."""
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for name, c in control.items():
        if not c:
            continue
        for ax, command, correction in ((axes[0], "v_cmd", "v_c"), (axes[1], "w_cmd", "w_c")):
            (line,) = ax.plot(c["t"], c[command], lw=1.2, label=f"{name} command")
            ax.plot(c["t"], c[correction], ":", color=line.get_color(), lw=1.2, label=f"{name} correction")
    return finish_stack(fig, axes, ("v, v_c [m/s]", "ω, ω_c [rad/s]"), out_dir / "avoidance.png")


def _obstacle_distance(out_dir: Path, scn: Scenario, truth: dict) -> Path:
    """Distance from each robot's q to the nearest obstacle footprint, with d_min and d_max (Table 3.1)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    for name, c in truth.items():
        if c:
            nearest = np.min([obstacle_distance(c["t"], c["x"], c["y"], o) for o in scn.obstacles], axis=0)
            ax.plot(c["t"], nearest, lw=1.2, label=name)
    p = ImpedanceParams()
    ax.axhline(p.d_min_m, color="tab:red", ls="--", lw=1.0, label="d_min")
    ax.axhline(p.d_max_m, color="k", ls=":", lw=1.0, label="d_max")
    ax.set_ylim(0.0, 3.0 * p.d_max_m)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("nearest obstacle [m]")
    ax.grid(alpha=0.3)
    legend(ax, fontsize=8, ncol=2)
    return save(fig, out_dir / "obstacle_distance.png")
