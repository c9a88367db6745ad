"""The fault-detection campaign of ``docs/shadow.md``: ``twin shadow`` (calibrated) between the example ground
station and ``twin serve`` of the lab's ∞ on a worn robot, in real time, on 127.0.0.1.

- **tuning** set: seeds 100–109 fault-free and 110–119 with a 50 % loss of the right motor at 5–7 s, all on
  the worn robot of the tests (``tests/data/shadow/worn_lab.yaml``);
- **acceptance** set, used by no tuning: seeds 200–219 fault-free and 220–239 with a 50 % loss of the left
  or right motor at 4–8.5 s, each robot's hardware drawn around the worn one (mass 11.8–13.6 kg, battery
  11.2–11.8 V with 0.05–0.12 Ω, gear efficiency 0.82–0.90, wheel friction 0.02–0.04 N·m), its
  calibration the truth;
- **uncalibrated** set: seeds 300–309, fault-free, drawn the same way, shadowed without calibration.

Each run's ``shadow.parquet`` holds every prediction's error and σ, so the alarm (``twin.real.shadow.alarm``)
is replayed for any bound multiple k and window: the grid is searched on the tuning set (no false alarm,
every fault found within 2 s, then the shortest mean delay), the choice applied to the acceptance set;
``model_mismatch``'s threshold is 1.25 × the highest median e/σ of the tuning runs' first seconds (rounded
up to 0.5), then counted on the acceptance (false) and uncalibrated (found within 10 s) runs.
Reported: detection delay (mean and 95 % t-interval), detection within 2 s, the wheel named, and false
alarms (fault-free runs, and before the fault), each with its 95 % Wilson interval.

    .venv/bin/python tools/shadow_campaign.py run OUT      # the runs (~25 min on two cores)
    .venv/bin/python tools/shadow_campaign.py report OUT   # tune, accept, print JSON (seconds)
"""

from __future__ import annotations

import itertools
import json
import math
import shutil
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import stats
from serve_figures import example, serve

from twin.outputs.runlog import read_events, table_columns
from twin.real.shadow.alarm import AlarmParams, replay
from twin.sweep.report import wilson

PY = sys.executable
DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "shadow"
WORN = yaml.safe_load((DATA / "worn_lab.yaml").read_text())["hardware"]
"""The tuning set's robot: the tests' worn one."""
FITTED = yaml.safe_load((DATA / "calibration.yaml").read_text())["robots"]["leader"]["fitted"]
"""The calibration's intervals: twin identify's on such a robot (docs/sim_to_real.md)."""
FREE_S = 12.0
GRID_K = (3.0, 3.5, 4.0, 5.0, 6.0, 8.0)
GRID_WINDOW_S = (0.2, 0.4, 0.6, 0.8)


def plan() -> list[dict[str, Any]]:
    """Every run: set, seed, hardware, fault (wheel, t) or None."""
    rng = np.random.default_rng(30)
    runs = [{"set": "tuning", "seed": s, "hardware": WORN, "fault": None} for s in range(100, 110)]
    runs += [
        {"set": "tuning", "seed": s, "hardware": WORN, "fault": ("right", 5.0 + 0.2 * (s - 110))}
        for s in range(110, 120)
    ]
    for s in [*range(200, 240), *range(300, 310)]:
        hw = {
            "battery_v": round(float(rng.uniform(11.2, 11.8)), 3),
            "battery_internal_resistance_ohm": round(float(rng.uniform(0.05, 0.12)), 4),
            "mass_kg": round(float(rng.uniform(11.8, 13.6)), 2),
            "gear_efficiency": round(float(rng.uniform(0.82, 0.90)), 3),
            "wheel_coulomb_friction_nm": round(float(rng.uniform(0.02, 0.04)), 4),
        }
        if s >= 300:  # shadowed without a calibration
            runs.append({"set": "uncalibrated", "seed": s, "hardware": hw, "fault": None})
            continue
        fault = None if s < 220 else (("left", "right")[s % 2], round(float(rng.uniform(4.0, 8.5)), 2))
        runs.append({"set": "acceptance", "seed": s, "hardware": hw, "fault": fault})
    return runs


