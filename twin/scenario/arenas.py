"""The arenas a scenario can name, and the extent of each one's floor, read from its MJCF without MuJoCo.

A scenario's starts, obstacles, slots and reference paths must lie on the floor (``twin.scenario.schema``);
the validator of a run checks the robots against the same floor in the compiled scene
(``twin.physics.validator.floor_extent``, held equal to this one by ``tests/twin/scenario/test_files.py``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache

from twin.scenario.shipped import shipped

ARENA_DIR = shipped("models") / "arenas"
ARENA_FILES = {"lab": ARENA_DIR / "lab.xml", "field": ARENA_DIR / "field.xml"}
"""Arena name → MJCF file: the OptiTrack lab (6 × 6 m) and the open field (200 × 200 m)."""


@dataclass(frozen=True)
class Floor:
    """An arena's floor: the rectangle of its plane geom named ``floor`` [m]."""

    arena: str
    center_m: tuple[float, float]
    half_m: tuple[float, float]

    def contains(self, x: float, y: float) -> bool:
        return abs(x - self.center_m[0]) <= self.half_m[0] and abs(y - self.center_m[1]) <= self.half_m[1]

    @property
    def diagonal_m(self) -> float:
        """The longest straight line on the floor [m]."""
        return 2.0 * math.hypot(*self.half_m)

    def describe(self) -> str:
        (cx, cy), (hx, hy) = self.center_m, self.half_m
        return f"the {self.arena} arena's floor (x in [{cx - hx:g}, {cx + hx:g}] m, y in [{cy - hy:g}, {cy + hy:g}] m)"


@cache
def floor(arena: str) -> Floor:
    """The floor of ``arena`` (a key of :data:`ARENA_FILES`), from its ``<geom name="floor" type="plane">``."""
    geom = next(g for g in ET.parse(ARENA_FILES[arena]).iter("geom") if g.get("name") == "floor")
    hx, hy = (float(v) for v in (geom.get("size") or "").split()[:2])
    cx, cy = (float(v) for v in (geom.get("pos") or "0 0 0").split()[:2])
    return Floor(arena, (cx, cy), (hx, hy))
