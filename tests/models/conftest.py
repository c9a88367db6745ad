"""Shared fixtures for the MuJoCo model tests: paths, the model generator, compiled models, and a
voltage-driven run of one robot that returns what the tests measure (speeds in the base frame, wheel
rates, contacts, MuJoCo warnings)."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
QGV_DIR = REPO / "models" / "qgv"
QGV_XML = QGV_DIR / "qgv.xml"
SCENE_XML = QGV_DIR / "scene.xml"
LAB_XML = REPO / "models" / "arenas" / "lab.xml"
FIELD_XML = REPO / "models" / "arenas" / "field.xml"
ARENAS = {"lab": LAB_XML, "field": FIELD_XML}

Pose = tuple[float, float, float]
"""Planar pose (x m, y m, yaw rad) of a robot's reference point q in the world."""
Volts = Callable[[float], Sequence[float]]
"""Voltage schedule: time (s) -> terminal voltages (V) of every actuator, in actuator order."""


PHYSICS_STEPS_S = (0.001, 0.002)
"""The robot file's physics step and the coarser one of large teams (``scenarios/scale_100.yaml``): the tests
of the robot's behaviour (motor, wheel–floor contact, slip, caster) run at both."""


@pytest.fixture(scope="session", params=PHYSICS_STEPS_S, ids=lambda dt: f"dt{dt * 1e3:g}ms")
def physics_step_s(request: pytest.FixtureRequest) -> float:
    """The physics step [s] a behaviour test's model is compiled with (each test runs at every step)."""
    return float(request.param)


@pytest.fixture(scope="session")
def physics_steps_s() -> tuple[float, ...]:
    """Every physics step the behaviour tests run at, the robot file's own first [s]."""
    return PHYSICS_STEPS_S


def _compiled(spec: mujoco.MjSpec, timestep_s: float) -> mujoco.MjModel:
    spec.option.timestep = timestep_s
    return spec.compile()


@pytest.fixture(scope="session")
def model_paths() -> dict[str, Path]:
    """MJCF files by short name: "qgv" (robot), "scene" (robot on a floor), "lab" and "field" (arenas)."""
    return {"qgv": QGV_XML, "scene": SCENE_XML, **ARENAS}


@pytest.fixture(scope="session")
def build_model() -> ModuleType:
    """``models/qgv/build_model.py`` imported as a module (it is a script, not a package)."""
    path = QGV_DIR / "build_model.py"
    spec = importlib.util.spec_from_file_location("qgv_build_model", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def qgv_spec() -> mujoco.MjSpec:
    """A fresh MjSpec of the robot file (editable; each test gets its own)."""
    return mujoco.MjSpec.from_file(str(QGV_XML))


@pytest.fixture(scope="session")
def qgv_model() -> mujoco.MjModel:
    """The robot file alone, compiled (no floor)."""
    return mujoco.MjModel.from_xml_path(str(QGV_XML))


@pytest.fixture(scope="session")
def scene_model(physics_step_s: float) -> mujoco.MjModel:
    """scene.xml: one robot on the default floor, at the test's physics step."""
    return _compiled(mujoco.MjSpec.from_file(str(SCENE_XML)), physics_step_s)


def _held_spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(QGV_XML))
    spec.delete(spec.joint("root"))  # base welded to the world; qgv.xml has no floor
    return spec


@pytest.fixture(scope="session")
def held_robot(physics_step_s: float) -> mujoco.MjModel:
    """The robot with its base fixed in the air (free joint removed, no floor): wheels spin freely; at the
    test's physics step."""
    return _compiled(_held_spec(), physics_step_s)


@pytest.fixture
def held_robot_with_timestep() -> Callable[[float], mujoco.MjModel]:
    """Factory: the held robot compiled with another physics timestep (s)."""

    def make(timestep_s: float) -> mujoco.MjModel:
        return _compiled(_held_spec(), timestep_s)

    return make


@pytest.fixture
def scene_with_floor(physics_step_s: float) -> Callable[[float], mujoco.MjModel]:
    """Factory: scene.xml whose floor imposes sliding friction ``mu`` on every contact with it, at the
    test's physics step.

    The robot's collision geoms carry priority 1, so a floor overrides them with priority 2; it then
    also governs solref/solimp, which it copies from the tyre (the recipe in models/qgv/README.md)."""

    def make(mu: float) -> mujoco.MjModel:
        spec = mujoco.MjSpec.from_file(str(SCENE_XML))
        floor, tyre = spec.geom("floor"), spec.geom("left_wheel_geom")
        floor.priority = 2
        floor.friction = [mu, 0.005, 0.0001]
        floor.solref, floor.solimp = tyre.solref, tyre.solimp
        return _compiled(spec, physics_step_s)

    return make


