"""Open-loop duty programs: steps, chirp frequency sweep, zero-order-hold replay."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.drive.openloop import Chirp, DutyProgram, DutyReplay


def test_steps_hold_until_the_next_step_and_saturate() -> None:
    prog = DutyProgram(
        step_times_s=(0.0, 1.0, 2.0),
        step_duties=((0.0, 0.0), (0.4, -0.4), (0.9, 0.9)),
        chirps=(Chirp("both", 2.0, 4.0, 1.0, 1.0, 0.5),),
    )
    assert np.allclose(prog.duty(0.99), [0.0, 0.0])
    assert np.allclose(prog.duty(1.0), [0.4, -0.4])
    assert np.allclose(prog.duty(1.999), [0.4, -0.4])
    d = np.array([prog.duty(t) for t in np.linspace(2.0, 3.99, 400)])
    assert d.max() == pytest.approx(1.0) and d.min() == pytest.approx(0.4, abs=0.01)  # 0.9 ± 0.5, clipped


def test_chirp_instantaneous_frequency_sweeps_linearly() -> None:
    """Zero crossings of a 0.5→4.5 Hz linear chirp over 8 s: local frequency = f0 + (f1 − f0)·τ/T."""
    c = Chirp("left", 10.0, 18.0, 0.5, 4.5, 0.2)
    t = np.arange(10.0, 18.0, 1e-4)
    x = np.array([c.value(ti) for ti in t])
    crossings = t[1:][np.diff(np.sign(x)) != 0]
    freq = 0.5 / np.diff(crossings)  # half a period between crossings
    mid = 0.5 * (crossings[1:] + crossings[:-1]) - 10.0
    assert np.allclose(freq, 0.5 + 4.0 * mid / 8.0, rtol=0.02)
    assert np.abs(x).max() == pytest.approx(0.2, rel=1e-3)
    assert c.value(9.999) == 0.0 and c.value(18.0) == 0.0
    prog = DutyProgram(chirps=(c,))
    assert prog.duty(12.3)[1] == 0.0  # the other wheel is untouched


def test_replay_is_a_zero_order_hold_of_the_record() -> None:
    rec = DutyReplay(np.array([0.0, 0.05, 0.10]), np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]))
    assert np.allclose(rec.duty(-0.01), [0.0, 0.0])
    assert np.allclose(rec.duty(0.05), [0.3, 0.4])
    assert np.allclose(rec.duty(0.0999), [0.3, 0.4])
    assert np.allclose(rec.duty(5.0), [0.5, 0.6])
    with pytest.raises(ValueError):
        DutyReplay(np.array([0.0, -1.0]), np.zeros((2, 2)))
