"""Every method of the ground-station contract guarded (``twin.run.guard``): a plug-in that raises in each in
turn, or answers NaN, fails ``twin run`` with a ``run_failed`` event naming the method, the robot and the
time with the traceback, its logs kept, ``metrics.json`` ``status: failed`` and exit 1; a shipped station
likewise; and in ``twin sweep`` such a sample is an error, neither a pass nor a fail."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from controllers.station.contract import LeaderBroadcast, RobotStation
from twin.cli import EXIT_FAILED, main
from twin.outputs.runlog import read_events, table_columns
from twin.run.runner import run_scenario
from twin.scenario import RobotCfg, load_scenario

PROBE = Path(__file__).with_name("probe_station.yaml")
RAISING = ("on_measurement", "on_range", "broadcast", "step", "command")
NON_FINITE = {"step_nan": "step", "broadcast_nan": "broadcast"}


def _failure(run_dir: Path) -> dict:
    failed = [e for e in read_events(run_dir) if e["type"] == "run_failed"]
    assert len(failed) == 1
    return failed[0]


@pytest.mark.parametrize("broken", [*RAISING, *NON_FINITE])
def test_a_plugin_that_breaks_any_contract_method_fails_the_run(tmp_path: Path, monkeypatch, capsys, broken) -> None:
    monkeypatch.setenv("PROBE_RAISE_IN", broken)
    assert main(["run", str(PROBE), "--out", str(tmp_path), "--no-plots"]) == EXIT_FAILED
    run_dir = tmp_path / "probe_station"
    event = _failure(run_dir)
    method = NON_FINITE.get(broken, broken)
    assert event["robot"] == "leader" and event["method"] == method
    assert 0.3 <= event["t"] <= 0.35 + 1e-9  # the first control period at or after the probe's 0.3 s
    if broken in RAISING:
        assert f"RuntimeError: the probe raised in {method}" in event["traceback"]
        assert str(PROBE.with_suffix(".py")) in event["traceback"]
    else:
        assert "not" in event["reason"] and "finite" in event["reason"]
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["failure_source"] == "station"
    truth = table_columns(run_dir, "truth", "f1")["t"]
    assert truth.max() >= event["t"] - 0.011  # the logs up to the failure were flushed
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("error:")]  # the rest: a line per phase
    assert len(errors) == 1 and f"at fault in {method}" in errors[0] and "Traceback" not in err
    assert re.search(r"probe_station: simulate 0\.3(5)?/0\.6 sim s in", err)  # the phase says how far it got


def test_a_shipped_follower_that_raises_in_on_team_message_fails_the_run(tmp_path: Path) -> None:
    """No plug-in follows a leader (only formation controllers do): the shipped follower's own station is
    made to raise there, through ``run_scenario``'s station hook."""

    class Raising:
        def __init__(self, station: RobotStation) -> None:
            self.station = station

        def __getattr__(self, name: str):  # noqa: ANN204 - the wrapped station's methods
            return getattr(self.station, name)

        def on_team_message(self, message: LeaderBroadcast) -> None:
            if message.t_s >= 0.3:
                raise ValueError("a follower's bug")
            self.station.on_team_message(message)

    def hook(robot: RobotCfg, station: RobotStation) -> RobotStation:
        return Raising(station) if robot.name == "f1" else station  # type: ignore[return-value]

    scn, path = load_scenario(str(PROBE))
    outcome = run_scenario(scn, path, tmp_path, station_hook=hook, plots=False)
    event = _failure(outcome.run_dir)
    assert (event["robot"], event["method"]) == ("f1", "on_team_message") and 0.3 <= event["t"] <= 0.4
    assert "ValueError: a follower's bug" in event["traceback"] and outcome.metrics["status"] == "failed"


def test_a_sweep_counts_a_broken_station_as_an_error_apart_from_passes_and_fails(tmp_path: Path, capsys) -> None:
    """Eight samples, a Latin hypercube over eight choices (one each): the seven broken ones are errors with
    their first line, the intact one ran; the sweep exits 1 and says how many errored."""
    broken = [*RAISING, *NON_FINITE]
    vary = f"robots.leader.controller.params.raise_in=choice({','.join([*broken, 'none'])})"
    args = ["sweep", str(PROBE), "--samples", "8", "--sampler", "lhs", "--vary", vary, "--workers", "2"]
    assert main([*args, "--out", str(tmp_path)]) == EXIT_FAILED
    rows = pq.read_table(tmp_path / "summary.parquet").to_pylist()
    by_choice = {r["value.robots.leader.controller.params.raise_in"]: r for r in rows}
    assert sorted(by_choice) == sorted([*broken, "none"])
    assert by_choice["none"]["error"] is None and by_choice["none"]["status"] == "ok"
    for b in broken:
        method = NON_FINITE.get(b, b)
        assert by_choice[b]["error"].startswith(f"run failed: station of 'leader' at fault in {method}")
    err = capsys.readouterr()
    assert "7 of 8 samples errored" in err.err and "8 samples" in err.out
    page = (tmp_path / "report.html").read_text()
    assert "8 samples: 1 ran, 7 errored" in page and "<h2>Errors</h2>" in page and "1 / 1 passed" not in page
