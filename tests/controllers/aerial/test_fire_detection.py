"""Fire detection from pixels (``controllers.aerial.fire_detection``): a flame-coloured ellipse painted into an
image of grass is found and its centroid and contour land where a pinhole camera puts them on the ground;
the colours of the scene that are not fire (the QGV's orange trim, brick obstacles, charcoal, grass) are
never taken for it; speckle below the pixel count is ignored."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from controllers.aerial.fire_detection import FireSegmentation, PinholeCamera, detect_fire, fire_mask

CAMERA = PinholeCamera(320, 240, 60.0)
DOWN = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # columns: image right = −y, up = +x
GRASS = (96, 128, 90)


def _image(colour: tuple[int, int, int], centre_px: tuple[int, int], axes_px: tuple[int, int]) -> np.ndarray:
    img = np.zeros((240, 320, 3), np.uint8)
    img[:] = GRASS
    cv2.ellipse(img, centre_px, axes_px, 0, 0, 360, colour, -1)
    return img


def test_a_flame_coloured_region_is_found_where_the_camera_puts_it_on_the_ground() -> None:
    height = 15.0
    pos = np.array([10.0, -20.0, height])
    img = _image((255, 40, 0), (200, 80), (30, 18))  # right of centre and up: world −y and +x
    det = detect_fire(img, CAMERA, pos, DOWN)
    assert det is not None
    metres_per_px = height / CAMERA.focal_px
    # pixel (200, 80)'s centre is 40.5 px right of and 39.5 px above the image's centre (160, 120)
    expected = pos[:2] + metres_per_px * np.array([39.5, -40.5])
    np.testing.assert_allclose(det.centroid_m, expected, atol=0.1 * metres_per_px)
    # the contour: on the ground ellipse of semi-axes 30 and 18 px (18 along x, 30 along y), within 1.5 px
    d = (det.boundary_m - det.centroid_m) / metres_per_px
    r = np.hypot(d[:, 0] / 18, d[:, 1] / 30)
    assert np.abs(r - 1).max() * 18 < 1.5
    assert det.pixels == pytest.approx(np.pi * 30 * 18, rel=0.05)


def test_the_ground_footprint_is_that_of_the_field_of_view() -> None:
    width, height = CAMERA.ground_footprint_m(10.0)
    assert height == pytest.approx(2 * 10.0 * np.tan(np.radians(30.0)))
    assert width == pytest.approx(height * 320 / 240)
    top = CAMERA.rays(np.array([[159.5, 0.0]]))[0]  # the top row's centre: half a pixel inside the edge
    assert top[0] == pytest.approx(0.0, abs=1e-12)
    assert top[1] / -top[2] == pytest.approx(np.tan(np.radians(30.0)) * 119.5 / 120)


@pytest.mark.parametrize(
    "colour",
    [(242, 153, 26), (191, 89, 51), (18, 15, 13), GRASS, (255, 255, 255), (230, 200, 30)],
    ids=["qgv orange trim", "brick obstacle", "charcoal", "grass", "white", "yellow"],
)
def test_colours_that_are_not_fire_are_never_found(colour: tuple[int, int, int]) -> None:
    assert detect_fire(_image(colour, (160, 120), (60, 40)), CAMERA, np.array([0, 0, 10.0]), DOWN) is None


def test_speckle_below_the_pixel_count_is_ignored() -> None:
    img = _image(GRASS, (160, 120), (1, 1))
    rng = np.random.default_rng(3)
    for u, v in rng.integers(0, [320, 240], size=(40, 2)):
        img[v, u] = (255, 40, 0)  # isolated flame-coloured pixels: removed by the opening
    assert not fire_mask(img).any()
    small = _image((255, 40, 0), (160, 120), (1, 1))
    assert detect_fire(small, CAMERA, np.array([0, 0, 10.0]), DOWN, FireSegmentation(min_pixels=12)) is None


def test_where_the_image_edge_cuts_a_fire_its_contour_keeps_only_the_fires_own_edge() -> None:
    img = _image((255, 40, 0), (300, 120), (60, 40))  # runs off the right edge
    det = detect_fire(img, CAMERA, np.array([0, 0, 10.0]), DOWN)
    assert det is not None
    metres_per_px = 10.0 / CAMERA.focal_px
    right_edge_y = -(319 + 0.5 - 160) * metres_per_px  # world y of the last column's centres
    assert det.boundary_m[:, 1].min() > right_edge_y + 0.5 * metres_per_px


def test_a_ring_cut_by_the_image_edge_gives_the_fires_outer_edge_not_its_burnt_inside() -> None:
    img = _image((255, 40, 0), (300, 120), (60, 40))  # the front, running off the right edge
    cv2.ellipse(img, (300, 120), (50, 30), 0, 0, 360, (18, 15, 13), -1)  # the burnt ground inside it
    det = detect_fire(img, CAMERA, np.array([0, 0, 10.0]), DOWN)
    assert det is not None
    metres_per_px = 10.0 / CAMERA.focal_px
    d = (det.boundary_m - [metres_per_px * (120 - 120.5), -metres_per_px * (300.5 - 160)]) / metres_per_px
    r = np.hypot(d[:, 0] / 40, d[:, 1] / 60)  # on the front's outer ellipse (40 px along x, 60 along y)
    assert np.abs(r - 1).max() * 40 < 1.5