def one_run(out: Path, r: dict[str, Any]) -> None:
    """Serve the run's lab, shadow it with its true calibration, drive it with the example station."""
    shutil.rmtree(out, ignore_errors=True)  # a run cut short before is run again
    out.mkdir(parents=True)
    duration = (10.0 if r["set"] == "uncalibrated" else FREE_S) if r["fault"] is None else r["fault"][1] + 3.5
    scenario: dict[str, Any] = {
        "base": str(DATA / "worn_lab.yaml"),
        "id": "lab",
        "seed": r["seed"],
        "hardware": r["hardware"],
    }
    if r["fault"] is not None:
        wheel, t = r["fault"]
        scenario["faults"] = [
            {"robot": "leader", "wheel": wheel, "t_s": t, "kind": "loss_of_effectiveness", "gamma": 0.5}
        ]
    (out / "lab.yaml").write_text(yaml.safe_dump(scenario, sort_keys=False))
    fitted = {k: {**f, "value": r["hardware"][k]} for k, f in FITTED.items()}
    cal = {"robots": {"leader": {"hardware": r["hardware"], "fitted": fitted}}}
    (out / "calibration.yaml").write_text(yaml.safe_dump(cal, sort_keys=False))
    p, ready = serve(out / "served", str(out / "lab.yaml"), "--external", "leader", "--duration", str(duration))
    natnet = ready["natnet"]["command_port"]
    cmd = [PY, "-m", "twin.cli", "shadow", "ch3_exp1_infinity", "--natnet", f"127.0.0.1:{natnet}"]
    cmd += ["--proxy", f"leader=0:127.0.0.1:{ready['robots']['leader']['port']}", "--out", str(out / "shadow")]
    if r["set"] != "uncalibrated":
        cmd += ["--calibration", str(out / "calibration.yaml")]
    sh = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    assert sh.stdout is not None
    proxied = json.loads(sh.stdout.readline())["ready"]["proxies"]["leader"]["port"]
    example(
        {"natnet": ready["natnet"], "robots": {"leader": {"port": proxied}}},
        str(out / "lab.yaml"),
        "--robot",
        "leader",
        "--duration",
        str(duration),
    )
    served = p.wait(60)
    sh.send_signal(signal.SIGINT)
    sh.communicate(timeout=120)
    if served != 0 or sh.returncode != 0 or not _ran(out):  # a run that did not finish is no result
        shutil.rmtree(out / "shadow", ignore_errors=True)
        raise SystemExit(f"{out}: twin serve exited {served}, twin shadow {sh.returncode}: run it again")


def _ran(run: Path) -> bool:
    """Whether the served run and its shadow both finished (their metrics say ok, or the shadow's were written)."""
    served, shadow = run / "served" / "lab" / "metrics.json", run / "shadow" / "ch3_exp1_infinity" / "metrics.json"
    return served.is_file() and json.loads(served.read_text())["status"] == "ok" and shadow.is_file()


def _rows(run: Path) -> list[dict[str, Any]]:
    c = table_columns(run / "shadow" / "ch3_exp1_infinity", "shadow", "leader")
    return [dict(zip(c, values)) for values in zip(*c.values())] if c else []


def outcome(run: Path, r: dict[str, Any], params: AlarmParams) -> dict[str, Any]:
    """The first alarm under ``params``: false (before any fault), its delay and wheel."""
    alarms = [f for kind, f in replay(_rows(run), "leader", params) if kind == "gap_alarm"]
    first = alarms[0] if alarms else None
    if r["fault"] is None:
        return {"false_alarm": first is not None}
    wheel, t_fault = r["fault"]
    injected = [e["t"] for e in read_events(run / "served" / "lab") if e["type"] == "fault_injected"]
    assert injected == [t_fault], injected
    if first is None or first["t"] <= t_fault:
        return {"false_alarm": first is not None, "detected": False}
    delay = first["t"] - t_fault
    return {"false_alarm": False, "detected": delay <= 2.0, "delay_s": delay, "wheel_named": first["wheel"] == wheel}


