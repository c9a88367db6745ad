"""How far from its prediction a robot may be at the horizon before the shadow calls it a gap: the twin's
own uncertainty, propagated over the horizon.

A prediction's position error at the horizon, e = ‖p_measured(t0 + H) − p_predicted(t0 + H)‖, has, per
axis, the variance (each source independent, first order)

    s² = σ_p²·(f₀ + f_H)                 the motion capture's noise in the fitted start and end positions
       + (d·σ_ψ)²·f₀                     the start heading's noise, turned into a lateral error over the
                                         distance d the prediction travels
       + (c·d)²                          the calibration's intervals (per metre travelled, below)
       + σ_t²·Σ_i (Δv_i² + (v̄·(H − τ_i)·Δω_i)²)   when each command acts: known to a tick (σ_t = tick/√12)

with σ_p, σ_ψ the OptiTrack's noise per sample (the scenario's ``mocap`` profile), f the pose fits' variance
factors (``twin.real.shadow.history``), and Δv_i, Δω_i the steps in steady-state forward and turn speed
the i-th command asks for (eq. 2.6 over the motor's steady state, eq. 4.3), τ_i its time in the horizon.
The calibration's term: each hardware value with an interval (``twin identify``'s ``ci95_segments`` or
``ci95``, σ = ci95/1.96; per wheel, each wheel apart) is moved by σ in the twin, which is run over a
reference drive (from rest, duty ``REFERENCE_DUTY`` held for the horizon); c² = Σ_j Δp_j² / d_ref² with Δp_j
the end position's shift. Without a calibration, the scenario's hardware is taken as exact (c = 0): a robot
that differs from it shows as a gap, which is the point. The bound is k·s (a Rayleigh error exceeds it
with probability exp(−k²/2) when the model is right), k chosen by the campaign of ``docs/shadow.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.qgv import GEAR_RATIO, HALF_AXLE_M, WHEEL_RADIUS_M
from twin.real.shadow.predictor import RobotTwin, Start
from twin.scenario import HardwareCfg

REFERENCE_DUTY = (0.30, 0.34)
"""The reference drive of the calibration's term: a gentle left curve from rest (assumption: the duty of
a QGV tracking the thesis's trajectories at 0.2–0.3 m/s)."""


@dataclass
class BoundModel:
    """One robot's error model (module docstring); :meth:`sigma` per prediction."""

    sigma_pos_m: float
    sigma_yaw_rad: float
    tick_s: float
    k: float
    per_m: float = 0.0
    """c: the calibration's term per metre travelled [m/m]."""
    parts: dict[str, float] = field(default_factory=dict)
    """Each calibration value's shift of the reference drive's end [m] (logged)."""

    def timing_var(self, steps: np.ndarray, remaining_s: np.ndarray, v_mean: float) -> float:
        """σ_t²·Σ (Δv² + (v̄·(H − τ)·Δω)²) for commands whose steady-state speed steps are ``steps`` (n × 2:
        Δv [m/s], Δω [rad/s]) at ``remaining_s`` before the horizon."""
        if len(steps) == 0:
            return 0.0
        sigma_t2 = self.tick_s**2 / 12.0
        return float(sigma_t2 * np.sum(steps[:, 0] ** 2 + (v_mean * remaining_s * steps[:, 1]) ** 2))

    def sigma(self, f0: float, f1: float, distance_m: float, timing_var: float) -> float:
        """s [m] per axis (module docstring)."""
        s2 = self.sigma_pos_m**2 * (f0 + f1) + (distance_m * self.sigma_yaw_rad) ** 2 * f0
        return math.sqrt(s2 + (self.per_m * distance_m) ** 2 + timing_var)

    def describe(self) -> dict[str, Any]:
        """How the bound is set (the ``shadow_bound`` event)."""
        return {
            "k": self.k,
            "sigma_pos_m": self.sigma_pos_m,
            "sigma_yaw_rad": self.sigma_yaw_rad,
            "command_tick_s": self.tick_s,
            "calibration_per_m": self.per_m,
            "calibration_shift_m": self.parts,
            "formula": "k * sqrt(sp^2 (f0 + fH) + (d sy)^2 f0 + (c d)^2 + st^2 sum(dv^2 + (v (H - tau) dw)^2))",
        }


