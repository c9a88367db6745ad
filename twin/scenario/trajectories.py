"""Scenario schema: the reference paths a tracker follows (thesis §3.6: the ∞ path, the circle; the lab's
square as a polyline with blended corners), each with the extremes the arena check uses and a peak speed."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from controllers.tracking.trajectory import Polyline
from twin.scenario.strict import MAX_TIME_S, Strict, Vec2

_Strict = Strict


class LissajousCfg(_Strict):
    """The thesis's ∞ path, eqs. 3.44–3.45 (misprint fixed): x = cx + ax sin(2πt/T), y = cy + ay sin(4πt/T)."""

    type: Literal["lissajous"]
    """Selects this trajectory: the ∞ (figure-eight) path of eqs. 3.44–3.45."""
    center_m: Vec2 = (0.0, 0.0)
    """(cx, cy): the centre of the ∞ in the world frame [m]."""
    amplitude_m: Vec2
    """(ax, ay): the half-width along x and the half-height along y of the ∞ [m]."""
    period_s: float = Field(gt=0, le=MAX_TIME_S)
    """T: the time of one full ∞ [s]; the path starts at its centre at t = 0."""

    def extremes_m(self) -> list[Vec2]:
        """The corners of the box the path stays in [m]."""
        (cx, cy), (ax, ay) = self.center_m, self.amplitude_m
        return [(cx + sx * ax, cy + sy * ay) for sx in (-1, 1) for sy in (-1, 1)]

    def peak_speed_m_s(self) -> float:
        """An upper bound of the reference speed [m/s]."""
        w = 2.0 * math.pi / self.period_s
        return math.hypot(self.amplitude_m[0] * w, 2.0 * self.amplitude_m[1] * w)


class CircleCfg(_Strict):
    """Circle of eqs. 3.46–3.47: x = cx + R cos(ωt + θ0), y = cy + R sin(ωt + θ0)."""

    type: Literal["circle"]
    """Selects this trajectory: the circle of eqs. 3.46–3.47."""
    center_m: Vec2 = (0.0, 0.0)
    """(cx, cy): the circle's centre in the world frame [m]."""
    radius_m: float = Field(gt=0)
    """R: the circle's radius [m]."""
    angular_rate_rad_s: float
    """ω: the rate the reference goes round [rad/s], positive counter-clockwise; non-zero (v_r = R·|ω|)."""
    phase_rad: float = 0.0
    """θ0: the reference's angle on the circle at t = 0, counter-clockwise from the world x axis [rad]."""

    def extremes_m(self) -> list[Vec2]:
        """The corners of the box the path stays in [m]."""
        (cx, cy), r = self.center_m, self.radius_m
        return [(cx + sx * r, cy + sy * r) for sx in (-1, 1) for sy in (-1, 1)]

    def peak_speed_m_s(self) -> float:
        """The reference speed R·|ω| [m/s] (eq. 3.18)."""
        return self.radius_m * abs(self.angular_rate_rad_s)

    @field_validator("angular_rate_rad_s")
    @classmethod
    def _nonzero(cls, v: float) -> float:
        if v == 0.0:
            raise ValueError("must be non-zero (v_r = R·ω would vanish, Remark 3.2)")
        return v


class PolylineCfg(_Strict):
    """Path through corners at constant speed with circular corner blends (the lab's square)."""

    type: Literal["polyline"]
    """Selects this trajectory: corners joined by straight sides and circular blends."""
    corners_m: list[Vec2] = Field(min_length=2)
    """The corners (x, y) in the world frame, in the order driven [m] (at least 3 for a closed path)."""
    speed_m_s: float = Field(gt=0)
    """The constant reference speed along the path, on sides and blends alike [m/s]."""
    blend_radius_m: float = Field(default=0.1, gt=0)
    """Radius of the arc that rounds each corner, tangent to both sides [m]; each side must be long enough
    for the blends at its two ends."""
    closed: bool = True
    """true: the path returns to the first corner and repeats; false: it runs from the first corner to the
    last, which it then holds at rest (blends at the interior corners only)."""

    def extremes_m(self) -> list[Vec2]:
        """The corners [m] (the blended path stays inside their hull)."""
        return list(self.corners_m)

    def peak_speed_m_s(self) -> float:
        """The reference speed [m/s]."""
        return self.speed_m_s

    @model_validator(mode="after")
    def _geometry(self) -> PolylineCfg:
        """The path can be built: distinct consecutive corners, no reversal, sides long enough for the blends."""
        Polyline(np.array(self.corners_m, dtype=float), self.speed_m_s, self.blend_radius_m, self.closed)
        return self


TrajectoryCfg = Annotated[LissajousCfg | CircleCfg | PolylineCfg, Field(discriminator="type")]
