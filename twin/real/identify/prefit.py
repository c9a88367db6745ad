"""The fast linear least-squares pre-fit of the drive, where volts, currents and wheel speeds are logged.

Two linear models, each fitted by ordinary least squares (``numpy.linalg.lstsq``) with its 95 % interval
from the parameter covariance s²(AᵀA)⁻¹ and Student's t:

- **armature**, per motor (eq. 4.3 at the 100 Hz log, L·di/dt negligible: L/R ≈ 0.1 ms):
  V = R·i + K·N·ω → the winding's resistance R [Ω] and the motor constant K [N·m/A = V·s/rad];
- **battery** (the driver's supply, step 4 of ``twin.lab.motor_driver``): V = a·(E − R_int·Σ a·i) over
  both motors, with a the duty the driver applies (the logged command saturated, quantised to the PWM's
  resolution and through the deadband, ``MotorDriver.applied_duty``) → the open-circuit voltage E [V] and
  internal resistance R_int [Ω], from samples with |d| > ``MIN_DUTY``.

To the armature's interval is added half the spread of the fit over a skew of ``TIMING_S`` between the
logged currents and wheel speeds (the pairing of samples is known only to that).

Each volts sample is what was held over the period ending at it (the twin's convention,
``twin.real.importer.HELD_OUTPUTS``), and only periods without a new command in them count. The armature
fit takes currents and speeds at the period's midpoint; the battery fit takes the currents at its start,
because the twin's driver sets the supply's sag once a period, at the motion capture's exposure, from the
currents then (``twin.run.loop``). Against the midpoint, that pairing and the PWM's quantisation (its
1/1000 step is 5.75 mV at 11.5 V, as large as the sag itself) took the fitted R_int from 0.0787–0.0862 Ω
on three seeds to 0.0800 Ω; a real driver's sag follows the current continuously, which the 10 ms period
makes a difference of the current's change over half a period.

The twin's drive carries a gearbox efficiency η only through the winding, as R/η (``docs/decisions.md``):
what the armature fit measures is that effective R/η, and no log of this drive can tell R from η. The
calibration writes it as ``motor_resistance_ohm`` with ``gear_efficiency`` 1.
"""

from __future__ import annotations

from typing import TypedDict

import numpy as np
from scipy import stats

from controllers.qgv import GEAR_RATIO, WHEELS
from twin.lab.motor_driver import MotorDriver, MotorDriverParams

RELATIVE_FLOOR = 1e-9
"""The narrowest half-width a fitted value gets, relative to itself: an exact fit (the twin's own logged
volts are the driver's model without a sensor's noise) is still only as exact as float64 rounding
(11.199999999999998 for 11.2 V)."""
TIMING_S = 0.001
"""How well the logged currents' timing against the logged wheel speeds' is known [s]: the armature fit is
repeated with the speeds moved by ± this, and its spread is added to the interval (the twin's current
follows the wheel speed of one 1 ms physics step earlier: 0.75–1.5 % on R/η, measured on seeds 11, 23,
37, 53 and 1999; a real logger's sampling has its own such skew)."""
MIN_DUTY = 0.15
MIN_WHEEL_SPEED = 0.5
"""[rad/s]: slower samples carry little back-EMF information."""


class DriveFit(TypedDict):
    """One pre-fitted value: a scalar, or a list over ``WHEELS`` for a per-motor key."""

    value: float | list[float]
    ci95: float | list[float]
    """95 % half-width, in the value's unit."""
    samples: int | list[int]


