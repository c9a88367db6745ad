"""The fire-spread model the leader WMR plans the UAVs' perimeter path from (thesis §3.5, Fig. 3.6 step iii).

The thesis names a "fire spread model" without giving one; this is the elliptical model of the US fire
behaviour systems (FARSITE, Finney 1998), the standard one for a point ignition under uniform fuel, slope
and wind:

- **Shape** (Anderson 1983): under a midflame wind speed U a fire grows as an ellipse of length-to-breadth
  ratio LB = 0.936·e^{0.2566·U} + 0.461·e^{−0.1548·U} − 0.397 (U in m/s, the form FARSITE uses; LB = 1
  without wind, about 3 at 10 mi/h as in Anderson's figure), its head to back ratio
  HB = (LB + √(LB² − 1)) / (LB − √(LB² − 1)).
- **Size**: with the head fire's rate of spread R [m/s] (a fuel model's output, here a scenario value),
  the back fire spreads at R/HB, so after t seconds of constant conditions the perimeter is the ellipse
  with semi-axis a = (R + R/HB)·t/2 along the wind, b = a/LB across it, centred c = (R − R/HB)·t/2
  downwind of the ignition point (:meth:`FireSpread.perimeter`, the closed form).
- **Propagation** (Richards 1990): each point of a perimeter moves as the outermost point, along its
  outward normal n, of the elementary ellipse (Huygens' wavelet) of the same shape growing from it: in the
  wind frame (u along the wind, v across), dx/dt = c_r·û + (a_r²·n_u·û + b_r²·n_v·v̂)/√(a_r²n_u² + b_r²n_v²)
  with the rates a_r = a/t, b_r = b/t, c_r = c/t (:meth:`FireSpread.advance`). Under constant conditions
  it keeps an elliptical perimeter elliptical, which the tests hold it to; it is what a varying wind or a
  perimeter learnt from detections would be advanced by.

Units: metres, seconds, radians; the wind direction is the direction the wind blows *towards*,
counter-clockwise from the world x axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def length_to_breadth(wind_m_s: float) -> float:
    """Anderson's (1983) LB of a wind-driven fire for a midflame wind speed [m/s]."""
    u = max(wind_m_s, 0.0)
    return 0.936 * math.exp(0.2566 * u) + 0.461 * math.exp(-0.1548 * u) - 0.397


def head_to_back(lb: float) -> float:
    """HB of an ellipse of length-to-breadth ratio ``lb`` (≥ 1)."""
    root = math.sqrt(max(lb * lb - 1.0, 0.0))
    return (lb + root) / (lb - root)


@dataclass(frozen=True)
class FireSpread:
    """A point ignition spreading under constant conditions."""

    ignition_m: tuple[float, float]
    head_rate_m_s: float
    """R: the head fire's rate of spread [m/s]."""
    wind_m_s: float = 0.0
    """Midflame wind speed [m/s]."""
    wind_dir_rad: float = 0.0
    """Where the wind blows to, counter-clockwise from x [rad]."""
    t_ignition_s: float = 0.0

    def __post_init__(self) -> None:
        if not (self.head_rate_m_s > 0 and math.isfinite(self.head_rate_m_s)):
            raise ValueError(f"FireSpread.head_rate_m_s must be > 0, got {self.head_rate_m_s!r}")

    @property
    def rates(self) -> tuple[float, float, float]:
        """(a_r, b_r, c_r) [m/s]: the growth rates of the semi-axis along the wind, across it, and of the
        centre's offset downwind of the ignition."""
        lb = length_to_breadth(self.wind_m_s)
        back = self.head_rate_m_s / head_to_back(lb)
        a = 0.5 * (self.head_rate_m_s + back)
        return a, a / lb, 0.5 * (self.head_rate_m_s - back)

    def _axes(self) -> tuple[np.ndarray, np.ndarray]:
        u = np.array([math.cos(self.wind_dir_rad), math.sin(self.wind_dir_rad)])
        return u, np.array([-u[1], u[0]])

    def ellipse(self, t: float) -> tuple[np.ndarray, float, float]:
        """(centre [m], semi-axis along the wind, across it [m]) of the perimeter at time t [s]."""
        dt = max(t - self.t_ignition_s, 0.0)
        a, b, c = (r * dt for r in self.rates)
        u, _ = self._axes()
        return np.asarray(self.ignition_m) + c * u, a, b

    def perimeter(self, t: float, n: int = 72) -> np.ndarray:
        """(n × 2) points of the perimeter at time t, counter-clockwise (the closed form)."""
        centre, a, b = self.ellipse(t)
        u, v = self._axes()
        phi = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        return centre + np.outer(a * np.cos(phi), u) + np.outer(b * np.sin(phi), v)

    def burnt_area_m2(self, t: float) -> float:
        _, a, b = self.ellipse(t)
        return math.pi * a * b

    def burning(self, points: np.ndarray, t: float) -> np.ndarray:
        """Whether each point (… × 2) lies inside the perimeter at time t."""
        centre, a, b = self.ellipse(t)
        if a <= 0:
            return np.zeros(np.shape(points)[:-1], dtype=bool)
        u, v = self._axes()
        d = np.asarray(points, dtype=float) - centre
        return (d @ u / a) ** 2 + (d @ v / b) ** 2 <= 1.0

    def advance(self, perimeter: np.ndarray, dt: float) -> np.ndarray:
        """Richards' (1990) step of a counter-clockwise perimeter (n × 2) by dt [s] (midpoint rule)."""
        half = perimeter + 0.5 * dt * self._velocity(perimeter)
        return perimeter + dt * self._velocity(half)

    def _velocity(self, p: np.ndarray) -> np.ndarray:
        a, b, c = self.rates
        u, v = self._axes()
        tangent = np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)
        normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])  # outward for a counter-clockwise order
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        nu, nv = normal @ u, normal @ v
        scale = np.sqrt(a * a * nu * nu + b * b * nv * nv)
        return c * u + (np.outer(a * a * nu / scale, u) + np.outer(b * b * nv / scale, v))
