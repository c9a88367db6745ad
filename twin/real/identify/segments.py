"""Short stretches of a run that a model of one robot replays from the measured state (``twin identify``).

A free robot's open-loop rollout drifts (a heading error grows into a position error without bound), so the
fit and its figure of merit use segments of ``SEGMENT_S`` (after ``WARM_S`` not compared), each started
from what was measured at its first valid capture frame: the pose from the motion capture (a local
quadratic fit over ``START_WINDOW`` frames), the body's velocity from the wheel speeds through eq. 2.6
(v = r(ω_l + ω_r)/2, ω = r(ω_r − ω_l)/2h; differentiating the capture's noisy positions would be
worse), the caster swivelled to trail that motion and its wheel rolling with it, the armature currents
as logged. The motors are
driven with what the robot held: the logged terminal volts (``motors.parquet``, each the value over the
period that ends at its sample) as a zero-order hold, never interpolated; the measured poses are the
valid capture frames inside the segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.signal import savgol_filter

from controllers.qgv import CASTER_AXIS_BEHIND_Q_M, HALF_AXLE_M, WHEEL_RADIUS_M
from twin.outputs.runlog import table_columns
from twin.physics.scene import RobotPlacement, build_spec, compile_model
from twin.scenario import HardwareCfg

SEGMENT_S = 2.0
"""Length of a replayed segment [s]: long enough for mass and friction to move the robot measurably (at
0.2 m/s, 0.4 m), short enough that an initial heading error of 0.01 rad costs < 4 mm."""
WARM_S = 0.2
"""The first stretch of each replayed segment that is not compared with the capture [s]: the replay starts
with its tyres' contacts unloaded, and their creep builds up in its first milliseconds; from a segment's
first frame on, that lag cost ~0.3 kg of mass bias on ``ch3_exp1_infinity`` (half as much once left out,
``docs/decisions.md``)."""
CASTER_WHEEL_RADIUS_M = 0.03
START_WINDOW = 21
"""Capture frames (0.2 s at 100 Hz) of the start pose's quadratic fit."""
NAME = "robot"
"""The robot's name (prefix) in the identification model."""


class IdentifyError(ValueError):
    """Logs that cannot be identified from (what is missing is named)."""


@dataclass
class Segment:
    run: str
    t0: float
    """Start on the run's clock [s]; every time below is relative to it."""
    qpos: np.ndarray
    qvel: np.ndarray
    act: np.ndarray
    t_held: np.ndarray
    """Sample times of the held outputs [s]: ``volts[k]``/``duty[k]`` applied over (t_held[k-1], t_held[k]]."""
    volts: np.ndarray
    duty: np.ndarray
    t_meas: np.ndarray
    xy: np.ndarray
    yaw: np.ndarray


