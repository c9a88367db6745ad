"""The mission's quadrotor (``models/uav``): it carries the values its flight controller assumes
(``controllers.aerial.quadrotor.QuadrotorParams``), stands level on its four feet, its rotors lag their commands by
the motors' time constant, hover thrust holds its weight, each rotor's drag torques the body the way its
spin says, and random rotor commands run 1 s without a MuJoCo warning alone and beside a QGV on the field."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from controllers.aerial.quadrotor import GRAVITY_M_S2, QuadrotorParams

UAV_DIR = Path(__file__).resolve().parents[2] / "models" / "uav"
P = QuadrotorParams()
MOTOR_TIME_CONSTANT_S = 1 / 15  # README: the Qball-X4 class's actuator bandwidth, 15 rad/s


@pytest.fixture(scope="module")
def scene() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(UAV_DIR / "scene.xml"))


def test_the_model_carries_the_controllers_values(scene: mujoco.MjModel) -> None:
    body = scene.body("body")
    assert body.mass[0] == pytest.approx(P.mass_kg)
    np.testing.assert_allclose(body.inertia, P.inertia_kg_m2)
    assert scene.opt.timestep == 0.001 and scene.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for i, ((x, y), sign) in enumerate(zip(P.rotor_xy_m, P.drag_sign), start=1):
        act = scene.actuator(f"rotor{i}")
        np.testing.assert_allclose(scene.site(f"rotor{i}").pos[:2], [x, y])
        assert np.hypot(x, y) == pytest.approx(0.2, abs=1e-6)  # the arm length
        np.testing.assert_allclose(act.gear, [0, 0, 1, 0, 0, sign * P.torque_per_thrust_m])
        np.testing.assert_allclose(act.ctrlrange, [0.0, P.max_thrust_n])
        assert act.dynprm[0] == pytest.approx(MOTOR_TIME_CONSTANT_S, rel=1e-3)
    assert 4 * P.max_thrust_n / (P.mass_kg * GRAVITY_M_S2) == pytest.approx(2.04, abs=0.01)  # thrust/weight


def test_stands_level_on_four_feet(scene: mujoco.MjModel) -> None:
    data = mujoco.MjData(scene)
    mujoco.mj_step(scene, data, nstep=1000)
    assert data.qpos[2] == pytest.approx(0.085, abs=1e-3)
    np.testing.assert_allclose(data.qpos[3:7], [1, 0, 0, 0], atol=1e-4)
    force, normals = np.zeros(6), {}
    for i in range(data.ncon):
        mujoco.mj_contactForce(scene, data, i, force)
        normals[scene.geom(data.contact.geom[i][1]).name] = force[0]
    assert set(normals) == {"foot_fl", "foot_fr", "foot_rl", "foot_rr"}
    weight = P.mass_kg * GRAVITY_M_S2
    assert sum(normals.values()) == pytest.approx(weight, rel=1e-3)
    assert all(n == pytest.approx(weight / 4, rel=0.05) for n in normals.values())


def test_rotor_thrust_lags_its_command_by_the_motor_time_constant(scene: mujoco.MjModel) -> None:
    data = mujoco.MjData(scene)
    data.ctrl[:] = 4.0
    n = round(MOTOR_TIME_CONSTANT_S / scene.opt.timestep)
    mujoco.mj_step(scene, data, nstep=n)
    np.testing.assert_allclose(data.act, 4.0 * (1 - np.exp(-1)), rtol=0.02)  # 63 % after one τ


def test_hover_thrust_holds_the_weight_and_drag_torques_the_body_by_spin(scene: mujoco.MjModel) -> None:
    data = mujoco.MjData(scene)
    data.qpos[2], data.act[:], data.ctrl[:] = 2.0, P.hover_thrust_n, P.hover_thrust_n
    mujoco.mj_step(scene, data, nstep=500)
    assert data.qvel[2] == pytest.approx(0.0, abs=1e-6)
    assert abs(data.qpos[2] - 2.0) < 1e-6
    # rotors 2 and 4 (clockwise) up, 1 and 3 down by the same amount: no net thrust, roll or pitch; yaw +
    mujoco.mj_resetData(scene, data)
    data.qpos[2] = 2.0
    delta = 0.5
    data.act[:] = data.ctrl[:] = P.hover_thrust_n + delta * np.array([-1, 1, -1, 1])
    mujoco.mj_forward(scene, data)
    yaw_acc = 4 * delta * P.torque_per_thrust_m / P.inertia_kg_m2[2]
    np.testing.assert_allclose(data.qacc[3:6], [0, 0, yaw_acc], atol=1e-9)
    assert data.qacc[2] == pytest.approx(0.0, abs=1e-9)


def _uav_beside_a_qgv(attach_robots) -> mujoco.MjModel:
    spec = attach_robots("field", {"leader": (0.0, 0.0, 0.0)})  # the scene builder's incantation (conftest)
    spec.attach(
        mujoco.MjSpec.from_file(str(UAV_DIR / "uav.xml")),
        frame=spec.worldbody.add_frame(pos=[1.0, 0, 0]),
        prefix="uav1/",
    )
    return spec.compile()


@pytest.mark.parametrize("where", ["scene", "field with a QGV"])
def test_random_rotor_commands_run_without_warnings(where: str, scene: mujoco.MjModel, attach_robots) -> None:
    model = scene if where == "scene" else _uav_beside_a_qgv(attach_robots)
    data = mujoco.MjData(model)
    rotors = [model.actuator(f"{'' if where == 'scene' else 'uav1/'}rotor{i}").id for i in range(1, 5)]
    commands = np.random.default_rng(7).uniform(0.0, 1.5 * P.max_thrust_n, size=(50, 4))  # beyond the range too
    for k in range(1000):
        data.ctrl[rotors] = commands[k // 20]
        mujoco.mj_step(model, data)
    assert {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(data.warning) if w.number} == {}
    assert np.all(np.isfinite(data.qpos))
    assert data.act[[model.actuator(r).actadr[0] for r in rotors]].max() <= P.max_thrust_n
