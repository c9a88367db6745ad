"""Fault-tolerant control whichever robot fails (issue 18), on the physics plant with each team's sensors.

- The case that started it: F1's left motor losing 75 % at 20 s in the lab triangle. Before, F2 drove from
  the leader's left to its right straight through it (47 contact episodes) and the contact loads cascaded
  into three robots diagnosed faulty. Now: no contact, no false alarm, F2 abreast right of the leader (the
  scenario's line shape) within the lab bounds (8 cm, 10°) once the transition is over.
- A healthy robot rammed from the side and pushed by another raises no alarm (the contact gate), while
  the same push without the gate does (what the gate is for).
- A sample of the fault-space matrix (``twin.bench.fault_space``): every team, every robot of it at least once
  (ch4_sim3_recoordination's cases are ch4_sim2_hungarian's team, shared between them), both γ classes.
  Each must be safe (no robot–robot contact, no false alarm), decide as γ̄ = 0.65 says, and end in
  formation within the team's bounds, or stop safely with the reason in a ``reconfiguration_failed``
  event. The whole matrix: ``python -m twin.bench.fault_space`` (docs/fault_space.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from twin.bench.fault_space import Case, run_case, scenario_for
from twin.outputs.runlog import read_events
from twin.run.runner import run_scenario
from twin.scenario import Scenario, scenario_path


def test_f1_failing_in_the_lab_triangle_is_contact_free(tmp_path: Path) -> None:
    case = Case("ch4_exp1_severe", "f1", "left", 0.75, 20.0)
    result = run_case(case, tmp_path, keep=True)
    events = read_events(tmp_path / case.id)
    assert result.ok and not result.stopped, result
    assert result.contacts == 0 and result.other_contacts == 0 and result.false_alarms == 0
    (assignment,) = [e for e in events if e["type"] == "assignment"]
    assert assignment["labels"] == {"f2": "S1"} and assignment["slots"]["f2"]["angle_deg"] == pytest.approx(270)
    assert result.transition_min_clearance_m is not None and result.transition_min_clearance_m > 0.0
    assert any(e["type"] == "reconfiguration_done" for e in events)
    assert result.formation_ok  # F2 within 8 cm and 10° of its slot abreast right, after the transition


def _line(a: tuple[float, float], b: tuple[float, float]) -> dict:
    return {"type": "polyline", "corners_m": [list(a), list(b)], "speed_m_s": 0.2, "closed": False}


PUSH = {
    "id": "push_contact",
    "description": "A healthy robot driving east is rammed from the side and pushed by another",
    "duration_s": 20.0,
    "sensors": "lab",
    "arena": "lab",
    "robots": [
        {
            "name": "victim",
            "start": {"x_m": -2.0, "y_m": 0.0, "heading_deg": 0},
            "controller": {
                "type": "trajectory_tracking",
                "fdd": True,
                "trajectory": {
                    "type": "polyline",
                    "corners_m": [[-2.0, 0.0], [2.0, 0.0]],
                    "speed_m_s": 0.2,
                    "closed": False,
                },
            },
        },
        {
            "name": "pusher",
            "start": {"x_m": -0.4, "y_m": -1.6, "heading_deg": 90},
            "controller": {
                "type": "trajectory_tracking",
                "fdd": True,
                "trajectory": {
                    "type": "polyline",
                    "corners_m": [[-0.4, -1.6], [0.6, 1.5]],
                    "speed_m_s": 0.2,
                    "closed": False,
                },
            },
        },
    ],
}


@pytest.mark.parametrize("gate_m", [0.05, 0.0])
def test_a_pushed_healthy_robot_raises_no_alarm(tmp_path: Path, gate_m: float) -> None:
    """Both robots healthy; the pusher's path crosses the victim's 8 s in and shoves it along for
    seconds (contact forces up to ≈ 200 N). With the gate: contact periods gated, no detection at all;
    without (``fdd_contact_gate_m: 0``): detections on both."""
    scn = Scenario.model_validate(PUSH | {"fdd_contact_gate_m": gate_m})
    outcome = run_scenario(scn, scenario_path("ch4_exp1_severe"), tmp_path, plots=False)
    m, events = outcome.metrics, read_events(outcome.run_dir)
    assert m["status"] == "ok" and m["collisions"] > 10  # the push happened
    detections = [e for e in events if e["type"] == "fault_detected"]
    if gate_m:
        assert detections == [] and m["false_alarms"] == 0 and m["contact_gated_periods"] > 100
    else:
        assert m["false_alarms"] >= 2 and {e["robot"] for e in detections} == {"victim", "pusher"}


SAMPLE = [
    Case("ch4_sim1_graph", "leader", "left", 0.85, 80.0),
    Case("ch4_sim1_graph", "f1", "right", 0.4, 60.0),
    Case("ch4_sim1_graph", "f2", "left", 0.85, 60.0),
    Case("ch4_sim1_graph", "f3", "right", 0.85, 80.0),
    Case("ch4_sim2_hungarian", "f1", "left", 0.85, 35.0),
    Case("ch4_sim2_hungarian", "f4", "right", 0.4, 45.0),
    Case("ch4_sim2_hungarian", "leader", "right", 0.85, 35.0),  # ch4_sim3_recoordination's team
    Case("ch4_sim2_hungarian", "f3", "left", 0.4, 35.0),  # ch4_sim3_recoordination's team
    Case("ch4_exp1_severe", "leader", "left", 0.85, 18.0),
    Case("ch4_exp1_severe", "leader", "right", 0.85, 12.0),  # stops safely (docs/fault_space.md)
    Case("ch4_exp2_degraded", "f2", "right", 0.4, 22.0),
    Case("ch4_exp2_degraded", "f1", "right", 0.85, 13.0),
    Case("ch5_sim_pso", "f4", "left", 0.85, 35.0),
    Case("ch5_sim_pso", "leader", "left", 0.4, 45.0),
    Case("ch5_sim_pso", "f1", "right", 0.85, 45.0),
    Case("ch5_sim_pso", "f3", "right", 0.4, 35.0),
]
"""Every team and robot, both γ classes, one case that stops safely; ch5_sim_pso's F2 is
``tests/twin/run/test_ch4_scenarios.py``'s."""


@pytest.mark.parametrize("case", SAMPLE, ids=lambda c: c.id)
def test_a_fault_anywhere_is_safe_and_decided_right(tmp_path: Path, case: Case) -> None:
    scn = scenario_for(case)
    assert math.isclose(scn.faults[0].gamma, case.gamma)
    result = run_case(case, tmp_path)
    assert result.status == "ok" and result.contacts == 0 and result.false_alarms == 0, result
    assert result.decision_ok, result
    if result.stopped:  # safe, at rest, and says which pair (or plan) could not be kept apart
        assert result.final_speed_m_s is not None and result.final_speed_m_s < 0.02, result
        assert result.reason.startswith(("no transition keeps", "no plan keeps")), result
    else:
        assert result.formation_ok, result