def robot_spec(hardware: HardwareCfg | None, arena: str = "lab") -> mujoco.MjSpec:
    """One robot on the arena's floor with two sensors: its base frame's position and orientation."""
    spec = build_spec(arena, [RobotPlacement(NAME, 0.0, 0.0, 0.0, None if hardware is None else hardware)])
    for name, kind in (("pos", mujoco.mjtSensor.mjSENS_FRAMEPOS), ("quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=f"{NAME}/base")
    return spec


def robot_model(hardware: HardwareCfg | None, arena: str = "lab") -> mujoco.MjModel:
    return compile_model(robot_spec(hardware, arena))


def held(t_held: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """What was held at times ``t``: the sample whose period (its predecessor's time, its own] holds t."""
    k = np.searchsorted(t_held, t, side="left")
    return values[np.clip(k, 0, len(t_held) - 1)]


def initial_state(model: mujoco.MjModel, pose: tuple[float, float, float], wheels: np.ndarray, act: np.ndarray):
    """qpos, qvel of the robot at (x, y, yaw) rolling with wheel speeds (left, right) [rad/s], eq. 2.6."""
    x, y, yaw = pose
    v = WHEEL_RADIUS_M * (wheels[0] + wheels[1]) / 2
    w = WHEEL_RADIUS_M * (wheels[1] - wheels[0]) / (2 * HALF_AXLE_M)
    qpos, qvel = model.qpos0.copy(), np.zeros(model.nv)
    qpos[0:2], qpos[3:7] = (x, y), (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    qvel[0:2], qvel[5] = (v * math.cos(yaw), v * math.sin(yaw)), w
    for side, speed in zip(("left", "right"), wheels):
        qvel[model.joint(f"{NAME}/{side}_wheel").dofadr[0]] = speed
    lateral = -CASTER_AXIS_BEHIND_Q_M * w  # the swivel axis's velocity in the body frame is (v, −d·ω)
    qpos[model.joint(f"{NAME}/caster_swivel").qposadr[0]] = math.atan2(lateral, v) if abs(v) + abs(w) > 1e-6 else 0.0
    qvel[model.joint(f"{NAME}/caster_wheel").dofadr[0]] = math.hypot(v, lateral) / CASTER_WHEEL_RADIUS_M
    return qpos, qvel, np.asarray(act, dtype=float)


def run_segments(
    run_dir: Path,
    robot: str,
    model: mujoco.MjModel,
    segment_s: float = SEGMENT_S,
    drive_shift_s: float = 0.0,
    starts: list[float] | None = None,
) -> list[Segment]:
    """Back-to-back segments of ``robot``'s log (from its second second on; the robot must be moving), the
    drive log's times moved by ``drive_shift_s`` onto the capture's clock; ``starts``: the segments' start
    times [s] instead (the same segments whatever the shift, as a fit of the shift needs)."""
    mocap, motors = table_columns(run_dir, "mocap", robot), table_columns(run_dir, "motors", robot)
    need = ("volts_left", "volts_right", "current_left", "current_right", "wheel_speed_left", "wheel_speed_right")
    if not mocap or not motors or any(not np.isfinite(motors.get(k, [np.nan])).any() for k in need):
        raise IdentifyError(
            f"{run_dir}: robot {robot!r}: identification needs its poses (mocap.parquet) and its drive log "
            f"(motors.parquet: {', '.join(need)})"
        )
    ok = mocap["valid"]
    t, xs, ys, yaws = mocap["t_capture"][ok], mocap["x"][ok], mocap["y"][ok], mocap["yaw"][ok]
    # the start pose from a local quadratic fit (Savitzky–Golay) rather than one noisy frame: a heading
    # error at the start grows into a position error along the segment
    smooth = [savgol_filter(v, START_WINDOW, 2) for v in (xs, ys, np.unwrap(yaws))]
    tm = motors["t"] + drive_shift_s
    keep = np.isfinite(motors["volts_left"]) & np.isfinite(motors["volts_right"])
    th, volts = tm[keep], np.column_stack([motors["volts_left"][keep], motors["volts_right"][keep]])
    duty = np.column_stack([motors["duty_left"][keep], motors["duty_right"][keep]])
    out = []
    grid = np.arange(max(t[0], th[0]) + 1.0, min(t[-1], th[-1]) - segment_s, segment_s) if starts is None else starts
    for start in grid:
        # given starts are kept whatever the shift (a fit's residuals keep their length from one shift to the next)
        if starts is None and start + WARM_S + segment_s > min(t[-1], th[-1]):
            continue
        i = int(np.searchsorted(t, start))
        t0 = float(t[i])
        wheels = np.array([np.interp(t0, tm, motors[f"wheel_speed_{s}"]) for s in ("left", "right")])
        if starts is None and np.hypot(*wheels) < 0.5:  # standing: nothing to learn
            continue
        act = np.array([np.interp(t0, tm, motors[f"current_{s}"]) for s in ("left", "right")])
        pose = (float(smooth[0][i]), float(smooth[1][i]), float(smooth[2][i]))
        qpos, qvel, act = initial_state(model, pose, wheels, act)
        sel = (t > t0 + WARM_S) & (t <= t0 + WARM_S + segment_s)
        inside = (th > t0) & (th <= t0 + WARM_S + segment_s + 0.05)
        out.append(
            Segment(
                str(run_dir),
                t0,
                qpos,
                qvel,
                act,
                th[inside] - t0,
                volts[inside],
                duty[inside],
                t[sel] - t0,
                np.column_stack([xs[sel], ys[sel]]),
                yaws[sel],
            )
        )
    if not out:
        raise IdentifyError(f"{run_dir}: robot {robot!r}: no {segment_s:g} s stretch of driving to fit")
    return out
