"""On-board motor driver of a QGV: PWM duty per wheel -> terminal volts, with actuator faults.

On the real robot the ground station sends a PWM command per wheel over the radio; the HiQ DAQ
drives "two PWM servo outputs" into the motor speed controller (thesis §2.7.1), which switches the
battery onto the motor terminals. This module is that driver. Its output is the terminal voltage E of
the thesis's motor model (eqs. 4.4-4.6), which becomes ``ctrl`` of MuJoCo's ``<dcmotor>`` actuator.

Signal path for each wheel (wheel order ``(left, right)``), in this order:

1. saturation of the commanded duty to ``[-max_duty, +max_duty]``;
2. quantisation to the nearest multiple of ``duty_resolution`` (never beyond ``max_duty``);
3. deadband: a quantised ``|duty| < deadband_duty`` gives 0; outside the band the duty passes
   unchanged (a neutral-band driver, no offset compensation);
4. duty -> volts: ``E = duty * V_s`` with the supply ``V_s = battery_v - internal_resistance_ohm * I_batt``
   (``I_batt = sum(duty_i * I_i)``; a stiff ``battery_v`` with the nominal 0 Ω);
5. the faults active at time t, applied to the volts in order of onset (ties: list order):

   - ``loss_of_effectiveness``: ``E <- (1 - gamma) * E`` (thesis eq. 4.9, ``u_F = (1 - gamma) u``,
     acting on the motor input as the thesis's FDD model assumes);
   - ``stuck``: ``E <- stuck_duty * V_s`` whatever the command (a frozen driver output);
   - ``outage``: ``E <- 0`` (open circuit / disconnected motor).

A fault is active for ``t_start_s <= t < t_end_s`` (``t_end_s=None``: until the end of the run).
Time comparisons allow ``TIME_TOL_S`` of floating-point slack so that a loop time computed as
``tick * dt`` activates a fault on the tick at which it is scheduled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from controllers.numerics import TIME_TOL_S
from controllers.qgv import BATTERY_V, DEADBAND_DUTY

__all__ = ["Fault", "FaultKind", "MotorDriver", "MotorDriverParams"]


FaultKind = Literal["loss_of_effectiveness", "stuck", "outage"]
_FAULT_KINDS: tuple[str, ...] = ("loss_of_effectiveness", "stuck", "outage")


@dataclass(frozen=True)
class MotorDriverParams:
    """Electrical parameters of the QGV motor driver (per robot, both wheels alike).

    Attributes:
        battery_v: supply voltage switched onto the motor at full duty (V). Default: the nominal
            ``controllers.qgv.BATTERY_V`` (a 3S LiPo-class pack, 11.1 V nominal / 12.6 V full, taken as
            12 V). Not in the thesis; identifiable.
        deadband_duty: duty magnitude below which the driver outputs nothing (dimensionless, 0..1).
            Default: the nominal ``controllers.qgv.DEADBAND_DUTY`` (a hobby-grade H-bridge's neutral band).
            Not in the thesis; identifiable from a slow duty ramp.
        duty_resolution: smallest duty step the PWM output can represent (dimensionless). Assumption:
            servo-style PWM with about 1000 timer steps between neutral and full (e.g. 0.5 us ticks
            on the 500 us neutral-to-full half range), so 1/1000. ``0`` disables quantisation.
        max_duty: saturation of the duty magnitude (dimensionless, 0 < max_duty <= 1). Default 1.0:
            full battery voltage available.
    """

    battery_v: float = BATTERY_V
    deadband_duty: float = DEADBAND_DUTY
    duty_resolution: float = 1.0 / 1000.0
    max_duty: float = 1.0
    internal_resistance_ohm: float = 0.0
    """The battery's internal resistance R_int [Ω]: the supply the H-bridge switches is E − R_int·I_batt,
    I_batt = Σ d_i·I_i (each motor's current through its duty). 0: a stiff supply (the nominal robot)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.battery_v) and self.battery_v > 0.0):
            raise ValueError(f"MotorDriverParams.battery_v must be > 0 V, got {self.battery_v!r}")
        if not (math.isfinite(self.internal_resistance_ohm) and self.internal_resistance_ohm >= 0.0):
            raise ValueError(
                f"MotorDriverParams.internal_resistance_ohm must be ≥ 0, got {self.internal_resistance_ohm!r}"
            )
        if not (math.isfinite(self.max_duty) and 0.0 < self.max_duty <= 1.0):
            raise ValueError(f"MotorDriverParams.max_duty must be in (0, 1], got {self.max_duty!r}")
        if not (math.isfinite(self.deadband_duty) and 0.0 <= self.deadband_duty < self.max_duty):
            raise ValueError(
                "MotorDriverParams.deadband_duty must be in [0, max_duty), "
                f"got {self.deadband_duty!r} (max_duty={self.max_duty!r})"
            )
        if not (math.isfinite(self.duty_resolution) and 0.0 <= self.duty_resolution <= self.max_duty):
            raise ValueError(
                "MotorDriverParams.duty_resolution must be in [0, max_duty] (0 = continuous), "
                f"got {self.duty_resolution!r}"
            )


@dataclass(frozen=True)
class Fault:
    """One actuator fault on one wheel of one robot.

    Attributes:
        wheel: 0 = left, 1 = right (conventions.md wheel order).
        t_start_s: onset time (s, run time).
        kind: ``"loss_of_effectiveness"`` (thesis eq. 4.9), ``"stuck"`` or ``"outage"``.
        gamma: loss of effectiveness, 0 <= gamma <= 1 (dimensionless); used by
            ``loss_of_effectiveness`` only (0 = healthy, 1 = no effect, eq. 4.9).
        stuck_duty: duty the driver outputs while ``stuck``, whatever the command
            (dimensionless, |stuck_duty| <= 1; :class:`MotorDriver` also requires <= max_duty).
        t_end_s: end time (s), exclusive; ``None`` = permanent.
    """

    wheel: int
    t_start_s: float
    kind: FaultKind
    gamma: float = 0.0
    stuck_duty: float = 0.0
    t_end_s: float | None = None

    def __post_init__(self) -> None:
        if self.wheel not in (0, 1) or isinstance(self.wheel, bool):
            raise ValueError(f"Fault.wheel must be 0 (left) or 1 (right), got {self.wheel!r}")
        if self.kind not in _FAULT_KINDS:
            raise ValueError(f"Fault.kind must be one of {_FAULT_KINDS}, got {self.kind!r}")
        if not math.isfinite(self.t_start_s):
            raise ValueError(f"Fault.t_start_s must be finite, got {self.t_start_s!r}")
        if self.t_end_s is not None and not (math.isfinite(self.t_end_s) and self.t_end_s > self.t_start_s):
            raise ValueError(
                f"Fault.t_end_s must be None or finite and > t_start_s={self.t_start_s!r}, got {self.t_end_s!r}"
            )
        if not (math.isfinite(self.gamma) and 0.0 <= self.gamma <= 1.0):
            raise ValueError(f"Fault.gamma must be in [0, 1] (eq. 4.9), got {self.gamma!r}")
        if not (math.isfinite(self.stuck_duty) and -1.0 <= self.stuck_duty <= 1.0):
            raise ValueError(f"Fault.stuck_duty must be in [-1, 1], got {self.stuck_duty!r}")

    def active(self, t: float) -> bool:
        """Whether the fault acts at time ``t`` (s): ``t_start_s <= t < t_end_s``."""
        if t < self.t_start_s - TIME_TOL_S:
            return False
        return self.t_end_s is None or t < self.t_end_s - TIME_TOL_S


class MotorDriver:
    """PWM duty -> terminal volts for the two motors of one robot, with scheduled faults.

    Args:
        params: driver parameters.
        faults: actuator faults of this robot (any number, any wheels; overlapping faults on a wheel
            compose in order of onset, see the module docstring).

    Raises:
        ValueError: if a stuck fault's duty exceeds ``params.max_duty``.
    """

    def __init__(self, params: MotorDriverParams, faults: Sequence[Fault] = ()) -> None:
        self.params = params
        # Stable sort: faults with the same onset keep the order in which they were given.
        self.faults: tuple[Fault, ...] = tuple(sorted(faults, key=lambda f: f.t_start_s))
        for f in self.faults:
            if f.kind == "stuck" and abs(f.stuck_duty) > params.max_duty:
                raise ValueError(f"Fault.stuck_duty={f.stuck_duty!r} exceeds max_duty={params.max_duty!r}")

    def applied_duty(self, duty: np.ndarray) -> np.ndarray:
        """Saturation, quantisation and deadband of duty commands (steps 1-3), any shape."""
        p = self.params  # np.minimum/np.maximum: what np.clip computes, without its overhead on two values
        d = np.minimum(np.maximum(duty, -p.max_duty), p.max_duty)
        if p.duty_resolution > 0.0:
            top = math.floor(p.max_duty / p.duty_resolution + 1e-9)
            d = np.minimum(np.maximum(np.round(d / p.duty_resolution), -top), top) * p.duty_resolution
        return np.where(np.abs(d) < p.deadband_duty, 0.0, d)

    def supply_v(self, duty: np.ndarray, current_a: np.ndarray | None) -> float:
        """The battery's terminal voltage [V] while the driver passes ``current_a`` (A, per motor) at
        ``duty``: E − R_int·Σ d_i·I_i (regeneration, d·I < 0, raises it)."""
        return self._supply(self.applied_duty(np.asarray(duty, dtype=float)), current_a)

    def _supply(self, applied: Sequence[float] | np.ndarray, current_a: np.ndarray | None) -> float:
        """:meth:`supply_v` of duties already through :meth:`applied_duty`."""
        p = self.params
        if p.internal_resistance_ohm == 0.0 or current_a is None:
            return p.battery_v
        return p.battery_v - p.internal_resistance_ohm * float(np.dot(applied, current_a))

    def volts(self, duty: np.ndarray, t: float, current_a: np.ndarray | None = None) -> np.ndarray:
        """Terminal voltage of each motor (V), shape (2,), for a duty command at time ``t`` (s).

        Args:
            duty: commanded PWM duty per wheel ``(left, right)``, dimensionless, nominally in
                [-1, 1]; positive drives the wheel forward.
            t: run time (s) at which the command is applied (selects the active faults).
            current_a: the motors' present currents [A], for the battery's sag (:meth:`supply_v`).

        Raises:
            ValueError: if ``duty`` is not a finite array of shape (2,).
        """
        d = np.asarray(duty, dtype=float)
        if d.shape != (2,) or not all(map(math.isfinite, values := d.tolist())):
            raise ValueError(f"MotorDriver.volts: duty must be finite with shape (2,), got {duty!r}")
        applied = [self._applied(v) for v in values]  # Python floats: ``applied_duty``'s arithmetic, two numbers
        supply = self._supply(applied, current_a)
        e = [a * supply for a in applied]
        for f in self.faults:
            if not f.active(t):
                continue
            if f.kind == "loss_of_effectiveness":
                e[f.wheel] *= 1.0 - f.gamma
            elif f.kind == "stuck":
                e[f.wheel] = f.stuck_duty * supply
            else:  # outage
                e[f.wheel] = 0.0
        return np.array(e)

    def _applied(self, duty: float) -> float:
        """``applied_duty`` of one finite duty, in Python floats (the same operations, in the same order)."""
        p = self.params
        d = min(max(duty, -p.max_duty), p.max_duty)
        if p.duty_resolution > 0.0:
            top = math.floor(p.max_duty / p.duty_resolution + 1e-9)
            d = min(max(round(d / p.duty_resolution), -top), top) * p.duty_resolution
        return 0.0 if abs(d) < p.deadband_duty else d

    def gamma_true(self, t: float) -> np.ndarray:
        """True loss of effectiveness per wheel at time ``t`` (s), shape (2,), in eq. 4.9's sense.

        Composes the active faults in the same order as :meth:`volts`: loss of effectiveness gives
        ``1 - prod(1 - gamma_i)``, outage gives 1, and a stuck actuator gives NaN, because its output
        no longer scales with the command and no gamma describes it. Healthy wheels give 0.
        """
        g = np.zeros(2)
        for f in self.faults:
            if not f.active(t):
                continue
            if f.kind == "loss_of_effectiveness":
                g[f.wheel] = 1.0 - (1.0 - g[f.wheel]) * (1.0 - f.gamma)
            elif f.kind == "stuck":
                g[f.wheel] = np.nan
            else:  # outage
                g[f.wheel] = 1.0
        return g

    def fault_times(self) -> list[float]:
        """Sorted, distinct start and end times (s) of all faults: the times the loop must hit."""
        times = {f.t_start_s for f in self.faults}
        times.update(f.t_end_s for f in self.faults if f.t_end_s is not None)
        return sorted(times)

    def activations(self, t_prev: float, t: float) -> list[Fault]:
        """Faults whose onset lies in ``(t_prev, t]`` (s), in onset order.

        Calling this once per tick with consecutive, non-overlapping windows reports every fault
        exactly once (for the ``fault_injected`` event); both window ends carry the same
        ``TIME_TOL_S`` slack as :meth:`Fault.active`, so an onset is reported in the window whose
        ``t`` first makes the fault active. Use ``t_prev=-math.inf`` on the first call
        so that a fault starting at t = 0 is reported.
        """
        return [f for f in self.faults if t_prev + TIME_TOL_S < f.t_start_s <= t + TIME_TOL_S]
