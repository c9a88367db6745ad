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

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Protocol

import mujoco
import numpy as np

from controllers.numerics import wrap_angles
from controllers.qgv import WHEELS
from twin.physics.contacts import ContactMonitor, ContactReport, Episode
from twin.physics.scene import OBSTACLE_PREFIX
from twin.scenario import ObstacleCfg

#: Layout of a plant's raw frame, one row per robot: what the loop copies at every motion-capture
#: exposure (a few µs, no derived quantities) and decodes in batches with :func:`decode_frames`.
FRAME_LAYOUT = {
    "pos": slice(0, 3),  # x, y, z of q, world [m]
    "quat": slice(3, 7),  # orientation (w, x, y, z)
    "wheel_angle": slice(7, 9),  # left, right [rad]
    "lin_vel": slice(9, 12),  # world velocity of q [m/s]
    "ang_vel": slice(12, 15),  # body-frame angular velocity [rad/s]
    "wheel_speed": slice(15, 17),  # left, right [rad/s]
    "current": slice(17, 19),  # armature current, left, right [A]
    "volts": slice(19, 21),  # terminal voltage applied, left, right [V]
}
FRAME_WIDTH = 21


def pose_quantities(frames: np.ndarray) -> dict[str, np.ndarray]:
    """The part of :func:`decode_frames` that the exposure chain needs at every control period: position
    x, y, z, yaw, world velocity vx, vy and tilt of raw frames (..., N, FRAME_WIDTH)."""
    pos, quat, lin = (
        frames[..., FRAME_LAYOUT["pos"]],
        frames[..., FRAME_LAYOUT["quat"]],
        frames[..., FRAME_LAYOUT["lin_vel"]],
    )
    w, x, y, z = (quat[..., i] for i in range(4))
    return {
        # tilt from upright: the angle between the body's z axis and the world's, cos = 1 − 2(x² + y²)
        "tilt": np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0)),
        "x": pos[..., 0],
        "y": pos[..., 1],
        "z": pos[..., 2],
        "yaw": np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
        "vx": lin[..., 0],
        "vy": lin[..., 1],
    }


def decode_frames(frames: np.ndarray) -> dict[str, np.ndarray]:
    """Named quantities of raw frames (..., N, FRAME_WIDTH): poses, yaw, velocities, wheels, motors."""
    f = {k: frames[..., sl] for k, sl in FRAME_LAYOUT.items()}
    w, x, y, z = (f["quat"][..., i] for i in range(4))
    wx, wy, wz = (f["ang_vel"][..., i] for i in range(3))
    q = pose_quantities(frames)
    yaw, vx, vy = q["yaw"], q["vx"], q["vy"]
    return {
        **q,
        "v": vx * np.cos(yaw) + vy * np.sin(yaw),
        # world yaw rate: row 3 of R(q) times the body-frame angular velocity
        "wz": 2 * (x * z - w * y) * wx + 2 * (y * z + w * x) * wy + (1 - 2 * (x * x + y * y)) * wz,
        "wheel_angle_left": f["wheel_angle"][..., 0],
        "wheel_angle_right": f["wheel_angle"][..., 1],
        "wheel_speed_left": f["wheel_speed"][..., 0],
        "wheel_speed_right": f["wheel_speed"][..., 1],
        "current_left": f["current"][..., 0],
        "current_right": f["current"][..., 1],
        "volts_left": f["volts"][..., 0],
        "volts_right": f["volts"][..., 1],
    }


class _FrameReadouts:
    """Named read-outs shared by both plants, all derived from :meth:`frame`."""

    def frame(self) -> np.ndarray:  # pragma: no cover - implemented by each plant
        raise NotImplementedError

    def poses(self) -> np.ndarray:
        """(N, 4): x, y, z [m], yaw [rad] of each robot's q."""
        d = decode_frames(self.frame())
        return np.column_stack([d["x"], d["y"], d["z"], d["yaw"]])

    def velocities(self) -> np.ndarray:
        """(N, 3): world vx, vy [m/s] of q and yaw rate wz [rad/s]."""
        d = decode_frames(self.frame())
        return np.column_stack([d["vx"], d["vy"], d["wz"]])

    def wheel_angles(self) -> np.ndarray:
        return self.frame()[:, FRAME_LAYOUT["wheel_angle"]]

    def wheel_speeds(self) -> np.ndarray:
        return self.frame()[:, FRAME_LAYOUT["wheel_speed"]]


