"""Fire detection from a UAV's downward camera (thesis §3.5, Fig. 3.6 step iii: "once a fire is detected by
the i-th UAV"): colour segmentation of the image with OpenCV and the burning pixels' ground positions.

Input is what a UAV has: one RGB image (rows top to bottom) and its camera's pose from its own navigation;
nothing of the simulated fire is read. Steps:

1. **segment**: flame pixels are saturated, bright and red to orange, in OpenCV's HSV (H in 0–180):
   H ≤ ``max_hue`` or H ≥ 180 − ``max_hue``, S ≥ ``min_saturation``, V ≥ ``min_value``
   (``cv2.inRange``), then a morphological opening (3 × 3) drops isolated pixels. The defaults take the
   twin's glowing front (about (255, 64, 0)) and leave out the QGV's orange trim (H ≈ 18) and the lab's
   brick obstacles (S ≈ 186), which the tests check;
2. **decide**: a fire is seen when at least ``min_pixels`` remain;
3. **locate**: the fire's extent is the burning pixels with the dark burnt ground that touches them (V ≤
   ``max_burnt_value``, connected components of both that hold a burning pixel: where the image's edge
   cuts the front's ring, the ring alone would have its inner, burnt side in its outer contour); the outer
   contours of that extent (``cv2.findContours``; without the pixels on the image's edge, where the
   footprint and not the fire ends a region) and the centroid of the burning pixels are cast as rays
   through a pinhole camera (``PinholeCamera``: MuJoCo's convention, the camera looks along its −z, x
   right, y up, vertical field of view ``fovy``) and intersected with the ground plane z = ``ground_z_m``:
   the world points a leader WMR fits the perimeter to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class PinholeCamera:
    """Image size [px] and vertical field of view [deg] of a camera with square pixels."""

    width_px: int
    height_px: int
    fovy_deg: float

    @property
    def focal_px(self) -> float:
        return 0.5 * self.height_px / math.tan(math.radians(self.fovy_deg) / 2)

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """Unit directions (n × 3) in the camera frame through pixel centres (n × 2, column u, row v)."""
        u, v = pixels[:, 0] + 0.5 - 0.5 * self.width_px, pixels[:, 1] + 0.5 - 0.5 * self.height_px
        d = np.column_stack([u / self.focal_px, -v / self.focal_px, -np.ones(len(pixels))])
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def ground_footprint_m(self, height_m: float) -> tuple[float, float]:
        """Width and height [m] of the ground seen straight down from ``height_m``."""
        return self.width_px * height_m / self.focal_px, self.height_px * height_m / self.focal_px


@dataclass(frozen=True)
class FireSegmentation:
    """Thresholds of step 1 (OpenCV HSV units) and the pixel count of step 2."""

    max_hue: int = 12
    min_saturation: int = 200
    min_value: int = 220
    min_pixels: int = 12
    max_burnt_value: int = 60
    """Darker pixels that touch flames are the burnt ground behind the front (step 3)."""


@dataclass(frozen=True)
class FireDetection:
    """A fire seen in one image: how many pixels burn, their centroid and contour points on the ground [m]."""

    pixels: int
    centroid_m: np.ndarray
    """(2,) world x, y."""
    boundary_m: np.ndarray
    """(n × 2) world x, y of the burning regions' outer contours (none where the image's edge cuts them)."""


def fire_mask(rgb: np.ndarray, seg: FireSegmentation = FireSegmentation()) -> np.ndarray:
    """Boolean (h × w): the burning pixels of an RGB image (uint8, h × w × 3)."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    low = cv2.inRange(hsv, (0, seg.min_saturation, seg.min_value), (seg.max_hue, 255, 255))
    high = cv2.inRange(hsv, (180 - seg.max_hue, seg.min_saturation, seg.min_value), (180, 255, 255))
    mask = cv2.morphologyEx(cv2.bitwise_or(low, high), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    return mask > 0


def _extent(rgb: np.ndarray, flames: np.ndarray, seg: FireSegmentation) -> np.ndarray:
    """uint8 mask of the burning pixels and the dark pixels connected to them (step 3)."""
    value = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)[..., 2]
    both = (flames | (value <= seg.max_burnt_value)).astype(np.uint8)
    _, labels = cv2.connectedComponents(both, connectivity=8)
    burning = np.unique(labels[flames])
    return np.isin(labels, burning[burning > 0]).astype(np.uint8)


def _on_ground(
    camera: PinholeCamera, pixels: np.ndarray, cam_pos: np.ndarray, cam_rot: np.ndarray, ground_z_m: float
) -> np.ndarray:
    d = camera.rays(pixels) @ cam_rot.T  # camera frame → world (columns of cam_rot: the camera's axes)
    s = (ground_z_m - cam_pos[2]) / np.where(d[:, 2] < -1e-9, d[:, 2], np.nan)  # rays that look down only
    return (cam_pos + s[:, None] * d)[:, :2]


def detect_fire(
    rgb: np.ndarray,
    camera: PinholeCamera,
    cam_pos: np.ndarray,
    cam_rot: np.ndarray,
    seg: FireSegmentation = FireSegmentation(),
    ground_z_m: float = 0.0,
) -> FireDetection | None:
    """The fire in one image taken from ``cam_pos`` [m] with orientation ``cam_rot`` (3 × 3, camera →
    world), or None when fewer than ``seg.min_pixels`` burn."""
    mask = fire_mask(rgb, seg)
    count = int(mask.sum())
    if count < seg.min_pixels:
        return None
    rows, cols = np.nonzero(mask)
    centroid = np.array([[cols.mean(), rows.mean()]])
    contours, _ = cv2.findContours(_extent(rgb, mask, seg), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    boundary = np.vstack([c.reshape(-1, 2) for c in contours]).astype(float)
    h, w = mask.shape
    inside = (boundary[:, 0] > 0) & (boundary[:, 0] < w - 1) & (boundary[:, 1] > 0) & (boundary[:, 1] < h - 1)
    boundary = boundary[inside]  # where the image's edge cuts a fire, its contour is not the fire's
    return FireDetection(
        pixels=count,
        centroid_m=_on_ground(camera, centroid, cam_pos, cam_rot, ground_z_m)[0],
        boundary_m=_on_ground(camera, boundary, cam_pos, cam_rot, ground_z_m),
    )
