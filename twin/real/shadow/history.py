"""What the shadow has seen of each robot, on the capture's clock: poses, commands, telemetry.

**The capture's clock** is the NatNet frames' own (their exposure ``timestamp`` [s]); every time in the
shadow's logs is on it, so a shadow of ``twin serve`` lines up with the served run's logs. A datagram's
kernel arrival time w (CLOCK_REALTIME) is put on it by :class:`CaptureClock`: a frame exposed at
``timestamp`` and sent ``latency`` later cannot arrive before wall = timestamp + latency + offset, so the
offset is the smallest (arrival − timestamp − latency) over the frames of the last ``WINDOW_S``
(:class:`ClockMap`, a sliding minimum: the fastest frames bound it, a slowly drifting clock is followed),
and w is at most w − offset. It is also at most the send time (timestamp + latency) of the first frame
that arrives after it: a server whose clock stalls (a ``twin serve`` writing its logs) sends that frame
late, and the datagram reached it no later on its clock. A datagram's time is the smaller of the two, once
that frame has come. The telemetry's own time stamps (the robot's clock) are mapped by the smallest
(arrival on the capture's clock − t_s).

**Poses** at any time t come from a local quadratic least-squares fit over the valid frames within
``FIT_HALF_WINDOW_S`` of t (x, y and the unwrapped yaw), which averages the motion capture's noise; the fit
also gives its variance factor at t, f = (AᵀA)⁻¹₀₀, so that a sample noise σ becomes σ·√f
(``twin.real.shadow.bound``). **Telemetry** wheel speeds are count differences over the control period
before t_s, so they stand for the period's midpoint: t_s − period/2.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

WINDOW_S = 10.0
FIT_HALF_WINDOW_S = 0.1
"""Half-width of the pose fit [s]: 21 frames at 100 Hz, over which a QGV at 0.3 m/s and 1 rad/s moves
along a path a quadratic follows to < 0.1 mm."""
MIN_FIT_FRAMES = 7
KEEP_S = 30.0
"""How much of each history is kept in memory [s] (the logs keep everything)."""


class ClockMap:
    """Sliding minimum of ``value`` over the last ``WINDOW_S`` of ``key`` [s] (module docstring)."""

    def __init__(self, window_s: float = WINDOW_S) -> None:
        self.window_s = window_s
        self._q: deque[tuple[float, float]] = deque()

    def add(self, key: float, value: float) -> None:
        while self._q and self._q[-1][1] >= value:
            self._q.pop()
        self._q.append((key, value))
        while self._q[0][0] < key - self.window_s:
            self._q.popleft()

    @property
    def offset(self) -> float | None:
        return self._q[0][1] if self._q else None


class CaptureClock:
    """Kernel arrival times [s] on the capture's clock (module docstring)."""

    def __init__(self) -> None:
        self.offsets = ClockMap()
        self._sent: deque[tuple[float, float]] = deque()  # recent frames: (arrival wall, timestamp + latency)

    def frame(self, wall: float, timestamp: float, latency_s: float) -> float:
        """A frame arrived at ``wall``; returns its arrival on the capture's clock."""
        self.offsets.add(wall, wall - timestamp - latency_s)
        self._sent.append((wall, timestamp + latency_s))
        while self._sent[0][0] < wall - self.offsets.window_s:
            self._sent.popleft()
        return wall - float(self.offsets.offset or 0.0)

    @property
    def started(self) -> bool:
        return self.offsets.offset is not None

    def at(self, wall: float, final: bool = False) -> float | None:
        """``wall`` on the capture's clock; None until a frame has arrived after it (``final``: do not wait;
        NaN if no frame ever came)."""
        if self.offsets.offset is None:
            return math.nan if final else None
        bound = wall - self.offsets.offset
        k = bisect.bisect_left(self._sent, (wall, -np.inf))
        if k == len(self._sent):
            return bound if final else None
        return min(bound, self._sent[k][1])


@dataclass
class Fit:
    """A local fit of the pose at t: x, y [m], yaw [rad] and the variance factor f (module docstring)."""

    pose: tuple[float, float, float]
    variance_factor: float
    frames: int


