"""The arenas (OptiTrack lab, open field): geometry, cameras, physics options matching the robot's, and
robots attached with MjSpec under name prefixes that collide with each other and with the walls."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

N_OPTITRACK_CAMERAS = 24  # thesis §2.7.3
CAMERA_RING_RADIUS_M = 3.0
CAMERA_HEIGHT_M = 3.0


def _camera_axes(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    forward = -data.cam_xmat.reshape(-1, 3, 3)[:, :, 2]  # a MuJoCo camera looks along its -z axis
    return data.cam_xpos.copy(), forward


def _miss_distance(pos: np.ndarray, forward: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Distance (m) from ``target`` to each camera's optical axis."""
    to_target = target - pos
    along = np.einsum("ij,ij->i", to_target, forward)
    return np.linalg.norm(to_target - along[:, None] * forward, axis=1)


def test_lab_floor_walls_and_no_robot(model_paths) -> None:
    model = mujoco.MjModel.from_xml_path(str(model_paths["lab"]))
    floor = model.geom("floor")
    assert floor.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    np.testing.assert_allclose(floor.size[:2], [3.0, 3.0])  # 6 x 6 m
    for wall in ("wall_east", "wall_west", "wall_north", "wall_south"):
        geom = model.geom(wall)
        top = model.body(wall).pos[2] + geom.size[2]
        assert 0.05 <= top <= 0.2, "low boundary wall"
        assert geom.contype[0] and geom.conaffinity[0], "robots bump into it"
    assert model.njnt == 0 and model.nu == 0


def test_lab_has_24_optitrack_cameras_on_a_ceiling_ring_aimed_at_the_centre(model_paths) -> None:
    model = mujoco.MjModel.from_xml_path(str(model_paths["lab"]))
    names = [f"optitrack_cam_{i:02d}" for i in range(N_OPTITRACK_CAMERAS)]
    ids = np.array([model.camera(name).id for name in names])
    pos, forward = _camera_axes(model)
    pos, forward = pos[ids], forward[ids]
    np.testing.assert_allclose(pos[:, 2], CAMERA_HEIGHT_M, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(pos[:, :2], axis=1), CAMERA_RING_RADIUS_M, atol=1e-9)
    bearings = np.sort(np.mod(np.degrees(np.arctan2(pos[:, 1], pos[:, 0])), 360.0))
    np.testing.assert_allclose(np.diff(bearings), 360.0 / N_OPTITRACK_CAMERAS, atol=1e-6)
    assert _miss_distance(pos, forward, np.zeros(3)).max() < 1e-6
    np.testing.assert_array_equal(model.cam_resolution[ids], [[640, 480]] * N_OPTITRACK_CAMERAS)
    overview_pos, overview_fwd = (a[model.camera("overview").id][None] for a in _camera_axes(model))
    assert _miss_distance(overview_pos, overview_fwd, np.zeros(3))[0] < 1e-3


def test_field_is_a_200_m_open_floor(model_paths) -> None:
    model = mujoco.MjModel.from_xml_path(str(model_paths["field"]))
    floor = model.geom("floor")
    assert floor.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    np.testing.assert_allclose(floor.size[:2], [100.0, 100.0])
    assert model.ngeom == 1 and model.njnt == 0
    pos, forward = _camera_axes(model)
    assert (
        _miss_distance(pos[[model.camera("overview").id]], forward[[model.camera("overview").id]], np.zeros(3))[0]
        < 1e-3
    )


@pytest.mark.parametrize("arena", ["lab", "field"])
def test_arena_options_match_the_robot(arena: str, model_paths) -> None:
    arena_spec = mujoco.MjSpec.from_file(str(model_paths[arena]))
    robot_spec = mujoco.MjSpec.from_file(str(model_paths["qgv"]))
    for field in ("timestep", "integrator", "cone", "impratio"):
        assert getattr(arena_spec.option, field) == getattr(robot_spec.option, field), field
    assert arena_spec.compiler.autolimits and robot_spec.compiler.autolimits
    assert arena_spec.compiler.degree == robot_spec.compiler.degree
    model = arena_spec.compile()
    floor_material = model.geom_matid[model.geom("floor").id]
    assert model.mat_reflectance[floor_material] == 0.0
    assert model.mat_texid[floor_material, mujoco.mjtTextureRole.mjTEXROLE_RGB] >= 0


@pytest.mark.parametrize("arena", ["lab", "field"])
def test_two_robots_attach_with_prefixed_names(arena: str, attach_robots) -> None:
    spec = attach_robots(arena, {"leader": (0.0, 0.0, 0.0), "f1": (-1.0, 0.5, 0.5)})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # MuJoCo reports an option conflict as a UserWarning at compile
        model = spec.compile()
    for robot in ("leader", "f1"):
        for body in ("base", "left_wheel", "right_wheel", "caster_swivel", "caster_wheel"):
            model.body(f"{robot}/{body}")
        for joint in ("root", "left_wheel", "right_wheel", "caster_swivel", "caster_wheel"):
            model.joint(f"{robot}/{joint}")
        for name in ("left_wheel_geom", "right_wheel_geom", "caster_wheel_geom", "chassis_geom"):
            model.geom(f"{robot}/{name}")
        model.site(f"{robot}/ref")
        assert model.joint(model.actuator(f"{robot}/left_motor").trnid[0]).name == f"{robot}/left_wheel"
    assert model.nu == 4 and model.na == 4
    np.testing.assert_allclose(model.body("f1/base").pos, [-1.0, 0.5, 0.078], atol=1e-12)
    assert model.nexclude == 2, "each robot keeps its own self-collision exclude"


def test_robots_collide_with_each_other_and_with_walls(attach_robots) -> None:
    """Two robots driven head-on stop against each other's bumpers; a robot driven into the east wall
    stops at it. Bumper fronts are 0.10 m ahead of q, so q-to-q stays above 0.2 m."""
    model = attach_robots("lab", {"leader": (0.0, 0.0, 0.0), "f1": (0.8, 0.0, np.pi), "f2": (2.2, 1.5, 0.0)}).compile()
    data = mujoco.MjData(model)
    data.ctrl[:] = 4.0
    q = {r: model.body(f"{r}/base").id for r in ("leader", "f1", "f2")}
    tree = model.body_rootid[model.geom_bodyid]
    robot_pair_contacts = 0
    min_gap = np.inf
    for _ in range(3000):
        mujoco.mj_step(model, data)
        pairs = tree[data.contact.geom[: data.ncon]]
        robot_pair_contacts += int(
            np.count_nonzero(np.isin(pairs, [q["leader"], q["f1"]]).all(axis=1) & (pairs[:, 0] != pairs[:, 1]))
        )
        min_gap = min(min_gap, np.linalg.norm(data.xpos[q["leader"]] - data.xpos[q["f1"]]))
    assert robot_pair_contacts > 0
    assert min_gap > 0.19
    wall_face_x = model.body("wall_east").pos[0] - model.geom("wall_east").size[0]
    assert data.xpos[q["f2"]][0] < wall_face_x - 0.09, "f2's bumper rests against the wall"
    assert all(w.number == 0 for w in data.warning)
