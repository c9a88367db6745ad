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


TEAM_MARGIN_M = 1.0  # around each framed point: a robot with its halo and what is near it, a UAV and its ring
TEAM_MIN_RADIUS_M = 1.5  # smallest half-height framed: a single robot keeps its surroundings in view
TEAM_OMEGA = 1.5  # rad/s: the team camera lags 1.3 s behind a steady drift
TEAM_ELEVATION_DEG = -55.0
CHASE_DISTANCE_M, CHASE_ELEVATION_DEG, CHASE_OMEGA = 1.8, -22.0, 3.0  # m, deg, rad/s


def _frame_step(t: np.ndarray) -> float:
    """Seconds between frames (1 for a single frame: nothing to smooth)."""
    return float(t[1] - t[0]) if len(t) > 1 else 1.0


def team_camera(
    t: np.ndarray, points: np.ndarray, fovy_deg: float, aspect: float, top: bool = False, reserved_top: float = 0.0
) -> CameraTrack:
    """A camera that keeps every vehicle in view: ``points`` ((K, N, 2) on the floor, or (K, N, 3) with their
    heights: UAVs in the air) [m], each widened by ``TEAM_MARGIN_M``, inside the frustum of vertical field of
    view ``fovy_deg`` and ``aspect`` (width over height), below a band ``reserved_top`` (a fraction of the
    picture's height: the legend, an inset) at its top. For a point q from the camera's lookat, in its
    forward f, right r and up u, a distance d keeps it in when (q·u + m) ≤ (1 − 2·reserved_top)·tan(fovy/2)·
    (d + q·f), (m − q·u) ≤ tan(fovy/2)·(d + q·f) and |q·r| + m ≤ aspect·tan(fovy/2)·(d + q·f). Each frame's
    lookat is the points' bounding-box centre moved along u to where the largest such d is least; lookat
    and distance are smoothed by :func:`critically_damped`, the distance never less than what keeps every
    point in from the smoothed lookat (the filter lags a growth). Oblique (elevation −55°) or, with ``top``,
    straight down; +x to the right of the picture, +y up."""
    if points.shape[-1] == 2:
        points = np.concatenate([points, np.zeros((*points.shape[:-1], 1))], axis=-1)
    elevation = math.radians(-90.0 if top else TEAM_ELEVATION_DEG)
    forward = np.array([0.0, math.cos(elevation), math.sin(elevation)])  # azimuth 90°: towards +y
    axes = (forward, np.array([1.0, 0.0, 0.0]), np.cross([1.0, 0.0, 0.0], forward))
    tan_v = math.tan(math.radians(fovy_deg) / 2)
    limits = (tan_v * (1.0 - 2.0 * reserved_top), tan_v, aspect * tan_v)
    centre = 0.5 * (points.min(axis=1) + points.max(axis=1))
    heights = (points - centre[:, None, :]) @ axes[2]
    lo, hi = heights.min(axis=1), heights.max(axis=1)  # the best shift along u lies between
    for _ in range(40):  # ternary search: the distance needed is convex in the shift
        a, b = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        worse_a = _distance_needed(points - (centre + a[:, None] * axes[2])[:, None, :], axes, limits) > (
            _distance_needed(points - (centre + b[:, None] * axes[2])[:, None, :], axes, limits)
        )
        lo, hi = np.where(worse_a, a, lo), np.where(worse_a, hi, b)
    step = _frame_step(t)
    lookat = critically_damped(centre + (0.5 * (lo + hi))[:, None] * axes[2], step, TEAM_OMEGA)
    needed = np.maximum(_distance_needed(points - lookat[:, None, :], axes, limits), TEAM_MIN_RADIUS_M / tan_v)
    distance = np.maximum(critically_damped(needed[:, None], step, TEAM_OMEGA)[:, 0], needed)
    k = len(t)
    return CameraTrack(
        lookat=lookat,
        distance=distance,
        azimuth=np.full(k, 90.0),
        elevation=np.full(k, -90.0 if top else TEAM_ELEVATION_DEG),
    )


def _distance_needed(
    q: np.ndarray, axes: tuple[np.ndarray, np.ndarray, np.ndarray], limits: tuple[float, float, float]
) -> np.ndarray:
    """(K,) [m]: the least camera distance that keeps every point q (K, N, 3) [m], relative to the lookat and
    widened by ``TEAM_MARGIN_M``, in the frustum (``team_camera``: ``limits`` are the tangents of the
    picture's top below its band, of its bottom, and of its sides)."""
    forward, right, up = axes
    top, bottom, side = limits
    m, height = TEAM_MARGIN_M, q @ up
    fit = np.maximum(np.maximum((height + m) / top, (m - height) / bottom), (np.abs(q @ right) + m) / side)
    return (fit - q @ forward).max(axis=1)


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
