"""The two plants: exact unicycle integration, physics against kinematics, every scene stable."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from twin.physics.plant import DriveGeometry, KinematicPlant, MujocoPlant
from twin.physics.scene import RobotPlacement, build_scene, build_spec, compile_model
from twin.scenario import SCENARIO_DIR, load_scenario


def _model(names=("leader",), arena="lab"):
    placements = [RobotPlacement(n, 0.5 * i, 0.0, 0.0) for i, n in enumerate(names)]
    return compile_model(build_spec(arena, placements))


def test_kinematic_plant_integrates_the_unicycle_exactly() -> None:
    """Constant wheel voltages → a circular arc of radius v/ω (eq. 2.4), matched by fine Euler steps."""
    model = _model()
    geo = DriveGeometry.from_model(model, "leader")
    plant = KinematicPlant(model, ["leader"], np.array([[0.0, 0.0, 0.3]]))
    volts = np.array([2.0, 4.0])
    plant.set_volts(0, volts)
    plant.advance(2000)  # 2 s in one exact step
    ws = geo.steady_wheel_speed(volts)
    v = geo.wheel_radius_m * ws.mean()
    w = geo.wheel_radius_m * (ws[1] - ws[0]) / (2 * geo.half_axle_m)
    x = y = 0.0
    th = 0.3
    dt = 1e-5
    for _ in range(200000):
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
    pose = plant.poses()[0]
    assert pose[0] == pytest.approx(x, abs=2e-5) and pose[1] == pytest.approx(y, abs=2e-5)
    assert pose[3] == pytest.approx(th, abs=1e-6)
    # the arc's radius is v/ω
    assert np.hypot(*plant.velocities()[0, :2]) / plant.velocities()[0, 2] == pytest.approx(v / w)


def test_dc_motor_steady_speed_is_the_motor_equation() -> None:
    """ω = K·V / (R·b + K²) / G from the model's own dcmotor parameters (eqs. 4.3–4.4 at rest)."""
    geo = DriveGeometry.from_model(_model(), "leader")
    assert geo.motor_const == pytest.approx(0.0235) and geo.resistance_ohm == pytest.approx(2.06)
    k, r, b, g = geo.motor_const, geo.resistance_ohm, geo.motor_damping_nms, geo.gear
    assert geo.steady_wheel_speed(12.0) == pytest.approx(k * 12 / (r * b + k * k) / g)
    assert geo.wheel_radius_m * geo.steady_wheel_speed(12.0) == pytest.approx(
        0.99, abs=0.02
    )  # docs/decisions.md, "drive"


@pytest.mark.parametrize("plant_kind", ["mujoco", "kinematic"])
def test_spin_in_place_yaw_rate_matches_eq_2_5(plant_kind: str, tmp_path) -> None:
    """Opposite duties: the body turns at r(ω_R − ω_L)/(2h) about q, which hardly moves."""
    from twin.outputs.runlog import table_columns
    from twin.run.runner import run_scenario

    scn, path = load_scenario("spin_in_place", {"plant": plant_kind})
    run_dir = run_scenario(scn, path, tmp_path).run_dir
    truth = table_columns(run_dir, "truth", "leader")
    steady = (truth["t"] > 3.0) & (truth["t"] < 6.0)
    r, h = 0.078, 0.20
    predicted = r * (truth["wheel_speed_right"] - truth["wheel_speed_left"]) / (2 * h)
    # physics: the caster scrubs and the tyres creep, so allow 10 % on the yaw rate from the measured
    # wheel speeds; kinematics is exact
    tol = 0.10 if plant_kind == "mujoco" else 1e-9
    assert np.median(truth["wz"][steady]) == pytest.approx(np.median(predicted[steady]), rel=tol)
    drift = np.hypot(truth["x"][steady] - truth["x"][steady][0], truth["y"][steady] - truth["y"][steady][0])
    assert drift.max() < (0.03 if plant_kind == "mujoco" else 1e-9)


def test_straight_line_at_low_pwm_matches_the_unicycle(tmp_path) -> None:
    """Equal low duty: the physics robot drives straight at r·ω of its wheels, like the unicycle."""
    from twin.outputs.runlog import table_columns
    from twin.run.runner import run_scenario

    scn, path = load_scenario("openloop_step", {"duration_s": 4.0})
    truth = table_columns(run_scenario(scn, path, tmp_path).run_dir, "truth", "leader")
    steady = (truth["t"] > 2.5) & (truth["t"] < 4.0)  # duty 0.2 on both wheels from t = 1 s
    wheel_surface = 0.078 * (truth["wheel_speed_left"] + truth["wheel_speed_right"]) / 2
    assert np.median(truth["v"][steady]) == pytest.approx(np.median(wheel_surface[steady]), rel=0.02)
    assert np.abs(truth["yaw"][steady]).max() < math.radians(0.5)  # no heading drift
    assert np.abs(truth["y"][steady]).max() < 0.005


