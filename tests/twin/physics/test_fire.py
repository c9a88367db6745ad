"""The fire as the world draws it (``twin.physics.fire``): its front's outer edge is the spread model's
closed-form perimeter at every time, the burnt ground lies a front's width inside it, nothing shows before
ignition, and the geoms never touch anything."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from controllers.aerial.fire_spread import FireSpread
from twin.physics.fire import BURNT, FRONT, add_fire, fire_geoms
from twin.physics.scene import build_spec

SPREAD = FireSpread((0.0, -25.0), 0.05, wind_m_s=2.0, wind_dir_rad=math.radians(60), t_ignition_s=10.0)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    spec = build_spec("field", [])
    add_fire(spec)
    return spec.compile()


@pytest.mark.parametrize("t", [30.0, 70.0, 200.0])
def test_the_front_is_the_closed_form_perimeter(model: mujoco.MjModel, t: float) -> None:
    g = fire_geoms(SPREAD, t, front_width_m=0.5)
    g.apply(model)
    centre, a, b = SPREAD.ellipse(t)
    front, burnt = model.geom(FRONT), model.geom(BURNT)
    np.testing.assert_allclose(front.pos[:2], centre)
    np.testing.assert_allclose(front.size[:2], [a, b])
    np.testing.assert_allclose(burnt.size[:2], [max(a - 0.5, 1e-3), max(b - 0.5, 1e-3)])
    assert burnt.pos[2] > front.pos[2]  # drawn over the front: the front shows as a ring
    # the ellipsoid's rim, rotated by its quaternion, lies on the spread model's perimeter
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, front.quat)
    phi = np.linspace(0, 2 * np.pi, 36, endpoint=False)
    rim = centre + (rot.reshape(3, 3)[:2, :2] @ np.vstack([a * np.cos(phi), b * np.sin(phi)])).T
    assert SPREAD.burning(rim * 0.999 + centre * 0.001, t).all()
    assert not SPREAD.burning(rim * 1.001 - centre * 0.001, t).any()
    assert front.rgba[3] == 1.0


def test_nothing_shows_before_ignition_and_nothing_collides(model: mujoco.MjModel) -> None:
    fire_geoms(SPREAD, 5.0, 0.5).apply(model)
    for name in (FRONT, BURNT):
        g = model.geom(name)
        assert g.rgba[3] == 0.0
        assert g.contype[0] == 0 and g.conaffinity[0] == 0


def test_the_forest_keeps_the_tracks_and_a_clearing_round_the_fire_and_touches_nothing() -> None:
    from twin.physics.fire import fire_of
    from twin.physics.forest import CLEAR_M, FIRE_CLEARING_M
    from twin.physics.scene import build_scene
    from twin.scenario import load_scenario

    scn, _ = load_scenario("ch3_sim5_fire")
    model = build_scene(scn).compile()
    crowns = [
        g
        for g in range(model.ngeom)
        if not model.geom(g).name and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
    ]
    assert len(crowns) > 50
    assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in crowns)
    xy = model.geom_pos[crowns, :2]
    path = np.array(scn.robots[0].controller.trajectory.corners_m)
    t = np.linspace(0, 1, 200)[:, None]
    dense = np.vstack([a + t * (b - a) for a, b in zip(path[:-1], path[1:])])
    assert np.hypot(*(xy[:, None] - dense[None]).transpose(2, 0, 1)).min() >= CLEAR_M
    centre, a, _ = fire_of(scn).ellipse(scn.duration_s)
    assert (np.hypot(*(xy - centre).T) - model.geom_size[crowns, 0]).min() >= a + FIRE_CLEARING_M
