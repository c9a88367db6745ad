"""Chapter-4 FDD in the loop: the ground station's two-stage filter on the physics twin (``fdd: true``)."""

from __future__ import annotations

from pathlib import Path

import yaml

from twin.runlog import read_events, table_columns
from twin.runner import run_scenario
from twin.scenario import load_scenario, scenario_path


def _run(write_scenario, tmp_path: Path, name: str, faults: list[dict],
         scenario: str = "ch3_sim1_infinity") -> tuple[dict, list[dict], Path]:
    """Run ``scenario`` with ``fdd: true`` on every tracker and the given faults."""
    raw = yaml.safe_load(scenario_path(scenario).read_text())
    for robot in raw["robots"]:
        if robot["controller"]["type"] in ("trajectory_tracking", "formation"):
            robot["controller"]["fdd"] = True
    path = write_scenario(None, name=f"{name}.yaml", **{**raw, "id": name, "faults": faults})
    scn, file = load_scenario(str(path))
    outcome = run_scenario(scn, file, tmp_path / "runs")
    return outcome.metrics, read_events(outcome.run_dir), outcome.run_dir


def _loe(gamma: float) -> list[dict]:
    return [{"robot": "leader", "wheel": "right", "t_s": 15.0, "kind": "loss_of_effectiveness", "gamma": gamma}]


def test_fault_free_run_has_no_false_alarm(write_scenario, tmp_path):
    m, events, run_dir = _run(write_scenario, tmp_path, "fdd_healthy", [])
    assert m["false_alarms"] == 0
    assert not [e for e in events if e["type"] == "fault_detected"]
    assert abs(m["gamma_hat_final.leader_left"]) < 0.01 and abs(m["gamma_hat_final.leader_right"]) < 0.01
    control = table_columns(run_dir, "control", "leader")
    assert "gamma_hat_left" in control and "gamma_hat_right" in control


def test_large_loss_of_effectiveness_detected_and_estimated(write_scenario, tmp_path):
    """γ = 0.85 on the right wheel at 15 s (the robot then loses its path: it pivots about that wheel).

    Measured: detected after 0.25 s, γ̂ within 0.02 from 0.1 s after the fault, 0.8507 over the last
    2 s (error 0.0007). The healthy left wheel is never flagged: the scrub of the pivot is in the load
    model and its low-volt stretches are gated (before the load model it was flagged 4.65 s later).
    """
    m, events, _ = _run(write_scenario, tmp_path, "fdd_loe85", _loe(0.85))
    assert 0.0 < m["fault_detect_delay_s.leader"] <= 0.5
    assert m["gamma_ss_error.leader_right"] <= 0.005
    assert m["false_alarms"] == 0
    detections = [e for e in events if e["type"] == "fault_detected"]
    assert [(e["robot"], e["wheel"]) for e in detections] == [("leader", "right")]
    assert 15.0 < detections[0]["t"] <= 15.5


def test_small_loss_of_effectiveness_isolated(write_scenario, tmp_path):
    """γ = 0.15: the tracker compensates, the robot stays on its path and only the faulty wheel is flagged.

    Measured: detected after 0.25 s, γ̂ 0.1461 over the last 2 s (error 0.0039), no false alarm."""
    m, events, _ = _run(write_scenario, tmp_path, "fdd_loe15", _loe(0.15))
    assert 0.0 < m["fault_detect_delay_s.leader"] <= 0.5
    assert m["gamma_ss_error.leader_right"] <= 0.007
    assert m["false_alarms"] == 0
    assert [e["wheel"] for e in events if e["type"] == "fault_detected"] == ["right"]


def test_lab_formation_without_fault_has_no_false_alarm(write_scenario, tmp_path):
    """``ch3_exp2_triangle`` (lab sensors: 20 ms radio latency, 1 % loss, mocap noise; three robots,
    FDD on each): the followers' chattering commands, start-up turns and caster swing gave 4 false
    alarms before the radio latency, load model and gates; now none, and every γ̂ ends near 0."""
    m, events, _ = _run(write_scenario, tmp_path, "fdd_lab_triangle", [], scenario="ch3_exp2_triangle")
    assert m["false_alarms"] == 0
    assert not [e for e in events if e["type"] == "fault_detected"]
    finals = [v for k, v in m.items() if k.startswith("gamma_hat_final.")]
    assert len(finals) == 6 and max(abs(v) for v in finals) < 0.05
