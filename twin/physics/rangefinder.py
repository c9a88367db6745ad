"""On-board range sensing with MuJoCo rays (thesis Assumptions 3.1–3.3, Fig. 3.4).

Each robot carries a planar range scanner: a fan of ``n_rays`` rays over ±``half_fov_rad`` about its
forward axis, cast with one ``mujoco.mj_multiRay`` call per robot. ``scan`` reduces the fan to what the
obstacle avoidance of eqs. 3.41–3.43 needs: the closest obstacle on the left and on the right, as
distance [m] and angle [rad, positive to the left] from the robot's reference point q (the midpoint of
the driven axle, where the thesis measures d_L, d_R, α_L, α_R); nothing seen on a side gives inf, nan.

Geometry (``RangeFinderParams``; assumptions, the thesis names no sensor, the reasons are in
``docs/decisions.md``, "range sensor"):

- Sensor point: on the robot's centre line ``sensor_forward_m`` = 0.12 m ahead of q,
  ``sensor_height_m`` = 0.09 m above the floor.
- Scan plane: horizontal; the rays turn with the robot's yaw only (pitch, roll ignored): none hits the floor.
- Rays: at the centres of ``n_rays`` equal sectors of the fan (none at exactly 0°), so every ray is
  either left (α > 0) or right (α < 0); angular resolution 2·half_fov/n_rays (1° by default).
  Maximum range ``max_range_m`` = 4 m from the sensor (above d_max = 1.5 m, Assumption 3.2).

What the rays see: collision geoms only (groups 0, 1, 3; the visual meshes of group 2 are decoration):
obstacle boxes (``obstacle/<name>``, static world geoms or mocap bodies), other robots' chassis bumper
and wheels, and the arena (walls). A hit on the arena's static geoms blocks the ray like any other, but
counts as an obstacle only with ``see_arena`` (off by default).

The robot never sees itself: ``mj_multiRay`` excludes its base (the chassis bumper, so the rays beyond
90° pass through it), and its wheels and caster stay out of the fan by geometry. The constructor casts
every fan once in the model's reference configuration and raises ValueError if a ray hits its own robot.

Timing: the rays use ``data``'s kinematics (``geom_xpos``, ``xpos``), which ``mj_step`` computes at the
start of a step: the scan shows the scene one physics step (1 ms) before ``data.time``, consistently for
the robot and every obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from twin.physics.scene import OBSTACLE_PREFIX


@dataclass(frozen=True)
class RangeFinderParams:
    """The simulated on-board scanner (module docstring; all values are assumptions)."""

    n_rays: int = 200
    """Rays per robot (even: none straight ahead, module docstring)."""
    half_fov_rad: float = math.radians(100.0)
    """Half the fan's opening [rad]: front, left and right (±100°)."""
    max_range_m: float = 4.0
    """Range cutoff from the sensor [m]; above d_max = 1.5 m (Assumption 3.2)."""
    sensor_forward_m: float = 0.12
    """Sensor point ahead of q along the robot's x axis [m]."""
    sensor_height_m: float = 0.09
    """Height of the scan plane above the floor (z = 0) [m]."""
    geom_groups: tuple[int, ...] = (0, 1, 3)
    """Geom groups the rays can hit: the world's and the robots' collision geoms, not the visuals (2)."""
    see_arena: bool = False
    """Count hits on the arena's static geoms (walls) as obstacles."""

    def __post_init__(self) -> None:
        if self.n_rays < 2 or self.n_rays % 2:
            raise ValueError(f"n_rays must be even and >= 2, got {self.n_rays}")
        if not 0.0 < self.half_fov_rad <= math.pi:
            raise ValueError(f"half_fov_rad must be in (0, π], got {self.half_fov_rad}")
        if self.max_range_m <= 0.0:
            raise ValueError("max_range_m must be positive")

    @property
    def ray_angles_rad(self) -> np.ndarray:
        """Ray directions from the robot's forward axis, positive to the left (n_rays,) [rad]."""
        width = 2.0 * self.half_fov_rad / self.n_rays
        return -self.half_fov_rad + (np.arange(self.n_rays) + 0.5) * width


class RawScan(NamedTuple):
    """The full fan of every robot (N robots, R rays)."""

    origin_m: np.ndarray
    """(N, 3) sensor points, world frame [m]."""
    direction: np.ndarray
    """(N, R, 3) unit ray directions, world frame."""
    range_m: np.ndarray
    """(N, R) distance from the sensor to the first hit along the ray [m]; inf: nothing within range."""
    geom_id: np.ndarray
    """(N, R) id of the geom hit, −1 for none."""
    detected: np.ndarray
    """(N, R) the hit counts as an obstacle (not the arena unless ``see_arena``)."""
    distance_m: np.ndarray
    """(N, R) horizontal distance from q to the hit point [m]; inf where not detected."""
    angle_rad: np.ndarray
    """(N, R) angle of the hit point at q from the robot's forward axis, positive left [rad]; nan where
    not detected."""


