"""Wheel encoders of a QGV: quantised wheel angle and a count-difference speed estimate.

The thesis's FDD (§4.1, eq. 4.6) measures the motor speeds; on the robot these come from the
wheel encoders read by the HiQ DAQ. The encoder resolution is not given in the thesis, so it is an
assumption (see :class:`EncoderParams`). Counts are expressed at the wheel output shaft, i.e.
already divided through the gearbox, and positive counts mean forward wheel rotation (the loop must
pass wheel angles with the conventions.md sign: positive rolls the robot forward).

Counts are ``floor(angle * counts_per_rev / (2 pi))``: a count changes exactly when the angle
crosses a multiple of ``2 pi / counts_per_rev``, the same way for positive and negative angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.qgv import ENCODER_COUNTS_PER_WHEEL_REV, GEAR_RATIO

__all__ = ["EncoderParams", "Encoders"]

_LINES_PER_REV = 1024
_QUADRATURE = 4


@dataclass(frozen=True)
class EncoderParams:
    """Encoder resolution.

    Attributes:
        counts_per_rev: encoder counts per revolution of the *wheel* (counts/rev, may be
            fractional for a non-integer gear ratio). Default: the nominal
            ``controllers.qgv.ENCODER_COUNTS_PER_WHEEL_REV`` = 1024 · 4 · 40 = 163840 (a 1024-line
            optical encoder on the motor shaft in quadrature behind the 40:1 gearbox). Not in the
            thesis; see :meth:`from_motor_encoder` for other hardware.
    """

    counts_per_rev: float = ENCODER_COUNTS_PER_WHEEL_REV

    def __post_init__(self) -> None:
        if not (math.isfinite(self.counts_per_rev) and self.counts_per_rev > 0.0):
            raise ValueError(f"EncoderParams.counts_per_rev must be > 0, got {self.counts_per_rev!r}")

    @classmethod
    def from_motor_encoder(
        cls,
        lines_per_rev: int = _LINES_PER_REV,
        quadrature: int = _QUADRATURE,
        gear_ratio: float = GEAR_RATIO,
    ) -> EncoderParams:
        """Wheel-side resolution of a motor-shaft encoder: ``lines * quadrature * gear_ratio``.

        Args:
            lines_per_rev: optical lines (pulses per channel) per motor revolution.
            quadrature: edges counted per line (1, 2 or 4).
            gear_ratio: motor revolutions per wheel revolution (> 0).
        """
        if lines_per_rev < 1 or quadrature not in (1, 2, 4) or not gear_ratio > 0.0:
            raise ValueError(
                "EncoderParams.from_motor_encoder: need lines_per_rev >= 1, quadrature in {1, 2, 4}, "
                f"gear_ratio > 0; got {lines_per_rev!r}, {quadrature!r}, {gear_ratio!r}"
            )
        return cls(counts_per_rev=lines_per_rev * quadrature * gear_ratio)

    @property
    def rad_per_count(self) -> float:
        """Angular resolution at the wheel (rad/count)."""
        return 2.0 * math.pi / self.counts_per_rev


class Encoders:
    """The encoders of one robot's wheels, with a count-difference speed estimator.

    Args:
        params: encoder resolution.
        n_wheels: number of wheels read together (2: ``(left, right)``).
    """

    def __init__(self, params: EncoderParams, n_wheels: int = 2) -> None:
        if n_wheels < 1:
            raise ValueError(f"Encoders: n_wheels must be >= 1, got {n_wheels!r}")
        self.params = params
        self.n_wheels = int(n_wheels)
        self._t_read = -math.inf
        self._prev: tuple[float, list[int]] | None = None

    def read(self, t: float, wheel_angle_rad: np.ndarray) -> np.ndarray:
        """Counts of each wheel (int64, shape (n_wheels,)) for the true wheel angles at time ``t``.

        Args:
            t: time of the reading (s); readings must not go back in time.
            wheel_angle_rad: accumulated wheel angle (rad) since the start, shape (n_wheels,);
                positive = forward.

        Raises:
            ValueError: on a shape mismatch, non-finite angles, or ``t`` earlier than the last read.
        """
        angle = np.asarray(wheel_angle_rad, dtype=float)
        values = angle.tolist() if angle.shape == (self.n_wheels,) else None
        if values is None or not all(map(math.isfinite, values)):
            raise ValueError(
                f"Encoders.read: wheel_angle_rad must be finite with shape ({self.n_wheels},), got {wheel_angle_rad!r}"
            )
        if t < self._t_read:
            raise ValueError(f"Encoders.read: t={t!r} is earlier than the last read {self._t_read!r}")
        self._t_read = t
        return np.array([math.floor(a * self.params.counts_per_rev / (2.0 * math.pi)) for a in values], dtype=np.int64)

    def speed(self, counts: np.ndarray, t: float) -> np.ndarray:
        """Wheel speed estimate (rad/s, shape (n_wheels,)) from ``counts`` taken at time ``t`` (s).

        The estimate is ``(counts - counts_prev) * rad_per_count / (t - t_prev)``, where
        ``(t_prev, counts_prev)`` are the arguments of the previous call: the mean speed over the
        interval, with an error below one count per interval. The first call has no interval and
        returns zeros (the robot starts at rest).

        Raises:
            ValueError: on a shape mismatch, or if ``t`` does not exceed the previous call's time.
        """
        array = np.asarray(counts)
        if array.shape != (self.n_wheels,):
            raise ValueError(f"Encoders.speed: counts must have shape ({self.n_wheels},), got {array.shape}")
        c = array.astype(np.int64).tolist()  # Python ints and floats: the same arithmetic on two numbers
        if self._prev is None:
            self._prev = (t, c)
            return np.zeros(self.n_wheels)
        t_prev, c_prev = self._prev
        if not t > t_prev:
            raise ValueError(f"Encoders.speed: t={t!r} must exceed the previous call's {t_prev!r}")
        self._prev = (t, c)
        rad, dt = self.params.rad_per_count, t - t_prev
        return np.array([(a - b) * rad / dt for a, b in zip(c, c_prev)])
