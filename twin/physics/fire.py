"""The forest fire as the world draws it (``ch3_sim5_fire``): its flame front and burnt ground as two flat
ellipses on the floor, posed from the spread model at each frame.

The fire is the world's, not the robots': it is drawn from ``controllers.aerial.fire_spread.FireSpread``'s closed
form (the true perimeter), and the UAVs learn of it only from what their cameras render
(``controllers.aerial.fire_detection``). Two visual ellipsoids, no contact, a few millimetres thick:

- ``fire/front``: the flame front, emissive red-orange (it glows whatever the light), out to the true
  perimeter;
- ``fire/burnt``: the burnt ground behind the front, charcoal, the perimeter shrunk by ``front_width_m`` and
  drawn just above the front, so that from above the front shows as a ring ``front_width_m`` wide whose
  outer edge is the perimeter (all of a fire younger than that is front).

Before ignition both are transparent. Changing a geom's size, pose and colour between frames is a
rendering-only change of the compiled model (no collision: contype and conaffinity 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.aerial.fire_spread import FireSpread
from twin.scenario import Scenario

FRONT, BURNT = "fire/front", "fire/burnt"
FRONT_RGBA = (1.0, 0.08, 0.0, 1.0)
BURNT_RGBA = (0.07, 0.06, 0.05, 1.0)
HALF_THICKNESS_M = 0.002
MIN_SIZE_M = 1e-3


@dataclass(frozen=True)
class FireGeoms:
    """What the renderer needs of the fire at one instant: per geom, centre (3,), half-sizes (3,),
    orientation (w, x, y, z) and colour (4,)."""

    pos: dict[str, np.ndarray]
    size: dict[str, np.ndarray]
    quat: dict[str, np.ndarray]
    rgba: dict[str, np.ndarray]

    def apply(self, model: mujoco.MjModel) -> None:
        """Write into a compiled model that has the fire's geoms (:func:`add_fire`)."""
        for name in (FRONT, BURNT):
            g = model.geom(name).id
            model.geom_pos[g], model.geom_size[g] = self.pos[name], self.size[name]
            model.geom_quat[g], model.geom_rgba[g] = self.quat[name], self.rgba[name]
            model.geom_rbound[g] = float(self.size[name].max())
            model.geom_sameframe[g] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE  # else an identity quat compiled in wins

    def as_json(self) -> dict[str, dict[str, list[float]]]:
        fields = {"pos": self.pos, "size": self.size, "quat": self.quat, "rgba": self.rgba}
        return {n: {k: [float(x) for x in v[n]] for k, v in fields.items()} for n in (FRONT, BURNT)}

    @classmethod
    def from_json(cls, raw: dict[str, dict[str, list[float]]]) -> FireGeoms:
        def field(k: str) -> dict[str, np.ndarray]:
            return {n: np.asarray(raw[n][k], dtype=float) for n in (FRONT, BURNT)}

        return cls(field("pos"), field("size"), field("quat"), field("rgba"))


def add_fire(spec: mujoco.MjSpec) -> None:
    """Add the fire's two geoms to a scene's world body (transparent until posed)."""
    for name, z in ((FRONT, HALF_THICKNESS_M), (BURNT, 3 * HALF_THICKNESS_M)):
        g = spec.worldbody.add_geom()
        g.name, g.type = name, mujoco.mjtGeom.mjGEOM_ELLIPSOID
        g.size = [MIN_SIZE_M, MIN_SIZE_M, HALF_THICKNESS_M]
        g.pos = [0.0, 0.0, z]
        g.contype = g.conaffinity = 0
        g.group = 1
        g.rgba = [0.0, 0.0, 0.0, 0.0]
    spec.add_material(name="fire/glow", emission=1.0, specular=0.0, reflectance=0.0)
    spec.geom(FRONT).material = "fire/glow"


def fire_geoms(spread: FireSpread, t: float, front_width_m: float) -> FireGeoms:
    """The fire's geoms at time t [s]: the true perimeter of ``spread`` (its closed form)."""
    centre, a, b = spread.ellipse(t)
    lit = a > 0.0
    yaw = spread.wind_dir_rad
    quat = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    size_front = np.array([max(a, MIN_SIZE_M), max(b, MIN_SIZE_M), HALF_THICKNESS_M])
    size_burnt = np.array([max(a - front_width_m, MIN_SIZE_M), max(b - front_width_m, MIN_SIZE_M), HALF_THICKNESS_M])
    hidden = np.zeros(4)
    return FireGeoms(
        pos={FRONT: np.array([*centre, HALF_THICKNESS_M]), BURNT: np.array([*centre, 3 * HALF_THICKNESS_M])},
        size={FRONT: size_front, BURNT: size_burnt},
        quat={FRONT: quat, BURNT: quat.copy()},
        rgba={FRONT: np.array(FRONT_RGBA) if lit else hidden, BURNT: np.array(BURNT_RGBA) if lit else hidden},
    )


def fire_of(scn: Scenario) -> FireSpread:
    """The scenario's fire (its ``fire`` block) as the spread model."""
    f = scn.fire
    if f is None:
        raise ValueError(f"scenario {scn.id!r} has no fire")
    return FireSpread(f.ignition_m, f.head_rate_m_s, f.wind_m_s, math.radians(f.wind_dir_deg), f.t_ignition_s)
