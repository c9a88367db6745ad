"""The one source of the nominal QGV (``controllers.qgv``) against the model card (``models/qgv/README.md``)
and against the compiled MuJoCo model that the model builder generates from it."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from controllers import qgv

REPO = Path(__file__).resolve().parents[2]
CARD = (REPO / "models" / "qgv" / "README.md").read_text()
MOTOR = qgv.MotorModel()


def _card(label: str, index: int = 0) -> float:
    """The ``index``-th number in the value column of the model card's table row starting with ``label``."""
    row = next(line for line in CARD.splitlines() if line.startswith(f"| {label}"))
    value = row.split("|")[2]
    return float(re.findall(r"[-−]?\d+(?:\.\d+)?(?:e-?\d+)?", value)[index].replace("−", "-"))


@pytest.mark.parametrize(
    ("label", "index", "value"),
    [
        ("drive-wheel radius r", 0, qgv.WHEEL_RADIUS_M),
        ("wheel-to-wheel distance", 0, 2 * qgv.HALF_AXLE_M),
        ("caster swivel axis behind the axle", 0, qgv.CASTER_AXIS_BEHIND_Q_M),
        ("caster trail", 0, qgv.CASTER_TRAIL_M),
        ("armature resistance R_a", 0, MOTOR.resistance_ohm),
        ("torque constant k_t", 0, MOTOR.torque_const_nm_a),
        ("torque constant k_t", 1, MOTOR.back_emf_v_s_rad),
        ("inductance L_a", 0, MOTOR.inductance_h * 1e3),  # mH
        ("viscous friction b", 0, MOTOR.viscous_friction_nm_s),
        ("rotor inertia I_m", 0, MOTOR.rotor_inertia_kg_m2),
        ("gear ratio N", 0, qgv.GEAR_RATIO),
        ("battery voltage", 0, qgv.BATTERY_V),
        ("swivel damping", 0, qgv.CASTER_SWIVEL_DAMPING_NM_S),
    ],
)
def test_nominal_values_are_the_model_cards(label: str, index: int, value: float) -> None:
    assert _card(label, index) == pytest.approx(value, rel=1e-12)


@pytest.fixture(scope="module")
def robot() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(REPO / "models" / "qgv" / "qgv.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_compiled_drive_is_the_nominal_drive(robot: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    """Geometry, the <dcmotor> and the caster of the generated model equal the ground station's belief."""
    model, data = robot
    left, right = (data.xpos[model.body(f"{s}_wheel").id] for s in qgv.WHEELS)
    base = data.xpos[model.body("base").id]
    assert model.geom("left_wheel_geom").size[0] == pytest.approx(qgv.WHEEL_RADIUS_M, abs=1e-12)
    assert np.linalg.norm(left - right) / 2 == pytest.approx(qgv.HALF_AXLE_M, abs=1e-12)
    swivel = data.xpos[model.body("caster_swivel").id]
    caster = data.xpos[model.body("caster_wheel").id]
    assert base[0] - swivel[0] == pytest.approx(qgv.CASTER_AXIS_BEHIND_Q_M, abs=1e-12)
    assert swivel[0] - caster[0] == pytest.approx(qgv.CASTER_TRAIL_M, abs=1e-12)
    assert model.joint("caster_swivel").damping[0] == pytest.approx(qgv.CASTER_SWIVEL_DAMPING_NM_S)
    act = model.actuator("left_motor")
    assert act.gainprm[0] == pytest.approx(MOTOR.resistance_ohm)
    assert act.gainprm[1] == pytest.approx(np.sqrt(MOTOR.torque_const_nm_a * MOTOR.back_emf_v_s_rad))
    assert act.dynprm[0] == pytest.approx(MOTOR.inductance_h / MOTOR.resistance_ohm)
    assert model.actuator_damping[act.id] == pytest.approx(MOTOR.viscous_friction_nm_s)
    assert model.actuator_armature[act.id] == pytest.approx(MOTOR.rotor_inertia_kg_m2)
    assert act.gear[0] == pytest.approx(qgv.GEAR_RATIO)
    np.testing.assert_allclose(act.ctrlrange, [-qgv.BATTERY_V, qgv.BATTERY_V])


def test_compiled_mass_properties_are_the_nominal_ones(robot: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    """Total mass, the centre of mass behind q, the yaw inertia about it and a wheel's inertia about its
    axle, computed from the compiled bodies, equal the rounded values the diagnosis uses (0.5 %)."""
    model, data = robot
    base = model.body("base").id
    mass = model.body_subtreemass[base]
    com = data.subtree_com[base]
    izz = 0.0
    for b in range(1, model.nbody):
        rot = data.ximat[b].reshape(3, 3)
        inertia = rot @ np.diag(model.body_inertia[b]) @ rot.T
        d = data.xipos[b] - com
        izz += inertia[2, 2] + model.body_mass[b] * (d[0] ** 2 + d[1] ** 2)
    assert mass == pytest.approx(qgv.MASS_KG, rel=5e-3)
    assert data.xpos[base][0] - com[0] == pytest.approx(qgv.COM_BEHIND_Q_M, rel=5e-3)
    assert izz == pytest.approx(qgv.YAW_INERTIA_COM_KG_M2, rel=5e-3)
    wheel = model.body("left_wheel").id
    rot = data.ximat[wheel].reshape(3, 3)
    assert (rot @ np.diag(model.body_inertia[wheel]) @ rot.T)[1, 1] == pytest.approx(qgv.WHEEL_INERTIA_KG_M2, rel=5e-3)
