"""Clock offsets between logs, found by cross-correlation (``scipy.signal.correlate``).

Two logs of one motion from different clocks (Motive's take time, QUARC's model time, the twin's simulated
time) differ by an offset c: the same event is at ``t_other + c`` on the reference clock. Both signals are
resampled on one uniform grid (linear interpolation over gaps) and the offset is the lag at which
Pearson's correlation over the samples both logs have peaks (a plain sum of products weights each lag by
its overlap and pulls a broad peak toward the largest one), refined below one sample by a parabola
through the peak and its neighbours. Lags are searched within ``max_lag_s`` where the logs overlap by at
least half the shorter one; the peak's correlation comes with the offset, so a caller can tell a real
match (near 1) from noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import correlate, correlation_lags

GRID_HZ = 100.0
"""Resampling rate of the correlation [Hz]: the motion-capture rate; the parabola resolves below 10 ms."""


@dataclass(frozen=True)
class Offset:
    offset_s: float
    """c: the other log's time + c = the reference's time [s]."""
    correlation: float
    """Normalised correlation at the peak (1: the shapes agree exactly)."""


def _uniform(t: np.ndarray, s: np.ndarray, dt: float) -> tuple[float, np.ndarray]:
    ok = np.isfinite(s) & np.isfinite(t)
    if ok.sum() < 4:
        raise ValueError("fewer than 4 finite samples")
    t, s = t[ok], s[ok]
    grid = np.arange(t[0], t[-1], dt)
    return float(grid[0]), np.interp(grid, t, s)


DERIVATIVE_WINDOW, DERIVATIVE_ORDER = 31, 3
"""The local cubic fit that differentiates a captured position: 31 samples (0.3 s at 100 Hz). A plain
difference of 1 mm-noise positions 10 ms apart has ≈ 0.14 m/s of noise, this fit ≈ 5 mm/s (0.050 σ/Δt);
its slope bias on the real throws of ``tests/data/real`` (6.4 m/s, 40 m/s²) is ≤ 0.15 %, where a
quadratic over 21 samples (3.6 mm/s of noise) took 0.5 % (``docs/decisions.md``)."""
GAP_PERIODS = 1.5
"""A step longer than this many sample periods is a gap (lost frames): the fit does not reach across it."""


def smoothed_derivative(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """d(values)/dt along axis 0 by a Savitzky–Golay cubic fit over each stretch of evenly spaced
    samples, at the stretch's own period (its median step: the frame period where ``t`` comes from frame
    numbers); the stretches are split where a step exceeds ``GAP_PERIODS`` periods (lost frames)."""
    from scipy.signal import savgol_filter

    t, values = np.asarray(t, float), np.asarray(values, float)
    n = len(t)
    if n < DERIVATIVE_ORDER + 2:
        return np.gradient(values, t, axis=0) if n > 1 else np.zeros_like(values)
    steps = np.diff(t)
    cuts = np.flatnonzero(steps > GAP_PERIODS * float(np.median(steps))) + 1
    out = np.empty_like(values)
    for a, b in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [n]])):
        m = b - a
        if m < DERIVATIVE_ORDER + 2:
            out[a:b] = np.gradient(values[a:b], t[a:b], axis=0) if m > 1 else 0.0
            continue
        window = min(DERIVATIVE_WINDOW, m - (1 - m % 2))
        period = float(np.median(steps[a : b - 1]))
        out[a:b] = savgol_filter(values[a:b], window, DERIVATIVE_ORDER, deriv=1, delta=period, axis=0)
    return out


def _pearson_by_lag(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pearson's correlation of a[n + lag] with b[n] over the samples both have, for every lag of
    ``correlation_lags(len(a), len(b))``, and the count of those samples (each sum by FFT)."""

    def xc(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return correlate(u, v, mode="full", method="fft")

    ones_a, ones_b = np.ones(len(a)), np.ones(len(b))
    n = np.maximum(xc(ones_a, ones_b).round(), 1.0)
    sa, sb = xc(a, ones_b), xc(ones_a, b)
    cov = xc(a, b) - sa * sb / n
    var = (xc(a * a, ones_b) - sa**2 / n) * (xc(ones_a, b * b) - sb**2 / n)
    return cov / np.sqrt(np.maximum(var, 1e-300)), n


def clock_offset(
    t_ref: np.ndarray, s_ref: np.ndarray, t_other: np.ndarray, s_other: np.ndarray, max_lag_s: float = 10.0
) -> Offset:
    """The offset c that best maps ``s_other(t)`` onto ``s_ref(t + c)`` (``ValueError`` when a signal is
    too short or constant)."""
    dt = 1.0 / GRID_HZ
    t0_ref, a = _uniform(np.asarray(t_ref, float), np.asarray(s_ref, float), dt)
    t0_oth, b = _uniform(np.asarray(t_other, float), np.asarray(s_other, float), dt)
    if not (np.ptp(a) > 0 and np.ptp(b) > 0):
        raise ValueError("a constant signal has no offset")
    r, count = _pearson_by_lag(a, b)
    lags = correlation_lags(len(a), len(b), mode="full")
    offsets = (t0_ref - t0_oth) + lags * dt  # the offset each lag stands for
    window = (np.abs(offsets) <= max_lag_s) & (count >= 0.5 * min(len(a), len(b)))
    if not window.any():
        raise ValueError(f"the logs do not overlap within ±{max_lag_s} s")
    k = int(np.flatnonzero(window)[np.argmax(r[window])])
    frac = 0.0
    if 0 < k < len(r) - 1 and window[k - 1] and window[k + 1]:
        y0, y1, y2 = r[k - 1], r[k], r[k + 1]
        denom = y0 - 2 * y1 + y2
        frac = 0.5 * (y0 - y2) / denom if denom < 0 else 0.0
    return Offset(float(offsets[k] + frac * dt), float(r[k]))
