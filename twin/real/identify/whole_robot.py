"""The whole-robot fit by MuJoCo's own identification (``mujoco.sysid``, the ``sysid`` extra).

The model is the twin's robot (``twin.physics.scene`` with ``twin.physics.hardware``: every candidate is
built as the twin would build that hardware), alone on the lab floor, driven by the logged terminal volts
through its ``dcmotor`` actuators, replayed over the segments of ``twin.real.identify.segments``. The
residual, per valid capture frame, is the position error over ``SIGMA_POSITION_M`` and the heading error
over ``SIGMA_YAW_RAD`` (their ratio weighs a heading error like the position error it causes 0.25 m
ahead); sysid's least squares (scipy's trust-region reflective) minimises it within each value's range,
and its ``calculate_intervals`` gives the 95 % intervals from the Jacobian at the optimum, the noise
variance estimated from the residual. Those treat every frame as an independent measurement; a
segment's error is mostly its start's, carried along, so ``ci95_segments`` is the cluster-robust interval
with the segments as clusters (``segment_intervals``): the interval to judge a fitted value by.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypedDict

import mujoco
import numpy as np

from twin.real.identify.segments import Segment, held, robot_model, robot_spec
from twin.scenario import HardwareCfg

SIGMA_POSITION_M = 0.005
SIGMA_YAW_RAD = 0.02
FITTED: dict[str, tuple[float, float]] = {
    "mass_kg": (5.0, 30.0),
    "wheel_coulomb_friction_nm": (0.0, 0.5),
    "wheel_viscous_friction_nm_s": (0.0, 0.2),
    "tyre_friction": (0.2, 2.0),
    "caster_swivel_damping_nm_s": (0.0, 0.5),
}
"""What the whole-robot fit can be asked for, with its search range (HardwareCfg's units)."""


class WholeFit(TypedDict):
    """One value fitted by the whole-robot stage, in HardwareCfg's unit."""

    value: float
    ci95: float
    """95 % half-width with every frame an independent measurement (sysid's ``calculate_intervals``)."""
    ci95_segments: float
    """95 % half-width with the segments as clusters (``segment_intervals``)."""
    nominal: float
    """Where the fit started."""


def mujoco_sysid() -> Any:
    """``mujoco.sysid``, imported by name: it ships type information, and a checker that follows it reads
    mujoco's own untyped package (whose names live in compiled modules) and reports every name missing."""
    try:
        return importlib.import_module("mujoco.sysid")
    except ImportError as e:
        raise RuntimeError(f"twin identify needs MuJoCo's identification: pip install -e '.[sysid]' ({e})") from e


def with_values(base: HardwareCfg, values: dict[str, float]) -> HardwareCfg:
    """``base`` with fitted scalars written in (a per-wheel key gets the value on both wheels)."""
    update: dict[str, Any] = {}
    for key, v in values.items():
        default = getattr(base, key)
        update[key] = (float(v), float(v)) if isinstance(default, tuple) else float(v)
    return HardwareCfg.model_validate(base.model_dump() | update)


def _yaw(quat: np.ndarray) -> np.ndarray:
    return 2.0 * np.arctan2(quat[:, 3], quat[:, 0])


SHIFT = "drive_clock_shift_s"
"""The drive log's clock against the capture's [s], fitted with the hardware values: a drive log late by
c looks like a heavier robot (both delay the response to the volts), so fixing c first biases the mass
by what c's estimate got wrong and hides that uncertainty from the mass's interval."""
SHIFT_RANGE_S = 0.03
"""How far the fit may move the shift from the model's first estimate (``model_clock_offset``) [s]."""
STEP: dict[str, float] = {
    "mass_kg": 0.05,
    "wheel_coulomb_friction_nm": 0.002,
    "wheel_viscous_friction_nm_s": 0.002,
    "tyre_friction": 0.02,
    "caster_swivel_damping_nm_s": 0.005,
    SHIFT: 0.002,
}
"""Central-difference steps of the Jacobian (HardwareCfg's units; s). A replayed segment's cost is rough
in the values at small scales (contact events come and go: ±1 % of a segment's cost per 0.01 kg of mass
on ``ch3_exp1_infinity``, ``docs/decisions.md``): scipy's default step (1e-8 relative) measured that
roughness instead of the trend, stalled the solver away from the optimum and gave intervals 10⁵ times too
narrow. These steps are a few times the roughness's scale and well inside the cost's curvature; the shift
moves the zero-order hold's edges by whole 1 ms physics steps, so its step is two of them."""


def fit_whole_robot(
    segments_at: Callable[[float], list[Segment]],
    shift0: float,
    base: HardwareCfg,
    keys: list[str],
    report: Path | None = None,
) -> dict[str, WholeFit]:
    """``{key: {value, ci95, ci95_segments, nominal}}`` for ``keys`` (of ``FITTED``) and the drive clock
    shift ``SHIFT``, from ``base``'s values and ``shift0``; ``segments_at(c)``: the segments with the drive
    log moved by c [s] onto the capture's clock."""
    sysid = mujoco_sysid()
    model0 = robot_model(base)
    params = sysid.ParameterDict()
    for key in keys:
        lo, hi = FITTED[key]
        start = getattr(base, key)
        start = float(start[0] if isinstance(start, tuple) else start)
        params.add(sysid.Parameter(key, nominal=start, min_value=lo, max_value=hi))
    params.add(
        sysid.Parameter(SHIFT, nominal=shift0, min_value=shift0 - SHIFT_RANGE_S, max_value=shift0 + SHIFT_RANGE_S)
    )
    params.move_off_bounds()  # a value that starts at its bound (a friction of 0) can stall the solver there
    names = [*keys, SHIFT]
    cache: dict[float, Any] = {}

    def sequences(shift: float) -> Any:
        if round(shift, 9) not in cache:
            cache[round(shift, 9)] = _sequences(sysid, segments_at(shift), model0, base)
        return cache[round(shift, 9)]

    def build(p: Any, _spec: mujoco.MjSpec) -> mujoco.MjModel:
        return robot_model(with_values(base, {k: float(p[k].value[0]) for k in keys}))

    def residual(_p: Any, pred: Any, meas: Any, _model: Any, _all: bool, **_: Any) -> tuple:
        p = pred.resample(meas.times)
        dxy = (meas.data[:, 0:2] - p.data[:, 0:2]) / SIGMA_POSITION_M
        dyaw = np.angle(np.exp(1j * (_yaw(meas.data[:, 3:7]) - _yaw(p.data[:, 3:7])))) / SIGMA_YAW_RAD
        return np.column_stack([dxy, dyaw]), p, sysid.TimeSeries(meas.times, meas.data, p.signal_mapping)

    inner = sysid.build_residual_fn(build_model=build, modify_residual=residual)

    def fn(x: np.ndarray, p: Any, **kw: Any) -> Any:
        return inner(x, p, models_sequences=[sequences(float(x[-1]))], **kw)

    steps = np.array([STEP[k] for k in names])
    x0 = params.as_vector()
    opt, result = sysid.optimize(
        initial_params=params,
        residual_fn=fn,
        optimizer="scipy",
        verbose=False,
        jac="3-point",
        diff_step=steps / np.maximum(1.0, np.abs(x0)),
        x_scale=steps,
    )
    r, _, _ = fn(opt.as_vector(), opt)
    flat = [np.ravel(x) for x in r]
    _, ci = sysid.calculate_intervals(flat, result.jac)
    ci_segments = segment_intervals(flat, np.asarray(result.jac))
    if report is not None:
        rep = sysid.default_report(
            [sequences(float(opt[SHIFT].value[0]))],
            params,
            opt,
            fn,
            result,
            title="twin identify: whole robot",
            build_model=build,
            generate_videos=False,
        )
        rep.save(str(report))
    return {
        key: {
            "value": float(opt[key].value[0]),
            "ci95": float(ci[k]),
            "ci95_segments": float(ci_segments[k]),
            "nominal": float(params[key].nominal[0]),
        }
        for k, key in enumerate(names)
    }


def _sequences(sysid: Any, segments: list[Segment], model0: mujoco.MjModel, base: HardwareCfg) -> Any:
    """The segments as sysid's measured rollouts: initial states, the held volts at every physics step
    (a zero-order hold), the capture's positions and headings."""
    dt = model0.opt.timestep
    states, controls, sensors = [], [], []
    for s in segments:
        states.append(sysid.create_initial_state(model0, s.qpos, s.qvel, s.act))
        steps = np.arange(int(round(s.t_meas[-1] / dt)) + 1) * dt
        controls.append(sysid.TimeSeries(steps, held(s.t_held, s.volts, steps + dt / 2)))
        half = np.column_stack([np.cos(s.yaw / 2), np.zeros((len(s.yaw), 2)), np.sin(s.yaw / 2)])
        data = np.column_stack([s.xy, np.full(len(s.yaw), model0.qpos0[2]), half])
        sensors.append(sysid.TimeSeries.from_names(s.t_meas, data, model0))
    names = [f"{Path(s.run).name}@{s.t0:.2f}s" for s in segments]
    return sysid.ModelSequences("qgv", robot_spec(base), names, states, controls, sensors)


def segment_intervals(residuals: list[np.ndarray], jac: np.ndarray) -> np.ndarray:
    """95 % half-widths from the cluster-robust ("sandwich") covariance with each segment a cluster:
    (JᵀJ)⁻¹ (Σ_g J_gᵀ r_g r_gᵀ J_g) (JᵀJ)⁻¹ · G/(G − 1), Student's t with G − 1 degrees of freedom. A
    segment's error is mostly its start's, carried along its frames, so the frames are not independent
    measurements; the segments nearly are."""
    from scipy import stats

    bread = np.linalg.pinv(jac.T @ jac)
    meat = np.zeros_like(bread)
    row = 0
    for r in residuals:
        jg = jac[row : row + r.size]
        score = jg.T @ r
        meat += np.outer(score, score)
        row += r.size
    g = len(residuals)
    cov = bread @ meat @ bread * g / max(g - 1, 1)
    return stats.t.ppf(0.975, max(g - 1, 1)) * np.sqrt(np.diag(cov))


def segment_rmse_m(segments: list[Segment], hardware: HardwareCfg, drive: str = "duty") -> float:
    """Position RMSE [m] of the segments replayed on ``hardware``: driven as the twin drives its robot, the
    held duty through the twin's motor driver and battery at every 10 ms exposure (``drive="duty"``), or by
    the logged volts (``"volts"``)."""
    paths = replay(segments, hardware, drive)
    errors = [np.sum((xy - s.xy) ** 2, axis=1) for xy, s in zip(paths, segments)]
    return float(np.sqrt(np.mean(np.concatenate(errors))))


def model_clock_offset(segments: list[Segment], hardware: HardwareCfg) -> float:
    """What still separates the drive log's clock from the capture's [s], found through the model: the
    forward speed of the segments replayed on the logged volts against the measured one
    (``twin.real.timing.clock_offset``). A clock offset found from the wheels' rim speed alone carries the
    lag of the chassis behind its wheels; the model has that lag, so its replay does not."""
    from twin.real.timing import clock_offset, smoothed_derivative

    paths = replay(segments, hardware, "volts")
    t: list[np.ndarray] = []
    pred: list[np.ndarray] = []
    meas: list[np.ndarray] = []
    for xy, s in zip(paths, segments):
        for series, out in ((xy, pred), (s.xy, meas)):
            out.append(np.hypot(*smoothed_derivative(s.t_meas, series).T))
        t.append(s.t0 + s.t_meas)
    # the replay runs on the drive's clock: its time + offset = the capture's
    return -clock_offset(np.concatenate(t), np.concatenate(pred), np.concatenate(t), np.concatenate(meas), 0.2).offset_s


def replay(segments: list[Segment], hardware: HardwareCfg, drive: str) -> list[np.ndarray]:
    """Each segment's replayed positions (n × 2) [m] at its measured frames: driven by the held duty through
    the twin's driver, sampled at each 10 ms period's middle as the twin's loop does (``"duty"``), or by
    the logged volts held at every physics step as the fit holds them (``"volts"``: sampled once a period
    they would move by a whole period as a clock shift crosses a period's middle)."""
    from twin.lab.motor_driver import MotorDriver, MotorDriverParams

    model = robot_model(hardware)
    data = mujoco.MjData(model)
    act = [model.actuator(f"robot/{w}_motor").id for w in ("left", "right")]
    period = 0.01
    substeps = int(round(period / model.opt.timestep))
    driver = MotorDriver(
        MotorDriverParams(
            battery_v=hardware.battery_v, internal_resistance_ohm=hardware.battery_internal_resistance_ohm
        )
    )
    out = []
    for s in segments:
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:], data.act[:] = s.qpos, s.qvel, s.act
        mujoco.mj_forward(model, data)
        n = int(math.ceil(s.t_meas[-1] / period))
        t_exp, xy = np.arange(1, n + 1) * period, np.zeros((n, 2))
        dt = model.opt.timestep
        step_volts = held(s.t_held, s.volts, (np.arange(n * substeps) + 0.5) * dt) if drive == "volts" else None
        for k in range(n):
            if step_volts is None:
                mid = np.array([(k + 0.5) * period])
                data.ctrl[act] = driver.volts(held(s.t_held, s.duty, mid)[0], k * period, data.act[act])
                mujoco.mj_step(model, data, nstep=substeps)
            else:
                for j in range(k * substeps, (k + 1) * substeps):
                    data.ctrl[act] = step_volts[j]
                    mujoco.mj_step(model, data)
            xy[k] = data.xpos[model.body("robot/base").id][:2]
        out.append(np.column_stack([np.interp(s.t_meas, t_exp, xy[:, j]) for j in (0, 1)]))
    return out
