"""Robust ratios for ``twin bench`` on a shared machine: both sides of a ratio timed in turn, A B A B …,
and the median taken.

A neighbour who loads the machine for a while slows the A and the B of the same round alike, so the ratio
of a round (a_k / b_k) moves far less than either side. :func:`rounds` runs the sides in a fixed order once
per round; :func:`paired_ratio` is the median over the rounds of a_k / b_k, and :func:`median` a side's own
median (what the bench reports beside the ratio, e.g. ``lmpc_step_in_loop_us_median``).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence


def rounds(sides: Sequence[tuple[str, Callable[[], float]]], repeats: int) -> dict[str, list[float]]:
    """Call every side once per round, in the order given, for ``repeats`` rounds: {name: its values in round
    order} (each call returns its own measurement, e.g. a wall time [s])."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    out: dict[str, list[float]] = {name: [] for name, _ in sides}
    for _ in range(repeats):
        for name, measure in sides:
            out[name].append(float(measure()))
    return out


def paired_ratio(a: Sequence[float], b: Sequence[float]) -> float:
    """The median over the rounds of a_k / b_k (``a`` and ``b`` measured in the same rounds)."""
    if len(a) != len(b) or not a:
        raise ValueError(f"a ratio needs the same rounds on both sides, got {len(a)} and {len(b)}")
    return statistics.median(x / y for x, y in zip(a, b))


def median(values: Sequence[float]) -> float:
    return float(statistics.median(values))
