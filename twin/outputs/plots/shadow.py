"""The plot of a shadow run (``twin shadow``, ``docs/shadow.md``): ``shadow.png``.

Per robot: the position error at the prediction horizon [mm] against its bound (log scale), the stretches
with the ``gap_alarm`` raised shaded, and the drive residual per wheel (measured − predicted encoder wheel
speed [rad/s]), from ``shadow.parquet`` and ``events.jsonl``.
"""

from __future__ import annotations

from pathlib import Path

from twin.outputs.plots.style import finish_stack, legend, plt
from twin.outputs.runlog import read_events, table_columns


def make_shadow_plots(run_dir: Path, robots: list[str]) -> list[Path]:
    """``plots/shadow.png`` if the run has predictions (else nothing)."""
    shadow = {r: table_columns(run_dir, "shadow", r) for r in robots}
    shadow = {r: c for r, c in shadow.items() if c}
    if not shadow:
        return []
    events = read_events(run_dir)
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for robot, c in shadow.items():
        (line,) = axes[0].plot(c["t"], 1000 * c["error_m"], lw=1.0, label=f"{robot} error at {c['horizon_s'][0]:g} s")
        axes[0].plot(c["t"], 1000 * c["bound_m"], ls="--", lw=0.8, color=line.get_color(), label=f"{robot} bound")
        for wheel, ls in (("left", "-"), ("right", "--")):
            axes[1].plot(c["t"], c[f"residual_{wheel}"], ls, lw=1.0, label=f"{robot} {wheel}")
        raised = None
        for e in (e for e in events if e.get("robot") == robot and e["type"] in ("gap_alarm", "gap_cleared")):
            if e["type"] == "gap_alarm":
                raised = float(e["t"])
            elif raised is not None:
                axes[0].axvspan(raised, float(e["t"]), color="tab:red", alpha=0.15)
                raised = None
        if raised is not None:
            axes[0].axvspan(raised, float(c["t"][-1]), color="tab:red", alpha=0.15, label=f"{robot} gap alarm")
    axes[0].set_yscale("log")
    legend(axes[1], fontsize=8, ncol=2)
    path = Path(run_dir) / "plots" / "shadow.png"
    return [finish_stack(fig, axes, ("horizon error [mm]", "drive residual [rad/s]"), path)]
