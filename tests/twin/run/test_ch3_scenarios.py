"""The chapter-3 experiment scenarios (thesis §3.6.3–3.6.4, §3.7) against the bounds of issue 3.

Physics plant (MuJoCo) where contact and the lab chain matter (the lab experiments); the kinematic plant
for the 80 s field simulations, whose point is the avoidance geometry and timing (their physics runs are
reported in the scenario notes; the avoidance itself is tested on the physics plant in
``test_avoidance_physics``). Distances are q to the obstacle's footprint; the d_min tolerance (5 cm,
two control periods at full speed) is justified in ``test_avoidance_physics``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from twin.outputs.runlog import table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

D_MIN_M = 0.5
TOLERANCE_M = 0.05


def _run(tmp_path: Path, scenario: str, **overrides):
    scn, path = load_scenario(scenario, overrides)
    outcome = run_scenario(scn, path, tmp_path)
    assert outcome.metrics["status"] == "ok", outcome.metrics  # no validator event: a physically valid run
    return outcome


def _onset(run_dir: Path, robot: str, threshold_rad_s: float = 0.02) -> float:
    """First time [s] the robot's avoidance turn correction |ω_c| exceeds the threshold."""
    c = table_columns(run_dir, "control", robot)
    return float(c["t"][np.nan_to_num(np.abs(c["w_c"])) > threshold_rad_s].min())


def test_lab_square_is_tracked_within_6_cm_corners_included(tmp_path: Path) -> None:
    """§3.7.1 on the physics plant with lab sensors: RMSE ≤ 0.06 m from t = 5 s, over all four blended
    corners (40 s, one lap of 37.9 s)."""
    m = _run(tmp_path, "ch3_exp1_square").metrics
    assert m["tracking_rmse_m"] <= 0.06
    assert m["max_tracking_error_m"] <= 0.06
    assert m["collisions"] == 0


def test_lab_triangle_holds_its_slots_without_contact(tmp_path: Path) -> None:
    """§3.7.2 on the physics plant, 25 s: the followers hold 0.75 m @225°/@135° within 2 cm / 1° RMS
    (measured 1.0 / 0.3 cm and 0.33° / 0.35°: mocap noise on the leader's yaw moves the slot by
    0.75 m × 0.2° = 2.6 mm), nobody touches."""
    m = _run(tmp_path, "ch3_exp2_triangle", duration_s=25).metrics
    assert m["collisions"] == 0
    assert m["min_robot_distance_m"] > 0.6
    for f in ("f1", "f2"):
        assert m[f"formation_distance_error_m.{f}"] < 0.02
        assert m[f"formation_angle_error_deg.{f}"] < 1.0


def test_sim_triangle_holds_its_slots_on_the_physics_plant(tmp_path: Path) -> None:
    """§3.6.2 with QGV-sized spacing (``ch3_sim2_triangle_qgv``; the printed starts overlap): issue 3's
    bound, ≤ 0.05 m and ≤ 5° RMS from 8 s, met with margin (measured 0.3 / 1.0 cm, 0.34° / 0.10°: the
    turning resistance makes every robot under-turn by 23 %, which the broadcast's measured yaw rate
    keeps out of the slots); and the thesis's own geometry on the kinematic plant, where the point
    robots of the thesis hold their slots to 0.1 mm."""
    m = _run(tmp_path, "ch3_sim2_triangle_qgv").metrics
    assert m["collisions"] == 0
    for f in ("f1", "f2"):
        assert m[f"formation_distance_error_m.{f}"] <= 0.05
        assert m[f"formation_angle_error_deg.{f}"] <= 5.0
        assert m[f"formation_distance_error_m.{f}"] <= 0.02 and m[f"formation_angle_error_deg.{f}"] <= 1.0
    k = _run(tmp_path / "kinematic", "ch3_sim2_triangle", plant="kinematic").metrics
    for f in ("f1", "f2"):
        assert k[f"formation_distance_error_m.{f}"] < 1e-3 and k[f"formation_angle_error_deg.{f}"] < 0.1


def test_lab_follower_avoids_the_obstacle_and_returns_to_its_slot(tmp_path: Path) -> None:
    """§3.7.3 on the physics plant: the follower passes the box at ≥ d_min, without contact, and holds
    its slot (1 m @135°) within 5 cm / 5° RMS after it (t ≥ 25 s)."""
    outcome = _run(tmp_path, "ch3_exp3_cluttered")
    m = outcome.metrics
    assert m["collisions"] == 0
    assert m["min_obstacle_distance_m"] >= D_MIN_M - TOLERANCE_M
    assert m["formation_distance_error_m.follower"] < 0.05
    assert m["formation_angle_error_deg.follower"] < 5.0
    c = table_columns(outcome.run_dir, "control", "follower")
    assert np.nanmax(np.abs(c["w_c"])) > 0.3  # a real avoidance, not a graze
    for plot in ("formation.png", "avoidance.png", "obstacle_distance.png"):  # Figs. 3.30–3.31, 3.18
        assert (outcome.run_dir / "plots" / plot).stat().st_size > 10_000


@pytest.mark.parametrize(
    ("scenario", "onsets", "duration_s"),
    [
        ("ch3_sim3_static_obstacles", {"f1": 28.0, "f2": 18.0}, 66.0),
        ("ch3_sim4_moving_obstacles", {"f1": 55.0, "f2": 33.0}, 72.0),
    ],
)
def test_field_team_avoids_the_obstacles_and_recovers_its_formation(
    tmp_path: Path, scenario: str, onsets: dict[str, float], duration_s: float
) -> None:
    """§3.6.3–3.6.4, kinematic plant, cut 6–7 s after the formation window opens (60 s, 65 s): nobody
    comes closer than d_min − 5 cm to an obstacle, the
    followers' corrections start within 1.5 s of the times the scenario notes report (sim3: the thesis's
    28 s and 18 s), the leader is never corrected (obs1 of sim3 sits exactly d_max from its path), and
    the formation is back within 1 cm / 0.5° RMS once the obstacles are passed."""
    outcome = _run(tmp_path, scenario, plant="kinematic", duration_s=duration_s)
    m = outcome.metrics
    assert m["min_obstacle_distance_m"] >= D_MIN_M - TOLERANCE_M
    assert m["min_robot_distance_m"] > 4.0
    for f, t in onsets.items():
        assert _onset(outcome.run_dir, f) == pytest.approx(t, abs=1.5)
        assert m[f"formation_distance_error_m.{f}"] < 0.01
        assert m[f"formation_angle_error_deg.{f}"] < 0.5
    assert np.nanmax(np.abs(table_columns(outcome.run_dir, "control", "leader")["w_c"])) < 1e-3


def test_chapter5_nonlinear_law_is_selectable_for_the_followers(tmp_path: Path) -> None:
    """``ch3_exp2_triangle_nonlinear`` (``law: nonlinear``, eqs. 5.1–5.27, on the followers), physics
    plant, lab sensors, 25 s: they hold their slots as the LMPC does (measured over 40 s: 1.2 / 0.2 cm,
    0.38° / 1.03°), no contact."""
    m = _run(tmp_path, "ch3_exp2_triangle_nonlinear", duration_s=25).metrics
    assert m["collisions"] == 0
    for f in ("f1", "f2"):
        assert m[f"formation_distance_error_m.{f}"] < 0.02
        assert m[f"formation_angle_error_deg.{f}"] < 2.0
