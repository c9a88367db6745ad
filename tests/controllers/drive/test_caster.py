"""The kinematic caster model of the FDD's caster gate (``controllers.drive.caster``)."""

from __future__ import annotations

import math

import pytest

from controllers.drive.caster import CasterModel
from controllers.qgv import CASTER_AXIS_BEHIND_Q_M, CASTER_TRAIL_M

TS = 0.05


def test_trails_straight_and_settles_to_the_rolling_angle_in_a_steady_turn():
    """Straight ahead it stays at δ = 0; in a steady turn (v, ω) the no-slip equilibrium of
    δ̇ = |u| sin(ψ − δ)/e − ω is sin(ψ − δ) = e ω / |u| (u = (v, −d ω))."""
    cm = CasterModel(TS)
    for _ in range(40):
        assert cm.step(0.3, 0.0) == 0.0
    v, w = 0.25, 0.25
    for _ in range(200):
        cm.step(v, w)
    d, e = CASTER_AXIS_BEHIND_Q_M, CASTER_TRAIL_M
    psi, speed = math.atan2(-d * w, v), math.hypot(v, d * w)
    assert cm.swivel_rad == pytest.approx(psi - math.asin(e * w / speed), abs=1e-6)
    assert cm.misalignment_rad == pytest.approx(math.asin(e * w / speed), abs=1e-6)


def test_reversal_swings_the_caster_round():
    """Driving backwards after forwards: the swivel axis's travel turns by π, the caster starts almost
    opposite (misaligned past 90°) and swings round to trail again within 0.75 s (0.23 m of travel)."""
    cm = CasterModel(TS)
    for _ in range(20):
        cm.step(0.3, 0.05)
    misalignment = [cm.step(-0.3, 0.05) for _ in range(40)]
    assert max(misalignment) > math.radians(120)  # the window mean flips after three periods
    assert max(misalignment[15:]) < math.radians(2)
    assert abs(math.remainder(cm.swivel_rad - math.pi, 2 * math.pi)) < math.radians(10)


def test_chatter_averages_out():
    """Period-to-period ω chatter of ±0.5 rad/s at 0.2 m/s (lab followers) stays far below 90°."""
    cm = CasterModel(TS)
    worst = max(cm.step(0.2, 0.5 if k % 2 else -0.5) for k in range(200))
    assert worst < math.radians(45)
