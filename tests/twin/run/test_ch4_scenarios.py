"""The chapter-4 scenarios (thesis §4.3–4.4) on the physics plant: FDD → decision → re-assignment or
re-coordination, executed through the drive chain (issue 5's in-loop tests).

Bounds: the fault is detected on the faulty motor within 2 s and γ̂ at the decision lies within 0.05 of
the truth (lab sensors: 0.12, the encoder quantisation and radio loss are in the loop); the decision and
assignment are the thesis's; no contact; after the reconfiguration the followers hold their new slots
within 5 cm (field, ideal sensors: the controllers are exact on a straight line) or 8 cm / 10° (lab).
The lab experiments' diagnosis (issue 5): γ̂ within 0.02 of the truth from 2 s after the fault on
(§4.4: "within 2 sec"), steady error ≤ 0.005 (§4.3.2: 0.0065).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from twin.outputs.runlog import read_events
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def _run(tmp_path: Path, scenario: str, **overrides):
    scn, path = load_scenario(scenario, overrides)
    outcome = run_scenario(scn, path, tmp_path)
    assert outcome.metrics["status"] == "ok", outcome.metrics  # no validator event: a physically valid run
    return outcome.metrics, read_events(outcome.run_dir)


def _decisions(events: list[dict]) -> list[dict]:
    return [e for e in events if e["type"] == "decision" and e["decision"] != "none"]


def _assert_diagnosed(events: list[dict], robot: str, wheel: str, gamma: float, t_fault: float, tol: float) -> dict:
    detected = [e for e in events if e["type"] == "fault_detected" and e["robot"] == robot and e["t"] >= t_fault]
    assert detected and detected[0]["wheel"] == wheel and detected[0]["t"] <= t_fault + 2.0
    decision = _decisions(events)[0]
    assert decision["robot"] == robot and decision["wheel"] == wheel
    assert abs(decision["gamma_hat"] - gamma) <= tol
    return decision


def test_sim2_severe_fault_reassigns_by_the_hungarian_algorithm(tmp_path: Path) -> None:
    """§4.3.2: γ = 0.85 on F2's right motor → reassign, the thesis's cost matrix and F1→S1, F3→S3, F4→S2."""
    m, events = _run(tmp_path, "ch4_sim2_hungarian")
    decision = _assert_diagnosed(events, "f2", "right", 0.85, 45.0, 0.05)
    assert decision["decision"] == "reassign"
    np.testing.assert_array_equal(np.array(decision["T"])[0], [0, 0, -1, 0, 0])
    (assignment,) = [e for e in events if e["type"] == "assignment"]
    s2, s10 = 2 * math.sqrt(2), 2 * math.sqrt(10)
    np.testing.assert_allclose(assignment["cost_m"], [[0, 4, s2], [s2, s10, 4], [s10, s2, 4]], atol=0.05)
    assert m["assignment"] == {"f1": "S1", "f3": "S3", "f4": "S2"}
    assert m["decision.f2"] == "reassign" and m["leader_after"] == "leader"
    assert m["collisions"] == 0 and m["min_robot_distance_m"] > 0.5
    for f in ("f1", "f3", "f4"):
        assert m[f"formation_distance_error_after_m.{f}"] <= 0.05
    assert any(e["type"] == "reconfiguration_done" for e in events)


def test_sim2_faulty_leader_hands_over_and_the_rest_are_reassigned_by_the_hungarian_algorithm(tmp_path: Path) -> None:
    """§6.2's open case: the leader fails under the optimal assignment. F1 takes the lead (label order), the
    other three solve the assignment to the diamond in F1's frame (the cheapest: F3 → S1, F2 → S2, F4 → S3
    from where they stand), hold it within 5 cm, and nobody touches."""
    m, events = _run(tmp_path, "ch4_sim2_hungarian_leader")
    decision = _assert_diagnosed(events, "leader", "left", 0.85, 45.0, 0.05)
    assert decision["decision"] == "reassign" and decision["leader_after"] == "f1" and m["leader_after"] == "f1"
    (assignment,) = [e for e in events if e["type"] == "assignment"]
    cost = np.array(assignment["cost_m"])
    brute = min(sum(cost[i, p[i]] for i in range(3)) for p in itertools.permutations(range(3)))
    chosen = [assignment["cost_rows"].index(f) for f in ("f2", "f3", "f4")]
    labels = [int(assignment["labels"][f][1:]) - 1 for f in ("f2", "f3", "f4")]
    assert sum(cost[r, c] for r, c in zip(chosen, labels)) == pytest.approx(brute)  # optimal, as brute force
    assert m["assignment"] == {"f2": "S2", "f3": "S1", "f4": "S3"} and m["false_alarms"] == 0
    assert m["collisions"] == 0 and m["min_robot_distance_m"] > 0.5
    for f in ("f2", "f3", "f4"):
        assert m[f"formation_distance_error_after_m.{f}"] <= 0.05
    assert any(e["type"] == "reconfiguration_done" and e["robot"] == "f1" for e in events)


def test_sim3_non_severe_fault_slows_the_whole_team(tmp_path: Path) -> None:
    """§4.3.3: γ = 0.35 → recoordinate; every robot then drives at 1 − γ̂ ≈ 65 % of its speed, in formation."""
    m, events = _run(tmp_path, "ch4_sim3_recoordination")
    decision = _assert_diagnosed(events, "f2", "right", 0.35, 45.0, 0.05)
    assert decision["decision"] == "recoordinate" and m["decision.f2"] == "recoordinate"
    for robot in ("leader", "f1", "f2", "f3", "f4"):
        assert m[f"speed_ratio_after.{robot}"] == pytest.approx(decision["speed_factor"], abs=0.02)
    assert m["collisions"] == 0
    assert max(m[f"formation_distance_error_after_m.{f}"] for f in ("f1", "f2", "f3", "f4")) <= 0.05


def test_sim1_faulty_leader_is_replaced_by_the_embedded_graph_reconfiguration(tmp_path: Path) -> None:
    """§4.3.1: the leader's left motor at 90 % → F1 leads, F3 takes F1's slot; G, H, T as printed. The
    promoted F1 reverses its spin right after the promotion (its caster swings round): no false alarm,
    hence no second decision (the caster gate of ``controllers.fault.fdd``)."""
    m, events = _run(tmp_path, "ch4_sim1_graph")
    assert m["false_alarms"] == 0 and len(_decisions(events)) == 1
    decision = _assert_diagnosed(events, "leader", "left", 0.9, 80.0, 0.05)
    np.testing.assert_array_equal(decision["G"], [[0, 1, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(decision["H"], [[0, 0, 0, 0], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(decision["T"], [[0, -1, -1, -1], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0]])
    assert m["leader_after"] == "f1" and m["assignment"] == {"f2": "f2", "f3": "f1"}
    assert m["collisions"] == 0
    for f in ("f2", "f3"):
        assert m[f"formation_distance_error_after_m.{f}"] <= 0.05


@pytest.mark.parametrize(
    ("scenario", "gamma", "decision"),
    [("ch4_exp1_severe", 0.92, "reassign"), ("ch4_exp2_degraded", 0.38, "recoordinate")],
)
def test_lab_experiments(tmp_path: Path, scenario: str, gamma: float, decision: str) -> None:
    """§4.4 with lab sensors and radio: F2's left motor; exp1 re-assigns F1 abreast (270°), exp2 slows down.

    Diagnosis (``controllers.fault.fdd.DriveFaultMonitor``'s output), measured in the loop: exp2 (γ = 0.38, the
    slow inner follower) seeds 0–7 within 0.02 from 0.50 / 1.05 / 0.25 / 0.50 / 0.35 / 0.50 / 0.75 /
    0.60 s after the fault, steady error ≤ 0.0032 (seed 0: 0.0004); exp1 (γ = 0.92) seeds 0–2 from
    0.40 / 0.60 / 0.75 s, error ≤ 0.0023."""
    m, events = _run(tmp_path, scenario)
    t_fault = 12.0 if decision == "reassign" else 13.0
    d = _assert_diagnosed(events, "f2", "left", gamma, t_fault, 0.12)
    assert d["decision"] == decision
    assert m["collisions"] == 0 and m["false_alarms"] == 0
    assert m["gamma_settle_s.f2_left"] is not None and m["gamma_settle_s.f2_left"] <= 2.0
    assert m["gamma_ss_error.f2_left"] <= 0.005
    if decision == "reassign":
        (assignment,) = [e for e in events if e["type"] == "assignment"]
        assert assignment["slots"]["f1"]["angle_deg"] == pytest.approx(270.0)
        assert m["formation_distance_error_after_m.f1"] <= 0.08 and m["formation_angle_error_after_deg.f1"] <= 10
    else:
        assert m["speed_ratio_after.leader"] == pytest.approx(d["speed_factor"], abs=0.05)


def test_a_reassignment_that_never_reaches_its_tolerance_fails_with_the_residuals(tmp_path: Path) -> None:
    """ch4_exp1_severe's re-assignment with a 1 mm tolerance the lab's sensors cannot hold: after the slot
    ramps and 3 s more, ``reconfiguration_failed`` names each follower's residual, and no
    ``reconfiguration_done`` is claimed."""
    import yaml

    from twin.scenario import scenario_dict

    raw = scenario_dict("ch4_exp1_severe")
    raw["ftcc"] |= {"done_tolerance_m": 0.001, "done_timeout_s": 3.0}
    path = tmp_path / "tight.yaml"
    path.write_text(yaml.safe_dump(raw))
    _, events = _run(tmp_path, str(path))
    assert not [e for e in events if e["type"] == "reconfiguration_done"]
    (failed,) = [e for e in events if e["type"] == "reconfiguration_failed"]
    assert failed["team"] == "in formation" and set(failed["residual_m"]) == {"f1"}
    assert failed["max_error_m"] == failed["residual_m"]["f1"] > 0.001
    decision = _decisions(events)[0]
    assert failed["t"] - decision["t"] >= 3.0


def test_ch5_sim_reconfigures_along_minimum_time_paths(tmp_path: Path) -> None:
    """§5.3 (issue 6): after the Hungarian assignment the followers track CPTD + PSO paths planned with
    D = 0.5 m; executed through the drive chain they keep D (tolerance 5 cm: tracking lag of the planned
    speed steps), touch nothing, and end within 0.15 m of their slots."""
    m, events = _run(tmp_path, "ch5_sim_pso")
    (plan,) = [e for e in events if e["type"] == "reconfiguration"]
    assert plan["pso_feasible"] and plan["pso_min_distance_m"] >= 0.5
    assert m["assignment"] == {"f1": "S1", "f3": "S3", "f4": "S2"}
    assert m["collisions"] == 0 and m["min_robot_distance_m"] >= 0.5 - 0.05
    assert m["reconfig_formation_error_m"] <= 0.15
    for f in ("f1", "f3", "f4"):
        assert m[f"formation_distance_error_after_m.{f}"] <= 0.05


def test_ch5_sim_cut_short_while_its_faulty_robot_parks(tmp_path: Path) -> None:
    """``--duration 60``: the run ends while F2 is still driving out on its weak motor. Its parking place is
    checked at the place itself (body centre ≥ the keep-off from every new slot), not where the shortened
    forecast leaves it: the team pauses, F2 leaves, nothing collides and no plan is made yet."""
    scn, path = load_scenario("ch5_sim_pso", {"duration_s": 60.0})
    outcome = run_scenario(scn, path, tmp_path, plots=False)
    events = read_events(outcome.run_dir)
    (assignment,) = [e for e in events if e["type"] == "assignment"]
    assert outcome.metrics["status"] == "ok" and outcome.metrics["collisions"] == 0
    assert assignment["transition"]["check"]["margin_m"] >= 0 and assignment["park_goal_m"] is not None
    assert not [e for e in events if e["type"] in ("reconfiguration", "reconfiguration_failed")]


def test_ch5_lab_reconfigures_around_a_virtual_faulty_robot(tmp_path: Path) -> None:
    """§5.4 (issue 6), lab sensors: the virtual F1's severe fault leads to the Hungarian assignment of
    the thesis (F2 keeps S2, F3 moves to S1); F3's straight route passes through the stopped leader, so
    the planned path keeps D around it, and so does the executed one (tolerance 5 cm, as ch5_sim); every
    follower ends within 0.15 m of its slot and the new formation holds."""
    m, events = _run(tmp_path, "ch5_exp_pso")
    assert m["decision.f1"] == "reassign" and m["assignment"] == {"f2": "S2", "f3": "S1"}
    (plan,) = [e for e in events if e["type"] == "reconfiguration"]
    assert plan["pso_feasible"] and plan["pso_min_distance_m"] >= 0.5
    assert plan["obstacle_robots"] == ["leader", "f1"]
    assert m["collisions"] == 0 and m["min_robot_distance_m"] >= 0.5 - 0.05
    assert m["reconfig_formation_error_m"] <= 0.15
    for f in ("f2", "f3"):
        assert m[f"formation_distance_error_after_m.{f}"] <= 0.05
    assert sorted(p.name for p in (tmp_path / "ch5_exp_pso" / "plots").glob("pso_*.png")) == [
        "pso_cost.png",
        "pso_distances.png",
        "pso_inputs.png",
        "pso_paths.png",
    ]
