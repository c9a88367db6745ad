"""The FDD figures of a campaign's ``summary.parquet`` (``twin sweep`` on ``campaigns/fdd_lab_*.yaml``):

- a fault-free campaign: the runs with a false alarm, their rate with its 95 % Wilson interval;
- a fault campaign (``faults.0.robot``, ``.wheel``, ``.gamma``, ``.t_s`` varied): from each sample's events,
  the detection delay on the faulty motor (median, 90 %, worst; missed: no detection on it after the fault),
  the γ̂ of the first decision on the faulty robot against the truth, and how often that decision names the
  faulty wheel and is the right one for γ̄ = 0.65 (re-assign at or above, re-coordinate below), with its
  interval. Runs with a false alarm count detections on motors without a fault (``false_alarms``).

    .venv/bin/python tools/fdd_campaign_figures.py SWEEP_DIR [SWEEP_DIR ...]
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from twin.outputs.runlog import read_events
from twin.sweep.report import wilson

GAMMA_BAR = 0.65


def figures(folder: Path) -> dict[str, object]:
    rows = [r for r in pq.read_table(folder / "summary.parquet").to_pylist() if not r.get("error")]
    out: dict[str, object] = {
        "samples": len(rows),
        "wall_s_per_sample_median": float(np.median([r["wall_s"] for r in rows])),
    }
    alarmed = sum(1 for r in rows if (r.get("false_alarms") or 0) > 0)
    out |= {"runs_with_false_alarm": alarmed, "false_alarm_rate_ci95": wilson(alarmed, len(rows))}
    faulted = [r for r in rows if r.get("value.faults.0.gamma") is not None]
    if not faulted:
        return out
    delays, errors, right, wrong_wheel, false_alarm_runs = [], [], 0, 0, 0
    for r in faulted:
        robot, wheel, gamma = r["value.faults.0.robot"], r["value.faults.0.wheel"], r["value.faults.0.gamma"]
        t_fault = r["value.faults.0.t_s"]
        events = read_events(next((folder / "runs" / f"{r['sample']:05d}").glob("*/events.jsonl")).parent)
        hits = [e for e in events if e["type"] == "fault_detected" and e["robot"] == robot and e["t"] >= t_fault]
        on_wheel = [e for e in hits if e["wheel"] == wheel]
        detections = [e for e in events if e["type"] == "fault_detected"]
        false_alarm_runs += any((e["robot"], e["wheel"]) != (robot, wheel) or e["t"] < t_fault for e in detections)
        delays.append(on_wheel[0]["t"] - t_fault if on_wheel else math.inf)
        decisions = [e for e in events if e["type"] == "decision" and e["robot"] == robot and e["t"] >= t_fault]
        decided = decisions[0] if decisions else None
        expected = "reassign" if gamma >= GAMMA_BAR else "recoordinate"
        if decided is not None and decided["wheel"] == wheel:
            errors.append(decided["gamma_hat"] - gamma)
            right += decided["decision"] == expected
        elif decided is not None:
            wrong_wheel += 1
    finite = np.array([d for d in delays if math.isfinite(d)])
    out |= {
        "detected": len(finite),
        "missed": len(delays) - len(finite),
        "detect_delay_s": {q: float(np.quantile(finite, p)) for q, p in (("median", 0.5), ("p90", 0.9), ("max", 1.0))}
        if len(finite)
        else None,
        "gamma_hat_at_decision_error": {
            "median_abs": float(np.median(np.abs(errors))),
            "max_abs": float(np.max(np.abs(errors))),
        }
        if errors
        else None,
        "runs_with_false_alarm": false_alarm_runs,  # from the events: another motor, or before the fault
        "false_alarm_rate_ci95": wilson(false_alarm_runs, len(faulted)),
        "right_decisions": right,
        "decided_on_the_other_wheel": wrong_wheel,
        "right_decision_rate_ci95": wilson(right, len(faulted)),
    }
    return out


if __name__ == "__main__":
    print(json.dumps({p: figures(Path(p)) for p in sys.argv[1:]}, indent=1))
