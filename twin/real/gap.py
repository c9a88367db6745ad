"""``twin gap REAL_RUN --scenario ID --out DIR``: the whole sim-to-real chain in one report.

1. identify the robots of the real run (``twin.real.identify``, its default parameters) →
   ``DIR/calibration.yaml``;
2. run the twin four ways into ``DIR/runs/``: the real run's PWM replayed open-loop from its first measured
   pose (the imported ``scenario.yaml``) on the nominal and on the calibrated robot, and the scenario re-run
   closed-loop on both;
3. compare each with the real run (``twin.real.compare``) → ``DIR/compare/``;
4. ``DIR/gap.json`` and ``DIR/report.html``: every fitted value against its nominal (change and interval),
   the segment replay error before and after, and each run's gap to the real one.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import yaml

from twin.real.compare import compare_runs
from twin.real.compare_report import write_outputs
from twin.real.identify import DEFAULT_PARAMS, IdentifyError, identify, write_calibration
from twin.run.runner import run_scenario
from twin.scenario import load_scenario, scenario_dict


def _run(raw: dict, name: str, out: Path) -> Path:
    path = out / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw | {"id": name}, sort_keys=False))
    scn, p = load_scenario(str(path))
    result = run_scenario(scn, p, out / "runs", plots=False)
    return result.run_dir


def gap_report(real_run: Path, scenario: str, out: Path) -> dict:
    """Run the chain (module docstring); returns what ``gap.json`` holds."""
    replay_file = real_run / "scenario.yaml"
    if not replay_file.exists():
        raise IdentifyError(f"{real_run}: no scenario.yaml (import the real logs with twin import first)")
    out.mkdir(parents=True, exist_ok=True)
    robots = (
        list(yaml.safe_load((real_run / "source.json").read_text()).get("drives", {}))
        if (real_run / "source.json").exists()
        else []
    )
    if not robots:
        raise IdentifyError(f"{real_run}: no robot has a drive log to identify")
    results = {r: identify([real_run], r, list(DEFAULT_PARAMS)) for r in robots}
    calibration = out / "calibration.yaml"
    write_calibration(calibration, results)
    replay = yaml.safe_load(replay_file.read_text())
    for r in replay["robots"]:  # the replayed PWM stays where the real run is
        if r["controller"]["type"] == "replay":
            r["controller"]["source"] = str(real_run.resolve())
    rerun = scenario_dict(scenario)
    runs = {
        "replay_nominal": _run(replay, "replay_nominal", out),
        "replay_calibrated": _run(replay | {"calibration": str(calibration.resolve())}, "replay_calibrated", out),
        "rerun_nominal": _run(rerun, "rerun_nominal", out),
        "rerun_calibrated": _run(rerun | {"calibration": str(calibration.resolve())}, "rerun_calibrated", out),
    }
    compared = [compare_runs(real_run, run, "none") for run in runs.values()]
    write_outputs(out / "compare", [c[0] for c in compared], [c[1] for c in compared])
    gap = {
        "real_run": str(real_run),
        "scenario": scenario,
        "identification": {
            r: {"fitted": res["fitted"], "segment_rmse_m": res["segment_rmse_m"]} for r, res in results.items()
        },
        "ape_rmse_m": {name: c[0]["ape_rmse_m"] for name, c in zip(runs, compared)},
        "frechet_m": {name: {r: v["frechet_m"] for r, v in c[0]["robots"].items()} for name, c in zip(runs, compared)},
    }
    (out / "gap.json").write_text(json.dumps(gap, indent=2) + "\n")
    _html(out / "report.html", gap)
    return gap


def _cell(v: object) -> str:
    return ", ".join(f"{x:.5g}" for x in v) if isinstance(v, list) else f"{v:.5g}"


def _html(path: Path, gap: dict) -> None:
    parts = [
        "<!doctype html><meta charset='utf-8'><title>twin gap</title>",
        "<style>body{font-family:sans-serif;max-width:70em}td,th{padding:2px 8px;text-align:right}</style>",
        f"<h1>Sim-to-real gap: {html.escape(gap['real_run'])} against {html.escape(gap['scenario'])}</h1>",
        "<h2>What the identification changed</h2>",
    ]
    for robot, ident in gap["identification"].items():
        parts.append(f"<h3>{html.escape(robot)}</h3><table><tr><th>value</th><th>fitted</th><th>± 95 %</th>")
        parts.append("<th>method</th></tr>")
        for key, f in ident["fitted"].items():
            ci = f["ci95_total"]
            parts.append(
                f"<tr><td style='text-align:left'>{html.escape(key)}</td><td>{_cell(f['value'])}</td>"
                f"<td>{_cell(ci)}</td><td>{html.escape(f['method'])}</td></tr>"
            )
        rmse = ident["segment_rmse_m"]
        parts.append(
            f"</table><p>segments replayed from measured states: position RMSE {1000 * rmse['nominal']:.2f} mm "
            f"nominal → {1000 * rmse['calibrated']:.2f} mm calibrated</p>"
        )
    parts.append(
        "<h2>Each run against the real one (no alignment)</h2><table><tr><th>run</th><th>APE RMSE [m]</th></tr>"
    )
    for name, v in gap["ape_rmse_m"].items():
        parts.append(f"<tr><td style='text-align:left'>{name}</td><td>{v:.4f}</td></tr>")
    parts.append("</table><p>Details: <a href='compare/report.html'>compare/report.html</a></p>")
    path.write_text("\n".join(parts) + "\n")
