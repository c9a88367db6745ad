"""Impedance obstacle avoidance (eqs. 3.41–3.43) on the MuJoCo plant: a QGV tracking a straight line
meets a wall or a box, sensed by the simulated on-board scanner (``twin.physics.rangefinder``).

Distances are from the reference point q (the axle midpoint) to the obstacle's footprint
(``min_obstacle_distance_m``). Tolerance on d_min = 0.5 m: 5 cm. The scan and the correction are
updated once per control period (0.05 s), and the impedance filter lags the force (slowest pole
−1.05 rad/s), so q can close in on the obstacle by a few centimetres after the force has saturated at
F_max (at 0.5 m/s, one period is 2.5 cm); 5 cm is two periods at full speed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from twin.outputs.runlog import table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

D_MIN_M = 0.5
TOLERANCE_M = 0.05


def _run(tmp_path: Path, obstacle: dict, duration_s: float) -> tuple[dict, dict, dict]:
    """One QGV from (0, 0) heading +x, tracking y = 0 at 0.3 m/s with avoidance, one box obstacle."""
    scenario = {
        "id": "avoid",
        "description": "avoidance probe",
        "duration_s": duration_s,
        "arena": "field",
        "robots": [
            {
                "name": "leader",
                "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0},
                "controller": {
                    "type": "trajectory_tracking",
                    "avoidance": True,
                    "trajectory": {
                        "type": "polyline",
                        "corners_m": [[0, 0], [14, 0]],
                        "speed_m_s": 0.3,
                        "closed": False,
                    },
                },
            }
        ],
        "obstacles": [{"name": "box", **obstacle}],
    }
    path = tmp_path / "avoid.yaml"
    path.write_text(yaml.safe_dump(scenario))
    scn, path = load_scenario(str(path))
    outcome = run_scenario(scn, path, tmp_path / "runs")
    return (
        outcome.metrics,
        table_columns(outcome.run_dir, "truth", "leader"),
        table_columns(outcome.run_dir, "control", "leader"),
    )


def test_a_robot_driving_at_a_wall_slows_turns_away_and_keeps_d_min(tmp_path: Path) -> None:
    """A 6 m wall across the path, its face 2.8 m ahead: symmetric, so F_L ≈ F_R and eq. 3.43 alone
    would never turn; the frontal part turns the robot left (the tie side). It stops short of the
    wall, turns away by more than 30°, and never comes closer than d_min − 5 cm."""
    metrics, truth, control = _run(tmp_path, {"center_m": [3.0, 0.0], "size_m": [0.4, 6.0]}, 16.0)
    assert metrics["collisions"] == 0
    assert metrics["min_obstacle_distance_m"] >= D_MIN_M - TOLERANCE_M
    near = control["d_left"] < 1.0
    assert near.any() and control["v_cmd"][near].min() < 0.0  # slowed down, even backed off
    assert control["v_c"].min() < -0.3
    assert np.degrees(truth["yaw"]).max() > 30.0  # turned away, to the left (tie side)
    assert np.degrees(truth["yaw"]).min() > -5.0


def _passes(tmp_path: Path, side: float) -> None:
    """A 1 × 1 m box whose edge is 0.1 m from the path, on the left (side = +1) or the right (−1):
    the robot turns away from it (ω > 0 for a box on the right), passes it at ≥ d_min − 5 cm, and
    returns to its reference afterwards (the correction is a temporary deviation)."""
    metrics, truth, control = _run(tmp_path, {"center_m": [3.0, side * 0.6]}, 40.0)
    assert metrics["collisions"] == 0
    assert metrics["min_obstacle_distance_m"] >= D_MIN_M - TOLERANCE_M
    active = control["w_c"] != 0.0
    assert (-side * control["w_c"][active] >= -1e-9).all()  # every correction turns away from the box
    deviation = -side * truth["y"]
    assert deviation.max() > 0.3  # swerved to the side away from the box
    assert (truth["x"][-1]) > 5.0  # passed it
    late = truth["t"] > truth["t"][-1] - 2.0
    assert np.abs(truth["y"][late]).max() < 0.15  # back on y = 0
    assert metrics["max_tracking_error_m"] > 0.5  # the deviation was real


def test_an_obstacle_on_the_right_turns_the_robot_left(tmp_path: Path) -> None:
    _passes(tmp_path, side=-1.0)


def test_an_obstacle_on_the_left_turns_the_robot_right(tmp_path: Path) -> None:
    _passes(tmp_path, side=1.0)