class PhysicsDiverged(RuntimeError):
    """MuJoCo reported a warning (bad qacc, contact overflow, ...) during a chunk of steps."""


class Plant(Protocol):
    """What the multi-rate loop needs from a plant."""

    model: mujoco.MjModel
    dt: float
    n_robots: int

    @property
    def time(self) -> float:
        """Simulated time [s]."""

    def set_volts(self, robot: int, volts: np.ndarray) -> None: ...
    def advance(self, nstep: int) -> None: ...
    def frame(self) -> np.ndarray: ...
    def scene_state(self) -> np.ndarray | None: ...
    def geometry_data(self) -> mujoco.MjData: ...
    def poses(self) -> np.ndarray: ...
    def wheel_angles(self) -> np.ndarray: ...
    def contacts(self, t: float) -> ContactReport: ...
    def open_episodes(self) -> list[Episode]: ...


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
    def from_model(cls, model: mujoco.MjModel, robot: str) -> DriveGeometry:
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
        """Unloaded steady-state wheel speed (rad/s) of eqs. 4.3–4.4 (:func:`steady_wheel_speed`)."""
        return steady_wheel_speed(volts, self.motor_const, self.resistance_ohm, self.motor_damping_nms, self.gear)

    def steady_current(self, volts: np.ndarray) -> np.ndarray:
        """Unloaded steady-state armature current (A) (:func:`steady_current`)."""
        return steady_current(self.steady_wheel_speed(volts), self.motor_const, self.motor_damping_nms, self.gear)


Constant = float | np.ndarray
"""A motor constant: one robot's (a float) or a team's, one row per robot ((N, 1) array)."""


def steady_wheel_speed(volts: np.ndarray, k: Constant, r_ohm: Constant, b: Constant, gear: Constant) -> np.ndarray:
    """Unloaded steady-state wheel speed [rad/s] at terminal volts V of eqs. 4.3–4.4: K·V / (R·b + K²) / G
    (K [N·m/A], R [Ω], b [N·m·s/rad] at the motor, G the gear ratio)."""
    return k * np.asarray(volts) / (r_ohm * b + k * k) / gear


def steady_current(wheel_speed: np.ndarray, k: Constant, b: Constant, gear: Constant) -> np.ndarray:
    """Unloaded steady-state armature current [A] at a steady wheel speed [rad/s]: i = b·ω_m / K, ω_m = G·ω."""
    return b * wheel_speed * gear / k


