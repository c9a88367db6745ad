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
from twin.real.identify.whole_robot import FITTED, fit_whole_robot, model_clock_offset, segment_rmse_m, with_values
from twin.scenario import HardwareCfg

PREFIT = ("battery_v", "battery_internal_resistance_ohm", "motor_resistance_ohm", "motor_torque_constant_nm_per_a")
DEFAULT_PARAMS = (*PREFIT, "mass_kg", "wheel_coulomb_friction_nm")
FOLDED = {
    "gear_efficiency": "the twin's drive carries η only as R/η: fit motor_resistance_ohm "
    "(written with gear_efficiency 1)"
}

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
    segments = [s for r in runs for s in run_segments(r, robot, model)]
    shift = model_clock_offset(segments, base)  # the drive log onto the capture's clock, through the model
    segments = [s for r in runs for s in run_segments(r, robot, model, drive_shift_s=shift)]
    whole = [k for k in params if k in FITTED]
    whole_fit = fit_whole_robot(segments, base, whole, report) if whole else {}
    for k, w in whole_fit.items():
        fitted[k] = {**w, "method": "mujoco.sysid (whole robot)"}
    calibrated = with_values(base, {k: w["value"] for k, w in whole_fit.items()})
    hardware = {
        k: list(v) if isinstance(v := getattr(calibrated, k), tuple) else v
        for k in (*fitted, *(("gear_efficiency",) if "motor_resistance_ohm" in fitted else ()))
    }
    rmse = {"nominal": segment_rmse_m(segments, HardwareCfg()), "calibrated": segment_rmse_m(segments, calibrated)}
    return {
        "hardware": hardware,
        "fitted": fitted,
        "segment_rmse_m": rmse,
        "segments": len(segments),
        "drive_clock_shift_s": shift,
        "runs": [str(r) for r in runs],
    }


def write_calibration(path: Path, results: dict[str, dict]) -> None:
    """``results``: robot → :func:`identify`'s result; written as a scenario's ``calibration:`` file."""
    body = {"robots": {r: res for r, res in results.items()}}
    header = "# twin identify: hardware fitted from logs; apply with `calibration: FILE` in a scenario\n"
    path.write_text(header + yaml.dump(body, Dumper=_PlainDumper, sort_keys=False))


class _PlainDumper(yaml.SafeDumper):
    """Writes repeated values out instead of as YAML anchors and aliases (the file is read by people)."""

    def ignore_aliases(self, data: object) -> bool:
        return True
