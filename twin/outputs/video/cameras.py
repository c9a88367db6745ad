"""The video's cameras: free cameras that follow the team or one robot, smoothed without overshoot, and the
projection of world points into a rendered picture (for the overlay's labels)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class CameraTrack:
    """A free camera per frame, as MuJoCo's ``mjvCamera``: it looks at ``lookat`` (K, 3) [m] from
    ``distance`` (K,) [m], along azimuth (K,) [deg] (0 = looking along +x, 90 = along +y) and elevation
    (K,) [deg] (negative: looking down). The vertical field of view is the model's ``visual/global/fovy``."""

    lookat: np.ndarray
    distance: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray


def critically_damped(target: np.ndarray, dt: float, omega: float) -> np.ndarray:
    """Follow ``target`` (K, D) with x'' = ω²(u − x) − 2ω·x' (critically damped: no overshoot, no jitter).

    Exact for a target held over each step ``dt`` [s]; ``omega`` [rad/s] sets the lag (2/ω seconds behind a
    ramp). Starts on the first target at rest.
    """
    target = np.asarray(target, dtype=float)
    out = np.empty_like(target)
    x, v = target[0].copy(), np.zeros_like(target[0])
    decay = math.exp(-omega * dt)
    for k, u in enumerate(target):
        e = x - u
        c = v + omega * e
        x = u + (e + c * dt) * decay
        v = (v - omega * c * dt) * decay
        out[k] = x
    return out


TEAM_MARGIN_M = 0.6  # around the team's bounding box (a robot and its halo)
TEAM_MIN_RADIUS_M = 1.5  # smallest half-extent framed: a single robot keeps its surroundings in view
TEAM_OMEGA = 1.5  # rad/s: the team camera lags 1.3 s behind a steady drift
TEAM_ELEVATION_DEG = -55.0
CHASE_DISTANCE_M, CHASE_ELEVATION_DEG, CHASE_OMEGA = 1.8, -22.0, 3.0  # m, deg, rad/s


def _frame_step(t: np.ndarray) -> float:
    """Seconds between frames (1 for a single frame: nothing to smooth)."""
    return float(t[1] - t[0]) if len(t) > 1 else 1.0


def team_camera(t: np.ndarray, xy: np.ndarray, fovy_deg: float, top: bool = False) -> CameraTrack:
    """A camera that keeps every robot in view: it looks at the centre of the team's bounding box (robot
    positions ``xy`` (K, N, 2) [m]) from far enough that a circle of the box's half-diagonal plus a margin
    fills the vertical field of view ``fovy_deg``, both smoothed by :func:`critically_damped`. Oblique
    (elevation −55°) or, with ``top``, straight down; +x to the right of the picture, +y up."""
    lo, hi = xy.min(axis=1), xy.max(axis=1)
    radius = np.maximum(0.5 * np.linalg.norm(hi - lo, axis=1) + TEAM_MARGIN_M, TEAM_MIN_RADIUS_M)
    smooth = critically_damped(np.column_stack([0.5 * (lo + hi), radius]), _frame_step(t), TEAM_OMEGA)
    k = len(t)
    return CameraTrack(
        lookat=np.column_stack([smooth[:, :2], np.zeros(k)]),
        distance=smooth[:, 2] / math.tan(math.radians(fovy_deg) / 2),
        azimuth=np.full(k, 90.0),
        elevation=np.full(k, -90.0 if top else TEAM_ELEVATION_DEG),
    )


def chase_camera(t: np.ndarray, pose: np.ndarray) -> CameraTrack:
    """Behind and above one robot (``pose`` (K, 3): x, y [m], yaw [rad]), looking along its smoothed heading."""
    heading = np.column_stack([pose[:, :2], np.unwrap(pose[:, 2])])
    smooth = critically_damped(heading, _frame_step(t), CHASE_OMEGA)
    k = len(t)
    return CameraTrack(
        lookat=np.column_stack([smooth[:, :2], np.full(k, 0.15)]),
        distance=np.full(k, CHASE_DISTANCE_M),
        azimuth=np.degrees(smooth[:, 2]),
        elevation=np.full(k, CHASE_ELEVATION_DEG),
    )


def project(cam: mujoco.MjvGLCamera, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (n, 2) (x right, y down) of world points (n, 3) [m] seen by an OpenGL camera of
    the scene (``mjvScene.camera``) in a ``width`` × ``height`` picture; NaN for points behind it. As in
    ``mjr_render``, the frustum's left and right edges follow the picture's aspect ratio."""
    forward, up = np.asarray(cam.forward), np.asarray(cam.up)
    rel = np.atleast_2d(points) - np.asarray(cam.pos)
    depth = rel @ forward
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rel @ np.cross(forward, up)) / depth * cam.frustum_near
        y = (rel @ up) / depth * cam.frustum_near
    frustum_h = cam.frustum_top - cam.frustum_bottom
    left = cam.frustum_center - 0.5 * frustum_h * width / height
    px = np.column_stack([(x - left) / frustum_h * height, (cam.frustum_top - y) / frustum_h * height])
    px[~(depth > 0)] = np.nan
    return px