def speed_steps(twin: RobotTwin, duties: np.ndarray, battery_v: float) -> np.ndarray:
    """Steady-state (v [m/s], ω [rad/s]) of each duty (n × 2) at ``battery_v`` [V] (eq. 4.3 at steady
    state, no load: ω_wheel = a·V/(K·N); eq. 2.6), differenced along the sequence: (n − 1) × 2."""
    if len(duties) < 2:
        return np.zeros((0, 2))
    driver = twin.driver(battery_v)
    wheel = (
        driver.applied_duty(duties)
        * battery_v
        / (np.asarray(twin.hardware.motor_torque_constant_nm_per_a) * GEAR_RATIO)
    )
    v = WHEEL_RADIUS_M * wheel.mean(axis=1)
    w = WHEEL_RADIUS_M * (wheel[:, 1] - wheel[:, 0]) / (2 * HALF_AXLE_M)
    return np.diff(np.column_stack([v, w]), axis=0)


def intervals(fitted: dict[str, Any]) -> list[tuple[str, int | None, float]]:
    """(key, wheel or None, σ) of every fitted value of a calibration's robot (σ = ci95/1.96); a value
    ``twin identify`` judged not identifiable (not applied to the robot) or an interval that is not a finite
    number is left out."""
    out: list[tuple[str, int | None, float]] = []
    for key, f in fitted.items():
        ci = f.get("ci95_segments", f.get("ci95"))
        if ci is None or f.get("identifiable") is False:
            continue
        widths = [(w, c) for w, c in enumerate(ci)] if isinstance(ci, list) else [(None, ci)]
        out += [(key, w, float(c) / 1.96) for w, c in widths if c and math.isfinite(float(c))]
    return out


def calibration_term(
    hardware: HardwareCfg, arena: str, horizon_s: float, sigmas: list[tuple[str, int | None, float]]
) -> tuple[float, dict[str, float]]:
    """c [m/m] and each value's shift of the reference drive's end [m] (module docstring)."""
    if not sigmas:
        return 0.0, {}

    def end(hw: HardwareCfg) -> np.ndarray:
        twin = RobotTwin(hw, arena, 0.01, 0.0)
        start = Start(0.0, (0.0, 0.0, 0.0), np.zeros(2), hw.battery_v, np.array(REFERENCE_DUTY))
        return twin.predict(start, [], horizon_s).pose[-1, :2]

    def shifted(key: str, wheel: int | None, delta: float) -> HardwareCfg:
        value = getattr(hardware, key)
        if isinstance(value, tuple):
            value = tuple(v + delta if wheel in (None, w) else v for w, v in enumerate(value))
        else:
            value = value + delta
        return HardwareCfg.model_validate(hardware.model_dump() | {key: value})

    base = end(hardware)
    parts = {}
    for key, wheel, sigma in sigmas:
        try:
            hw = shifted(key, wheel, sigma)
        except ValueError:  # a value at its bound (a friction of 0): moved the other way
            try:
                hw = shifted(key, wheel, -sigma)
            except ValueError as e:
                why = " ".join(str(e).split())
                raise ValueError(
                    f"{key}: a 95 % interval of ±{1.96 * sigma:.3g} leaves the value's range: {why}"
                ) from None
        label = key if wheel is None else f"{key}.{('left', 'right')[wheel]}"
        parts[label] = float(np.hypot(*(end(hw) - base)))
    distance = float(np.hypot(*base))
    return math.sqrt(sum(p * p for p in parts.values())) / max(distance, 1e-3), parts
