"""Each hardware value has the physical effect it should (``twin.scenario.hardware``,
``twin.physics.hardware``): a heavier robot accelerates less (F = m·a), a sagging battery gives lower
terminal volts under load (V = E − R_int·I), a lossy gearbox and wheel friction lower the free-wheel speed
as the motor equations predict, a mis-calibrated rigid body reports another point as q."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from controllers.qgv import GEAR_RATIO, WHEEL_INERTIA_KG_M2, WHEEL_RADIUS_M
from twin.lab.motor_driver import MotorDriver, MotorDriverParams
from twin.outputs.runlog import table_columns
from twin.physics.hardware import apply_hardware, robot_mass_kg
from twin.physics.plant import FRAME_LAYOUT, MujocoPlant
from twin.physics.scene import ROBOT_FILE, RobotPlacement, build_spec, compile_model
from twin.run.runner import run_scenario
from twin.scenario import HardwareCfg, ScenarioError, load_scenario


def _held(hw: HardwareCfg) -> mujoco.MjModel:
    """The robot's base welded in the air, its hardware written in: the wheels spin freely."""
    spec = mujoco.MjSpec.from_file(str(ROBOT_FILE))
    for mesh in spec.meshes:
        mesh.file = str((ROBOT_FILE.parent / spec.meshdir / mesh.file).resolve())
    spec.delete(spec.joint("root"))
    apply_hardware(spec, hw)
    return spec.compile()


@pytest.mark.parametrize("efficiency", [1.0, 0.8])
def test_a_lossy_gearbox_and_wheel_friction_lower_the_free_wheel_speed_as_predicted(efficiency: float) -> None:
    """Steady state: η·K·N·(V − K·N·ω)/R = (b·N² + c)·ω + τ_c, so ω = (η·K·N·V/R − τ_c)/(η·K²N²/R + b·N² + c)."""
    nominal = _held(HardwareCfg())
    coulomb, viscous, volts = 0.05, 0.002, 6.0
    model = _held(
        HardwareCfg(gear_efficiency=efficiency, wheel_coulomb_friction_nm=coulomb, wheel_viscous_friction_nm_s=viscous)
    )
    data = mujoco.MjData(model)
    data.ctrl[:] = volts
    mujoco.mj_step(model, data, nstep=1500)
    act = nominal.actuator("left_motor")
    r_ohm, k, b = act.gainprm[0], act.gainprm[1], nominal.actuator_damping[act.id]
    n = GEAR_RATIO
    expected = (efficiency * k * n * volts / r_ohm - coulomb) / (efficiency * (k * n) ** 2 / r_ohm + b * n**2 + viscous)
    for side in ("left", "right"):
        omega = data.qvel[model.joint(f"{side}_wheel").dofadr[0]]
        assert omega == pytest.approx(expected, rel=0.02)
    free = mujoco.MjData(nominal)
    free.ctrl[:] = volts
    mujoco.mj_step(nominal, free, nstep=1500)
    assert omega < free.qvel[nominal.joint("left_wheel").dofadr[0]]


def _launch(mass_kg: float, volts: float = 3.0) -> tuple[float, float]:
    """(measured, predicted) forward acceleration [m/s²] of a robot of ``mass_kg`` 20–60 ms after ``volts``
    are applied from rest: m_eff·a = Σ (K·N·I − b·N²·ω)/r, m_eff = m + 2·(J_wheel + N²·J_rotor)/r²."""
    model = compile_model(build_spec("lab", [RobotPlacement("leader", 0.0, 0.0, 0.0, HardwareCfg(mass_kg=mass_kg))]))
    plant = MujocoPlant(model, ["leader"], [])
    plant.advance(300)  # settle on the wheels
    plant.set_volts(0, np.array([volts, volts]))
    frames = []
    for _ in range(60):
        plant.advance(1)
        frames.append(plant.frame()[0].copy())
    f = np.array(frames)
    v = f[:, FRAME_LAYOUT["lin_vel"]][:, 0]
    window = slice(20, 60)
    measured = np.polyfit(np.arange(60)[window] * 1e-3, v[window], 1)[0]
    act = model.actuator("leader/left_motor")
    k, b, n, rotor = act.gainprm[1], model.actuator_damping[act.id], GEAR_RATIO, model.actuator_armature[act.id]
    current, omega = f[window, FRAME_LAYOUT["current"]], f[window, FRAME_LAYOUT["wheel_speed"]]
    force = np.mean(np.sum(k * n * current - b * n**2 * omega, axis=1)) / WHEEL_RADIUS_M
    m_eff = robot_mass_kg_of(model) + 2.0 * (WHEEL_INERTIA_KG_M2 + n**2 * rotor) / WHEEL_RADIUS_M**2
    return measured, force / m_eff


def robot_mass_kg_of(model: mujoco.MjModel) -> float:
    return float(model.body_subtreemass[model.body("leader/base").id])


def test_a_heavier_robot_accelerates_less_as_f_equals_m_a() -> None:
    nominal, heavy = _launch(11.4), _launch(16.0)
    for measured, predicted in (nominal, heavy):
        assert measured == pytest.approx(predicted, rel=0.05)
    assert heavy[0] < nominal[0]  # less than by the mass ratio: slower, the motors draw more current


