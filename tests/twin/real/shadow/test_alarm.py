"""The gap alarm's logic on series whose answer is known: a run of exceedances as long as the window raises
it (skipped predictions do not break the run), a run within the bound as long clears it, the wheel the
residual points to is named, and a robot whose first predictions all miss is not the model."""

from __future__ import annotations

import numpy as np
import pytest

from twin.real.shadow.alarm import AlarmParams, GapAlarm, Step, pointed_wheel, replay

P = AlarmParams(k=4.0, window_s=0.4, min_predictions=3, mismatch_predictions=1000)
SPEED = np.array([5.0, 5.0])


def _step(t: float, ratio: float, residual: tuple[float, float] = (0.0, 0.0)) -> Step:
    """A prediction whose error is ``ratio`` × σ (σ = 1 mm)."""
    return Step(t, ratio * 1e-3, 1e-3, np.array(residual), SPEED)


def _events(alarm: GapAlarm, steps: list[Step]) -> list[tuple[str, float]]:
    return [(kind, fields["t"]) for s in steps for kind, fields in alarm.update(s)]


def test_an_alarm_needs_the_whole_window_above_and_clears_after_the_whole_window_below() -> None:
    ratios = [1, 2, 5, 6, 3, 5, 6, 7, 8, 9, 2, 1, 5, 1, 1, 2, 1]  # k = 4: above at 5 and more
    times = [round(0.2 * i, 9) for i in range(len(ratios))]
    steps = [_step(t, r, (-0.1, -2.0)) for t, r in zip(times, ratios)]
    alarm = GapAlarm("leader", P)
    # 5, 6, then 3 breaks the run; 5 6 7 from t = 1.0 hold for 0.4 s at t = 1.4;
    # 2 1, then 5 breaks the clearing; 1 1 2 from t = 2.6 hold at t = 3.0
    assert _events(alarm, steps) == [("gap_alarm", 1.4), ("gap_cleared", 3.0)]


def test_skipped_predictions_do_not_break_the_run() -> None:
    alarm = GapAlarm("leader", P)
    assert _events(alarm, [_step(5.0, 9), _step(5.6, 9), _step(6.4, 9)]) == [("gap_alarm", 6.4)]


def test_the_alarm_names_the_wheel_the_residual_points_to() -> None:
    alarm = GapAlarm("leader", P)
    events = [e for t in (1.0, 1.2, 1.4) for e in alarm.update(_step(t, 9, (-0.1, -2.0)))]
    assert events[0][0] == "gap_alarm" and events[0][1]["wheel"] == "right"
    assert events[0][1]["error_m"] == pytest.approx(9e-3) and events[0][1]["bound_m"] == pytest.approx(4e-3)
    assert pointed_wheel(np.array([-1.5, -0.05]), SPEED, P) == "left"
    assert pointed_wheel(np.array([-1.0, -0.8]), SPEED, P) is None  # both wheels: the chassis, not a motor
    assert pointed_wheel(np.array([-0.2, 0.0]), SPEED, P) is None  # 3 % of the wheel's speed: no motor fault


def test_replaying_a_logged_series_gives_the_live_events() -> None:
    ratios = np.random.default_rng(2).choice([1.0, 2.0, 6.0, 9.0], size=200)
    rows = [
        {"t": 0.2 * i, "error_m": r * 1e-3, "sigma_m": 1e-3, "residual_left": 0.0, "residual_right": -1.0}
        | {"wheel_speed_pred_left": 5.0, "wheel_speed_pred_right": 5.0}
        for i, r in enumerate(ratios)
    ]
    live = GapAlarm("leader", P)
    expected = [e for r in rows for e in live.update(_step(r["t"], r["error_m"] * 1e3, (0.0, -1.0)))]

    def brief(events: list) -> list:
        return [(kind, f["t"], f.get("wheel")) for kind, f in events]

    assert brief(replay(rows, "leader", P)) == brief(expected) and len(expected) >= 4


def test_a_robot_whose_first_predictions_miss_by_far_is_not_the_model() -> None:
    params = AlarmParams(k=100.0, mismatch_predictions=15, mismatch_ratio=5.0)
    far, near = GapAlarm("leader", params), GapAlarm("leader", params)
    far_events = _events(far, [_step(1.0 + 0.2 * i, 6.0 if i % 3 else 2.0) for i in range(40)])
    assert far_events == [("model_mismatch", 1.0 + 0.2 * 14)]  # once, at the 15th prediction
    assert _events(near, [_step(1.0 + 0.2 * i, 4.0 if i % 2 else 2.0) for i in range(40)]) == []
