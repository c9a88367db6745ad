"""Chapter-4 FDD in the loop: the ground station's two-stage filter on the physics twin (``fdd: true``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from twin.outputs.runlog import read_events, table_columns
from twin.run.runner import run_scenario
from twin.scenario import Scenario, load_scenario, scenario_dict, scenario_path


def _run(
    write_scenario, tmp_path: Path, name: str, faults: list[dict], scenario: str = "ch3_sim1_infinity", **fields
) -> tuple[dict, list[dict], Path]:
    """Run ``scenario`` with ``fdd: true`` on every tracker, the given faults and top-level ``fields``."""
    raw = scenario_dict(scenario)
    for robot in raw["robots"]:
        if robot["controller"]["type"] in ("trajectory_tracking", "formation"):
            robot["controller"]["fdd"] = True
    path = write_scenario(None, name=f"{name}.yaml", **{**raw, "id": name, "faults": faults, **fields})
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

    Measured: detected after 0.25 s, the diagnosis γ̂ within 0.02 from then on, 0.8500 over the last
    2 s (error 0.0000; the filter's own γ̂ before issue 5: 0.8507). The healthy left wheel is never
    flagged: the scrub of the pivot is in the load model and its low-volt stretches are gated (before
    the load model it was flagged 4.65 s later).
    """
    m, events, _ = _run(write_scenario, tmp_path, "fdd_loe85", _loe(0.85))
    assert 0.0 < m["fault_detect_delay_s.leader"] <= 0.5
    assert m["gamma_ss_error.leader_right"] <= 0.005
    assert m["gamma_settle_s.leader_right"] is not None and m["gamma_settle_s.leader_right"] <= 0.5
    assert m["false_alarms"] == 0
    detections = [e for e in events if e["type"] == "fault_detected"]
    assert [(e["robot"], e["wheel"]) for e in detections] == [("leader", "right")]
    assert 15.0 < detections[0]["t"] <= 15.5


def test_small_loss_of_effectiveness_isolated(write_scenario, tmp_path):
    """γ = 0.15: the tracker compensates, the robot stays on its path and only the faulty wheel is flagged.

    Measured: detected after 0.25 s, γ̂ 0.1482 over the last 2 s (error 0.0018; before issue 5's
    load model and diagnosis output: 0.1461, error 0.0039), no false alarm."""
    m, events, _ = _run(write_scenario, tmp_path, "fdd_loe15", _loe(0.15))
    assert 0.0 < m["fault_detect_delay_s.leader"] <= 0.5
    assert m["gamma_ss_error.leader_right"] <= 0.005
    assert m["gamma_settle_s.leader_right"] is not None and m["gamma_settle_s.leader_right"] <= 0.5
    assert m["false_alarms"] == 0
    assert [e["wheel"] for e in events if e["type"] == "fault_detected"] == ["right"]


