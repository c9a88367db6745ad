"""``ch3_sim5_fire`` on the physics plant (thesis §3.6.5): three QGVs carry three UAVs, the UAVs search in
formation, the first follower UAV sees the fire in its rendered images at 70 ± 10 s, the leader WMR's
spread model comes back from the detections, the UAVs follow the true perimeter within 0.25 m RMS, every
UAV lands on its own carrier, nothing collides and MuJoCo never warns; the QGVs keep their formation
within 0.1 m and 5° once settled; the video shows the fire and, in its inset, what the detecting UAV's
camera saw, and the circling UAVs in the team camera's picture, clear of its panels. The layout (take-off
time, search leg) and the estimator's coverage gate were chosen on this run; ``ch3_sim5_fire_thesis_slots``
(the printed 0.5 m slot, a different geometry of the cameras) was not used for any choice and is accepted on
the same bounds.

The perimeter bound: the detected contour lies within two pixels of the true front (asserted for a still
camera in ``tests/twin/outputs/video/test_onboard_camera.py``; a pixel is 6–7 cm on the ground at 12–15 m), the
flight controller tracks a 1 m/s path within 3 cm (``tests/controllers/aerial/test_quadrotor.py``), and the
model's growth between two re-plans adds centimetres: 2 × 7 + 3 cm is 0.17 m, and 0.25 m leaves about half
that again for the growth."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from controllers.aerial.fire_detection import fire_mask
from controllers.formation.leader_follower import relative_position
from twin.outputs.fire.video import INSET_FRACTION
from twin.outputs.runlog import read_events, table_columns
from twin.outputs.video.render import RenderOptions, render_run
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

SETTLED_S = 30.0


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    scn, path = load_scenario("ch3_sim5_fire")
    outcome = run_scenario(scn, path, tmp_path_factory.mktemp("fire"), plots=False)
    return outcome.run_dir, outcome.metrics


def test_the_first_follower_uav_sees_the_fire_at_about_70_s(run) -> None:
    _, m = run
    assert m["status"] == "ok"
    assert m["fire_detected_by"] == "uav2"
    assert m["fire_detected_s"] == pytest.approx(70.0, abs=10.0)


def test_the_leader_wmr_recovers_the_spread_model_and_the_uavs_follow_the_true_perimeter(run) -> None:
    _, m = run
    assert m["fire_wind_m_s_est"] == pytest.approx(2.0, abs=0.3)
    assert m["fire_wind_dir_deg_est"] == pytest.approx(120.0, abs=3.0)
    assert m["fire_head_rate_m_s_est"] == pytest.approx(0.045, rel=0.1)
    assert abs(m["burnt_area_error"]) < 0.1
    for uav in ("uav1", "uav2", "uav3"):
        assert m[f"perimeter_rms_m.{uav}"] < 0.25


def test_every_uav_lands_on_its_carrier_and_nothing_collides(run) -> None:
    run_dir, m = run
    assert m["uavs_landed"] == 3
    assert m["collisions"] == 0 and m["mujoco_warnings"] == 0
    kinds = [e["type"] for e in read_events(run_dir)]
    assert kinds.count("uav_landed") == 3 and kinds.count("uav_takeoff") == 3
    assert "collision" not in kinds
    uav = table_columns(run_dir, "uav")
    assert uav["thrust1"].max() <= 7.0 and uav["thrust1"].min() >= 0.0


def test_the_qgvs_keep_their_formation_once_settled(run) -> None:
    run_dir, m = run
    lead = table_columns(run_dir, "truth", "leader")
    for follower, angle in (("f1", 150.0), ("f2", 210.0)):
        f = table_columns(run_dir, "truth", follower)
        keep = f["t"] >= SETTLED_S
        rel = np.array(
            [
                relative_position((lead["x"][k], lead["y"][k]), lead["yaw"][k], (f["x"][k], f["y"][k]))
                for k in np.flatnonzero(keep)
            ]
        )
        distance = np.hypot(rel[:, 0], rel[:, 1]) - 5.0
        bearing = np.degrees(np.arctan2(rel[:, 1], rel[:, 0])) % 360 - angle
        assert np.abs(distance).max() < 0.1 and np.abs(bearing).max() < 5.0
        assert m[f"formation_distance_error_m.{follower}"] < 0.1
        assert m[f"formation_angle_error_deg.{follower}"] < 5.0
    assert math.isfinite(m["min_robot_distance_m"]) and m["min_robot_distance_m"] > 3.0


def test_the_video_shows_the_fire_and_the_detecting_uavs_camera(run) -> None:
    run_dir, m = run
    result = render_run(run_dir, RenderOptions(size="640x480", fps=1), run_dir / "fire.mp4")
    cap = cv2.VideoCapture(str(result.path))
    frames = []
    while (got := cap.read())[0]:
        frames.append(cv2.cvtColor(got[1], cv2.COLOR_BGR2RGB))
    cap.release()
    assert len(frames) == 230
    inset = (slice(0, int(0.75 * INSET_FRACTION * 640) + 12), slice(640 - int(INSET_FRACTION * 640) - 8, 640))
    on_pad, circling = frames[10], frames[110]  # uav2 on its carrier; uav2 on the perimeter path
    assert not fire_mask(on_pad[inset]).any()
    assert fire_mask(circling[inset]).sum() > 50  # the fire in uav2's camera
    outside = circling.copy()
    outside[inset] = 0
    assert fire_mask(outside).sum() > 50  # and in the team camera's picture
    # the circling UAVs drawn in their colour (ring, path, line to the floor), in the picture and not under
    # the legend or the inset: magenta pixels below the panels' band
    r, g, b = (outside[..., c].astype(int) for c in range(3))
    magenta = (r > 200) & (g < 110) & (b > 160)
    magenta[: int(0.3 * 480)] = False
    assert magenta.sum() > 150


@pytest.fixture(scope="module")
def untuned(tmp_path_factory: pytest.TempPathFactory) -> dict:
    scn, path = load_scenario("ch3_sim5_fire_thesis_slots")
    return run_scenario(scn, path, tmp_path_factory.mktemp("fire_thesis"), plots=False).metrics


def test_the_thesis_slots_run_no_choice_was_made_on_meets_the_same_bounds(untuned: dict) -> None:
    m = untuned
    assert m["status"] == "ok" and m["collisions"] == 0 and m["uavs_landed"] == 3
    assert m["fire_detected_s"] == pytest.approx(70.0, abs=10.0)
    assert m["fire_wind_m_s_est"] == pytest.approx(2.0, abs=0.3)
    assert m["fire_wind_dir_deg_est"] == pytest.approx(120.0, abs=3.0)
    assert abs(m["burnt_area_error"]) < 0.1
    assert all(m[f"perimeter_rms_m.{u}"] < 0.25 for u in ("uav1", "uav2", "uav3"))
