"""The QGV's footprint: rectangle clearance against hand geometry, the body circle against the collision geoms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.reconfiguration.footprint import (
    BODY_CENTRE_BEHIND_Q_M,
    BODY_RADIUS_M,
    FOOTPRINT_HALF_WIDTH_M,
    FOOTPRINT_X_M,
    REACH_M,
    body_centre,
    clearance_m,
    corners,
)

WIDTH = 2 * FOOTPRINT_HALF_WIDTH_M  # 0.415 m
LENGTH = FOOTPRINT_X_M[1] - FOOTPRINT_X_M[0]  # 0.48 m


@pytest.mark.parametrize(
    ("b", "expected"),
    [
        ((0.0, 0.75, 0.0), 0.75 - WIDTH),  # abreast, same heading: the gap between the wheels
        ((-0.75, 0.0, 0.0), 0.75 - LENGTH),  # in column: the follower's front to the leader's rear
        ((0.0, 0.0, 0.0), 0.0),  # on top of each other
        ((0.2, 0.1, 1.0), 0.0),  # overlapping at an angle
    ],
)
def test_clearance_between_two_footprints(b, expected):
    assert float(clearance_m((0.0, 0.0, 0.0), b)) == pytest.approx(expected, abs=1e-12)


def test_clearance_at_right_angles_is_corner_to_edge():
    """B turned 90° straight ahead of A: A's front edge (x = 0.10) to B's nearest edge (its side, at
    x_B − 0.2075): the clearance is x_B − 0.2075 − 0.10."""
    assert float(clearance_m((0, 0, 0), (1.0, 0.0, math.pi / 2))) == pytest.approx(1.0 - 0.2075 - 0.10, abs=1e-12)


def test_clearance_is_symmetric_and_batched():
    rng = np.random.default_rng(3)
    a = np.column_stack([rng.uniform(-1, 1, (200, 2)), rng.uniform(-np.pi, np.pi, 200)])
    b = np.column_stack([rng.uniform(-1, 1, (200, 2)), rng.uniform(-np.pi, np.pi, 200)])
    ab, ba = clearance_m(a, b), clearance_m(b, a)
    np.testing.assert_allclose(ab, ba, atol=1e-12)
    np.testing.assert_allclose(ab[:5], [float(clearance_m(a[k], b[k])) for k in range(5)])
    # never more than the distance between the q (both lie inside their rectangles)
    assert np.all(ab <= np.linalg.norm(a[:, :2] - b[:, :2], axis=-1) + 1e-12)


def test_body_circle_holds_the_collision_geoms_and_reach_is_the_far_corner():
    """The chassis box's corners (x ∈ [−0.38, 0.10] m, y = ±0.165 m) and the drive wheels' outer rims
    (radius 0.078 m about the axle, out to y = ±0.2075 m) lie within R of the body centre; the bounding
    rectangle's corners (which no geom reaches) do not need to."""
    geoms = [(x, y) for x in FOOTPRINT_X_M for y in (-0.165, 0.165)]
    geoms += [
        (r * math.cos(a), s * FOOTPRINT_HALF_WIDTH_M)
        for a in np.linspace(0, math.pi, 19)
        for r in (0.078,)
        for s in (-1, 1)
    ]
    centre = np.array([-BODY_CENTRE_BEHIND_Q_M, 0.0])
    assert max(np.linalg.norm(np.array(g) - centre) for g in geoms) == pytest.approx(BODY_RADIUS_M)
    pose = np.array([0.3, -0.2, 0.7])
    assert np.linalg.norm(body_centre(pose) - pose[:2]) == pytest.approx(BODY_CENTRE_BEHIND_Q_M)
    assert np.max(np.linalg.norm(corners(pose) - pose[:2], axis=-1)) == pytest.approx(REACH_M)
