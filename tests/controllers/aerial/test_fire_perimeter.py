"""The leader WMR's fire estimate (``controllers.aerial.fire_perimeter``): a direct ellipse fit recovers an ellipse
from a quarter of its rim; from noisy partial rims seen over 30 s the spread model's wind, ignition and
rates come back and predict the perimeter 100 s later to within 0.2 m RMS; nothing is claimed before
the moments span long enough; the perimeter path spaces its UAVs 120° apart outside the fire, with
velocities that are the exact derivatives of its positions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.aerial.fire_perimeter import PerimeterPath, SpreadEstimator, fit_ellipse, wind_for_length_to_breadth
from controllers.aerial.fire_spread import FireSpread, length_to_breadth


def test_a_quarter_of_a_rim_gives_the_ellipse() -> None:
    phi = np.linspace(0.2, 0.2 + np.pi / 2, 60)
    u, v = np.array([math.cos(0.5), math.sin(0.5)]), np.array([-math.sin(0.5), math.cos(0.5)])
    pts = np.array([3.0, -4.0]) + np.outer(5.0 * np.cos(phi), u) + np.outer(2.5 * np.sin(phi), v)
    fit = fit_ellipse(pts, 1.0)
    assert fit is not None
    np.testing.assert_allclose(fit.centre_m, [3.0, -4.0], atol=1e-3)
    assert fit.semi_major_m == pytest.approx(5.0, abs=1e-3) and fit.semi_minor_m == pytest.approx(2.5, abs=1e-3)
    assert fit.major_dir_rad == pytest.approx(0.5, abs=1e-4)
    assert fit_ellipse(pts[:5], 1.0) is None


def test_anderson_inverted() -> None:
    for wind in (0.0, 0.7, 3.0, 9.0):
        assert wind_for_length_to_breadth(length_to_breadth(wind)) == pytest.approx(wind, abs=1e-9)


def _observe(true: FireSpread, times: np.ndarray, seed: int) -> SpreadEstimator:
    """Partial rims (120–360° of the true perimeter, 3 cm noise) as UAVs' detections would give them."""
    rng = np.random.default_rng(seed)
    est = SpreadEstimator()
    for t in times:
        rim = true.perimeter(float(t), 360)
        start, span = rng.integers(0, 360), rng.integers(120, 360)
        est.add(float(t), rim[(start + np.arange(span)) % 360] + rng.normal(0, 0.03, (span, 2)))
    return est


@pytest.mark.parametrize(
    ("wind", "direction_deg", "seed"), [(3.0, 70.0, 5), (0.5, 200.0, 6), (6.0, -30.0, 7)], ids=["3 m/s", "0.5", "6"]
)
def test_the_spread_model_comes_back_from_partial_noisy_rims(wind: float, direction_deg: float, seed: int) -> None:
    true = FireSpread((0.0, -25.0), 0.08, wind_m_s=wind, wind_dir_rad=math.radians(direction_deg), t_ignition_s=20.0)
    est = _observe(true, np.arange(70.0, 100.0, 0.5), seed).spread()
    assert est is not None
    turn = math.degrees(math.remainder(est.wind_dir_rad - true.wind_dir_rad, 2 * math.pi))
    assert abs(turn) < (2.0 if wind >= 3 else 15.0)  # a weak wind makes a near-circle, whose axis is loose
    assert est.wind_m_s == pytest.approx(wind, abs=0.3)
    assert est.t_ignition_s == pytest.approx(20.0, abs=3.0)
    np.testing.assert_allclose(est.ignition_m, (0.0, -25.0), atol=0.3)
    for t in (100.0, 200.0):
        centre, a, b = true.ellipse(t)
        pts = est.perimeter(t, 180)
        d = pts - centre  # radial miss of each predicted point against the true ellipse
        u = np.array([math.cos(true.wind_dir_rad), math.sin(true.wind_dir_rad)])
        r = np.hypot(d @ u / a, d @ np.array([-u[1], u[0]]) / b)
        assert np.sqrt(np.mean(((r - 1) * np.hypot(d @ u, d @ np.array([-u[1], u[0]])) / r) ** 2)) < 0.2


def test_nothing_is_claimed_before_the_moments_span_long_enough() -> None:
    true = FireSpread((0.0, -25.0), 0.08, wind_m_s=2.0, t_ignition_s=20.0)
    assert _observe(true, np.arange(70.0, 77.0, 0.5), 1).spread() is None
    assert _observe(true, np.arange(70.0, 79.0, 0.5), 1).spread() is not None


def test_the_perimeter_path_spaces_three_uavs_outside_the_fire_with_exact_velocities() -> None:
    spread = FireSpread((0.0, -25.0), 0.08, wind_m_s=3.0, wind_dir_rad=1.2, t_ignition_s=20.0)
    path = PerimeterPath(spread, 80.0, 3, 0.3, 1.0, 2.0, 10.0)
    t = 95.0
    refs = path.references(t)
    centre, a, b = spread.ellipse(t)
    u = np.array([math.cos(1.2), math.sin(1.2)])
    v = np.array([-u[1], u[0]])
    phases = []
    for p, _ in refs:
        d = p[:2] - centre
        assert np.hypot(d @ u / (a + 2.0), d @ v / (b + 2.0)) == pytest.approx(1.0)  # 2 m outside, parametrically
        assert p[2] == 10.0
        phases.append(math.atan2(d @ v / (b + 2.0), d @ u / (a + 2.0)))
    gaps = np.diff(np.unwrap(phases))
    np.testing.assert_allclose(gaps, 2 * math.pi / 3)
    assert not spread.burning(np.array([p[:2] for p, _ in refs]), t).any()
    h = 1e-4
    for (_, vel), (p_plus, _), (p_minus, _) in zip(refs, path.references(t + h), path.references(t - h)):
        np.testing.assert_allclose(vel, (p_plus - p_minus) / (2 * h), atol=1e-6)
    _, a0, b0 = spread.ellipse(80.0)
    assert path.rate_rad_s * (0.5 * (a0 + b0) + 2.0) == pytest.approx(1.0)  # the ground speed at the start
