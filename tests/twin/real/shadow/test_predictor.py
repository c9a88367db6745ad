"""The shadow's physics twin predicts the twin itself: started from a run's true state and driven by the
run's own duties, it lands where the run went, one second later."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from twin.outputs.runlog import table_columns
from twin.real.shadow.predictor import RobotTwin, Start
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

HORIZON_S = 1.0


def test_a_prediction_from_the_true_state_lands_within_a_millimetre_of_the_run(tmp_path: Path) -> None:
    """ch3_sim1_infinity (ideal sensors and radio, the nominal robot): from the truth at t0 (pose, wheel
    speeds) under the duties the run sent, the predicted position 1 s later is within 1 mm of the run's
    (measured 0.05–0.56 mm: the start state lacks only the armature currents, taken at steady state, and
    the caster's swivel, taken trailing the motion; the robot travels 0.15–0.3 m in that second)."""
    scn, path = load_scenario("ch3_sim1_infinity", {"duration_s": 8.0})
    run = run_scenario(scn, path, tmp_path, plots=False).run_dir
    truth, control = table_columns(run, "truth", "leader"), table_columns(run, "control", "leader")
    twin = RobotTwin(scn.hardware_of("leader"), scn.arena, 1.0 / scn.mocap_params().rate_hz, 0.0)
    duties = np.column_stack([control["duty_left"], control["duty_right"]])
    errors, travelled = [], []
    for t0 in np.arange(1.0, 6.6, 0.5):
        i, j = (int(np.argmin(np.abs(truth["t"] - t))) for t in (t0, t0 + HORIZON_S))
        held = duties[np.searchsorted(control["t"], t0, side="right") - 1]
        wheels = np.array([truth["wheel_speed_left"][i], truth["wheel_speed_right"][i]])
        start = Start(
            t0, (truth["x"][i], truth["y"][i], truth["yaw"][i]), wheels, scn.hardware_of("leader").battery_v, held
        )
        sent = (control["t"] > t0) & (control["t"] <= t0 + HORIZON_S)
        pred = twin.predict(start, list(zip(control["t"][sent], duties[sent])), HORIZON_S)
        errors.append(math.hypot(pred.pose[-1, 0] - truth["x"][j], pred.pose[-1, 1] - truth["y"][j]))
        travelled.append(math.hypot(truth["x"][j] - truth["x"][i], truth["y"][j] - truth["y"][i]))
    assert max(errors) < 1e-3 and min(travelled) > 0.1, (errors, travelled)
