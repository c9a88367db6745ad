"""The leader WMR's estimate of the fire from the UAVs' detections, and the UAVs' perimeter path (thesis
§3.5, Fig. 3.6 steps iii–iv: "the leader WMR controller will re-plan the UAVs reference trajectory and the
new formation reconfiguration based on calculating the fire spread model").

1. **Ellipse of one moment** (:func:`fit_ellipse`): the detections' contour points on the ground
   (``controllers.aerial.fire_detection``) of the last ``window_s`` seconds, from any UAV, fitted by Fitzgibbon's
   direct least-squares ellipse (``cv2.fitEllipseDirect``): centre, semi-axes, direction of the major axis;
   kept only if the points go round at least ``MIN_COVERAGE_SECTORS`` of its twelve 30° sectors.
2. **The spread model's parameters** (:class:`SpreadEstimator`): under constant conditions the model of
   ``controllers.aerial.fire_spread`` grows every semi-axis linearly from the ignition time and moves the centre
   downwind at a constant rate. Straight-line least squares over the moments give the rates a_r, b_r and
   the ignition time t₀ (where a(t) = 0); the wind's direction is the major axis (axial mean), turned
   to where the centre drifts; the ignition point is the centre's line at t₀. The model's own parameters
   follow: LB = a_r / b_r, the wind speed U that gives it (Anderson's LB(U) inverted, ``scipy.optimize``'s
   ``brentq``), HB(LB), and the head fire's rate R = 2a_r / (1 + 1/HB). The estimate is a
   ``FireSpread``: it predicts the perimeter at any later time.
3. **Perimeter path** (:class:`PerimeterPath`): n UAVs spaced 2π/n apart in the ellipse's parametric
   angle (the thesis's "formation angle 120°" for three), all moving along it at a ground speed, flown
   ``standoff_m`` outside the predicted perimeter (so the downward cameras keep the front in view) at
   a fixed altitude; positions and velocities are the exact derivatives of that moving point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.optimize import brentq

from controllers.aerial.fire_spread import FireSpread, head_to_back, length_to_breadth

MIN_POINTS = 6
MIN_COVERAGE_SECTORS = 9
"""Of the ellipse's 12 sectors of 30°, how many a moment's points must reach for its fit to count: an arc
seen at a footprint's edge fits ellipses of almost any size (measured: the first estimate's ignition time
off by 95 s when they counted)."""
MAX_WIND_M_S = 40.0


@dataclass(frozen=True)
class EllipseFit:
    """A perimeter at one moment: centre [m], semi-axes [m] and the major axis's direction [rad, mod π]."""

    t_s: float
    centre_m: np.ndarray
    semi_major_m: float
    semi_minor_m: float
    major_dir_rad: float


def fit_ellipse(points_m: np.ndarray, t_s: float) -> EllipseFit | None:
    """Fitzgibbon's direct fit to ground points (n × 2) [m]; None with fewer than ``MIN_POINTS``."""
    if len(points_m) < MIN_POINTS:
        return None
    (cx, cy), (w, h), angle = cv2.fitEllipseDirect(np.asarray(points_m, dtype=np.float32))
    if not (np.isfinite([cx, cy, w, h, angle]).all() and w > 0 and h > 0):
        return None
    direction = math.radians(angle) + (0.0 if w >= h else math.pi / 2)  # angle is the first axis's (w)
    return EllipseFit(t_s, np.array([cx, cy]), max(w, h) / 2, min(w, h) / 2, direction % math.pi)


def coverage_sectors(fit: EllipseFit, points_m: np.ndarray) -> int:
    """How many of the fitted ellipse's twelve 30° sectors (of its parametric angle) hold points."""
    u = np.array([math.cos(fit.major_dir_rad), math.sin(fit.major_dir_rad)])
    d = np.asarray(points_m, dtype=float) - fit.centre_m
    angle = np.arctan2(d @ np.array([-u[1], u[0]]) / fit.semi_minor_m, d @ u / fit.semi_major_m)
    return int(len(np.unique(np.floor((angle + math.pi) / (math.pi / 6)).astype(int) % 12)))


