"""Open-loop worlds in one process (``twin.sweep.rollout``): MuJoCo's threaded rollout of an open-loop scenario
is the twin's own run, state for state; a campaign's worlds are its samples (a heavier robot accelerates
less); a scenario whose commands depend on the state is refused, naming the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from twin.outputs.runlog import table_columns
from twin.run.runner import composed_scene, run_scenario
from twin.scenario import Scenario, load_scenario
from twin.sweep.campaign import SweepArgs, campaign_design
from twin.sweep.rollout import RolloutError, rollout_campaign, rollout_scenarios


def _root_xyz(scenario: str, states: np.ndarray, overrides: dict | None = None) -> np.ndarray:
    scn, path = load_scenario(scenario, overrides)
    adr = composed_scene(scn, path)[1].joint("leader/root").qposadr[0]
    return states[..., 1 + adr : 4 + adr]  # a full-physics state is [time, qpos, qvel, act, ...]


@pytest.mark.parametrize("scenario", ["openloop_step", "openloop_replay"])
def test_a_rollout_is_the_runs_physics(scenario: str, tmp_path: Path) -> None:
    """8 s of each open-loop scenario, with a loss of effectiveness off the tick grid (at 3.0137 s, acting from
    the next physics step as in the loop): the rolled-out position equals the run's truth at every exposure."""
    overrides = {
        "duration_s": 8.0,
        "faults": [{"robot": "leader", "wheel": "left", "t_s": 3.0137, "kind": "loss_of_effectiveness", "gamma": 0.4}],
    }
    scn, path = load_scenario(scenario, overrides)
    truth = table_columns(run_scenario(scn, path, tmp_path, plots=False).run_dir, "truth", "leader")
    times, states = rollout_scenarios([scn], path, nthread=1, every=10)
    assert states.shape[:2] == (1, 800) and times[-1] == pytest.approx(8.0)
    at = np.searchsorted(times, truth["t"][1:] - 1e-9)
    np.testing.assert_array_equal(times[at], truth["t"][1:])
    xyz = _root_xyz(scenario, states[0], overrides)[at]
    np.testing.assert_array_equal(xyz, np.column_stack([truth["x"], truth["y"], truth["z"]])[1:])
    assert np.ptp(truth["x"]) > 0.5, "the robot drove"


def test_a_campaigns_worlds_are_its_samples(tmp_path: Path) -> None:
    """Three samples of openloop_step with the mass drawn, on two threads: each world is the run of its
    sample's scenario, and the heavier robot is slower 0.1 s into the 0.2 duty step at 1 s (F = m·a)."""
    vary = ("robots.*.hardware.mass_kg=uniform(10.3,12.5)",)
    args = SweepArgs("openloop_step", vary, 3, seed=4, duration_s=2.0, workers=2)
    times, states = rollout_campaign(args)
    path, raw, design = campaign_design(args)
    values, seeds = design.values(), design.seeds()
    scn = Scenario.model_validate(design.scenario(raw, values[1], seeds[1]))
    truth = table_columns(run_scenario(scn, path, tmp_path, plots=False).run_dir, "truth", "leader")
    xyz = _root_xyz("openloop_step", states, {"duration_s": 2.0})
    np.testing.assert_array_equal(xyz[1, np.searchsorted(times, 1.5 - 1e-9), 0], truth["x"][150])
    i = np.searchsorted(times, 1.1 - 1e-9)
    speed = (xyz[:, i + 1, 0] - xyz[:, i - 1, 0]) / (times[i + 1] - times[i - 1])
    mass = np.array([v["robots.leader.hardware.mass_kg"] for v in values])
    assert np.all(np.diff(speed[np.argsort(mass)]) < 0), (mass, speed)


@pytest.mark.parametrize(
    ("scenario", "overrides", "field"),
    [
        ("ch3_sim1_infinity", {}, "robots.0.controller.type"),
        ("openloop_step", {"sensors": "lab"}, "radio"),
        ("openloop_step", {"hardware": {"battery_internal_resistance_ohm": 0.08}}, "battery_internal_resistance_ohm"),
    ],
)
def test_commands_that_depend_on_the_state_are_refused(scenario: str, overrides: dict, field: str) -> None:
    scn, path = load_scenario(scenario, overrides)
    with pytest.raises(RolloutError, match=field):
        rollout_scenarios([scn], path, nthread=1, every=10)
