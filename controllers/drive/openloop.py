"""Open-loop PWM programs: duty steps, chirps, and replay of a recorded duty sequence.

These generate per-wheel duty commands at the control rate without feedback, for motor and friction
validation (``openloop_step``), spinning in place (``spin_in_place``) and replay of a run's or a real
robot's logged PWM (``openloop_replay``) so that the same commands can be played through another plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

WHEEL_INDEX = {"left": (0,), "right": (1,), "both": (0, 1)}


@dataclass(frozen=True)
class Chirp:
    """Linear chirp d(t) = A·sin(2π(f0·τ + (f1 − f0)·τ²/(2T))), τ = t − t_start, on ``wheel``, while
    t is in [t_start, t_end)."""

    wheel: str
    t_start_s: float
    t_end_s: float
    f0_hz: float
    f1_hz: float
    amplitude: float

    def value(self, t: float) -> float:
        if not (self.t_start_s <= t < self.t_end_s):
            return 0.0
        tau, span = t - self.t_start_s, self.t_end_s - self.t_start_s
        phase = 2 * math.pi * (self.f0_hz * tau + (self.f1_hz - self.f0_hz) * tau * tau / (2 * span))
        return self.amplitude * math.sin(phase)


@dataclass(frozen=True)
class DutyProgram:
    """Piecewise-constant duty steps ``(t_s, (left, right))`` plus chirps, saturated to [-1, 1]."""

    step_times_s: tuple[float, ...] = ()
    step_duties: tuple[tuple[float, float], ...] = ()
    chirps: tuple[Chirp, ...] = field(default_factory=tuple)

    def duty(self, t: float) -> np.ndarray:
        out = np.zeros(2)
        idx = int(np.searchsorted(self.step_times_s, t + 1e-12, side="right")) - 1
        if idx >= 0:
            out[:] = self.step_duties[idx]
        for c in self.chirps:
            out[list(WHEEL_INDEX[c.wheel])] += c.value(t)
        return np.clip(out, -1.0, 1.0)


@dataclass(frozen=True)
class DutyReplay:
    """Zero-order-hold replay of a recorded duty sequence: the last sample at or before t, zeros before."""

    t_s: np.ndarray
    duty_lr: np.ndarray  # (K, 2)

    def __post_init__(self) -> None:
        if self.t_s.ndim != 1 or self.duty_lr.shape != (len(self.t_s), 2):
            raise ValueError(f"replay needs t (K,) and duty (K, 2), got {self.t_s.shape}, {self.duty_lr.shape}")
        if np.any(np.diff(self.t_s) < 0):
            raise ValueError("replay times must be non-decreasing")

    def duty(self, t: float) -> np.ndarray:
        idx = int(np.searchsorted(self.t_s, t + 1e-12, side="right")) - 1
        return np.zeros(2) if idx < 0 else np.clip(self.duty_lr[idx], -1.0, 1.0)