@pytest.mark.parametrize("scenario", sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml")))
def test_every_scenario_scene_runs_1s_of_random_pwm_without_warning(scenario: str) -> None:
    scn, _ = load_scenario(scenario)
    model = compile_model(build_scene(scn))
    plant = MujocoPlant(model, scn.robot_names, scn.obstacles)
    rng = np.random.default_rng(0)
    for _ in range(20):  # 1 s in control periods of 50 ms
        for i in range(plant.n_robots):
            plant.set_volts(i, rng.uniform(-12, 12, 2))
        plant.advance(50)
    assert plant.warnings == 0
    assert all(w.number == 0 for w in plant.data.warning)
    assert np.isfinite(plant.data.qpos).all()


def test_two_robots_are_attached_with_prefixes_and_collide() -> None:
    """Robots are separate prefixed subtrees; driving one into the other is a collision episode."""
    model = compile_model(
        build_spec("lab", [RobotPlacement("leader", 0.0, 0.0, 0.0), RobotPlacement("f1", 1.2, 0.0, math.pi)])
    )
    assert model.joint("f1/left_wheel").id != model.joint("leader/left_wheel").id
    plant = MujocoPlant(model, ["leader", "f1"])
    episodes = []
    for _ in range(300):
        plant.set_volts(0, np.array([4.0, 4.0]))
        plant.set_volts(1, np.array([4.0, 4.0]))
        plant.advance(10)
        episodes += [(e.a, e.b) for e in plant.contacts(plant.time).started]
    assert ("f1", "leader") in episodes
    assert episodes.count(("f1", "leader")) == 1  # one episode while they push against each other


def test_saved_scene_reloads_with_the_same_model(tmp_path) -> None:
    from twin.physics.scene import save_scene

    scn, _ = load_scenario("ch3_sim1_infinity")
    spec = build_scene(scn)
    model = compile_model(spec)
    save_scene(spec, tmp_path / "scene.xml")
    again = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    assert (again.nbody, again.ngeom, again.nu, again.nmesh) == (model.nbody, model.ngeom, model.nu, model.nmesh)
    assert np.allclose(again.body_mass, model.body_mass)


def test_tyre_friction_override_reaches_the_contact() -> None:
    """A full-voltage launch slips on μ = 0.3 (surface speed ≫ body speed) but not at the default μ."""

    def slip_ratio(mu: float | None) -> float:
        model = compile_model(build_spec("field", [RobotPlacement("leader", 0, 0, 0)], tyre_floor_friction=mu))
        plant = MujocoPlant(model, ["leader"])
        plant.set_volts(0, np.array([12.0, 12.0]))
        plant.advance(150)
        surface = 0.078 * plant.wheel_speeds()[0].mean()
        return (surface - plant.velocities()[0, 0]) / surface

    assert slip_ratio(0.3) > 0.10
    assert slip_ratio(None) < slip_ratio(0.3)


def test_a_contact_lasting_a_single_millisecond_is_counted() -> None:
    """A box that touches the robot's chassis for one 1 ms physics step between two 10 ms exposures: the
    exposure after it sees no contact, the per-step contact sensors do (one episode of 1 ms)."""
    from twin.physics.contacts import ContactMonitor
    from twin.physics.scene import add_contact_sensors
    from twin.scenario import ObstacleCfg

    box = ObstacleCfg(name="box", center_m=(3.0, 0.0), velocity_m_s=(0.1, 0.0))
    spec = build_spec("lab", [RobotPlacement("leader", 0.0, 0.0, 0.0)], [box])
    add_contact_sensors(spec, ["leader"], nsample=10)
    model = compile_model(spec)
    data = mujoco.MjData(model)
    monitor = ContactMonitor(model, ["leader"])
    mocap = model.body("obstacle/box").mocapid[0]
    away, touching = np.array([3.0, 0.0, 0.25]), np.array([0.10 + 0.5 - 0.002, 0.0, 0.25])  # 2 mm into the chassis
    data.mocap_pos[mocap] = away
    reports = []
    for step in range(30):
        data.mocap_pos[mocap] = touching if step == 13 else away
        mujoco.mj_step(model, data)
        if (step + 1) % 10 == 0:
            assert data.ncon == 0 or all("obstacle" not in model.geom(int(g)).name for g in data.contact.geom.ravel())
            reports.append(monitor.update(data, round(data.time, 9)))
    assert [len(r.started) for r in reports] == [0, 1, 0] and [len(r.ended) for r in reports] == [0, 1, 0]
    ep = reports[1].started[0]
    assert (ep.a, ep.b) == ("leader", "obstacle/box") and ep.t_start == pytest.approx(0.013)
    assert ep.t_end - ep.t_start == pytest.approx(0.001) and ep.max_force_n > 0 and ep.max_depth_m > 0
