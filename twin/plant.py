"""The two plants behind one interface: the MuJoCo physics twin and the ideal kinematic unicycle.

Both take per-wheel terminal voltages (what the motor driver outputs), advance a whole number of physics
steps, and expose named read-outs of each robot's reference point q (the midpoint of the driven axle):
pose ``(x, y, z, yaw)``, world velocity ``(vx, vy, wz)``, wheel angles and speeds, motor currents.

- :class:`MujocoPlant` steps ``mj_step(model, data, nstep)``: the DC motors are MuJoCo ``<dcmotor>``
  actuators (eqs. 4.1–4.6 in the model), the wheels touch the floor through MuJoCo contacts (slip, caster
  drag). Auto-reset is disabled at compile time; any MuJoCo warning after a chunk of steps raises
  :class:`PhysicsDiverged` (the run ends with a ``run_failed`` event and keeps its logs).
- :class:`KinematicPlant` is what the thesis simulated: the unicycle of eq. 2.4 driven through eqs. 2.5–2.6
  by wheels that reach the steady-state DC-motor speed of their voltage instantly,
  ω = K·V / (R·b + K²) / G (eqs. 4.3–4.4 at rest, referred through the gear G). Motor constants, wheel
  radius and axle come from the same compiled model as the physics plant, so the two cannot disagree.
  Integration is exact (constant inputs between events): arcs, not Euler steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np

from twin.scenario import ObstacleCfg
from twin.scene import OBSTACLE_PREFIX

WHEELS = ("left", "right")


class PhysicsDiverged(RuntimeError):
    """MuJoCo reported a warning (bad qacc, contact overflow, ...) during a chunk of steps."""


class Plant(Protocol):
    """What the multi-rate loop needs from a plant."""

    dt: float
    n_robots: int
    time: float

    def set_volts(self, robot: int, volts: np.ndarray) -> None: ...
    def advance(self, nstep: int) -> None: ...
    def poses(self) -> np.ndarray: ...
    def velocities(self) -> np.ndarray: ...
    def wheel_angles(self) -> np.ndarray: ...
    def wheel_speeds(self) -> np.ndarray: ...
    def motor_currents(self) -> np.ndarray: ...
    def applied_volts(self) -> np.ndarray: ...
    def new_contacts(self) -> list[tuple[str, str]]: ...


@dataclass(frozen=True)
class DriveGeometry:
    """Wheel radius and half axle h (eq. 2.5), and the dcmotor constants, read from a compiled model."""

    wheel_radius_m: float
    half_axle_m: float
    resistance_ohm: float
    motor_const: float
    motor_damping_nms: float
    gear: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel, robot: str) -> "DriveGeometry":
        left = model.body(f"{robot}/left_wheel")
        right = model.body(f"{robot}/right_wheel")
        act = model.actuator(f"{robot}/left_motor")
        return cls(
            wheel_radius_m=float(model.geom(f"{robot}/left_wheel_geom").size[0]),
            half_axle_m=float(abs(left.pos[1] - right.pos[1]) / 2),
            resistance_ohm=float(act.gainprm[0]),
            motor_const=float(act.gainprm[1]),
            motor_damping_nms=float(model.actuator_damping[act.id]),
            gear=float(act.gear[0]),
        )

    def steady_wheel_speed(self, volts: np.ndarray) -> np.ndarray:
        """Unloaded steady-state wheel speed (rad/s) of eqs. 4.3–4.4: K·V / (R·b + K²) / G."""
        k, r, b = self.motor_const, self.resistance_ohm, self.motor_damping_nms
        return k * np.asarray(volts) / (r * b + k * k) / self.gear

    def steady_current(self, volts: np.ndarray) -> np.ndarray:
        """Unloaded steady-state armature current (A): i = b·ω_m / K."""
        return self.motor_damping_nms * self.steady_wheel_speed(volts) * self.gear / self.motor_const


def _yaw_from_quat(q: np.ndarray) -> np.ndarray:
    """Yaw (rad) of (N, 4) unit quaternions (w, x, y, z): rotation about world z."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class MujocoPlant:
    """The physics twin: stepping, named read-outs, moving obstacles, contact episodes."""

    def __init__(
        self,
        model: mujoco.MjModel,
        robot_names: list[str],
        obstacles: list[ObstacleCfg] = (),  # type: ignore[assignment]
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.dt = float(model.opt.timestep)
        self.robot_names = list(robot_names)
        self.n_robots = len(robot_names)
        root = [model.joint(f"{n}/root") for n in robot_names]
        self._qpos_root = np.array([j.qposadr[0] for j in root])
        self._dof_root = np.array([j.dofadr[0] for j in root])
        self._qpos_wheel = np.array(
            [[model.joint(f"{n}/{w}_wheel").qposadr[0] for w in WHEELS] for n in robot_names]
        )
        self._dof_wheel = np.array(
            [[model.joint(f"{n}/{w}_wheel").dofadr[0] for w in WHEELS] for n in robot_names]
        )
        self._act = np.array([[model.actuator(f"{n}/{w}_motor").id for w in WHEELS] for n in robot_names])
        self._act_state = np.array([[model.actuator_actadr[a] for a in row] for row in self._act])
        self._moving = [
            (model.body(f"{OBSTACLE_PREFIX}{o.name}").mocapid[0], np.array(o.center_m), np.array(o.velocity_m_s))
            for o in obstacles
            if o.moving
        ]
        self._entity = self._geom_entities(model, robot_names)
        self._touching: set[tuple[str, str]] = set()
        self._warnings = 0
        mujoco.mj_forward(model, self.data)

    @staticmethod
    def _geom_entities(model: mujoco.MjModel, robot_names: list[str]) -> list[str | None]:
        """Which entity (robot name, obstacle name, ``wall``) each geom belongs to; None for the floor."""
        out: list[str | None] = []
        for g in range(model.ngeom):
            name = model.geom(g).name
            body = model.body(model.geom_bodyid[g]).name
            owner = next((r for r in robot_names if body.startswith(f"{r}/")), None)
            if owner is not None:
                out.append(owner)
            elif name.startswith(OBSTACLE_PREFIX):
                out.append(name)
            elif name == "floor" or model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                out.append(None)
            else:
                out.append("wall")
        return out

    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_volts(self, robot: int, volts: np.ndarray) -> None:
        self.data.ctrl[self._act[robot]] = volts

    def advance(self, nstep: int) -> None:
        if self._moving:
            t_mid = self.data.time + 0.5 * nstep * self.dt
            for mocap_id, p0, vel in self._moving:
                self.data.mocap_pos[mocap_id, :2] = p0 + vel * t_mid
        mujoco.mj_step(self.model, self.data, nstep=nstep)
        n = int(self.data.warning.number.sum())
        if n != self._warnings:
            self._warnings = n
            raise PhysicsDiverged(self.warning_summary())

    def warning_summary(self) -> str:
        parts = [
            f"{name}×{self.data.warning[int(value)].number}"
            for name, value in mujoco.mjtWarning.__members__.items()
            if name != "mjNWARNING" and self.data.warning[int(value)].number
        ]
        return f"MuJoCo warning at t = {self.time:.3f} s: " + ", ".join(parts)

    @property
    def warnings(self) -> int:
        return self._warnings

    def poses(self) -> np.ndarray:
        q = self.data.qpos
        pos = q[self._qpos_root[:, None] + np.arange(3)]
        quat = q[self._qpos_root[:, None] + np.arange(3, 7)]
        return np.column_stack([pos, _yaw_from_quat(quat)])

    def velocities(self) -> np.ndarray:
        """World-frame (vx, vy) of q and yaw rate wz (rad/s) per robot."""
        v = self.data.qvel
        lin = v[self._dof_root[:, None] + np.arange(2)]
        # free-joint angular velocity is in the body frame: the world yaw rate is row 3 of R(q) times it
        w, x, y, z = self.data.qpos[self._qpos_root[:, None] + np.arange(3, 7)].T
        r3 = np.column_stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
        ang_local = v[self._dof_root[:, None] + np.arange(3, 6)]
        return np.column_stack([lin, np.sum(r3 * ang_local, axis=1)])

    def wheel_angles(self) -> np.ndarray:
        return self.data.qpos[self._qpos_wheel]

    def wheel_speeds(self) -> np.ndarray:
        return self.data.qvel[self._dof_wheel]

    def motor_currents(self) -> np.ndarray:
        return self.data.act[self._act_state]

    def applied_volts(self) -> np.ndarray:
        """(N, 2) terminal voltages in ``ctrl`` (V)."""
        return self.data.ctrl[self._act]

    def new_contacts(self) -> list[tuple[str, str]]:
        """Contact episodes that started since the last call: pairs of entities now touching.

        Entities are robot names, ``obstacle/<name>`` and ``wall``; floor contacts are not collisions. Each
        episode is reported once, when it begins.
        """
        now: set[tuple[str, str]] = set()
        geoms = self.data.contact.geom[: self.data.ncon]
        for g1, g2 in geoms:
            a, b = self._entity[g1], self._entity[g2]
            if a is None or b is None or a == b:
                continue
            now.add((a, b) if a < b else (b, a))
        started = sorted(now - self._touching)
        self._touching = now
        return started


class KinematicPlant:
    """The ideal unicycle of eq. 2.4 with instantaneous steady-state motors (what the thesis simulated)."""

    def __init__(self, model: mujoco.MjModel, robot_names: list[str], start_poses: np.ndarray) -> None:
        self.dt = float(model.opt.timestep)
        self.robot_names = list(robot_names)
        self.n_robots = len(robot_names)
        self.geometry = [DriveGeometry.from_model(model, n) for n in robot_names]
        self._pose = np.array(start_poses, dtype=float).reshape(self.n_robots, 3)  # x, y, yaw
        self._z = np.array([float(model.body(f"{n}/base").pos[2]) for n in robot_names])
        self._volts = np.zeros((self.n_robots, 2))
        self._wheel_angle = np.zeros((self.n_robots, 2))
        self._steps = 0
        self.warnings = 0

    @property
    def time(self) -> float:
        return self._steps * self.dt

    def set_volts(self, robot: int, volts: np.ndarray) -> None:
        self._volts[robot] = volts

    def wheel_speeds(self) -> np.ndarray:
        return np.array([g.steady_wheel_speed(v) for g, v in zip(self.geometry, self._volts)])

    def _body_rates(self) -> tuple[np.ndarray, np.ndarray]:
        ws = self.wheel_speeds()
        r = np.array([g.wheel_radius_m for g in self.geometry])
        h = np.array([g.half_axle_m for g in self.geometry])
        v = r * (ws[:, 0] + ws[:, 1]) / 2  # eqs. 2.5–2.6 inverted
        w = r * (ws[:, 1] - ws[:, 0]) / (2 * h)
        return v, w

    def advance(self, nstep: int) -> None:
        """Exact integration of eq. 2.4 over nstep·dt with constant (v, ω)."""
        tau = nstep * self.dt
        v, w = self._body_rates()
        x, y, th = self._pose.T
        small = np.abs(w * tau) < 1e-9
        w_safe = np.where(small, 1.0, w)
        th1 = th + w * tau
        dx = np.where(small, v * tau * np.cos(th + w * tau / 2), v / w_safe * (np.sin(th1) - np.sin(th)))
        dy = np.where(small, v * tau * np.sin(th + w * tau / 2), -v / w_safe * (np.cos(th1) - np.cos(th)))
        self._pose = np.column_stack([x + dx, y + dy, np.angle(np.exp(1j * th1))])
        self._wheel_angle += self.wheel_speeds() * tau
        self._steps += nstep

    def poses(self) -> np.ndarray:
        return np.column_stack([self._pose[:, :2], self._z, self._pose[:, 2]])

    def velocities(self) -> np.ndarray:
        v, w = self._body_rates()
        th = self._pose[:, 2]
        return np.column_stack([v * np.cos(th), v * np.sin(th), w])

    def wheel_angles(self) -> np.ndarray:
        return self._wheel_angle.copy()

    def motor_currents(self) -> np.ndarray:
        return np.array([g.steady_current(v) for g, v in zip(self.geometry, self._volts)])

    def applied_volts(self) -> np.ndarray:
        return self._volts.copy()

    def new_contacts(self) -> list[tuple[str, str]]:
        """The kinematic plant has no contact model: robots pass through obstacles (as in the thesis)."""
        return []