def attach(arena: str, poses: dict[str, Pose]) -> mujoco.MjSpec:
    """Arena ("lab" or "field") spec with one qgv.xml attached per entry of ``poses``, under the prefix
    ``name + "/"``.

    This is the incantation the scene builder uses: a frame per robot at its pose, then
    ``spec.attach(robot_spec, frame=frame, prefix=...)``."""
    spec = mujoco.MjSpec.from_file(str(ARENAS[arena]))
    for name, (x, y, yaw) in poses.items():
        frame = spec.worldbody.add_frame(pos=[x, y, 0.0], quat=[np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        spec.attach(mujoco.MjSpec.from_file(str(QGV_XML)), frame=frame, prefix=f"{name}/")
    return spec


@pytest.fixture
def attach_robots() -> Callable[[str, dict[str, Pose]], mujoco.MjSpec]:
    """Factory: ``attach(arena, {name: pose})`` -> MjSpec with the robots attached (see ``attach``)."""
    return attach


@pytest.fixture
def one_robot(physics_step_s: float) -> Callable[[str], tuple[mujoco.MjModel, str]]:
    """Factory: ``one_robot(scene)`` -> (model, robot name prefix) for scene in {"scene", "lab", "field"}:
    scene.xml as it is, or an arena with one robot attached as ``leader/`` at (0, 0, 0.3 rad); at the test's
    physics step."""

    def make(scene: str) -> tuple[mujoco.MjModel, str]:
        if scene == "scene":
            return _compiled(mujoco.MjSpec.from_file(str(SCENE_XML)), physics_step_s), ""
        return _compiled(attach(scene, {"leader": (0.0, 0.0, 0.3)}), physics_step_s), "leader/"

    return make


@dataclass(frozen=True)
class DriveLog:
    """One voltage-driven run of one robot of a model, sampled every physics step."""

    t_s: np.ndarray
    """Time since the command started, s, shape (n,)."""
    v_forward_m_s: np.ndarray
    """Velocity of point q along the base x axis, m/s."""
    v_lateral_m_s: np.ndarray
    """Velocity of point q along the base y axis, m/s."""
    yaw_rate_rad_s: np.ndarray
    """Yaw rate of the base about its own z axis (vertical when level), rad/s."""
    yaw_rad: np.ndarray
    """Heading of the base x axis in the world (unwrapped), rad."""
    wheel_rate_rad_s: np.ndarray
    """Drive-wheel joint rates (left, right), rad/s, shape (n, 2)."""
    current_a: np.ndarray
    """Armature currents of the robot's (left, right) motors, A, shape (n, 2)."""
    settled_pose: np.ndarray
    """Root free-joint qpos (x, y, z m; quaternion w, x, y, z) at the end of the settle phase."""
    settled_normal_n: dict[str, float]
    """Normal force on each of the robot's geoms in contact at the end of the settle phase (N), keyed by
    geom name without the robot prefix."""
    self_contacts: int
    """Contacts seen between two geoms of the same robot (same kinematic tree), summed over all steps."""
    warnings: dict[str, int]
    """MuJoCo warning counters that are non-zero at the end of the run."""

    def rim_speed_m_s(self, radius_m: float) -> np.ndarray:
        """Mean drive-wheel surface speed r·(ω_L + ω_R)/2, m/s, shape (n,)."""
        return radius_m * self.wheel_rate_rad_s.mean(axis=1)


def _normal_forces(model: mujoco.MjModel, data: mujoco.MjData, base: int, prefix: str) -> dict[str, float]:
    """Sum of contact normal forces (N) on each geom of the robot whose base body is ``base``."""
    force = np.zeros(6)
    normal: dict[str, float] = {}
    for i, contact in enumerate(data.contact[: data.ncon]):
        mujoco.mj_contactForce(model, data, i, force)
        for geom in contact.geom:
            if model.body_rootid[model.geom_bodyid[geom]] == base:
                name = model.geom(geom).name.removeprefix(prefix)
                normal[name] = normal.get(name, 0.0) + force[0]
    return normal


def drive(model: mujoco.MjModel, volts: Volts, duration_s: float, settle_s: float = 0.5, prefix: str = "") -> DriveLog:
    """Let robot ``prefix`` settle at 0 V for ``settle_s``, then apply ``volts(t)`` for ``duration_s``."""
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(round(settle_s / model.opt.timestep)))
    base = model.body(f"{prefix}base").id
    root_qpos = model.joint(f"{prefix}root").qposadr[0]
    settled_pose = data.qpos[root_qpos : root_qpos + 7].copy()
    settled_normal = _normal_forces(model, data, base, prefix)
    root_dof = model.joint(f"{prefix}root").dofadr[0]
    wheels = [model.joint(f"{prefix}{side}_wheel").dofadr[0] for side in ("left", "right")]
    currents = [model.actuator(f"{prefix}{side}_motor").actadr[0] for side in ("left", "right")]
    tree_of_geom = model.body_rootid[model.geom_bodyid]  # 0 for world geoms, else the robot's base
    n = int(round(duration_s / model.opt.timestep))
    rows = np.empty((n, 9))
    rot = np.empty(9)
    self_contacts = 0
    for k in range(n):
        data.ctrl[:] = volts(k * model.opt.timestep)
        mujoco.mj_step(model, data)
        mujoco.mju_quat2Mat(rot, data.qpos[root_qpos + 3 : root_qpos + 7])  # post-step orientation
        v_body = rot.reshape(3, 3).T @ data.qvel[root_dof : root_dof + 3]
        rows[k] = (
            k * model.opt.timestep,
            v_body[0],
            v_body[1],
            data.qvel[root_dof + 5],
            np.arctan2(rot[3], rot[0]),
            data.qvel[wheels[0]],
            data.qvel[wheels[1]],
            data.act[currents[0]],
            data.act[currents[1]],
        )
        trees = tree_of_geom[data.contact.geom[: data.ncon]]
        self_contacts += int(np.count_nonzero((trees[:, 0] == trees[:, 1]) & (trees[:, 0] != 0)))
    return DriveLog(
        t_s=rows[:, 0],
        v_forward_m_s=rows[:, 1],
        v_lateral_m_s=rows[:, 2],
        yaw_rate_rad_s=rows[:, 3],
        yaw_rad=np.unwrap(rows[:, 4]),
        wheel_rate_rad_s=rows[:, 5:7],
        current_a=rows[:, 7:9],
        settled_pose=settled_pose,
        settled_normal_n=settled_normal,
        self_contacts=self_contacts,
        warnings={mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number},
    )


@pytest.fixture
def run_drive() -> Callable[..., DriveLog]:
    """Factory: ``run_drive(model, volts, duration_s, settle_s=0.5, prefix="")`` -> DriveLog (``drive``)."""
    return drive
