"""Floor contact of the QGV, at the robot file's 1 ms step and at the 2 ms of large teams (conftest): it stands
level on three wheels, runs warning-free in every scene, rolls without slip under gentle commands, slips on
full-voltage launches on a slippery floor, drives straight, turns on the spot at the kinematic yaw rate within
the tyre-scrub bound, and drives at 2 ms as at 1 ms."""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
import pytest

HALF_AXLE_M = 0.20  # h of thesis eq. 2.5 (§2.7.1)
RANDOM_COMMAND_PERIOD_S = 0.02


def test_stands_level_on_three_wheels(scene_model: mujoco.MjModel, run_drive) -> None:
    model = scene_model
    log = run_drive(model, lambda t: (0.0, 0.0), 0.0, settle_s=1.0)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, log.settled_pose[3:])
    rot = rot.reshape(3, 3)
    roll, pitch = np.degrees(np.arctan2(rot[2, 1], rot[2, 2])), np.degrees(np.arcsin(-rot[2, 0]))
    assert abs(roll) < 0.5 and abs(pitch) < 0.5
    assert log.settled_pose[2] == pytest.approx(0.078, abs=0.5e-3), "q stays at wheel-centre height"
    normal = log.settled_normal_n
    assert set(normal) == {"left_wheel_geom", "right_wheel_geom", "caster_wheel_geom"}
    weight = model.body_subtreemass[model.body("base").id] * -model.opt.gravity[2]
    assert sum(normal.values()) == pytest.approx(weight, rel=1e-3)
    assert all(n > 0.2 * weight for n in normal.values()), "every wheel carries load"
    # Design requirement: the motor's stall force exceeds the tyre's grip, so hard launches slip.
    act = model.actuator("left_motor")
    stall = (
        act.gainprm[1]
        * model.actuator_ctrlrange[act.id, 1]
        / act.gainprm[0]
        * act.gear[0]
        / model.geom("left_wheel_geom").size[0]
    )
    grip = model.geom("left_wheel_geom").friction[0] * normal["left_wheel_geom"]
    assert stall > 1.5 * grip


@pytest.mark.parametrize("scene", ["scene", "lab", "field"])
def test_random_voltages_run_without_warnings(scene: str, one_robot, run_drive) -> None:
    model, prefix = one_robot(scene)
    commands = np.random.default_rng(7).uniform(-12.0, 12.0, size=(50, model.nu))
    log = run_drive(model, lambda t: commands[min(int(t / RANDOM_COMMAND_PERIOD_S), 49)], 1.0, prefix=prefix)
    assert log.warnings == {}
    assert log.self_contacts == 0
    assert np.all(np.isfinite(log.wheel_rate_rad_s))
    # Below no-load speed the back-EMF is at most Vmax, so |i| <= (|V| + |EMF|)/R <= 2·Vmax/R.
    r_ohm, v_max = model.actuator_gainprm[0, 0], model.actuator_ctrlrange[0, 1]
    assert np.abs(log.current_a).max() <= 2 * v_max / r_ohm


def test_full_voltage_launch_slips_on_slippery_floor(
    scene_with_floor: Callable[[float], mujoco.MjModel], run_drive
) -> None:
    mu = 0.3
    model = scene_with_floor(mu)
    log = run_drive(model, lambda t: (12.0, 12.0), 0.5)
    radius = model.geom("left_wheel_geom").size[0]
    rim = log.rim_speed_m_s(radius)
    launch = (log.t_s > 0.02) & (log.t_s < 0.3)
    slip = (rim[launch] - log.v_forward_m_s[launch]) / rim[launch]
    assert slip.max() > 0.10
    # Traction limit: the floor pushes the driven wheels forward with at most mu times their load, and
    # the caster only rolls, so the mean acceleration is at most mu·N_drive/m (load transfer to the
    # caster while accelerating lowers it further, by m·a·z_G/0.33 ~ 15 %).
    n_drive = log.settled_normal_n["left_wheel_geom"] + log.settled_normal_n["right_wheel_geom"]
    traction_limit = mu * n_drive / model.body_subtreemass[model.body("base").id]
    accel = np.polyfit(log.t_s[launch], log.v_forward_m_s[launch], 1)[0]
    assert 0.7 * traction_limit < accel <= traction_limit


