"""The exposure chain (``twin.run.exposures``): the exposures of a control period processed together give the
same run as each exposure processed as it happens (what ``twin serve`` does), table by table and event by event:
the ∞ run, and a lab team with an actuator fault, its FDD and the team executive, on the ideal sensors (the
lab's OptiTrack noise is drawn per batch of exposures, so a served run has its own noise: ``twin.lab.mocap``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from twin.outputs.runlog import TABLES, RunLog, table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


class _Silent:
    """A world outside the process that is there but says nothing (``twin.run.chain.LoopIO``): the loop then
    processes every exposure as it happens."""

    def start(self, log: RunLog) -> None:
        pass

    def metrics(self) -> dict[str, object]:
        return {}

    def on_mocap(self, samples: list) -> None:
        pass

    def before_control(self, t: float, counts: np.ndarray, speeds: np.ndarray, supply_v: np.ndarray) -> None:
        pass

    def commands(self, t: float) -> list:
        return []

    def pace(self, t_next: float) -> None:
        pass


def _events(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "events.jsonl").read_text().splitlines()]


@pytest.mark.parametrize(("scenario", "duration_s"), [("ch3_sim1_infinity", 6.0), ("ch4_exp1_severe", 16.0)])
def test_a_period_at_once_is_every_exposure_as_it_happens(tmp_path: Path, scenario: str, duration_s: float) -> None:
    scn, path = load_scenario(scenario, {"duration_s": duration_s, "sensors": "ideal"})
    batched = run_scenario(scn, path, tmp_path / "batched", plots=False).run_dir
    single = run_scenario(scn, path, tmp_path / "single", plots=False, io=_Silent()).run_dir
    events = _events(batched)
    assert events == _events(single)
    assert any(e["type"] == "fault_detected" for e in events) or scenario != "ch4_exp1_severe"
    for name in TABLES:
        a, b = table_columns(batched, name), table_columns(single, name)
        assert list(a) == list(b) and len(a["t"]) > 0, name
        for column, values in a.items():
            np.testing.assert_array_equal(values, b[column], err_msg=f"{name}.{column}")