def figures(results: list[dict[str, Any]]) -> dict[str, Any]:
    free = [x for x in results if "detected" not in x]
    faulty = [x for x in results if "detected" in x]
    delays = np.array([x["delay_s"] for x in faulty if x.get("detected")])
    out: dict[str, Any] = {"fault_free_runs": len(free), "faulty_runs": len(faulty)}
    k = sum(x["false_alarm"] for x in free)
    out["false_alarm_runs"] = k
    out["false_alarm_rate_ci95"] = wilson(k, len(free)) if free else None
    k = sum(x["false_alarm"] for x in faulty)
    out["alarm_before_fault_runs"], out["alarm_before_fault_ci95"] = k, wilson(k, len(faulty)) if faulty else None
    n = len(delays)
    out["detected_within_2_s"], out["detection_rate_ci95"] = n, wilson(n, len(faulty)) if faulty else None
    if n:
        half = float(stats.t.ppf(0.975, n - 1) * delays.std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan")
        out |= {
            "delay_s_mean": float(delays.mean()),
            "delay_s_mean_ci95": [float(delays.mean()) - half, float(delays.mean()) + half],
        }
        out |= {"delay_s_min": float(delays.min()), "delay_s_max": float(delays.max())}
        named = sum(bool(x.get("wheel_named")) for x in faulty if x.get("detected"))
        out["wheel_named"], out["wheel_named_ci95"] = named, wilson(named, n)
    return out


def report(root: Path) -> dict[str, Any]:
    runs = [(root / f"seed_{r['seed']}", r) for r in plan() if _ran(root / f"seed_{r['seed']}")]
    tuning = [(p, r) for p, r in runs if r["set"] == "tuning"]
    grid = []
    for k, window in itertools.product(GRID_K, GRID_WINDOW_S):
        params = AlarmParams(k=k, window_s=window)
        f = figures([outcome(p, r, params) for p, r in tuning])
        ok = (
            f["false_alarm_runs"] == 0
            and f["alarm_before_fault_runs"] == 0
            and f["detected_within_2_s"] == f["faulty_runs"]
        )
        grid.append({"k": k, "window_s": window, "ok": ok, **f})
    chosen = min((g for g in grid if g["ok"]), key=lambda g: (g.get("delay_s_mean", 9.0), -g["k"]), default=None)
    if chosen is None or not tuning:
        raise SystemExit(f"{root}: no (k, window) of the grid passes the {len(tuning)} tuning runs: nothing chosen")
    params = AlarmParams(k=chosen["k"], window_s=chosen["window_s"])
    accept = [(p, r) for p, r in runs if r["set"] == "acceptance"]
    errors = [m for p, _ in accept if (m := _median_error(p)) is not None]
    # model_mismatch: a threshold above every calibrated tuning run's first-seconds median e/σ, by 25 %
    n = params.mismatch_predictions
    tuning_medians = [float(np.median(_ratios(p)[:n])) for p, _ in tuning]
    params = replace(params, mismatch_ratio=math.ceil(1.25 * max(tuning_medians) * 2) / 2)
    uncalibrated = [(p, r) for p, r in runs if r["set"] == "uncalibrated"]
    return {
        "chosen": {"k": params.k, "window_s": params.window_s, "mismatch_ratio": params.mismatch_ratio},
        "mismatch_tuning_medians_max": max(tuning_medians),
        "false_mismatch_acceptance": _rate([_mismatched(p, params) is not None for p, _ in accept]),
        "uncalibrated": _uncalibrated(uncalibrated, params),
        "tuning": next((g for g in grid if g["k"] == params.k and g["window_s"] == params.window_s), None),
        "acceptance": figures([outcome(p, r, params) for p, r in accept]),
        "acceptance_horizon_error_m_median_of_runs": float(np.median(errors)) if errors else None,
        "grid": grid,
    }


def _ratios(run: Path) -> np.ndarray:
    c = table_columns(run / "shadow" / "ch3_exp1_infinity", "shadow", "leader")
    return c["error_m"] / c["sigma_m"]


def _mismatched(run: Path, params: AlarmParams, calibrated: bool = True) -> float | None:
    """When the run's model_mismatch comes under ``params``, after its first prediction [s]; None if never."""
    rows = _rows(run)
    events = [f["t"] for kind, f in replay(rows, "leader", params, calibrated) if kind == "model_mismatch"]
    return events[0] - rows[0]["t"] if events else None


def _rate(flags: list[bool]) -> dict[str, Any]:
    k = int(sum(flags))
    return {"runs": len(flags), "count": k, "rate_ci95": wilson(k, len(flags)) if flags else None}


def _uncalibrated(runs: list[tuple[Path, dict[str, Any]]], params: AlarmParams) -> dict[str, Any]:
    """Robots shadowed without their calibration: model_mismatch and a first gap_alarm within 10 s."""
    after = [_mismatched(p, params, calibrated=False) for p, _ in runs]
    alarms = []
    for p, _ in runs:
        rows = _rows(p)
        events = replay(rows, "leader", params, calibrated=False)
        first = [f["t"] - rows[0]["t"] for kind, f in events if kind == "gap_alarm"]
        alarms.append(bool(first) and first[0] <= 10.0)
    return {
        "mismatch_within_10_s": _rate([a is not None and a <= 10.0 for a in after]),
        "mismatch_after_first_prediction_s": [round(float(a), 3) for a in after if a is not None],
        "gap_alarm_within_10_s": _rate(alarms),
        "horizon_error_m_median_of_runs": float(np.median([_median_error(p) for p, _ in runs])) if runs else None,
    }


def _median_error(run: Path) -> float | None:
    m = json.loads((run / "shadow" / "ch3_exp1_infinity" / "metrics.json").read_text())
    return m.get("shadow_horizon_error_m_median.leader")


if __name__ == "__main__":
    what, root = sys.argv[1], Path(sys.argv[2])
    if what == "run":
        for r in plan():
            if not (root / f"seed_{r['seed']}" / "shadow" / "ch3_exp1_infinity" / "metrics.json").is_file():
                one_run(root / f"seed_{r['seed']}", r)
                print(f"seed {r['seed']} done", file=sys.stderr, flush=True)
    else:
        print(json.dumps(report(root), indent=1))
