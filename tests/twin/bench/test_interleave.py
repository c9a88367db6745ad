"""``twin bench``'s robust ratios (``twin.bench.interleave``) and group selection (``twin bench --only``)."""

from __future__ import annotations

import pytest

from twin.bench import GROUPS, groups_for
from twin.bench.interleave import median, paired_ratio, rounds


def test_sides_run_in_turn_and_a_neighbour_spoils_one_round_not_the_ratio() -> None:
    """A side costing 2 s and one costing 1 s; a neighbour triples every call's time from the middle of the
    second round on. The rounds run A B A B A B; the median of the rounds' ratios is still 2, the ratio of the
    sides' medians is 2/3."""
    calls: list[str] = []
    load = iter([1.0, 1.0, 1.0, 3.0, 3.0, 3.0])  # the slowdown of each call, in call order

    def side(name: str, seconds: float) -> float:
        calls.append(name)
        return seconds * next(load)

    out = rounds([("a", lambda: side("a", 2.0)), ("b", lambda: side("b", 1.0))], 3)
    assert calls == ["a", "b"] * 3
    assert paired_ratio(out["a"], out["b"]) == 2.0
    assert median(out["a"]) / median(out["b"]) == pytest.approx(2.0 / 3.0)


def test_a_ratio_needs_both_sides_from_the_same_rounds() -> None:
    with pytest.raises(ValueError, match="same rounds"):
        paired_ratio([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="at least 1"):
        rounds([("a", lambda: 1.0)], 0)


def test_only_picks_the_groups_that_give_the_keys() -> None:
    assert groups_for(None) == list(GROUPS)
    assert groups_for(["loop_over_bare_mj_step", "plots_added_s"]) == ["loop", "run"]
    assert groups_for(["campaign"]) == ["campaign"]
    with pytest.raises(ValueError, match="'no_such_key'"):
        groups_for(["no_such_key"])