def _com(hw: HardwareCfg) -> tuple[float, np.ndarray]:
    """(total mass [kg], centre of mass [m] relative to q at rest) of the robot with ``hw``."""
    spec = mujoco.MjSpec.from_file(str(ROBOT_FILE))
    for mesh in spec.meshes:
        mesh.file = str((ROBOT_FILE.parent / spec.meshdir / mesh.file).resolve())
    apply_hardware(spec, hw)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base = model.body("base").id
    return robot_mass_kg(spec), data.subtree_com[base] - data.xpos[base]


def test_mass_and_payload_set_the_robot_and_its_centre_of_mass() -> None:
    """A 2 kg payload 0.2 m behind and 0.2 m above q on a 13 kg robot: 15 kg, and the centre of mass moves
    to the mass-weighted mean of the robot's and the payload's (the lever rule)."""
    mass, com = _com(HardwareCfg(mass_kg=13.0, payload_kg=2.0, payload_offset_m=(-0.2, 0.0, 0.2)))
    bare_mass, bare_com = _com(HardwareCfg(mass_kg=13.0))
    assert (mass, bare_mass) == (pytest.approx(15.0), pytest.approx(13.0))
    expected = (13.0 * bare_com + 2.0 * np.array([-0.2, 0.0, 0.2])) / 15.0
    assert com == pytest.approx(expected, abs=1e-9)


def test_the_battery_sags_with_the_current_it_delivers() -> None:
    """V_s = E − R_int·Σ d_i·I_i; each motor gets d·V_s (driver unit), and lower volts under load."""
    driver = MotorDriver(MotorDriverParams(battery_v=12.0, internal_resistance_ohm=0.3))
    volts = driver.volts(np.array([0.5, 0.8]), 0.0, np.array([2.0, 3.0]))
    supply = 12.0 - 0.3 * (0.5 * 2.0 + 0.8 * 3.0)
    assert volts == pytest.approx([0.5 * supply, 0.8 * supply])
    assert MotorDriver(MotorDriverParams()).volts(np.array([0.5, 0.8]), 0.0, np.array([2.0, 3.0])) == pytest.approx(
        [6.0, 9.6]
    )


def _openloop(tmp_path: Path, hardware: dict, sensors: str = "ideal", duration_s: float = 2.0) -> Path:
    raw = {
        "id": "hw",
        "description": "hardware",
        "duration_s": duration_s,
        "sensors": sensors,
        "hardware": hardware,
        "robots": [
            {
                "name": "leader",
                "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 30.0},
                "controller": {"type": "openloop", "steps": [{"t_s": 0.0, "duty": [0.6, 0.6]}]},
            }
        ],
    }
    path = tmp_path / "hw.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_in_a_run_the_motors_get_the_sagging_supply(tmp_path: Path) -> None:
    scn, p = load_scenario(str(_openloop(tmp_path, {"battery_internal_resistance_ohm": 0.3, "battery_v": 12.6})))
    run_dir = run_scenario(scn, p, tmp_path / "runs", plots=False).run_dir
    m = table_columns(run_dir, "motors", "leader")
    on = np.flatnonzero(m["t"] > 0.1)[1:]  # volts at an exposure: set at the previous one with its currents
    supply = 12.6 - 0.3 * 0.6 * (m["current_left"][on - 1] + m["current_right"][on - 1])
    assert m["volts_left"][on] == pytest.approx(0.6 * supply, rel=1e-9)
    assert np.all(m["volts_left"][on] < 0.6 * 12.6) and m["current_left"][on].min() > 0.0
    resolved = yaml.safe_load((run_dir / "scenario.yaml").read_text())["robots"][0]["hardware"]
    assert resolved["battery_internal_resistance_ohm"] == 0.3 and resolved["mass_kg"] == 11.4


def test_a_mis_calibrated_rigid_body_reports_its_pivot_as_q(tmp_path: Path) -> None:
    scn, p = load_scenario(str(_openloop(tmp_path, {"mocap_offset_m": [0.05, -0.02]}, duration_s=1.0)))
    run_dir = run_scenario(scn, p, tmp_path / "runs", plots=False).run_dir
    truth, mocap = table_columns(run_dir, "truth", "leader"), table_columns(run_dir, "mocap", "leader")
    c, s = np.cos(truth["yaw"]), np.sin(truth["yaw"])
    assert mocap["x"] - truth["x"] == pytest.approx(0.05 * c + 0.02 * s, abs=1e-12)
    assert mocap["y"] - truth["y"] == pytest.approx(0.05 * s - 0.02 * c, abs=1e-12)


def test_a_robots_keys_override_the_team_default_and_bad_values_are_named(tmp_path: Path) -> None:
    path = _openloop(tmp_path, {"mass_kg": 13.0, "battery_v": 11.5})
    raw = yaml.safe_load(path.read_text())
    raw["robots"][0]["hardware"] = {"battery_v": 12.4}
    path.write_text(yaml.safe_dump(raw))
    scn, _ = load_scenario(str(path))
    hw = scn.hardware_of("leader")
    assert (hw.mass_kg, hw.battery_v, hw.gear_efficiency) == (13.0, 12.4, 1.0)
    raw["robots"][0]["hardware"] = {"gear_efficiency": 1.2}
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ScenarioError, match=r"robots\.0\.hardware\.gear_efficiency: value 1\.2"):
        load_scenario(str(path))
    assert math.isclose(HardwareCfg().mass_kg, 11.4)
