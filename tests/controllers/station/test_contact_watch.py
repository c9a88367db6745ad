"""The ground station's contact watch: footprints within reach by the estimates hold the FDD."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.reconfiguration.footprint import FOOTPRINT_HALF_WIDTH_M, FOOTPRINT_X_M, REACH_M, clearance_m
from controllers.station.contact_watch import ContactWatch, ContactWatchParams
from controllers.station.contract import ControlStep, HoldDiagnosis


def _steps(poses: dict[str, tuple[float, float, float] | None]) -> dict[str, ControlStep]:
    return {n: ControlStep(np.zeros(2), estimate=p) for n, p in poses.items()}


@pytest.mark.parametrize(("gap", "held"), [(0.04, True), (0.06, False)])
def test_robots_abreast_closer_than_the_gate_are_held(gap, held):
    """Two robots side by side, ``gap`` between their wheels: held (both, for 1 s) within 5 cm."""
    watch = ContactWatch(["a", "b", "c"], ContactWatchParams(distance_m=0.05, hold_s=1.0))
    y = 2 * FOOTPRINT_HALF_WIDTH_M + gap
    orders = watch.after_control(10.0, _steps({"a": (0.0, 0.0, 0.0), "b": (0.0, y, 0.0), "c": (5.0, 5.0, 0.0)}))
    assert orders == ([("a", HoldDiagnosis(11.0)), ("b", HoldDiagnosis(11.0))] if held else [])
    assert watch.near_since("a", 10.9) is held and not watch.near_since("c", 10.0)


@pytest.mark.parametrize(("gap", "held"), [(0.049, True), (0.06, False)])
def test_rear_corners_pointing_at_each_other_are_seen(gap, held):
    """The farthest q can be for a given clearance: rear corners facing along the diagonal, q 2·REACH_M + gap
    apart (0.915 m at a 4.9 cm gap), still compared and held within 5 cm."""
    corner = np.array([FOOTPRINT_X_M[0], FOOTPRINT_HALF_WIDTH_M])
    u = corner / REACH_M
    q_b = 2 * corner + gap * u
    assert clearance_m((0.0, 0.0, 0.0), (*q_b, np.pi)) == pytest.approx(gap)
    watch = ContactWatch(["a", "b"], ContactWatchParams(distance_m=0.05, hold_s=1.0))
    orders = watch.after_control(3.0, _steps({"a": (0.0, 0.0, 0.0), "b": (*q_b, np.pi)}))
    assert [name for name, _ in orders] == (["a", "b"] if held else [])


def test_robots_without_an_estimate_are_not_compared():
    watch = ContactWatch(["a", "b"])
    assert watch.after_control(0.0, _steps({"a": (0.0, 0.0, 0.0), "b": None})) == []