def _line(t: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Slope and intercept of y ≈ slope·t + intercept (least squares)."""
    slope, intercept = np.polyfit(t, y, 1)
    return float(slope), float(intercept)


def wind_for_length_to_breadth(lb: float) -> float:
    """The midflame wind [m/s] at which Anderson's LB(U) equals ``lb`` (0 for lb ≤ 1)."""
    if lb <= 1.0:
        return 0.0
    if lb >= length_to_breadth(MAX_WIND_M_S):
        return MAX_WIND_M_S
    return float(brentq(lambda u: length_to_breadth(u) - lb, 0.0, MAX_WIND_M_S))


@dataclass
class SpreadEstimator:
    """Collects the detections' ground points and estimates the fire's spread model from them."""

    window_s: float = 2.0
    """Points of the last this many seconds make one moment's ellipse."""
    min_span_s: float = 8.0
    """The moments must span at least this long before the rates are trusted."""
    fits: list[EllipseFit] = field(default_factory=list)
    _points: list[tuple[float, np.ndarray]] = field(default_factory=list)

    def add(self, t_s: float, boundary_m: np.ndarray) -> EllipseFit | None:
        """Record one detection's contour points seen at t_s [s]; returns the ellipse of this moment."""
        self._points.append((t_s, np.asarray(boundary_m, dtype=float)))
        self._points = [(t, p) for t, p in self._points if t >= t_s - self.window_s]
        points = np.vstack([p for _, p in self._points])
        fit = fit_ellipse(points, t_s)
        if fit is None or coverage_sectors(fit, points) < MIN_COVERAGE_SECTORS:
            return None
        self.fits.append(fit)
        return fit

    def spread(self) -> FireSpread | None:
        """The spread model the moments so far imply (module docstring), or None before ``min_span_s``."""
        if len(self.fits) < 3 or self.fits[-1].t_s - self.fits[0].t_s < self.min_span_s:
            return None
        t = np.array([f.t_s for f in self.fits])
        a_r, a_0 = _line(t, np.array([f.semi_major_m for f in self.fits]))
        b_r, _ = _line(t, np.array([f.semi_minor_m for f in self.fits]))
        if a_r <= 0 or b_r <= 0:
            return None
        t_ign = -a_0 / a_r
        doubled = np.array([2 * f.major_dir_rad for f in self.fits])
        axis = 0.5 * math.atan2(np.sin(doubled).mean(), np.cos(doubled).mean())
        u = np.array([math.cos(axis), math.sin(axis)])
        centres = np.array([f.centre_m for f in self.fits])
        drift, _ = _line(t, centres @ u)
        if drift < 0:  # the centre moves downwind
            axis, u = axis + math.pi, -u
        lb = a_r / b_r
        hb = head_to_back(max(lb, 1.0))
        head = 2 * a_r / (1 + 1 / hb)
        c_r = 0.5 * (head - head / hb)
        # the ignition point: each centre less its downwind drift since t₀, averaged
        ignition = (centres - np.outer(c_r * (t - t_ign), u)).mean(axis=0)
        return FireSpread(
            (float(ignition[0]), float(ignition[1])), head, wind_for_length_to_breadth(lb), axis % (2 * math.pi), t_ign
        )


@dataclass(frozen=True)
class PerimeterPath:
    """``n`` UAVs on the predicted perimeter of ``spread`` (step 3 of the module docstring), from ``t0_s``.

    The parametric rate is fixed at the start, from ``speed_m_s`` at the perimeter then (a rate that
    followed the growing ellipse would make the phase jump): the ground speed grows with the fire."""

    spread: FireSpread
    t0_s: float
    n: int
    phase0_rad: float
    speed_m_s: float
    standoff_m: float
    altitude_m: float

    @property
    def rate_rad_s(self) -> float:
        _, a, b = self.spread.ellipse(self.t0_s)
        return self.speed_m_s / (0.5 * (a + b) + self.standoff_m)

    def references(self, t_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """(position (3,) [m], velocity (3,) [m/s]) of each UAV at t_s."""
        centre, a, b = self.spread.ellipse(t_s)
        a_r, b_r, c_r = self.spread.rates if t_s > self.spread.t_ignition_s else (0.0, 0.0, 0.0)
        u = np.array([math.cos(self.spread.wind_dir_rad), math.sin(self.spread.wind_dir_rad)])
        v = np.array([-u[1], u[0]])
        a_s, b_s, rate = a + self.standoff_m, b + self.standoff_m, self.rate_rad_s
        out = []
        for i in range(self.n):
            phi = self.phase0_rad + rate * (t_s - self.t0_s) + 2 * math.pi * i / self.n
            c, s = math.cos(phi), math.sin(phi)
            p = centre + a_s * c * u + b_s * s * v
            dp = c_r * u + (a_r * c - a_s * rate * s) * u + (b_r * s + b_s * rate * c) * v
            out.append((np.array([p[0], p[1], self.altitude_m]), np.array([dp[0], dp[1], 0.0])))
        return out
