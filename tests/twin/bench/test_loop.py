"""``twin bench``'s bare ``mj_step`` side (``twin.bench.loop.BareReplay``): the run's own physics, without the loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from twin.bench.loop import BareReplay
from twin.outputs.runlog import table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def test_the_bare_replay_is_the_runs_own_motion(tmp_path: Path) -> None:
    """Ideal radio: every command reaches the motors at an exposure, so the run's voltages held over each 10 ms
    reproduce its physics exactly: the replay ends where the run's truth log does, to the last bit."""
    scn, path = load_scenario("ch3_sim1_infinity", {"duration_s": 3.0})
    run_dir = run_scenario(scn, path, tmp_path, plots=False).run_dir
    replay = BareReplay(run_dir)
    assert replay.seconds() > 0.0 and replay.final is not None
    truth = table_columns(run_dir, "truth", "leader")
    root = replay.model.joint("leader/root").qposadr[0]
    end = replay.final.qpos[root : root + 2]
    assert float(np.hypot(truth["x"][-1] - truth["x"][0], truth["y"][-1] - truth["y"][0])) > 0.3  # it drove
    np.testing.assert_array_equal(end, [truth["x"][-1], truth["y"][-1]])
