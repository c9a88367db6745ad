"""``twin shadow``'s refusals: bad arguments exit 2 with one line naming the option and value, what cannot be
opened (a port in use, no NatNet server, a server without the robot) exits 1; none writes anything."""

from __future__ import annotations

import math
import socket
from pathlib import Path

import pytest
import yaml

from twin.cli import main
from twin.real.shadow.bound import intervals

from .conftest import CALIBRATION, HOST

BASE = ["shadow", "ch3_exp1_infinity", "--natnet", f"{HOST}:9", "--connect-timeout", "0.5"]


def _free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((HOST, 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _refused(tmp_path: Path, capsys, args: list[str]) -> tuple[int, str]:
    code = main([*args, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert not (tmp_path / "out").exists(), "nothing is written"
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    return code, err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--proxy", "nobody=0:127.0.0.1:9"], "--proxy: value 'nobody=0:127.0.0.1:9': robot 'nobody' is not in"),
        (["--proxy", "leader=x:127.0.0.1:9"], "LISTEN_PORT 'x' is not a port"),
        (["--proxy", "leader=0:127.0.0.1:0"], "ROBOT_PORT '0' is not a port"),
        (["--proxy", "leader"], "expected ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT"),
        (["--proxy", "leader=0:127.0.0.1:9", "leader=0:127.0.0.1:8"], "robot 'leader' is given twice"),
        (["--proxy", "leader=0:127.0.0.1:9", "--natnet", "127.0.0.1:port"], "--natnet: value '127.0.0.1:port'"),
        (["--proxy", "leader=0:127.0.0.1:9", "--multicast", "10.1.2.3"], "--multicast: value '10.1.2.3'"),
        (["--proxy", "leader=0:127.0.0.1:9", "--horizon", "0"], "--horizon: value 0.0"),
        (["--proxy", "leader=0:127.0.0.1:9", "--calibration", "none.yaml"], "--calibration: value 'none.yaml'"),
    ],
)
def test_bad_arguments_exit_2_naming_the_option_and_value(
    tmp_path: Path, capsys, args: list[str], message: str
) -> None:
    code, err = _refused(tmp_path, capsys, BASE + args)
    assert code == 2 and message in err


def test_an_unknown_scenario_exits_2(tmp_path: Path, capsys) -> None:
    code, err = _refused(tmp_path, capsys, ["shadow", "no_such", "--natnet", HOST, "--proxy", "leader=0:127.0.0.1:9"])
    assert code == 2 and "no_such: no such scenario id or file" in err


def test_a_port_in_use_exits_1(tmp_path: Path, capsys) -> None:
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind((HOST, 0))
    try:
        code, err = _refused(tmp_path, capsys, BASE + ["--proxy", f"leader={taken.getsockname()[1]}:127.0.0.1:9"])
    finally:
        taken.close()
    assert code == 1 and "--proxy: Address already in use" in err


def test_no_natnet_server_exits_1(tmp_path: Path, capsys) -> None:
    args = ["shadow", "ch3_exp1_infinity", "--natnet", f"{HOST}:{_free_port()}", "--connect-timeout", "0.5"]
    code, err = _refused(tmp_path, capsys, [*args, "--proxy", "leader=0:127.0.0.1:9"])
    assert code == 1 and "no NatNet server answered a connect" in err


def test_a_server_that_does_not_stream_the_robot_exits_1(tmp_path: Path, capsys, motive) -> None:
    """A real Motive's answers (its only rigid body is RaceQuad): the scenario's leader is not there."""
    args = ["shadow", "ch3_exp1_infinity", "--natnet", f"{HOST}:{motive.port}", "--proxy", "leader=0:127.0.0.1:9"]
    code, err = _refused(tmp_path, capsys, args)
    assert code == 1 and "streams no rigid body named 'leader' (it streams 'RaceQuad')" in err


def test_a_calibration_that_is_not_yaml_exits_2(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "calibration.yaml"
    bad.write_text("robots: [leader: {fitted: ")
    code, err = _refused(tmp_path, capsys, BASE + ["--proxy", "leader=0:127.0.0.1:9", "--calibration", str(bad)])
    assert code == 2 and str(bad) in err


def test_a_calibration_interval_wider_than_the_values_range_exits_2_and_a_loose_one_is_left_out(
    tmp_path: Path, capsys
) -> None:
    """A mass of 12.6 ± 40 kg cannot move one σ either way within the mass's range (≥ 5 kg, docs/parameters.md):
    refused, naming the value; the same interval marked not identifiable (``twin identify``'s verdict, the value
    not applied) or infinite is no term of the bound."""
    cal = yaml.safe_load(CALIBRATION.read_text())
    cal["robots"]["leader"]["fitted"]["mass_kg"].update(ci95=40.0, ci95_segments=40.0)
    wide = tmp_path / "wide.yaml"
    wide.write_text(yaml.safe_dump(cal))
    code, err = _refused(tmp_path, capsys, BASE + ["--proxy", "leader=0:127.0.0.1:9", "--calibration", str(wide)])
    assert code == 2 and "--calibration" in err and "mass_kg: a 95 % interval of ±40" in err
    fitted = cal["robots"]["leader"]["fitted"]
    assert "mass_kg" in {k for k, _, _ in intervals(fitted)} - {k for k, _, _ in intervals(_loose(fitted, False))}
    assert "mass_kg" not in {k for k, _, _ in intervals(_loose(fitted, math.inf))}


def _loose(fitted: dict, how: object) -> dict:
    """``fitted`` with its mass not identifiable (``how`` False) or of an infinite interval."""
    mass = dict(fitted["mass_kg"], **({"identifiable": False} if how is False else {"ci95_segments": how}))
    return {**fitted, "mass_kg": mass}