FAULT_FREE = [
    *(
        f"ch3_{s}"
        for s in (
            "sim1_infinity",
            "exp1_infinity",
            "sim3_static_obstacles",
            "sim4_moving_obstacles",
            "exp1_square",
            "exp2_triangle",
            "exp3_cluttered",
        )
    ),
    "ch4_exp1_severe",  # = ch4_exp2_degraded without its fault
    "ch5_exp_pso",  # its fault is virtual: the three real robots are healthy through a PSO reconfiguration
    "ch4_sim1_graph",
    "ch4_sim2_hungarian",  # = ch4_sim3 and ch5_sim_pso's team without the fault
]
"""Every scenario with a closed-loop team, without its motor faults (issue 5). Left out:
``ch3_sim2_triangle``, whose thesis spacing puts the robots in contact on the physics plant (29–397
contacts per run with lab sensors; a contact is a real load, and its γ̂ excursions are not false alarms
of the filter)."""
FIVE_ROBOT_DURATION_S = 40.0
"""The ch4 five-robot runs (120 s / 100 s straight east) are cut here: start-up and the settled
formation are covered, the rest repeats (measured over the whole runs, seeds 0–2: no detection)."""


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("scenario", FAULT_FREE)
def test_fault_free_teams_have_no_false_alarm_with_lab_sensors(write_scenario, tmp_path, scenario, seed):
    """FDD on every tracker, lab sensors (mocap noise and dropouts, 20 ms radio latency, 1 % loss):
    no detection on any motor of any robot. (γ̂ itself may wander where a robot stands still at the
    end, e.g. ch5_exp_pso's leader: at zero volts γ is unobservable, eq. 4.11, and the gate holds.)"""
    fields = {"sensors": "lab", "seed": seed}
    if scenario.startswith("ch4_sim"):
        fields["duration_s"] = FIVE_ROBOT_DURATION_S
    m, events, _ = _run(write_scenario, tmp_path, f"{scenario}_healthy", [], scenario=scenario, **fields)
    assert m["false_alarms"] == 0 and m["collisions"] == 0
    assert not [e for e in events if e["type"] == "fault_detected"]
    assert any(k.startswith("gamma_hat_final.") for k in m)  # the filters ran


def test_the_augmented_state_filter_diagnoses_the_same_run_as_the_two_stage_one(write_scenario, tmp_path):
    """``fdd_filter: askf`` (§4.1.2's augmented-state filter, filterpy) on the same lab run as the thesis's
    two-stage filter: the diagnosis leaves the control untouched here (no FTCC), so both filters see the
    same inputs, and they detect at the same instant with the same γ̂ to round-off (eqs. 4.16–4.33 are
    the ASKF rewritten)."""
    runs = {}
    for name in ("tskf", "askf"):
        raw = scenario_dict("ch3_exp1_infinity")
        raw["robots"][0]["controller"] |= {"fdd": True, "fdd_filter": name}
        path = write_scenario(
            None,
            name=f"{name}.yaml",
            **{
                **raw,
                "id": name,
                "duration_s": 22.0,
                "faults": [
                    {"robot": "leader", "wheel": "right", "t_s": 15.0, "kind": "loss_of_effectiveness", "gamma": 0.38}
                ],
            },
        )
        scn, file = load_scenario(str(path))
        run_dir = run_scenario(scn, file, tmp_path / "runs").run_dir
        runs[name] = (table_columns(run_dir, "control", "leader"), read_events(run_dir))
    (c_t, e_t), (c_a, e_a) = runs["tskf"], runs["askf"]
    assert (c_t["duty_left"] == c_a["duty_left"]).all()  # the same run
    for column in ("gamma_tskf_left", "gamma_tskf_right", "gamma_hat_left", "gamma_hat_right"):
        assert abs(c_t[column] - c_a[column]).max() < 1e-8, column
    detections = [[(e["t"], e["wheel"]) for e in ev if e["type"] == "fault_detected"] for ev in (e_t, e_a)]
    assert detections[0] == detections[1] and [w for _, w in detections[0]] == ["right"]


def test_the_thesis_literal_diagnosis_mistakes_a_healthy_robots_start_for_faults(tmp_path):
    """``fdd_model: thesis`` (eq. 4.6's bare motor, no gates) on the lab team with no fault: the robot's
    mass, which the bare motor model leaves out, makes every start look like a loss of effectiveness,
    where the project's drive model raises nothing (the campaigns of docs/sweep.md measure both)."""
    alarms = {}
    for model in ("drive", "thesis"):
        raw = scenario_dict("ch4_exp1_severe")
        raw.update(id=f"fdd_{model}", duration_s=4.0, faults=[])
        for r in raw["robots"]:
            r["controller"]["fdd_model"] = model
        outcome = run_scenario(Scenario.model_validate(raw), scenario_path("ch4_exp1_severe"), tmp_path, plots=False)
        alarms[model] = outcome.metrics["false_alarms"]
    assert alarms["drive"] == 0 and alarms["thesis"] >= 3  # at least one motor of each robot
