"""The quadrotor's flight control (``controllers.aerial.quadrotor``) flying ``models/uav`` in MuJoCo at 200 Hz: it
takes off and hovers at a commanded height within 1 cm, steps 5 m sideways and settles within 2 % (0.1 m)
in 7 s without overshoot, turns to a commanded yaw, tracks a circle at 1 m/s within 3 cm with its velocity
and acceleration fed forward, and keeps every rotor command within [0, 7 N] and the tilt within its limit
when a far set-point and a half-turn saturate it; the mixer realises a feasible wrench exactly and gives
up yaw before roll and pitch."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from controllers.aerial.quadrotor import QuadrotorController, QuadrotorParams
from twin.run.aerial import flight_state

SCENE = Path(__file__).resolve().parents[3] / "models" / "uav" / "scene.xml"
CONTROL_PERIOD_S = 0.005


def _fly(data: mujoco.MjData, model: mujoco.MjModel, ctl: QuadrotorController, ref, seconds: float, yaw=0.0):
    """Fly toward ``ref`` (a point, or t → position, velocity, acceleration) for ``seconds``: rows of t, x, y,
    z, tilt [rad], yaw [rad], four rotor commands."""
    rows = []
    substeps = round(CONTROL_PERIOD_S / model.opt.timestep)
    for _ in range(round(seconds / CONTROL_PERIOD_S)):
        s = flight_state(data, 0, 0)  # the scene's one free joint
        r = s.rotation
        p, v, a = ref(data.time) if callable(ref) else (np.array(ref), None, None)
        data.ctrl[:] = ctl(s, p, yaw, v, a)
        mujoco.mj_step(model, data, nstep=substeps)
        tilt, heading = np.arccos(np.clip(r[2, 2], -1, 1)), np.arctan2(r[1, 0], r[0, 0])
        rows.append([data.time, *data.qpos[:3], tilt, heading, *data.ctrl])
    assert not any(w.number for w in data.warning)
    return np.array(rows)


@pytest.fixture
def sim() -> tuple[mujoco.MjModel, mujoco.MjData, QuadrotorController]:
    model = mujoco.MjModel.from_xml_path(str(SCENE))
    return model, mujoco.MjData(model), QuadrotorController()


def test_takes_off_and_hovers_at_the_commanded_height(sim) -> None:
    model, data, ctl = sim
    log = _fly(data, model, ctl, [0.0, 0.0, 3.0], 10.0)
    after = log[log[:, 0] >= 8.0]
    assert np.abs(after[:, 3] - 3.0).max() < 0.01
    assert np.abs(after[:, 1:3]).max() < 0.01
    assert log[:, 3].max() < 3.05  # no overshoot past 5 cm


def test_steps_five_metres_and_settles_within_two_percent_in_seven_seconds(sim) -> None:
    model, data, ctl = sim
    _fly(data, model, ctl, [0.0, 0.0, 3.0], 8.0)
    t0 = data.time
    log = _fly(data, model, ctl, [5.0, 0.0, 3.0], 12.0)
    err = np.linalg.norm(log[:, 1:4] - [5.0, 0.0, 3.0], axis=1)
    outside = log[err > 0.1, 0]
    assert outside.max() - t0 <= 7.0
    assert log[:, 1].max() < 5.05
    assert err[-1] < 0.005


def test_turns_to_a_commanded_yaw(sim) -> None:
    model, data, ctl = sim
    _fly(data, model, ctl, [0.0, 0.0, 2.0], 6.0)
    log = _fly(data, model, ctl, [0.0, 0.0, 2.0], 6.0, yaw=1.5)
    assert log[-1, 5] == pytest.approx(1.5, abs=0.01)
    assert np.abs(log[:, 3] - 2.0).max() < 0.05  # the height holds while the small yaw authority saturates


def test_saturation_keeps_rotor_commands_in_range_and_the_tilt_bounded(sim) -> None:
    model, data, ctl = sim
    _fly(data, model, ctl, [0.0, 0.0, 2.0], 5.0)
    log = _fly(data, model, ctl, [30.0, -20.0, 12.0], 40.0, yaw=np.pi - 0.01)
    thrust = log[:, 6:]
    assert thrust.min() >= 0.0 and thrust.max() <= QuadrotorParams().max_thrust_n
    assert np.isclose(thrust, QuadrotorParams().max_thrust_n).any() or np.isclose(thrust, 0).any()  # saturated
    assert log[:, 4].max() < ctl.gains.max_tilt_rad + 0.05
    np.testing.assert_allclose(log[-1, 1:4], [30.0, -20.0, 12.0], atol=0.02)
    speed = np.linalg.norm(np.diff(log[:, 1:4], axis=0), axis=1) / CONTROL_PERIOD_S
    assert speed.max() < 2.0  # the clipped position error bounds the speed toward a far set-point


def test_the_mixer_realises_a_feasible_wrench_and_gives_up_yaw_first() -> None:
    ctl = QuadrotorController()
    mixer, p = QuadrotorParams().mixer(), QuadrotorParams()
    feasible = np.array([4 * p.hover_thrust_n, 0.2, -0.1, 0.05])
    np.testing.assert_allclose(mixer @ ctl.rotor_thrusts(feasible), feasible, atol=1e-12)
    too_much_yaw = np.array([4 * p.hover_thrust_n, 0.3, 0.0, 2.0])
    t = ctl.rotor_thrusts(too_much_yaw)
    got = mixer @ t
    assert t.min() >= -1e-12 and t.max() <= p.max_thrust_n + 1e-12
    np.testing.assert_allclose(got[:3], too_much_yaw[:3], atol=1e-12)  # thrust, roll and pitch kept
    assert 0.0 < got[3] < too_much_yaw[3]
    assert np.isclose(t, p.max_thrust_n).any() or np.isclose(t, 0.0).any()  # yaw scaled to the range's edge


def test_tracks_a_moving_reference_with_feed_forward(sim) -> None:
    model, data, ctl = sim
    radius, omega = 5.0, 0.2  # 1 m/s, as along a fire's perimeter

    def circle(t: float, feed_forward: bool = True):
        c, s = np.cos(omega * t), np.sin(omega * t)
        p = np.array([radius * c, radius * s, 3.0])
        v = radius * omega * np.array([-s, c, 0.0])
        a = -radius * omega**2 * np.array([c, s, 0.0])
        return (p, v, a) if feed_forward else (p, None, None)

    data.qpos[:3] = [radius, 0.0, 3.0]
    data.act[:] = QuadrotorParams().hover_thrust_n
    log = _fly(data, model, ctl, circle, 40.0)
    after = log[log[:, 0] >= 10.0]
    ref = np.array([circle(t)[0] for t in after[:, 0]])
    assert np.linalg.norm(after[:, 1:4] - ref, axis=1).max() < 0.03
    mujoco.mj_resetData(model, data)
    data.qpos[:3] = [radius, 0.0, 3.0]
    data.act[:] = QuadrotorParams().hover_thrust_n
    lagging = _fly(data, model, ctl, lambda t: circle(t, feed_forward=False), 40.0)
    behind = lagging[lagging[:, 0] >= 10.0]
    assert np.linalg.norm(behind[:, 1:4] - ref, axis=1).min() > 0.5  # a position loop alone trails by metres