class RangeFinder:
    """Per-robot scanners over a compiled scene (module docstring).

    robot_names: the prefixes of the robots to scan for (bodies ``<name>/base``), in team order.
    """

    def __init__(self, model: mujoco.MjModel, robot_names: list[str], params: RangeFinderParams | None = None) -> None:
        self.model = model
        self.robot_names = list(robot_names)
        self.params = p = params or RangeFinderParams()
        self.ray_angles_rad = p.ray_angles_rad
        self._base = np.array([model.body(f"{n}/base").id for n in self.robot_names])
        self._geomgroup = np.zeros(mujoco.mjNGROUP, dtype=np.uint8)
        self._geomgroup[list(p.geom_groups)] = 1
        obstacle = np.array([model.geom(g).name.startswith(OBSTACLE_PREFIX) for g in range(model.ngeom)], dtype=bool)
        movable = model.body_weldid[model.geom_bodyid] != 0  # robots, mocap obstacles: not welded to the world
        self._detectable = obstacle | movable | p.see_arena
        self._root = model.body_rootid[model.geom_bodyid]  # each geom's top-level body (a robot's base)
        n, r = len(self.robot_names), p.n_rays
        self._geomid = np.empty(r, dtype=np.int32)
        self._dist = np.empty(r)
        self._local = np.column_stack([np.cos(self.ray_angles_rad), np.sin(self.ray_angles_rad)])  # (R, 2)
        self._shape = (n, r)
        self._check_no_self_hits()

    def _check_no_self_hits(self) -> None:
        """Raise ValueError if a robot's fan hits its own geoms in the model's reference configuration."""
        data = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, data)
        raw = self.raw(data)
        hit = raw.geom_id >= 0
        own = hit & (self._root[np.where(hit, raw.geom_id, 0)] == self._base[:, None])
        if own.any():
            robot, ray = np.argwhere(own)[0]
            geom = self.model.geom(int(raw.geom_id[robot, ray]))
            raise ValueError(
                f"ray at {math.degrees(self.ray_angles_rad[ray]):.1f}° of {self.robot_names[robot]} hits its own "
                f"geom {geom.name or geom.id}: move the sensor point or narrow the fan"
            )

    def raw(self, data: mujoco.MjData) -> RawScan:
        """Cast every robot's fan in ``data``'s current kinematics."""
        p = self.params
        n, r = self._shape
        q = data.xpos[self._base]  # (N, 3): the base origin is q
        rot = data.xmat[self._base]  # (N, 9) row-major
        yaw = np.arctan2(rot[:, 3], rot[:, 0])
        heading = np.column_stack([np.cos(yaw), np.sin(yaw)])
        origin = np.column_stack([q[:, :2] + p.sensor_forward_m * heading, np.full(n, p.sensor_height_m)])
        world_angle = yaw[:, None] + self.ray_angles_rad[None, :]
        direction = np.stack([np.cos(world_angle), np.sin(world_angle), np.zeros((n, r))], axis=-1)
        range_m = np.empty((n, r))
        geom_id = np.empty((n, r), dtype=np.int32)
        for i in range(n):
            mujoco.mj_multiRay(
                self.model,
                data,
                origin[i],
                direction[i].reshape(-1),
                self._geomgroup,
                True,
                int(self._base[i]),
                self._geomid,
                self._dist,
                None,
                r,
                p.max_range_m,
            )
            range_m[i], geom_id[i] = self._dist, self._geomid
        hit = geom_id >= 0
        range_m[~hit] = np.inf
        detected = hit & self._detectable[np.where(hit, geom_id, 0)]
        reach = np.where(detected, range_m, 0.0)
        hx = p.sensor_forward_m + reach * self._local[None, :, 0]  # hit point in the robot frame, from q
        hy = reach * self._local[None, :, 1]
        distance = np.where(detected, np.hypot(hx, hy), np.inf)
        angle = np.where(detected, np.arctan2(hy, hx), np.nan)
        return RawScan(origin, direction, range_m, geom_id, detected, distance, angle)

    def scan(self, data: mujoco.MjData) -> np.ndarray:
        """(N, 4): [d_left, α_left, d_right, α_right] of each robot's closest left and right obstacle.

        Distances [m] horizontal from q, angles [rad] at q from the forward axis, positive to the
        left (α_left > 0, α_right < 0). Nothing seen on a side: distance inf, angle nan.
        """
        raw = self.raw(data)
        left = self.ray_angles_rad > 0.0
        rows = np.arange(len(self.robot_names))
        out = np.empty((len(rows), 4))
        for col, side in ((0, left), (2, ~left)):
            dist = np.where(side[None, :], raw.distance_m, np.inf)
            k = np.argmin(dist, axis=1)
            out[:, col] = dist[rows, k]
            out[:, col + 1] = np.where(np.isfinite(out[:, col]), raw.angle_rad[rows, k], np.nan)
        return out
