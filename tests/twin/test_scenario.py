"""Scenario files: every shipped one validates; bad ones are refused naming the file, field and value."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from twin.cli import EXIT_INVALID, main
from twin.scenario import SCENARIO_DIR, ScenarioError, list_scenarios, load_scenario, scenario_path

REQUIRED_IDS = {"ch3_sim1_infinity", "ch3_exp1_infinity", "openloop_step", "openloop_replay", "spin_in_place"}


def test_every_shipped_scenario_validates_and_ids_match_file_names() -> None:
    ids = {sid for sid, _ in list_scenarios()}
    assert REQUIRED_IDS <= ids
    for path in SCENARIO_DIR.glob("*.yaml"):
        scn, _ = load_scenario(str(path))
        assert scn.id == path.stem
        assert scn.duration_s > 0


def test_profiles_follow_the_spec() -> None:
    assert load_scenario("ch3_sim1_infinity")[0].sensors == "ideal"  # simulation → ideal
    exp = load_scenario("ch3_exp1_infinity")[0]
    assert exp.sensors == "lab" and exp.arena == "lab"  # experiment → lab


@pytest.mark.parametrize(
    ("change", "field", "value"),
    [
        ({"durration_s": 3}, "durration_s", "3"),  # unknown key
        ({"duration_s": "long"}, "duration_s", "'long'"),  # wrong type
        ({"duration_s": -1}, "duration_s", "-1"),  # out of range
        ({"sensors": "perfect"}, "sensors", "'perfect'"),
        ({"timing": {"physics_dt_s": 0.001, "control_period_s": 0.0525}}, "control_period_s", "0.0525"),
        ({"mocap": {"latency_s": 0.0105}}, "latency_s", "0.0105"),
        # the lab profile's own 10 ms latency and 20 ms radio delay are not multiples of a 3 ms step
        ({"sensors": "lab", "timing": {"physics_dt_s": 0.003, "control_period_s": 0.051}}, "latency_s", "0.01"),
    ],
)
def test_bad_field_is_named_with_its_value(write_scenario, change, field, value) -> None:
    path = write_scenario("ch3_sim1_infinity", **change)
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(path))
    msg = str(err.value)
    assert str(path) in msg and field in msg and value in msg


def test_nested_bad_value_names_the_full_path(write_scenario) -> None:
    raw = yaml.safe_load((SCENARIO_DIR / "ch3_sim1_infinity.yaml").read_text())
    raw["robots"][0]["controller"]["trajectory"]["period_s"] = 0
    path = write_scenario(**raw)
    with pytest.raises(ScenarioError, match=r"robots\.0\.controller\.trajectory\.period_s: value 0"):
        load_scenario(str(path))


def test_cli_exits_2_and_writes_nothing(write_scenario, tmp_path: Path, capsys) -> None:
    good = write_scenario("ch3_sim1_infinity", name="good.yaml")
    bad = write_scenario("ch3_sim1_infinity", name="bad.yaml", robots="none")
    out = tmp_path / "runs"
    assert main(["run", str(good), str(bad), "--out", str(out)]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "robots" in err and "'none'" in err
    assert not out.exists()  # the valid scenario before it was not run either


def test_cli_rejects_unknown_id_and_bad_override(tmp_path: Path, capsys) -> None:
    assert main(["run", "no_such_scenario", "--out", str(tmp_path / "r")]) == EXIT_INVALID
    assert "no_such_scenario" in capsys.readouterr().err
    assert main(["run", "ch3_sim1_infinity", "--duration", "-5", "--out", str(tmp_path / "r")]) == EXIT_INVALID
    assert "duration_s" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_replay_source_must_exist(write_scenario) -> None:
    raw = yaml.safe_load((SCENARIO_DIR / "openloop_replay.yaml").read_text())
    raw["robots"][0]["controller"]["source"] = "missing.csv"
    path = write_scenario(**raw)
    with pytest.raises(ScenarioError, match=r"robots\.0\.controller\.source: value 'missing.csv'"):
        load_scenario(str(path))


def test_twin_list_prints_every_id(capsys) -> None:
    assert main(["list"]) == 0
    printed = capsys.readouterr().out
    for sid in REQUIRED_IDS:
        assert sid in printed


def test_base_scenario_is_extended_at_the_top_level(tmp_path: Path) -> None:
    path = tmp_path / "child.yaml"
    path.write_text(yaml.safe_dump({"base": "ch4_sim2_hungarian", "id": "child", "duration_s": 5}))
    scn, _ = load_scenario(str(path))
    base, _ = load_scenario("ch4_sim2_hungarian")
    assert scn.id == "child" and scn.duration_s == 5
    assert scn.robots == base.robots and scn.ftcc == base.ftcc


def test_base_cycle_is_refused(write_scenario, tmp_path: Path) -> None:
    for name, other in (("a", "b"), ("b", "a")):
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump({"base": str(tmp_path / f"{other}.yaml"), "id": name}))
    with pytest.raises(ScenarioError, match="cycle"):
        load_scenario(str(tmp_path / "a.yaml"))


def test_ftcc_new_formation_must_fit_the_team(write_scenario) -> None:
    path = write_scenario(
        "ch4_sim2_hungarian", name="bad.yaml", ftcc={"method": "hungarian", "new_slots_m": [[-2.0, -2.0]]}
    )
    with pytest.raises(ScenarioError, match=r"ftcc.new_slots_m: 1 slots given"):
        load_scenario(str(path))
    path = write_scenario("ch4_sim2_hungarian", name="bad2.yaml", ftcc={"method": "hungarian", "new_shape": "star"})
    with pytest.raises(ScenarioError, match="ftcc.new_shape: 'star'"):
        load_scenario(str(path))


def test_virtual_fault_names_a_robot_that_is_not_real(write_scenario) -> None:
    scn, _ = load_scenario("ch5_exp_pso")
    assert scn.ftcc.virtual_fault.robot == "f1" and "f1" not in scn.robot_names
    assert len(scn.ftcc_slots()) == 2  # the team after the fault: leader, f2, f3
    ftcc = yaml.safe_load(scenario_path("ch5_exp_pso").read_text())["ftcc"]
    real = {**ftcc["virtual_fault"], "robot": "f2"}
    path = write_scenario("ch5_exp_pso", name="bad.yaml", ftcc={**ftcc, "virtual_fault": real})
    with pytest.raises(ScenarioError, match=r"ftcc.virtual_fault.robot: 'f2' is a real robot"):
        load_scenario(str(path))
    path = write_scenario("ch5_exp_pso", name="bad2.yaml", ftcc={**ftcc, "new_slots_m": [[0.65, -0.65]]})
    with pytest.raises(ScenarioError, match=r"ftcc.new_slots_m: 1 slots given"):
        load_scenario(str(path))


def test_ftcc_needs_trajectory_tracking_followers(write_scenario) -> None:
    raw = yaml.safe_load(scenario_path("ch4_exp1_severe").read_text())
    raw["robots"][1]["controller"]["law"] = "nonlinear"
    path = write_scenario(None, name="bad_law.yaml", **raw)
    with pytest.raises(ScenarioError, match=r"ftcc: robots.1.controller.law: 'nonlinear'"):
        load_scenario(str(path))
