"""The interval machinery of ``twin identify``, fast: the segment-clustered (sandwich) interval holds the
truth at its nominal rate where the residuals of a segment share its start's error, which the per-frame
interval does not; a value the logs cannot pin down is reported as such and not applied. The campaign
over hidden robots is ``tools/identify_coverage.py`` (``docs/identify_coverage.md``)."""

from __future__ import annotations

import numpy as np

from twin.real.identify import NOT_IDENTIFIABLE_RANGE, _judge_identifiable
from twin.real.identify.whole_robot import FITTED, segment_intervals

SEGMENTS, FRAMES = 14, 200
TRIALS = 400


def _trial(rng: np.random.Generator) -> tuple[float, float, float]:
    """y = θ·x + e over segments whose frames share an offset (a start's error carried along) plus frame
    noise; the least-squares θ with its clustered and its per-frame 95 % half-widths."""
    x = np.concatenate([np.linspace(0, 1, FRAMES) * rng.uniform(0.5, 1.5) for _ in range(SEGMENTS)])
    shared = np.repeat(rng.normal(0, 1.0, SEGMENTS), FRAMES) * x  # a slope error per segment
    y = 2.0 * x + shared + rng.normal(0, 0.2, x.size)
    theta = float(x @ y / (x @ x))
    r = y - theta * x
    residuals = np.split(r, SEGMENTS)
    jac = -x[:, None]
    clustered = float(segment_intervals(residuals, jac)[0])
    s2 = float(r @ r) / (r.size - 1)
    per_frame = 1.96 * float(np.sqrt(s2 / (x @ x)))
    return theta - 2.0, clustered, per_frame


def test_the_segment_clustered_interval_holds_the_truth_where_frames_are_not_independent() -> None:
    rng = np.random.default_rng(20260101)
    err, clustered, per_frame = np.array([_trial(rng) for _ in range(TRIALS)]).T
    coverage = np.mean(np.abs(err) <= clustered)
    assert 0.90 <= coverage <= 0.99, coverage
    assert np.mean(np.abs(err) <= per_frame) < 0.5  # independent frames: far too narrow


def test_a_value_the_logs_do_not_pin_down_is_reported_and_not_applied() -> None:
    lo, hi = FITTED["mass_kg"]
    loose = {"value": 11.0, "ci95_total": 1.01 * NOT_IDENTIFIABLE_RANGE * (hi - lo)}
    tight = {"value": 12.0, "ci95_total": 0.3}
    drive = {"value": [2.1, 2.0], "ci95_total": [0.01, 1.5]}  # one motor's R spans most of itself
    for f in (loose, tight, drive):
        _judge_identifiable("motor_resistance_ohm" if f is drive else "mass_kg", f)
    assert not loose["identifiable"] and "not identifiable from this run: excite it with openloop_step" in loose["note"]
    assert tight["identifiable"] and "note" not in tight
    assert not drive["identifiable"]