def _ols(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients and their 95 % half-widths."""
    coef, *_ = np.linalg.lstsq(a, b, rcond=None)
    dof = max(len(b) - a.shape[1], 1)
    s2 = float(np.sum((b - a @ coef) ** 2)) / dof
    cov = s2 * np.linalg.inv(a.T @ a)
    return coef, np.maximum(stats.t.ppf(0.975, dof) * np.sqrt(np.diag(cov)), RELATIVE_FLOOR * np.abs(coef))


def _mid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (x[1:] + x[:-1])


def drive_prefit(
    motors: dict[str, np.ndarray], gear_ratio: float = GEAR_RATIO, driver: MotorDriverParams | None = None
) -> dict[str, DriveFit]:
    """``{key: {value, ci95, samples}}`` for ``motor_resistance_ohm`` and ``motor_torque_constant_nm_per_a``
    (per wheel, lists), ``battery_v`` and ``battery_internal_resistance_ohm``; empty if not logged.
    ``driver``: the PWM's saturation, resolution and deadband (default: the twin's driver)."""
    need = [f"{k}_{w}" for k in ("volts", "current", "wheel_speed", "duty") for w in WHEELS]
    if not motors or any(k not in motors or not np.isfinite(motors[k]).any() for k in need):
        return {}
    v = {w: motors[f"volts_{w}"][1:] for w in WHEELS}
    i = {w: _mid(motors[f"current_{w}"]) for w in WHEELS}
    om = {w: _mid(motors[f"wheel_speed_{w}"]) for w in WHEELS}
    applied = MotorDriver(driver or MotorDriverParams()).applied_duty
    a = {w: applied(np.nan_to_num(motors[f"duty_{w}"][1:])) for w in WHEELS}
    i_start = {w: motors[f"current_{w}"][:-1] for w in WHEELS}
    d = {w: motors[f"duty_{w}"][1:] for w in WHEELS}
    # a period in which a new command arrived held two voltages, of which the log shows the last
    steady = np.logical_and.reduce([motors[f"duty_{w}"][1:] == motors[f"duty_{w}"][:-1] for w in WHEELS])
    out: dict[str, DriveFit] = {}
    res, kt, res_ci, kt_ci, counts = [], [], [], [], []
    period = float(np.nanmedian(np.diff(motors["t"]))) if "t" in motors else 0.01
    for w in WHEELS:
        ok = steady & np.isfinite(v[w]) & np.isfinite(i[w]) & np.isfinite(om[w]) & (np.abs(om[w]) > MIN_WHEEL_SPEED)
        coef, ci = _ols(np.column_stack([i[w][ok], gear_ratio * om[w][ok]]), v[w][ok])
        rate = np.diff(motors[f"wheel_speed_{w}"]) / period  # dω/dt over each period
        for skew in (-TIMING_S, TIMING_S):
            moved = om[w] + skew * rate
            alt, _ = _ols(np.column_stack([i[w][ok], gear_ratio * moved[ok]]), v[w][ok])
            ci = ci + np.abs(alt - coef) / 2
        res.append(float(coef[0]))
        kt.append(float(coef[1]))
        res_ci.append(float(ci[0]))
        kt_ci.append(float(ci[1]))
        counts.append(int(ok.sum()))
    out["motor_resistance_ohm"] = {"value": res, "ci95": res_ci, "samples": counts}
    out["motor_torque_constant_nm_per_a"] = {"value": kt, "ci95": kt_ci, "samples": counts}
    load = np.sum([a[w] * i_start[w] for w in WHEELS], axis=0)
    rows, rhs = [], []
    for w in WHEELS:
        ok = steady & np.isfinite(v[w]) & np.isfinite(load) & np.isfinite(d[w]) & (np.abs(d[w]) > MIN_DUTY)
        rows.append(np.column_stack([a[w][ok], -a[w][ok] * load[ok]]))
        rhs.append(v[w][ok])
    coef, ci = _ols(np.vstack(rows), np.concatenate(rhs))
    n = int(sum(len(r) for r in rhs))
    out["battery_v"] = {"value": float(coef[0]), "ci95": float(ci[0]), "samples": n}
    out["battery_internal_resistance_ohm"] = {"value": max(float(coef[1]), 0.0), "ci95": float(ci[1]), "samples": n}
    return out