def _moving_obstacles(
    model: mujoco.MjModel, obstacles: Sequence[ObstacleCfg]
) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(mocap id, p0, velocity) of each moving obstacle: p(t) = p0 + velocity·t."""
    return [
        (model.body(f"{OBSTACLE_PREFIX}{o.name}").mocapid[0], np.array(o.center_m), np.array(o.velocity_m_s))
        for o in obstacles
        if o.moving
    ]


def _place_obstacles(data: mujoco.MjData, moving: list[tuple[int, np.ndarray, np.ndarray]], t: float) -> None:
    for mocap_id, p0, vel in moving:
        data.mocap_pos[mocap_id, :2] = p0 + vel * t


class MujocoPlant(_FrameReadouts):
    """The physics twin: stepping, named read-outs, moving obstacles, contact episodes."""

    def __init__(
        self,
        model: mujoco.MjModel,
        robot_names: list[str],
        obstacles: Sequence[ObstacleCfg] = (),
        riders: dict[str, str] | None = None,
    ) -> None:
        """``riders``: UAVs and the robots that carry them (``twin.physics.contacts.ContactMonitor``)."""
        self.model = model
        self.data = mujoco.MjData(model)
        self.dt = float(model.opt.timestep)
        self.robot_names = list(robot_names)
        self.n_robots = len(robot_names)
        root = [model.joint(f"{n}/root") for n in robot_names]
        qpos_root = np.array([j.qposadr[0] for j in root])[:, None]
        dof_root = np.array([j.dofadr[0] for j in root])[:, None]
        qpos_wheel = np.array([[model.joint(f"{n}/{w}_wheel").qposadr[0] for w in WHEELS] for n in robot_names])
        dof_wheel = np.array([[model.joint(f"{n}/{w}_wheel").dofadr[0] for w in WHEELS] for n in robot_names])
        self._act = np.array([[model.actuator(f"{n}/{w}_motor").id for w in WHEELS] for n in robot_names])
        act_state = np.array([[model.actuator_actadr[a] for a in row] for row in self._act])
        # frame = [qpos: pos, quat, wheel angles | qvel: linear (world), angular (body), wheels | act | ctrl]
        self._i_qpos = np.hstack([qpos_root + np.arange(7), qpos_wheel])
        self._i_qvel = np.hstack([dof_root + np.arange(6), dof_wheel])
        self._moving = _moving_obstacles(model, obstacles)
        self._act_state = act_state
        self._contacts = ContactMonitor(model, self.robot_names, riders)
        self._warnings = 0
        self._warning_counts = self.data.warning.number  # a view of mjData's warning counters
        self._mocap_flat = self.data.mocap_pos.reshape(-1)  # a view: the moving obstacles' positions
        self._i_wheel = self._i_qpos[:, 7:9]
        mujoco.mj_forward(model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_volts(self, robot: int, volts: np.ndarray) -> None:
        self.data.ctrl[self._act[robot]] = volts

    def advance(self, nstep: int) -> None:
        if self._moving:
            _place_obstacles(self.data, self._moving, self.data.time + 0.5 * nstep * self.dt)
        mujoco.mj_step(self.model, self.data, nstep=nstep)
        n = sum(self._warning_counts.tolist())  # a list's sum: a numpy reduction costs ten times more here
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

    def geometry_data(self) -> mujoco.MjData:
        """The MjData whose kinematics the on-board range rays are cast in."""
        return self.data

    def scene_state(self) -> np.ndarray:
        """The whole scene's configuration for rendering: ``[qpos, mocap_pos (flattened)]``."""
        return np.concatenate((self.data.qpos, self._mocap_flat))

    def frame(self) -> np.ndarray:
        """Raw per-robot state (N, FRAME_WIDTH), see :data:`FRAME_LAYOUT` (a fresh array)."""
        d = self.data
        parts = (d.qpos[self._i_qpos], d.qvel[self._i_qvel], d.act[self._act_state], d.ctrl[self._act])
        return np.concatenate(parts, 1)

    def wheel_angles(self) -> np.ndarray:
        """(N, 2) left and right wheel angles [rad] (the frame's, without the rest of it)."""
        return self.data.qpos[self._i_wheel]

    def contacts(self, t: float) -> ContactReport:
        """Collision episodes that began or ended since the last call and the robots on their wheels, at the
        exposure time t [s] (``twin.physics.contacts``)."""
        return self._contacts.update(self.data, t)

    def open_episodes(self) -> list[Episode]:
        """Collision episodes still in progress (at the end of a run)."""
        return self._contacts.still_open()


