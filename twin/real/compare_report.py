"""What ``twin compare`` writes into ``--out``: ``compare.json`` (one entry per candidate, the figures of
``twin.real.compare``), ``paths.png`` (the reference and each aligned candidate in the plane),
``error.png`` (position error over time, the reference's phase boundaries marked) and ``report.html``
(the tables and both figures in one self-contained page)."""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import numpy as np

from twin.outputs.plots.style import finish_map, finish_stack, plt
from twin.real.compare import Associated

_ROWS = (
    ("APE RMSE [m]", lambda r: r["ape"]["trans_rmse_m"]),
    ("APE max [m]", lambda r: r["ape"]["trans_max_m"]),
    ("heading RMSE [deg]", lambda r: r["ape"]["yaw_rmse_deg"]),
    ("RPE per m: translation [m]", lambda r: r["rpe_per_m"]["trans_rmse_m"]),
    ("RPE per m: rotation [deg]", lambda r: r["rpe_per_m"]["rot_rmse_deg"]),
    ("RPE per s: translation [m]", lambda r: r["rpe_per_s"]["trans_rmse_m"]),
    ("RPE per s: rotation [deg]", lambda r: r["rpe_per_s"]["rot_rmse_deg"]),
    ("Fréchet distance [m]", lambda r: r["frechet_m"]),
)


def write_outputs(out: Path, results: list[dict], assoc: list[dict[str, Associated]]) -> list[Path]:
    """Write the four outputs (the folder is created); returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "compare.json"]
    written[0].write_text(json.dumps({"candidates": results}, indent=2, default=_finite) + "\n")
    written.append(_paths(out / "paths.png", results, assoc))
    written.append(_errors(out / "error.png", results, assoc))
    written.append(_html(out / "report.html", results, written[1:]))
    return written


def _finite(v: object) -> object:
    return None if isinstance(v, float) and not math.isfinite(v) else str(v)


def _label(result: dict) -> str:
    return Path(result["candidate"]).name


def _paths(path: Path, results: list[dict], assoc: list[dict[str, Associated]]) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    for robot, x in assoc[0].items():
        ax.plot(x.ref[:, 0], x.ref[:, 1], "k-", lw=1.6, label=f"{robot}: reference")
    for k, (res, paths) in enumerate(zip(results, assoc)):
        for robot, x in paths.items():
            ax.plot(x.est[:, 0], x.est[:, 1], f"C{k}--", lw=1.0, label=f"{robot}: {_label(res)}")
    return finish_map(fig, ax, "paths (candidates aligned)", path)


def _errors(path: Path, results: list[dict], assoc: list[dict[str, Associated]]) -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.0), sharex=True, squeeze=False)
    ax_p, ax_y = axes[:, 0]
    for k, (res, paths) in enumerate(zip(results, assoc)):
        for j, (robot, x) in enumerate(paths.items()):
            style = ["-", "--", ":", "-."][j % 4]
            e = np.hypot(*(x.est[:, :2] - x.ref[:, :2]).T)
            dyaw = np.degrees((x.est[:, 2] - x.ref[:, 2] + math.pi) % (2 * math.pi) - math.pi)
            ax_p.plot(x.t, 1000 * e, f"C{k}{style}", lw=1.0, label=f"{robot}: {_label(res)}")
            ax_y.plot(x.t, dyaw, f"C{k}{style}", lw=1.0)
    for phase in next(iter(results[0]["robots"].values()))["phases"][1:]:
        for ax in (ax_p, ax_y):
            ax.axvline(phase["t_start_s"], color="0.5", lw=0.8, ls=":")
        ax_p.annotate(phase["phase"], (phase["t_start_s"], 0), fontsize=7, rotation=90, va="bottom")
    return finish_stack(fig, np.array([ax_p, ax_y]), ("position error [mm]", "heading error [deg]"), path)


def _img(path: Path) -> str:
    return f'<img src="data:image/png;base64,{base64.b64encode(path.read_bytes()).decode()}">'


def _html(path: Path, results: list[dict], figures: list[Path]) -> Path:
    parts = [
        "<!doctype html><meta charset='utf-8'><title>twin compare</title>",
        "<style>body{font-family:sans-serif;max-width:70em}td,th{padding:2px 8px;text-align:right}</style>",
        f"<h1>Compared with {html.escape(results[0]['reference'])}</h1>",
    ]
    for res in results:
        off, al = res["time_offset"], res["alignment"]
        parts.append(f"<h2>{html.escape(res['candidate'])}</h2>")
        parts.append(
            f"<p>time offset {off['offset_s']:+.3f} s ({html.escape(off['method'])}); alignment "
            f"{html.escape(al['method'])}: {al['theta_deg']:+.3f}°, shift ({al['shift_m'][0]:+.4f}, "
            f"{al['shift_m'][1]:+.4f}) m; APE RMSE over all robots {res['ape_rmse_m']:.4f} m</p>"
        )
        robots = list(res["robots"])
        parts.append("<table><tr><th></th>" + "".join(f"<th>{html.escape(r)}</th>" for r in robots) + "</tr>")
        for label, get in _ROWS:
            cells = "".join(f"<td>{get(res['robots'][r]):.4g}</td>" for r in robots)
            parts.append(f"<tr><td style='text-align:left'>{label}</td>{cells}</tr>")
        parts.append("</table>")
        for r in robots:
            rows = res["robots"][r]
            if rows["residuals"]:
                parts.append(f"<p>{html.escape(r)}, drive residuals (candidate − reference): ")
                parts.append(
                    "; ".join(f"{k} RMSE {v['rmse']:.4g}, mean {v['mean']:+.4g}" for k, v in rows["residuals"].items())
                )
            phase_cells = ", ".join(f"{p['phase']} {p['trans_rmse_m']:.4f} m" for p in rows["phases"])
            parts.append(f"<p>{html.escape(r)}, APE RMSE per phase: {html.escape(phase_cells)}</p>")
    parts += [_img(f) for f in figures]
    path.write_text("\n".join(parts) + "\n")
    return path
