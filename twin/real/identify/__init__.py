"""``twin identify RUN… --params KEY… --out calibration.yaml``: the robot's hardware values fitted from its
logs (``docs/sim_to_real.md``), in two stages:

1. ``prefit``: linear least squares on the drive log (battery E and R_int, each winding's effective
   resistance R/η and motor constant K), where volts, currents and wheel speeds are logged;
2. ``whole_robot``: ``mujoco.sysid`` on segments replayed from measured states (``segments``): mass, wheel
   friction, tyre friction, caster damping, with the electrical values of stage 1 in the model; before it,
   what remains of the drive log's clock offset is found through the model (``model_clock_offset``) and
   the drive log moved by it (``drive_clock_shift_s`` in the result).

The result is a calibration file a scenario applies with ``calibration: FILE`` (each robot named in it
gets its ``hardware`` values over the scenario's own), with every value's 95 % interval, the method, and
the segments' replay error on the nominal and on the calibrated robot (driven by the held duty through the
twin's motor driver, as a scenario would drive it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from twin.outputs.runlog import table_columns
from twin.real.identify.prefit import drive_prefit
from twin.real.identify.segments import IdentifyError, robot_model, run_segments
from twin.real.identify.whole_robot import (
    FITTED,
    SHIFT,
    fit_whole_robot,
    model_clock_offset,
    segment_rmse_m,
    with_values,
)
from twin.scenario import HardwareCfg

PREFIT = ("battery_v", "battery_internal_resistance_ohm", "motor_resistance_ohm", "motor_torque_constant_nm_per_a")
DEFAULT_PARAMS = (*PREFIT, "mass_kg", "wheel_coulomb_friction_nm")
FOLDED = {
    "gear_efficiency": "the twin's drive carries η only as R/η: fit motor_resistance_ohm "
    "(written with gear_efficiency 1)"
}

MODEL_ERROR_FACTOR: dict[str, float] = {
    "motor_resistance_ohm": 2.7,
    "motor_torque_constant_nm_per_a": 1.6,
    "mass_kg": 5.0,
    "wheel_coulomb_friction_nm": 3.0,
}
"""How much wider than its statistical interval (``ci95_segments``, the drive pre-fit's ``ci95``) a value's
reported one, ``ci95_total``, is: what the segments' replay and the armature model leave out biases the
values by about their statistical interval's width. Measured on the coverage campaign's tuning seeds
(2001–2020: the 95th percentile of |error| / statistical half-width, 2.61, 1.53, 4.84, 5.26, rounded up),
validated on others (2021–2040), ``docs/identify_coverage.md``; the battery's values need none. The wheel
friction's error does not shrink with its statistical interval (that is narrowest where the friction is
small): it gets 3 × that interval but at least ``MODEL_ERROR_FLOOR``, chosen on seeds 2001–2040 and
validated on 2041–2060."""
MODEL_ERROR_FLOOR: dict[str, float] = {"wheel_coulomb_friction_nm": 0.008}
"""The narrowest reported half-width of a value [its unit] (``MODEL_ERROR_FACTOR``)."""
NOT_IDENTIFIABLE_RANGE = 0.25
"""A whole-robot value whose 95 % half-width exceeds this fraction of its search range is not identifiable."""
NOT_IDENTIFIABLE_RELATIVE = 0.5
"""A drive pre-fit value whose 95 % half-width exceeds this fraction of itself is not identifiable."""
EXCITATION = {
    "mass_kg": "openloop_step (hard accelerations: mass is seen only while the speed changes)",
    "battery_internal_resistance_ohm": "openloop_step (large currents: the sag is R_int times them)",
    "wheel_coulomb_friction_nm": "openloop_step (slow driving and stops: friction shows where the torque is small)",
}
"""What a value needs to be seen, for the note of one the logs did not pin down."""

__all__ = ["DEFAULT_PARAMS", "IdentifyError", "identify", "write_calibration"]


def _check(params: list[str]) -> None:
    for key in params:
        if key in FOLDED:
            raise IdentifyError(f"--params: value {key!r}: {FOLDED[key]}")
        if key not in PREFIT and key not in FITTED:
            raise IdentifyError(f"--params: value {key!r}: expected one of {list(PREFIT) + list(FITTED)}")


def identify(runs: list[Path], robot: str, params: list[str], report: Path | None = None) -> dict:
    """Fit ``params`` of ``robot`` from ``runs``: ``{hardware, fitted, segment_rmse_m, runs}``."""
    _check(params)
    motors = [table_columns(r, "motors", robot) for r in runs]
    # one table of every run's drive log, a NaN sample between runs so no pre-fit period spans two of them
    gap = {k: np.array([np.nan]) for k in motors[0]}
    merged = (
        {k: np.concatenate([x for m in motors for x in (m[k], gap[k])]) for k in motors[0] if k != "robot"}
        if all(motors)
        else {}
    )
    pre = drive_prefit(merged)
    asked_pre = [k for k in params if k in PREFIT]
    if asked_pre and not pre:
        raise IdentifyError(f"{runs[0]}: robot {robot!r}: {asked_pre} need logged volts, currents and wheel speeds")
    fitted: dict[str, dict[str, object]] = {k: {**pre[k], "method": "least squares (drive log)"} for k in asked_pre}
    base = HardwareCfg.model_validate(
        HardwareCfg().model_dump()
        | {k: tuple(v) if isinstance(v := pre[k]["value"], list) else v for k in asked_pre}
        | ({"gear_efficiency": 1.0} if "motor_resistance_ohm" in fitted else {})
    )
    model = robot_model(base)
    first = {r: run_segments(r, robot, model) for r in runs}
    # a first estimate of what remains of the drive log's clock offset, through the nominal-mass model
    shift0 = model_clock_offset([s for v in first.values() for s in v], base)
    shift: dict[str, object] = {"value": shift0, "method": "model replay"}
    starts = {r: [s.t0 for s in v] for r, v in first.items()}

    def segments_at(c: float) -> list:
        return [s for r in runs for s in run_segments(r, robot, model, drive_shift_s=c, starts=starts[r])]

    whole = [k for k in params if k in FITTED]
    whole_fit = fit_whole_robot(segments_at, shift0, base, whole, report) if whole else {}
    if whole_fit:
        fitted_shift = whole_fit.pop(SHIFT)
        shift0 = fitted_shift["value"]
        shift = {**fitted_shift, "method": "mujoco.sysid (whole robot), fitted with the values"}
    for k, w in whole_fit.items():
        fitted[k] = {**w, "method": "mujoco.sysid (whole robot)"}
    for k, f in fitted.items():
        statistical = np.atleast_1d(np.asarray(f.get("ci95_segments", f["ci95"]), dtype=float))
        total = np.maximum(MODEL_ERROR_FACTOR.get(k, 1.0) * statistical, MODEL_ERROR_FLOOR.get(k, 0.0))
        f["ci95_total"] = total.tolist() if isinstance(f["value"], list) else float(total[0])
        _judge_identifiable(k, f)
    applied = {k: w["value"] for k, w in whole_fit.items() if fitted[k]["identifiable"]}
    calibrated = with_values(base, applied)
    hardware = {
        k: list(v) if isinstance(v := getattr(calibrated, k), tuple) else v
        for k in (
            *(k for k in fitted if fitted[k]["identifiable"]),
            *(("gear_efficiency",) if "motor_resistance_ohm" in fitted else ()),
        )
    }
    segments = segments_at(shift0)
    rmse = {"nominal": segment_rmse_m(segments, HardwareCfg()), "calibrated": segment_rmse_m(segments, calibrated)}
    return {
        "hardware": hardware,
        "fitted": fitted,
        "segment_rmse_m": rmse,
        "segments": len(segments),
        "drive_clock_shift_s": shift,
        "runs": [str(r) for r in runs],
    }


def _judge_identifiable(key: str, f: dict) -> None:
    """Mark ``f`` identifiable or not: a whole-robot value whose interval spans more than
    ``NOT_IDENTIFIABLE_RANGE`` of its search range, or a drive value whose interval exceeds
    ``NOT_IDENTIFIABLE_RELATIVE`` of itself, was not pinned down by the logs; it is reported with the
    excitation it needs and not applied."""
    ci = np.atleast_1d(f["ci95_total"])
    if key in FITTED:
        lo, hi = FITTED[key]
        loose = bool(np.any(~np.isfinite(ci) | (ci > NOT_IDENTIFIABLE_RANGE * (hi - lo))))
    else:
        loose = bool(np.any(~np.isfinite(ci) | (ci > NOT_IDENTIFIABLE_RELATIVE * np.abs(np.atleast_1d(f["value"])))))
    f["identifiable"] = not loose
    if loose:
        f["note"] = f"not identifiable from this run: excite it with {EXCITATION.get(key, 'openloop_step')}"


def write_calibration(path: Path, results: dict[str, dict]) -> None:
    """``results``: robot → :func:`identify`'s result; written as a scenario's ``calibration:`` file."""
    body = {"robots": {r: res for r, res in results.items()}}
    header = "# twin identify: hardware fitted from logs; apply with `calibration: FILE` in a scenario\n"
    path.write_text(header + yaml.dump(body, Dumper=_PlainDumper, sort_keys=False))


class _PlainDumper(yaml.SafeDumper):
    """Writes repeated values out instead of as YAML anchors and aliases (the file is read by people)."""

    def ignore_aliases(self, data: object) -> bool:
        return True