class KinematicPlant(_FrameReadouts):
    """The ideal unicycle of eq. 2.4 with instantaneous steady-state motors (what the thesis simulated)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        robot_names: list[str],
        start_poses: np.ndarray,
        obstacles: Sequence[ObstacleCfg] = (),
    ) -> None:
        self.model = model
        self._data = mujoco.MjData(model)  # posed on demand, for range rays only (no dynamics)
        self._moving = _moving_obstacles(model, obstacles)
        self._qpos_root = np.array([model.joint(f"{n}/root").qposadr[0] for n in robot_names])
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
        column = {f.name: np.array([getattr(g, f.name) for g in self.geometry]) for f in fields(DriveGeometry)}
        self._k, self._r_ohm, self._b, self._gear = (
            column[a][:, None] for a in ("motor_const", "resistance_ohm", "motor_damping_nms", "gear")
        )
        self._radius, self._half = column["wheel_radius_m"], column["half_axle_m"]
        self._frame = np.zeros((self.n_robots, FRAME_WIDTH))
        self._frame[:, FRAME_LAYOUT["pos"].start + 2] = self._z
        self._stale = True  # the held voltages changed since ``_refresh``

    @property
    def time(self) -> float:
        return self._steps * self.dt

    def set_volts(self, robot: int, volts: np.ndarray) -> None:
        self._volts[robot] = volts
        self._stale = True

    def _refresh(self) -> None:
        """Every robot's wheel speeds and currents (:func:`steady_wheel_speed`, :func:`steady_current`) and
        body rates (v, ω; eqs. 2.5–2.6 inverted) at its held voltages, for the whole team at once and only when
        a voltage changed."""
        ws = steady_wheel_speed(self._volts, self._k, self._r_ohm, self._b, self._gear)
        self._ws, self._currents = ws, steady_current(ws, self._k, self._b, self._gear)
        self._v = self._radius * (ws[:, 0] + ws[:, 1]) / 2
        self._w = self._radius * (ws[:, 1] - ws[:, 0]) / (2 * self._half)
        self._stale = False

    def advance(self, nstep: int) -> None:
        """Exact integration of eq. 2.4 over nstep·dt with constant (v, ω)."""
        if self._stale:
            self._refresh()
        tau = nstep * self.dt
        v, w = self._v, self._w
        x, y, th = self._pose.T
        small = np.abs(w * tau) < 1e-9
        w_safe = np.where(small, 1.0, w)
        th1 = th + w * tau
        dx = np.where(small, v * tau * np.cos(th + w * tau / 2), v / w_safe * (np.sin(th1) - np.sin(th)))
        dy = np.where(small, v * tau * np.sin(th + w * tau / 2), -v / w_safe * (np.cos(th1) - np.cos(th)))
        self._pose = np.column_stack([x + dx, y + dy, wrap_angles(th1)])
        self._wheel_angle += self._ws * tau
        self._steps += nstep

    def scene_state(self) -> None:
        """No MuJoCo state: a renderer poses the robots from ``truth.parquet`` instead."""
        return None

    def geometry_data(self) -> mujoco.MjData:
        """An MjData with the robots and moving obstacles where the unicycles are (``mj_kinematics``)."""
        d = self._data
        x, y, yaw = self._pose.T
        for i, adr in enumerate(self._qpos_root):
            d.qpos[adr : adr + 7] = (x[i], y[i], self._z[i], np.cos(yaw[i] / 2), 0.0, 0.0, np.sin(yaw[i] / 2))
        _place_obstacles(d, self._moving, self.time)
        mujoco.mj_kinematics(self.model, d)
        return d

    def frame(self) -> np.ndarray:
        """Raw per-robot state (N, FRAME_WIDTH), see :data:`FRAME_LAYOUT` (a fresh array): level, the yaw
        quaternion (cos φ/2, 0, 0, sin φ/2), world velocity v·(cos φ, sin φ, 0), body rate (0, 0, ω)."""
        if self._stale:
            self._refresh()
        f, th, lay = self._frame, self._pose[:, 2], FRAME_LAYOUT
        f[:, 0:2] = self._pose[:, :2]
        quat, lin, ang = lay["quat"].start, lay["lin_vel"].start, lay["ang_vel"].start
        f[:, quat], f[:, quat + 3] = np.cos(th / 2), np.sin(th / 2)
        f[:, lay["wheel_angle"]] = self._wheel_angle
        f[:, lin], f[:, lin + 1] = self._v * np.cos(th), self._v * np.sin(th)
        f[:, ang + 2] = self._w
        f[:, lay["wheel_speed"]], f[:, lay["current"]], f[:, lay["volts"]] = self._ws, self._currents, self._volts
        return f.copy()

    def contacts(self, t: float) -> ContactReport:
        """The kinematic plant has no contact model: robots pass through obstacles (as in the thesis) and
        stand on the floor by construction."""
        return ContactReport([], [], np.ones(self.n_robots, dtype=bool))

    def open_episodes(self) -> list[Episode]:
        return []
