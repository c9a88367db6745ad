"""The fire-spread model (``controllers.aerial.fire_spread``): Anderson's shape, the closed-form ellipse, and
Richards' propagation, which under constant conditions carries an elliptical perimeter onto the closed
form's ellipse at a later time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.aerial.fire_spread import FireSpread, head_to_back, length_to_breadth


def test_no_wind_is_a_circle_and_wind_stretches_it() -> None:
    assert length_to_breadth(0.0) == pytest.approx(1.0, abs=1e-12)
    assert head_to_back(1.0) == pytest.approx(1.0)
    ratios = [length_to_breadth(u) for u in (1.0, 3.0, 6.0)]
    assert ratios == sorted(ratios) and ratios[0] > 1.0
    # a 10 mi/h (4.47 m/s) wind: an ellipse about three times as long as it is wide (Anderson 1983)
    assert length_to_breadth(10 / 2.236936) == pytest.approx(2.8, abs=0.1)
    fire = FireSpread((0.0, -25.0), head_rate_m_s=0.05)
    centre, a, b = fire.ellipse(100.0)
    assert centre == pytest.approx([0.0, -25.0]) and a == pytest.approx(5.0) and b == pytest.approx(5.0)


@pytest.mark.parametrize("wind", [0.0, 2.0, 5.0])
def test_richards_propagation_follows_the_closed_form_ellipse(wind: float) -> None:
    fire = FireSpread((0.0, -25.0), head_rate_m_s=0.05, wind_m_s=wind, wind_dir_rad=math.radians(60))
    p = fire.perimeter(10.0, n=400)
    for _ in range(300):  # 10 s → 70 s in 0.2 s steps
        p = fire.advance(p, 0.2)
    centre, a, b = fire.ellipse(70.0)
    u = np.array([math.cos(math.radians(60)), math.sin(math.radians(60))])
    v = np.array([-u[1], u[0]])
    d = p - centre
    radius = np.sqrt((d @ u / a) ** 2 + (d @ v / b) ** 2)  # 1 on the closed-form ellipse
    assert np.abs(radius - 1.0).max() < 0.01
    head = p[np.argmax(p @ u)] - np.asarray(fire.ignition_m)
    assert head @ u == pytest.approx(0.05 * 70.0, rel=0.01)  # the head has run R·t downwind


def test_burning_points_and_area() -> None:
    fire = FireSpread((2.0, 1.0), head_rate_m_s=0.1, wind_m_s=3.0, wind_dir_rad=0.0)
    centre, a, b = fire.ellipse(50.0)
    assert fire.burnt_area_m2(50.0) == pytest.approx(math.pi * a * b)
    inside = fire.burning(np.array([[2.0 + 4.9, 1.0], [2.0 - 2.0, 1.0], [centre[0], 1.0 + 0.99 * b]]), 50.0)
    assert inside.tolist() == [True, False, True]
    assert not fire.burning(np.array([2.0, 1.0]), 0.0)  # not yet burning anywhere at ignition
