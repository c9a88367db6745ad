"""The QGV's footprint on the floor: where its collision geometry is, relative to its reference point q.

The thesis's robots are points (its safety distance D is between reference points); a QGV is a
0.48 × 0.415 m body whose q, the midpoint of the driven axle, sits 0.10 m behind its front and 0.38 m ahead of
its rear. Two robots whose q are D = 0.5 m apart can overlap (rear to rear: 0.76 m of body). What is
contact-free is a clearance between footprints:

- :func:`clearance_m`: the exact distance between two footprint rectangles (0 when they overlap), for the
  twin's metrics and the ground station's contact gate;
- :data:`BODY_CENTRE_BEHIND_Q_M` and :data:`BODY_RADIUS_M`: the centre and radius of the smallest circle
  about the rectangle's centre line that holds the collision geoms (chassis box, wheel cylinders, caster),
  so that two robots whose body centres are more than 2·R apart cannot touch, whatever their headings —
  the distance a planner can bound along a path (``controllers.reconfiguration.plan``, ``body_offset_m``).

Values from the collision geoms of ``models/qgv/qgv.xml`` (held against them by ``tests/controllers/test_qgv.py``):
the chassis box x ∈ [−0.38, 0.10] m, y ∈ ±0.165 m; the drive-wheel cylinders, radius 0.078 m at y = ±0.2,
out to y = ±0.2075 m; the caster inside the chassis outline.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

FOOTPRINT_X_M = (-0.38, 0.10)
"""The footprint's rear and front along the robot's x axis, from q [m]."""
FOOTPRINT_HALF_WIDTH_M = 0.2075
"""Half its width over the wheels' collision cylinders [m]."""
BODY_CENTRE_BEHIND_Q_M = 0.14
"""The footprint's centre behind q [m]."""
_CHASSIS_HALF_WIDTH_M = 0.165
_WHEEL_RADIUS_M = 0.078
BODY_RADIUS_M = max(
    math.hypot(-FOOTPRINT_X_M[0] - BODY_CENTRE_BEHIND_Q_M, _CHASSIS_HALF_WIDTH_M),  # a chassis corner, 0.291 m
    math.hypot(BODY_CENTRE_BEHIND_Q_M + _WHEEL_RADIUS_M, FOOTPRINT_HALF_WIDTH_M),  # a wheel's outer edge, 0.301 m
)
"""The circle about the body centre that holds the collision geoms [m] (0.301 m)."""
REACH_M = math.hypot(FOOTPRINT_X_M[0], FOOTPRINT_HALF_WIDTH_M)
"""The footprint's farthest point from q [m] (a rear corner, 0.433 m): q this far inside a wall keeps the
robot off it, whatever its heading."""


def body_centre(pose: ArrayLike) -> np.ndarray:
    """Body centres (..., 2) [m] of poses (..., 3): x, y [m], yaw [rad] of q."""
    p = np.asarray(pose, dtype=float)
    return p[..., :2] - BODY_CENTRE_BEHIND_Q_M * np.stack([np.cos(p[..., 2]), np.sin(p[..., 2])], -1)


def corners(pose: ArrayLike) -> np.ndarray:
    """The footprint rectangle's corners (..., 4, 2) [m], counter-clockwise, of poses (..., 3)."""
    p = np.asarray(pose, dtype=float)
    (x0, x1), w = FOOTPRINT_X_M, FOOTPRINT_HALF_WIDTH_M
    local = np.array([[x0, -w], [x1, -w], [x1, w], [x0, w]])
    c, s = np.cos(p[..., 2])[..., None], np.sin(p[..., 2])[..., None]
    return np.stack(
        [p[..., None, 0] + c * local[:, 0] - s * local[:, 1], p[..., None, 1] + s * local[:, 0] + c * local[:, 1]], -1
    )


def _point_to_edges(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Smallest distance (...,) from each of the points (..., 4, 2) to the edges of poly (..., 4, 2)."""
    a = poly[..., None, :, :]  # (..., 1, 4, 2) edge starts
    b = np.roll(poly, -1, axis=-2)[..., None, :, :]
    p = points[..., :, None, :]  # (..., 4, 1, 2)
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.sum(ab * ab, -1), 0.0, 1.0)
    d = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)
    return d.min(axis=(-1, -2))


def _separated(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether two rectangles (..., 4, 2) are disjoint (a separating axis among their edge normals)."""
    out = np.zeros(a.shape[:-2], dtype=bool)
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=-2) - poly
        normals = np.stack([-edges[..., 1], edges[..., 0]], -1)  # (..., 4, 2)
        pa = np.einsum("...kd,...jd->...kj", normals, a)  # (..., 4 axes, 4 points)
        pb = np.einsum("...kd,...jd->...kj", normals, b)
        gap = (pa.max(-1) < pb.min(-1)) | (pb.max(-1) < pa.min(-1))
        out |= gap.any(-1)
    return out


def clearance_m(pose_a: ArrayLike, pose_b: ArrayLike) -> np.ndarray:
    """The distance [m] between the footprints of robots at poses (..., 3) and (..., 3), 0 where they overlap."""
    a, b = corners(pose_a), corners(pose_b)
    gap = np.minimum(_point_to_edges(a, b), _point_to_edges(b, a))
    return np.where(_separated(a, b), gap, 0.0)
