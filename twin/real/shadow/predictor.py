"""One robot's physics twin run forward from a measured state under the commands that went out.

The model is the twin's robot (``twin.real.identify.segments.robot_model``: the scenario's hardware, or the
calibration's, alone on the arena's floor; robots of a team are predicted each in its own world, so
contact between them is not predicted). A prediction starts at t0 from

- the pose of the robot's reference point q (x, y [m], yaw [rad]) as the motion capture measured it,
- the wheel speeds ω_l, ω_r [rad/s] of the telemetry: the body's speed follows from eq. 2.6
  (v = r(ω_l + ω_r)/2, ω = r(ω_r − ω_l)/2h), the caster trailing that motion
  (``twin.real.identify.segments.initial_state``),
- the battery's terminal voltage V_b [V] of the telemetry: the driver's open-circuit E = V_b + R_int·Σ a_i·i_i,
- the armature currents at steady state for the held duty, i = (a·V_s − K·N·ω)/(R/η) (eq. 4.3 without
  L·di/dt), which the telemetry does not carry,

and runs on the twin's tick grid exactly as the twin's loop drives its robots (``twin.run.loop``): the held
duty through the motor driver (``twin.lab.motor_driver``: saturation, quantisation, deadband, the sag of
the battery re-applied at every motion-capture exposure), each command acting from the tick it reaches
the robot (its time on the capture's clock + the radio's delay). It returns the pose at every exposure
and the wheel angles, from which the encoder-style wheel speeds at any telemetry time follow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.qgv import GEAR_RATIO, WHEELS
from twin.lab.motor_driver import MotorDriver, MotorDriverParams
from twin.real.identify.segments import NAME, initial_state, robot_model
from twin.scenario import HardwareCfg


@dataclass(frozen=True)
class Start:
    """The measured state a prediction starts from (module docstring)."""

    t0: float
    """On the capture's clock [s]."""
    pose: tuple[float, float, float]
    """q's x, y [m] and yaw [rad]."""
    wheels: np.ndarray
    """Wheel speeds (left, right) [rad/s]."""
    battery_v: float
    """The battery's terminal voltage [V]."""
    duty: np.ndarray
    """The duty the robot holds at t0 (left, right)."""


@dataclass
class Prediction:
    """A prediction's path: at ``t`` [s] (capture clock, every exposure from t0 to the horizon) the pose
    (n × 3: x, y [m], yaw [rad], unwrapped) and the wheel angles (n × 2) [rad]."""

    t: np.ndarray
    pose: np.ndarray
    wheel_angle: np.ndarray

    def wheel_speed(self, t_end: float, period_s: float) -> np.ndarray:
        """The encoders' wheel speeds (left, right) [rad/s] read at ``t_end``: the angle difference over
        the period before it, as the robot's telemetry computes it (``docs/serve.md``)."""
        a = [np.interp([t_end - period_s, t_end], self.t, self.wheel_angle[:, j]) for j in range(2)]
        return np.array([(x[1] - x[0]) / period_s for x in a])


class RobotTwin:
    """One robot's world (module docstring), built once; :meth:`predict` is called for every start."""

    def __init__(self, hardware: HardwareCfg, arena: str, exposure_s: float, radio_delay_s: float) -> None:
        self.hardware = hardware
        self.model = robot_model(hardware, arena)
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self.n_exposure = max(1, round(exposure_s / self.dt))
        self.radio_delay_s = radio_delay_s
        m = self.model
        self._act = [m.actuator(f"{NAME}/{w}_motor").id for w in WHEELS]
        self._wheel_qpos = [int(m.joint(f"{NAME}/{w}_wheel").qposadr[0]) for w in WHEELS]
        self._base = m.body(f"{NAME}/base").id
        self._r_eff = np.array(hardware.motor_resistance_ohm) / hardware.gear_efficiency
        self._k = np.array(hardware.motor_torque_constant_nm_per_a)

    def driver(self, battery_v: float) -> MotorDriver:
        """The robot's motor driver with open-circuit voltage ``battery_v`` [V] (no fault: the twin's robot
        is the healthy one)."""
        hw = self.hardware
        return MotorDriver(
            MotorDriverParams(battery_v=battery_v, internal_resistance_ohm=hw.battery_internal_resistance_ohm)
        )

    def steady_currents(self, driver: MotorDriver, duty: np.ndarray, wheels: np.ndarray) -> np.ndarray:
        """Armature currents [A] at steady state for ``duty`` at wheel speeds ``wheels`` (eq. 4.3)."""
        volts = driver.applied_duty(np.asarray(duty, dtype=float)) * driver.params.battery_v
        return (volts - self._k * GEAR_RATIO * np.asarray(wheels)) / self._r_eff

    def predict(self, start: Start, commands: Sequence[tuple[float, np.ndarray]], horizon_s: float) -> Prediction:
        """Run from ``start`` for ``horizon_s`` [s] under ``commands`` ((time sent on the capture's clock
        [s], duty), in time order; each acts from its arrival at the robot, + the radio's delay)."""
        m, d = self.model, self.data
        r_int = self.hardware.battery_internal_resistance_ohm
        # the open-circuit voltage behind the measured terminal one (an estimate of the sag's current)
        probe = self.driver(start.battery_v)
        currents = self.steady_currents(probe, start.duty, start.wheels)
        load = float(np.dot(probe.applied_duty(np.asarray(start.duty, dtype=float)), currents))
        driver = self.driver(max(start.battery_v + r_int * load, 1e-3))
        currents = self.steady_currents(driver, start.duty, start.wheels)
        qpos, qvel, act = initial_state(m, start.pose, np.asarray(start.wheels, dtype=float), currents)
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:], d.act[:] = qpos, qvel, act
        mujoco.mj_forward(m, d)
        n_end = max(1, round(horizon_s / self.dt))
        switches = {}  # tick → duty acting from it
        for t_sent, duty in commands:
            tick = round((t_sent + self.radio_delay_s - start.t0) / self.dt)
            if 0 < tick <= n_end:
                switches[tick] = np.asarray(duty, dtype=float)
        exposures = range(0, n_end + 1, self.n_exposure)
        ticks = sorted(set(exposures) | set(switches) | {n_end})
        applied = driver.applied_duty(np.asarray(start.duty, dtype=float))
        e_open = driver.params.battery_v
        t_out, pose, angle = [], [], []
        tick = 0
        for nxt in ticks:
            if nxt > tick:
                mujoco.mj_step(m, d, nstep=nxt - tick)
                tick = nxt
            if tick in switches:
                applied = driver.applied_duty(switches[tick])
            # MotorDriver.volts without faults, the duty's steps 1–3 done once per command (same numbers)
            supply = e_open - r_int * float(applied @ d.act[self._act]) if r_int > 0.0 else e_open
            d.ctrl[self._act] = applied * supply
            if tick % self.n_exposure == 0 or tick == n_end:
                q = d.qpos
                t_out.append(start.t0 + tick * self.dt)
                pose.append((d.xpos[self._base, 0], d.xpos[self._base, 1], 2.0 * math.atan2(q[6], q[3])))
                angle.append([q[i] for i in self._wheel_qpos])
        p = np.array(pose)
        p[:, 2] = start.pose[2] + np.unwrap(p[:, 2] - start.pose[2])
        return Prediction(np.array(t_out), p, np.array(angle))
