"""MuJoCo's <dcmotor> reproduces the DC-motor equations (thesis eqs. 4.1-4.6) with the model's own
parameters: steady no-load wheel speed and the electrical time constant L/R."""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
import pytest

LOCKED_ARMATURE_KGM2 = 1e6
"""Joint armature that holds a wheel still for the current test (1e6 kg·m² vs a 1.4e-3 wheel)."""


def _motor(model: mujoco.MjModel, side: str) -> tuple[float, float, float, float, float]:
    """(R ohm, K N·m/A, L/R s, b motor-side N·m·s, gear) read from the compiled model."""
    act = model.actuator(f"{side}_motor")
    return (act.gainprm[0], act.gainprm[1], act.dynprm[0], model.actuator_damping[act.id], act.gear[0])


@pytest.mark.parametrize("volts", [3.0, 6.0, 12.0, -12.0])
def test_free_wheel_steady_speed_and_current(held_robot: mujoco.MjModel, volts: float) -> None:
    data = mujoco.MjData(held_robot)
    data.ctrl[:] = volts
    mujoco.mj_step(held_robot, data, nstep=400)  # 0.4 s >> mechanical time constant (~3.5 ms)
    for side in ("left", "right"):
        r_ohm, k, _, b, gear = _motor(held_robot, side)
        dof = held_robot.joint(f"{side}_wheel").dofadr[0]
        c = held_robot.dof_damping[dof]  # any wheel-joint damping (none in this model)
        # Steady state: gear·K·i = (b·gear² + c)·ω with i = (V - K·gear·ω)/R.
        omega = gear * k * volts / (r_ohm * (b * gear**2 + c) + (k * gear) ** 2)
        assert data.qvel[dof] == pytest.approx(omega, rel=0.01)
        assert data.qvel[dof] == pytest.approx(k * volts / (r_ohm * b + k * k) / gear, rel=0.01)
        current = data.act[held_robot.actuator(f"{side}_motor").actadr[0]]
        assert current == pytest.approx((volts - k * gear * data.qvel[dof]) / r_ohm, rel=0.01)


def test_positive_voltage_rolls_forward(held_robot: mujoco.MjModel) -> None:
    data = mujoco.MjData(held_robot)
    data.ctrl[:] = 6.0
    mujoco.mj_step(held_robot, data, nstep=50)
    for side in ("left", "right"):
        assert data.qvel[held_robot.joint(f"{side}_wheel").dofadr[0]] > 0.0


def test_current_time_constant_is_l_over_r(held_robot_with_timestep: Callable[[float], mujoco.MjModel]) -> None:
    """Locked rotor, 12 V step: i(t) = V/R·(1 - exp(-t·R/L)) reaches 63.2 % of V/R at t = L/R."""
    model = held_robot_with_timestep(1e-6)
    dof = model.joint("left_wheel").dofadr[0]
    model.dof_armature[dof] = LOCKED_ARMATURE_KGM2
    r_ohm, _, tau_model, _, _ = _motor(model, "left")
    volts = 12.0
    data = mujoco.MjData(model)
    data.ctrl[:] = volts
    adr = model.actuator("left_motor").actadr[0]
    n = 1000  # 1 ms = 8.7 time constants
    t = np.empty(n + 1)
    current = np.empty(n + 1)
    t[0], current[0] = 0.0, data.act[adr]
    for k in range(1, n + 1):
        mujoco.mj_step(model, data)
        t[k], current[k] = data.time, data.act[adr]
    assert abs(data.qvel[dof]) < 1e-6, "the rotor stayed locked"
    assert current[-1] == pytest.approx(volts / r_ohm, rel=0.001)
    tau_measured = np.interp((1.0 - np.exp(-1.0)) * volts / r_ohm, current, t)
    assert tau_measured == pytest.approx(0.238e-3 / 2.06, rel=0.01)  # thesis Table 4.1: L/R = 0.1155 ms
    assert tau_measured == pytest.approx(tau_model, rel=0.01)
