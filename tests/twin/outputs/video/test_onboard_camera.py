"""A UAV's downward camera rendered off-screen as a run goes (``twin.outputs.video.onboard_camera``) and the fire
found in its pictures (``controllers.aerial.fire_detection``, which gets only the image and the camera's pose):
a fire placed inside the camera's footprint between two frames is found in the next one, at its true
place to within two pixels on the ground; a fire just outside the footprint, a QGV and a brick obstacle
below the UAV are never taken for one."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from controllers.aerial.fire_detection import PinholeCamera, detect_fire
from controllers.aerial.fire_spread import FireSpread
from twin.outputs.video.onboard_camera import OnboardCameras
from twin.physics.fire import add_fire, fire_geoms
from twin.physics.scene import RobotPlacement, add_uav, build_spec, save_scene
from twin.scenario import ObstacleCfg

HEIGHT_M, WIDTH_PX, HEIGHT_PX, FOVY_DEG = 15.0, 320, 240, 60.0
PERIOD_S = 0.2
UAV_XY = np.array([20.0, -40.0])
CAMERA = PinholeCamera(WIDTH_PX, HEIGHT_PX, FOVY_DEG)


@pytest.fixture(scope="module")
def scene(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, mujoco.MjModel, mujoco.MjData]:
    spec = build_spec(
        "field",
        [RobotPlacement("leader", UAV_XY[0] + 2.0, UAV_XY[1] + 3.0, 0.4)],
        [ObstacleCfg(name="brick", center_m=(UAV_XY[0] - 4.0, UAV_XY[1] - 2.0))],
    )
    add_uav(spec, "uav1", [UAV_XY[0], UAV_XY[1], HEIGHT_M])
    add_fire(spec)
    path = tmp_path_factory.mktemp("onboard") / "scene.xml"
    save_scene(spec, path)
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    return path, model, data


def _camera_pose(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    cam = model.camera("uav1/down").id
    return data.cam_xpos[cam].copy(), data.cam_xmat[cam].reshape(3, 3).copy()


def _frames(scene, spread: FireSpread, t_place: float, n: int) -> list[tuple[float, object]]:
    """Capture every PERIOD_S for n frames; the fire exists from t_place on."""
    path, model, data = scene
    pos, rot = _camera_pose(model, data)
    out = []
    with OnboardCameras(path, WIDTH_PX, HEIGHT_PX) as cams:
        for k in range(n):
            t = k * PERIOD_S
            geoms = fire_geoms(spread, t if t >= t_place else spread.t_ignition_s - 1.0, front_width_m=0.5)
            image = cams.capture("uav1/down", data.qpos, data.mocap_pos, geoms)
            out.append((t, detect_fire(image, CAMERA, pos, rot)))
    return out


def test_a_fire_placed_in_the_footprint_is_found_in_the_next_frame_where_it_is(scene) -> None:
    centre = UAV_XY + [3.0, -4.0]
    spread = FireSpread(tuple(centre), 0.05, wind_m_s=2.0, wind_dir_rad=math.radians(60), t_ignition_s=-40.0)
    t_place = 0.53
    frames = _frames(scene, spread, t_place, 6)
    seen = [t for t, det in frames if det is not None]
    assert seen and seen[0] > t_place and seen[0] - t_place <= PERIOD_S
    assert all(t >= t_place for t in seen) and len(seen) == len([t for t, _ in frames if t >= t_place])
    det = frames[-1][1]
    px_m = (HEIGHT_M - 0.135) / CAMERA.focal_px  # the camera is 5 cm below the UAV's centre, 8.5 cm above it
    true_centre, a, b = spread.ellipse(frames[-1][0])
    np.testing.assert_allclose(det.centroid_m, true_centre, atol=2 * px_m)
    # every contour point within two pixels of the true perimeter (radially, in the ellipse's frame)
    u = np.array([math.cos(spread.wind_dir_rad), math.sin(spread.wind_dir_rad)])
    d = det.boundary_m - true_centre
    r = np.hypot(d @ u / a, d @ np.array([-u[1], u[0]]) / b)
    assert np.abs(r - 1).max() * min(a, b) < 2 * px_m


def test_a_fire_outside_the_footprint_and_the_robots_below_are_never_found(scene) -> None:
    half_w, half_h = (0.5 * x for x in CAMERA.ground_footprint_m(HEIGHT_M))
    spread = FireSpread((0.0, 0.0), 0.05, t_ignition_s=-20.0)  # a circle of radius 1 m at t = 0
    radius = spread.ellipse(0.0)[1]
    # image up is the UAV's +x: the footprint's half-height runs along x; put the fire 1 m beyond its edge
    outside = FireSpread((UAV_XY[0] + half_h + radius + 1.0, UAV_XY[1]), 0.05, t_ignition_s=-20.0)
    assert all(det is None for _, det in _frames(scene, outside, 0.0, 4))
    beside = FireSpread((UAV_XY[0], UAV_XY[1] + half_w + radius + 1.0), 0.05, t_ignition_s=-20.0)
    assert all(det is None for _, det in _frames(scene, beside, 0.0, 4))
