"""The ground station's contact watch: footprints within reach by the estimates hold the FDD."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.footprint import FOOTPRINT_HALF_WIDTH_M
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
    assert watch.near_since("a", 10.9, 1.0) is held and not watch.near_since("c", 10.0, 1.0)


def test_robots_without_an_estimate_are_not_compared():
    watch = ContactWatch(["a", "b"])
    assert watch.after_control(0.0, _steps({"a": (0.0, 0.0, 0.0), "b": None})) == []
