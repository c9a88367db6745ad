"""``twin bench``'s controller-step measurement: the replay is the run's own computation (no timing asserted)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from twin.bench.controllers import _recorded_run, _replayed_step_us
from twin.outputs.runlog import table_columns
from twin.run.stations import make_station
from twin.scenario import load_scenario


def test_replayed_controller_reproduces_every_duty_of_the_run(tmp_path: Path) -> None:
    """Lab sensors (mocap noise, dropouts, radio delay): the recorded calls fed to a fresh controller give the
    duties the run logged, period by period, so the replayed step time is that of the run's computation."""
    scn, path = load_scenario("ch3_exp1_infinity", {"duration_s": 4.0})
    _, record = _recorded_run(scn, path, tmp_path)
    control = table_columns(tmp_path / scn.id, "control", scn.robots[0].name)
    np.testing.assert_array_equal(
        np.array(record.duties), np.column_stack([control["duty_left"], control["duty_right"]])
    )
    step_us = _replayed_step_us(record, make_station(scn.robots[0], scn, path))
    assert len(step_us) == len(control["t"]) and min(step_us) > 0.0


def test_a_replay_that_diverges_from_the_run_is_refused(tmp_path: Path) -> None:
    scn, path = load_scenario("ch3_sim1_infinity", {"duration_s": 2.0, "plant": "kinematic"})
    _, record = _recorded_run(scn, path, tmp_path)
    record.duties[10] = record.duties[10] + 1e-12
    with pytest.raises(RuntimeError, match="diverged"):
        _replayed_step_us(record, make_station(scn.robots[0], scn, path))