@dataclass
class RobotHistory:
    """One robot's samples, each list in time order (appended as they come, pruned to ``KEEP_S``)."""

    control_period_s: float
    pose_t: list[float] = field(default_factory=list)
    pose: list[tuple[float, float, float]] = field(default_factory=list)
    command_t: list[float] = field(default_factory=list)
    command: list[np.ndarray] = field(default_factory=list)
    telemetry_t: list[float] = field(default_factory=list)
    """Each sample's time on the capture's clock (its t_s mapped)."""
    telemetry: list[np.ndarray] = field(default_factory=list)
    """(wheel speed left, right [rad/s], battery [V])."""

    def add_pose(self, t: float, x: float, y: float, yaw: float) -> None:
        if self.pose_t and t <= self.pose_t[-1]:
            return  # a frame again, or out of order: the fit wants each exposure once
        self.pose_t.append(t)
        self.pose.append((x, y, yaw))

    def add_command(self, t: float, duty: np.ndarray) -> None:
        _insert(self.command_t, self.command, t, duty)

    def add_telemetry(self, t: float, values: np.ndarray) -> None:
        _insert(self.telemetry_t, self.telemetry, t, values)

    @property
    def newest_pose_t(self) -> float:
        return self.pose_t[-1] if self.pose_t else -np.inf

    @property
    def newest_telemetry_t(self) -> float:
        return self.telemetry_t[-1] if self.telemetry_t else -np.inf

    def fit(self, t: float) -> Fit | None:
        """The pose at t from the valid frames around it; None with fewer than ``MIN_FIT_FRAMES`` each side
        in total (a dropout) or none after t."""
        lo = bisect.bisect_left(self.pose_t, t - FIT_HALF_WINDOW_S)
        hi = bisect.bisect_right(self.pose_t, t + FIT_HALF_WINDOW_S)
        if hi - lo < MIN_FIT_FRAMES or self.pose_t[hi - 1] < t or self.pose_t[lo] > t:
            return None
        tt = np.asarray(self.pose_t[lo:hi]) - t
        values = np.asarray(self.pose[lo:hi])
        values[:, 2] = np.unwrap(values[:, 2])
        a = np.column_stack([np.ones_like(tt), tt, tt * tt])
        coef, *_ = np.linalg.lstsq(a, values, rcond=None)
        factor = float(np.linalg.inv(a.T @ a)[0, 0])
        return Fit((float(coef[0, 0]), float(coef[0, 1]), float(coef[0, 2])), factor, hi - lo)

    def held(self, t: float) -> np.ndarray | None:
        """The newest command sent at or before t (None before the first)."""
        k = bisect.bisect_right(self.command_t, t)
        return self.command[k - 1] if k else None

    def commands(self, t0: float, t1: float) -> list[tuple[float, np.ndarray]]:
        """Commands sent in (t0, t1]."""
        lo, hi = bisect.bisect_right(self.command_t, t0), bisect.bisect_right(self.command_t, t1)
        return list(zip(self.command_t[lo:hi], self.command[lo:hi]))

    def wheels_at(self, t: float) -> tuple[np.ndarray, float] | None:
        """Wheel speeds [rad/s] at t, interpolated between the telemetry periods' midpoints, and the battery
        volts of the newest sample at or before t; None outside the telemetry."""
        mid = np.asarray(self.telemetry_t) - 0.5 * self.control_period_s
        if len(mid) < 2 or not mid[0] <= t <= mid[-1]:
            return None
        values = np.asarray(self.telemetry)
        wheels = np.array([np.interp(t, mid, values[:, j]) for j in (0, 1)])
        k = max(bisect.bisect_right(self.telemetry_t, t) - 1, 0)
        return wheels, float(values[k, 2])

    def telemetry_between(self, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
        """Telemetry samples with t in (t0, t1]: times and values (n × 3)."""
        lo, hi = bisect.bisect_right(self.telemetry_t, t0), bisect.bisect_right(self.telemetry_t, t1)
        return np.asarray(self.telemetry_t[lo:hi]), np.asarray(self.telemetry[lo:hi]).reshape(-1, 3)

    def prune(self, before: float) -> None:
        for times, values in (
            (self.pose_t, self.pose),
            (self.command_t, self.command),
            (self.telemetry_t, self.telemetry),
        ):
            k = bisect.bisect_left(times, before)
            if k > 1:  # the newest sample before the cut stays: it is what was held then
                del times[: k - 1]
                del values[: k - 1]


def _insert(times: list[float], values: list, t: float, value: object) -> None:
    """Keep ``times`` sorted (datagrams are copied in arrival order, but a late mapping can reorder)."""
    k = bisect.bisect_right(times, t)
    times.insert(k, t)
    values.insert(k, value)
