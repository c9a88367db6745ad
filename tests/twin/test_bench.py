"""``twin bench``'s controller-step measurement: the replay is the run's own computation (no timing asserted)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from twin.bench import _controller_step, _RecordingController, _replayed_step_us
from twin.loop import RobotController
from twin.robots import make_controller
from twin.runlog import table_columns
from twin.runner import run_scenario
from twin.scenario import RobotCfg, Scenario, load_scenario


def _recorded_run(ref: str, out: Path, **overrides) -> tuple[Scenario, Path, Path, _RecordingController]:
    """(scenario, its file, run directory, the first robot's recorded controller) of a run."""
    scn, path = load_scenario(ref, overrides)
    records: list[_RecordingController] = []

    def record(_robot: RobotCfg, controller: RobotController) -> RobotController:
        records.append(_RecordingController(controller))
        return records[-1]

    outcome = run_scenario(scn, path, out, controller_hook=record)
    return scn, path, outcome.run_dir, records[0]


def test_replayed_controller_reproduces_every_duty_of_the_run(tmp_path: Path) -> None:
    """Lab sensors (mocap noise, dropouts, radio delay): the recorded calls fed to a fresh controller give the
    duties the run logged, period by period, so the replayed step time is that of the run's computation."""
    scn, path, run_dir, record = _recorded_run("ch3_exp1_infinity", tmp_path, duration_s=4.0)
    control = table_columns(run_dir, "control", scn.robots[0].name)
    np.testing.assert_array_equal(np.array(record.duties), np.column_stack([control["duty_left"],
                                                                            control["duty_right"]]))
    step_us = _replayed_step_us(record, make_controller(scn.robots[0], scn, path))
    assert len(step_us) == len(control["t"]) and min(step_us) > 0.0


def test_a_replay_that_diverges_from_the_run_is_refused(tmp_path: Path) -> None:
    scn, path, _, record = _recorded_run("ch3_sim1_infinity", tmp_path, duration_s=2.0, plant="kinematic")
    record.duties[10] = record.duties[10] + 1e-12
    with pytest.raises(RuntimeError, match="diverged"):
        _replayed_step_us(record, make_controller(scn.robots[0], scn, path))


def test_controller_step_returns_the_run_metrics_and_a_replayed_median(tmp_path: Path) -> None:
    scn, path = load_scenario("ch3_sim1_infinity", {"duration_s": 2.0, "plant": "kinematic"})
    metrics, step_us = _controller_step(scn, path, tmp_path)
    assert metrics["status"] == "ok" and step_us > 0.0
