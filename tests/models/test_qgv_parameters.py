"""The compiled QGV model carries the thesis's geometry (§2.7.1) and motor (Table 4.1), read back from
MjModel, plus the derived quantities the model card quotes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

WHEEL_RADIUS_M = 0.078  # thesis §2.7.1
AXLE_LENGTH_M = 0.40  # thesis §2.7.1
CASTER_OFFSET_M = 0.30  # thesis §2.7.1
R_OHM, K_NM_PER_A, L_H = 2.06, 0.0235, 0.238e-3  # thesis Table 4.1
B_NMS, I_M_KGM2 = 3.5077e-6, 1.07e-7  # thesis Table 4.1 (1.07 g·cm²)
GEAR, BATTERY_V = 40.0, 12.0  # assumptions (model card)


def _world_pos(model: mujoco.MjModel, body: str) -> np.ndarray:
    """World position (m) of a body's frame in the compiled pose."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data.xpos[model.body(body).id].copy()


def _site_pos(model: mujoco.MjModel, site: str) -> np.ndarray:
    """World position (m) of a site in the compiled pose."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data.site_xpos[model.site(site).id].copy()


def test_wheels_radius_spacing_and_axes(qgv_model: mujoco.MjModel) -> None:
    left, right = _world_pos(qgv_model, "left_wheel"), _world_pos(qgv_model, "right_wheel")
    base = _world_pos(qgv_model, "base")
    for side in ("left", "right"):
        geom = qgv_model.geom(f"{side}_wheel_geom")
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_CYLINDER
        assert geom.size[0] == pytest.approx(WHEEL_RADIUS_M, abs=1e-12)
        joint = qgv_model.joint(f"{side}_wheel")
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(joint.axis, [0.0, 1.0, 0.0])
    assert np.linalg.norm(left - right) == pytest.approx(AXLE_LENGTH_M, abs=1e-12)
    # q is the axle midpoint at wheel-centre height, and the robot stands with its wheels on z = 0.
    np.testing.assert_allclose((left + right) / 2.0, base, atol=1e-12)
    assert base[2] == pytest.approx(WHEEL_RADIUS_M, abs=1e-12)
    np.testing.assert_allclose(_site_pos(qgv_model, "ref"), base, atol=1e-12)


def test_caster_behind_axle_with_trail_and_touching_floor(qgv_model: mujoco.MjModel) -> None:
    base = _world_pos(qgv_model, "base")
    swivel, wheel = _world_pos(qgv_model, "caster_swivel"), _world_pos(qgv_model, "caster_wheel")
    assert base[0] - swivel[0] == pytest.approx(CASTER_OFFSET_M, abs=1e-12)
    assert swivel[1] == pytest.approx(base[1], abs=1e-12)
    np.testing.assert_allclose(qgv_model.joint("caster_swivel").axis, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(qgv_model.joint("caster_wheel").axis, [0.0, 1.0, 0.0])
    assert swivel[0] - wheel[0] > 0.0, "the caster wheel trails behind its swivel axis"
    caster_radius = qgv_model.geom("caster_wheel_geom").size[0]
    assert 0.03 <= caster_radius <= 0.04
    # All three wheels touch z = 0 in the compiled pose: the chassis stands level.
    assert wheel[2] - caster_radius == pytest.approx(0.0, abs=1e-12)
    assert qgv_model.dof_damping[qgv_model.joint("caster_swivel").dofadr[0]] > 0.0


@pytest.mark.parametrize("side", ["left", "right"])
def test_dcmotor_carries_table_4_1(qgv_model: mujoco.MjModel, side: str) -> None:
    act = qgv_model.actuator(f"{side}_motor")
    assert act.dyntype[0] == mujoco.mjtDyn.mjDYN_DCMOTOR
    assert qgv_model.joint(act.trnid[0]).name == f"{side}_wheel"
    # What MuJoCo stores for <dcmotor>: gainprm = (R, K, ...), dynprm[0] = L/R, damping and armature
    # on the motor side of the gear.
    assert act.gainprm[0] == pytest.approx(R_OHM, rel=1e-12)
    assert act.gainprm[1] == pytest.approx(K_NM_PER_A, rel=1e-12)
    assert act.dynprm[0] == pytest.approx(L_H / R_OHM, rel=1e-6)
    assert qgv_model.actuator_damping[act.id] == pytest.approx(B_NMS, rel=1e-12)
    assert qgv_model.actuator_armature[act.id] == pytest.approx(I_M_KGM2, rel=1e-12)
    assert act.gear[0] == pytest.approx(GEAR)
    assert act.ctrllimited[0]
    np.testing.assert_allclose(act.ctrlrange, [-BATTERY_V, BATTERY_V])
    assert qgv_model.actuator_actnum[act.id] == 1, "one activation: the armature current"


def test_derived_motor_figures(qgv_model: mujoco.MjModel, build_model) -> None:
    act = qgv_model.actuator("left_motor")
    r_ohm, k = act.gainprm[0], act.gainprm[1]
    b, gear = qgv_model.actuator_damping[act.id], act.gear[0]
    radius = qgv_model.geom("left_wheel_geom").size[0]
    no_load_rim_speed = k * BATTERY_V / (r_ohm * b + k * k) / gear * radius
    assert no_load_rim_speed == pytest.approx(0.99, abs=0.01)  # model card: ~0.99 m/s at 12 V
    assert no_load_rim_speed > 0.5, "above the 0.5 m/s the controllers command (thesis Table 5.1)"
    stall_force = k * BATTERY_V / r_ohm * gear / radius
    assert stall_force == pytest.approx(70.2, abs=0.1)
    assert stall_force == pytest.approx(build_model.stall_force_per_wheel_n(), rel=1e-12)
    assert no_load_rim_speed / radius == pytest.approx(build_model.no_load_wheel_speed_rad_s(BATTERY_V), rel=1e-12)


def test_total_mass_of_a_heavy_research_platform(qgv_model: mujoco.MjModel) -> None:
    assert 10.0 <= qgv_model.body_subtreemass[qgv_model.body("base").id] <= 14.0


def test_names_and_classes_the_code_relies_on(qgv_spec: mujoco.MjSpec) -> None:
    spec = qgv_spec
    for cls in ("qgv", "visual", "collision", "wheel", "caster"):
        assert spec.find_default(cls) is not None, cls
    model = spec.compile()
    assert model.joint("root").type[0] == mujoco.mjtJoint.mjJNT_FREE
    for name in ("left_wheel_geom", "right_wheel_geom", "caster_wheel_geom", "chassis_geom"):
        geom = model.geom(name)
        assert (geom.contype[0], geom.conaffinity[0], geom.group[0]) == (1, 1, 3), name
    visual = [i for i in range(model.ngeom) if model.geom_group[i] == 2]
    assert visual and all(model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0 for i in visual)
    assert model.opt.timestep == 0.001
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