def test_gentle_ramp_does_not_slip(scene_model: mujoco.MjModel, run_drive) -> None:
    log = run_drive(scene_model, lambda t: (min(2.0 * t, 6.0),) * 2, 4.0)  # 2 V/s up to 6 V
    rim = log.rim_speed_m_s(scene_model.geom("left_wheel_geom").size[0])
    moving = rim > 0.05
    assert moving.sum() * scene_model.opt.timestep > 3.0  # s of the 4 s ramp
    slip = np.abs(rim[moving] - log.v_forward_m_s[moving]) / rim[moving]
    assert slip.max() < 0.02


def test_straight_line_at_low_voltage(scene_model: mujoco.MjModel, run_drive) -> None:
    log = run_drive(scene_model, lambda t: (3.0, 3.0), 5.0)
    rim = log.rim_speed_m_s(scene_model.geom("left_wheel_geom").size[0])
    steady = log.t_s > 1.0
    assert log.v_forward_m_s[steady] == pytest.approx(rim[steady], rel=0.005)
    assert np.degrees(abs(log.yaw_rad[-1] - log.yaw_rad[0])) < 0.05
    assert np.abs(log.v_lateral_m_s).max() < 1e-3


def test_spin_in_place_matches_kinematics_within_scrub_bound(scene_model: mujoco.MjModel, run_drive) -> None:
    """+V/-V spin: yaw rate ≈ r(ω_R - ω_L)/(2h). Each tyre touches the floor at two points, w/2 apart
    across the tread (collision half-width c = w/4). Both cannot roll on a circle about q: the robot
    spins between the rate at which the outer edge rolls, r·Δω/(2(h + c)), and the inner edge's,
    r·Δω/(2(h - c)); caster drag can only slow it. Hence the ratio lies in [h/(h + c), h/(h - c)]."""
    model = scene_model
    log = run_drive(model, lambda t: (-2.0, 2.0), 3.0)
    radius = model.geom("left_wheel_geom").size[0]
    c = model.geom("left_wheel_geom").size[1]
    steady = log.t_s > 1.5  # the caster has swung round to roll sideways
    omega_left, omega_right = log.wheel_rate_rad_s[steady].T
    predicted = radius * (omega_right - omega_left) / (2 * HALF_AXLE_M)
    ratio = log.yaw_rate_rad_s[steady].mean() / predicted.mean()
    assert HALF_AXLE_M / (HALF_AXLE_M + c) <= ratio <= HALF_AXLE_M / (HALF_AXLE_M - c)
    assert np.abs(log.v_forward_m_s[steady]).max() < 0.02, "q stays put"


COARSE_STEP_DRIVES = {
    "swerve": lambda t: (3.0 + 2.0 * np.sin(np.pi * t), 3.0 - 2.0 * np.sin(np.pi * t)),
    "turn": lambda t: (5.0, 2.5) if t < 3.0 else (-2.0, -4.0),
    "spin": lambda t: (-3.0, 3.0),
}
"""6 s drives: a swerve (3 ± 2 V antisymmetric at 0.5 Hz, ≈ 0.25 m/s; the bounds below were first set on it),
and, chosen after it, a curve forward then backward and a spin in place."""


@pytest.mark.parametrize("drive", list(COARSE_STEP_DRIVES))
def test_the_coarse_step_drives_as_the_files_step(
    drive: str, model_paths, physics_steps_s: tuple[float, ...], run_drive
) -> None:
    """Each coarser step against the robot file's own: forward speed within 1 cm/s at every instant, and the
    heading within 1 % of the angle turned, a quarter of the tyre-scrub band the spin test allows
    (h/(h ± c): ±3.7 %); on the swerve also within 0.5°. Measured at 2 ms: 4.5 / 5.5 / 4.2 mm/s, 0.06 /
    0.39 / 0.53 % (0.10°, 0.50°, 2.0°)."""
    volts = COARSE_STEP_DRIVES[drive]
    fine, *coarse = physics_steps_s
    reference = run_drive(mujoco.MjModel.from_xml_path(str(model_paths["scene"])), volts, 6.0)
    assert reference.t_s[1] == pytest.approx(fine), "the file's own step is the reference"
    turned = np.abs(np.diff(reference.yaw_rad)).sum()
    for step in coarse:
        spec = mujoco.MjSpec.from_file(str(model_paths["scene"]))
        spec.option.timestep = step
        log = run_drive(spec.compile(), volts, 6.0)
        t, t_ref = log.t_s + step, reference.t_s + fine  # a sample is the state after its step
        heading = np.abs(log.yaw_rad - np.interp(t, t_ref, reference.yaw_rad)).max()
        assert np.abs(log.v_forward_m_s - np.interp(t, t_ref, reference.v_forward_m_s)).max() < 0.01
        assert heading < 0.01 * turned
        assert drive != "swerve" or np.degrees(heading) < 0.5
