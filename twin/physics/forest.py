"""The fire mission's forest (``ch3_sim5_fire``): trees on a jittered grid over the mission's area, visual
only and cheap to render (two geoms a tree: a trunk cylinder and an ellipsoid crown, no mesh, no contact).

Trees stand ``SPACING_M`` apart (± a third of that at random, a fixed seed: every run draws the same
forest) over ``AREA_M``, except within ``CLEAR_M`` of the robots' paths (their start, reference polyline
and, for followers, their slots on either side: the QGVs drive on tracks through the forest), and within
``FIRE_CLEARING_M`` of the ignition point plus the fire's final extent: a UAV's camera looks down on the
fire through a clearing (crowns over the front would hide it, and the twin draws the fire on the ground).
The crowns are a lit mid green (HSV value above the detector's burnt-ground threshold, so no crown next to
the fire's image joins its extent).
"""

from __future__ import annotations

import mujoco
import numpy as np

AREA_M = ((-40.0, 40.0), (-70.0, 10.0))
SPACING_M = 7.0
CLEAR_M = 9.0
FIRE_CLEARING_M = 4.0
TRUNK_RGBA = (0.36, 0.25, 0.15, 1.0)
CROWN_RGBA = (0.25, 0.50, 0.22, 1.0)


def _distance_to_polyline(p: np.ndarray, corners: np.ndarray) -> float:
    if len(corners) == 1:
        return float(np.hypot(*(p - corners[0])))
    a, b = corners[:-1], corners[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    return float(np.hypot(*(a + s[:, None] * ab - p).T).min())


def add_forest(spec: mujoco.MjSpec, tracks: list[np.ndarray], fire_centre_m: np.ndarray, fire_radius_m: float) -> int:
    """Plant the trees (module docstring) around ``tracks`` (polylines (K, 2) [m] the robots keep clear) and a
    clearing of ``fire_radius_m`` + ``FIRE_CLEARING_M`` around ``fire_centre_m``; returns how many."""
    rng = np.random.default_rng(20161)
    (x0, x1), (y0, y1) = AREA_M
    n = 0
    for x in np.arange(x0, x1, SPACING_M):
        for y in np.arange(y0, y1, SPACING_M):
            p = np.array([x, y]) + rng.uniform(-SPACING_M / 3, SPACING_M / 3, 2)
            height, crown = rng.uniform(5.0, 8.0), rng.uniform(1.4, 2.2)
            if np.hypot(*(p - fire_centre_m)) < fire_radius_m + FIRE_CLEARING_M + crown:
                continue
            if any(_distance_to_polyline(p, t) < CLEAR_M for t in tracks):
                continue
            trunk = spec.worldbody.add_geom()  # unnamed: no contact sensor looks for them
            trunk.type = mujoco.mjtGeom.mjGEOM_CYLINDER
            trunk.size, trunk.pos = [0.18, height / 2, 0.0], [p[0], p[1], height / 2]
            crown_geom = spec.worldbody.add_geom()
            crown_geom.type = mujoco.mjtGeom.mjGEOM_ELLIPSOID
            crown_geom.size, crown_geom.pos = [crown, crown, 0.45 * height], [p[0], p[1], 0.75 * height]
            for g, rgba in ((trunk, TRUNK_RGBA), (crown_geom, CROWN_RGBA)):
                g.contype = g.conaffinity = 0
                g.group, g.density, g.rgba = 1, 0.0, list(rgba)
            n += 1
    return n


def mission_tracks(leader_path: np.ndarray, starts: list[np.ndarray]) -> list[np.ndarray]:
    """The polylines the forest keeps clear: the leader's path and each robot's start joined to it."""
    return [leader_path, *(np.vstack([s, leader_path[min(1, len(leader_path) - 1)]]) for s in starts)]
