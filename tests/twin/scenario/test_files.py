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


def _one_line_error(capsys, *args: str) -> str:
    """Run the CLI, expect exit 2, return its single stderr line."""
    assert main(list(args)) == EXIT_INVALID
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_binary_file_is_refused_naming_it(tmp_path: Path, capsys) -> None:
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"id: x\n\xff\xfe\x00junk\n")
    line = _one_line_error(capsys, "run", str(path), "--out", str(tmp_path / "out"))
    assert line == f"error: {path}: not UTF-8 text (byte 6: b'\\xff')"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")])
def test_non_finite_numbers_are_refused(write_scenario, tmp_path: Path, capsys, value: float) -> None:
    raw = yaml.safe_load(scenario_path("ch3_exp1_infinity").read_text())
    raw["robots"][0]["start"]["x_m"] = value
    path = write_scenario(None, name="nan.yaml", **raw)
    line = _one_line_error(capsys, "run", str(path), "--out", str(tmp_path / "out"))
    assert f"{path}: robots.0.start.x_m: value {value!r}: Input should be a finite number" in line
    assert not (tmp_path / "out").exists()


def test_starts_obstacles_paths_and_slots_must_lie_on_the_floor(write_scenario, capsys) -> None:
    """A start 1000 km away, a box outside the 6 × 6 m lab, a reference circle over its edge, a 1 km slot:
    each refused with the arena's extent."""
    lab = "the lab arena's floor (x in [-3, 3] m, y in [-3, 3] m)"
    cases = [
        (["robots", 0, "start", "x_m"], 1e6, "robots.0.start: (1e+06, -1.75) m is outside " + lab),
        (["robots", 1, "controller", "distance_m"], 1000.0, "robots.1.controller.distance_m: 1000 m is longer than"),
        (
            ["robots", 0, "controller", "trajectory", "radius_m"],
            3.0,
            "robots.0.controller.trajectory: (-3.1, -3.3) m is outside " + lab,
        ),
    ]
    for keys, value, expected in cases:
        raw = yaml.safe_load(scenario_path("ch3_exp2_triangle").read_text())
        node = raw
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
        path = write_scenario(None, name="far.yaml", **raw)
        with pytest.raises(ScenarioError) as err:
            load_scenario(str(path))
        assert str(err.value).startswith(f"{path}: {expected}"), str(err.value)
    raw = yaml.safe_load(scenario_path("ch3_exp2_triangle").read_text())
    path = write_scenario(None, name="box.yaml", **raw, obstacles=[{"name": "box", "center_m": [50.0, 0.0]}])
    with pytest.raises(ScenarioError, match=r"obstacles\.0\.center_m: \(50, 0\) m is outside the lab arena's floor"):
        load_scenario(str(path))


def test_cross_field_errors_name_the_field_not_the_whole_scenario(write_scenario, capsys, tmp_path: Path) -> None:
    raw = yaml.safe_load(scenario_path("ch3_exp2_triangle").read_text())
    raw["robots"][1]["name"] = "leader"
    line = _one_line_error(capsys, "run", str(write_scenario(None, name="dup.yaml", **raw)), "--out", str(tmp_path))
    assert line.endswith("dup.yaml: robots.1.name: 'leader' is used twice") and len(line) < 200
    raw = yaml.safe_load(scenario_path("ch3_exp2_triangle").read_text())
    raw["faults"] = [{"robot": "ghost", "wheel": "left", "t_s": 1.0, "kind": "outage"}]
    line = _one_line_error(capsys, "run", str(write_scenario(None, name="ghost.yaml", **raw)), "--out", str(tmp_path))
    assert line.endswith("ghost.yaml: faults.0.robot: 'ghost' is not a robot of the scenario (leader, f1, f2)")


def test_arena_floor_of_the_schema_is_the_compiled_one() -> None:
    """The schema reads the floor from the arena's MJCF without MuJoCo; the validator from the compiled scene."""
    import numpy as np

    from twin.physics.scene import build_scene, compile_model
    from twin.physics.validator import floor_extent
    from twin.scenario.arenas import floor

    for sid in ("ch3_exp1_infinity", "ch3_sim3_static_obstacles"):
        scn, _ = load_scenario(sid)
        center, half = floor_extent(compile_model(build_scene(scn)))
        np.testing.assert_allclose([*center, *half], [*floor(scn.arena).center_m, *floor(scn.arena).half_m])


def test_version_and_a_help_line_for_every_run_option(capsys) -> None:
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.startswith("twin ")
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    options = [line.split()[0] for line in text.split("options:")[1].splitlines() if line.strip().startswith("-")]
    assert {"--out", "--seed", "--plant", "--sensors", "--duration", "--video,", "--plots,"} <= set(options)
    for line in text.split("options:")[1].splitlines():
        if line.strip().startswith("--") and len(line.split()) == 1:  # the help text wrapped to the next line
            continue
        if line.strip().startswith("--"):
            assert len(line.split("  ")) > 1 or line.strip().endswith("]"), line


def test_yaml_alias_bomb_is_refused_without_expanding_it(tmp_path: Path, capsys) -> None:
    """Nine levels of nine aliases (9⁹ strings if expanded): refused with bounded messages, nothing written."""
    levels = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for prev, name in zip("abcdefgh", "bcdefghi"):
        levels.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    path = tmp_path / "bomb.yaml"
    path.write_text("id: bomb\ndescription: x\nduration_s: 1\nrobots: []\n" + "\n".join(levels) + "\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert all(len(line) < 300 for line in err.splitlines()) and "i: value" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a["uavs"][1].update(carrier="f9"), "aerial.uavs.1.carrier: 'f9' is not a robot"),
        (lambda a: a["uavs"][2].update(carrier="f1"), "already carries a UAV"),
        (lambda a: a["uavs"][1].pop("distance_m"), "a slot needs both distance_m and angle_deg"),
        (lambda a: [(u.pop("distance_m", None), u.pop("angle_deg", None)) for u in a["uavs"]], "exactly one UAV"),
        (lambda a: a["uavs"][0].update(name="f1"), "aerial.uavs.0.name: 'f1' is already a robot's name"),
        (lambda a: a.update(control_rate_hz=300.0), "aerial.control_rate_hz (as a period)"),
        (lambda a: a.update(camera={"rate_hz": 40.0}, control_rate_hz=100.0), "does not divide the UAVs' control rate"),
        (
            lambda a: a.update(search_path_m=[[12.0, -36.0], [12.0, -500.0]]),
            "aerial.search_path_m: (12, -500) m is outside",
        ),
    ],
    ids=[
        "unknown carrier",
        "two on one carrier",
        "half a slot",
        "no single leader",
        "name taken",
        "off the grid",
        "camera off the control grid",
        "off the floor",
    ],
)
def test_a_bad_aerial_block_is_named(write_scenario, change, message: str) -> None:
    raw = yaml.safe_load(scenario_path("ch3_sim5_fire").read_text())
    change(raw["aerial"])
    path = write_scenario(None, **raw)
    with pytest.raises(ScenarioError, match="aerial") as err:
        load_scenario(str(path))
    assert message in str(err.value)


def test_uavs_fly_on_the_physics_plant_and_need_a_fire(write_scenario) -> None:
    for fields, message in (
        ({"plant": "kinematic"}, "UAVs fly on the physics plant only"),
        ({"fire": None}, "give fire"),
    ):
        raw = {**yaml.safe_load(scenario_path("ch3_sim5_fire").read_text()), **fields}
        with pytest.raises(ScenarioError, match=message):
            load_scenario(str(write_scenario(None, **raw)))
