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


DERIVATIVE_WINDOW = 21
"""Samples of the local quadratic fit that differentiates a captured position (0.2 s at 100 Hz): a plain
difference of 1 mm-noise positions 10 ms apart has ≈ 0.14 m/s of noise, the fit ≈ 3 mm/s."""


def smoothed_derivative(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """d(values)/dt along axis 0 by a Savitzky–Golay quadratic fit (samples taken as evenly spaced at their
    median period; gaps of a few lost frames shift it by a fraction of the window)."""
    from scipy.signal import savgol_filter

    n = len(t)
    if n < 5:
        return np.gradient(values, t, axis=0)
    window = min(DERIVATIVE_WINDOW, n - (1 - n % 2))
    return savgol_filter(values, window, 2, deriv=1, delta=float(np.median(np.diff(t))), axis=0)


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
