"""The re-assignment's completion check (``controllers.station.completion``): done only when every healthy
follower is within tolerance of its new reference, failed with each residual when that has not happened
``timeout_s`` after the slot ramps."""

from __future__ import annotations

import pytest

from controllers.station.completion import CompletionWatch


def test_done_only_when_every_follower_is_within_tolerance() -> None:
    w = CompletionWatch(tolerance_m=0.05, timeout_s=10.0)
    assert w.check(1.0, "leader", {"f1": 0.0}) is None  # nothing pending
    w.start(t_decision=2.0, ramps_end_s=6.0)
    assert w.check(5.0, "leader", {"f1": 0.01, "f2": 0.01}) is None  # the ramps still run
    assert w.check(6.5, "leader", {"f1": 0.01, "f2": 0.08}) is None  # f2 not there yet
    assert w.check(7.0, "leader", {"f1": 0.01, "f2": None}) is None  # f2 without a reference
    kind, robot, fields = w.check(7.5, "leader", {"f1": 0.01, "f2": 0.04})
    assert (kind, robot) == ("reconfiguration_done", "leader")
    assert fields == {"duration_s": pytest.approx(5.5), "max_error_m": 0.04}
    assert not w.pending and w.check(8.0, "leader", {"f1": 0.0, "f2": 0.0}) is None


def test_failed_with_the_residuals_after_the_timeout() -> None:
    w = CompletionWatch(tolerance_m=0.05, timeout_s=10.0)
    w.start(t_decision=2.0, ramps_end_s=6.0)
    assert w.check(15.95, "f1", {"f2": 0.2, "f3": 0.01}) is None
    kind, robot, fields = w.check(16.0, "f1", {"f2": 0.2, "f3": 0.01})
    assert (kind, robot) == ("reconfiguration_failed", "f1")
    assert fields["residual_m"] == {"f2": 0.2, "f3": 0.01} and fields["max_error_m"] == 0.2
    assert fields["team"] == "in formation" and fields["duration_s"] == pytest.approx(14.0)
    assert not w.pending
