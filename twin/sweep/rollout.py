"""Open-loop worlds in one process: many variants of an open-loop scenario rolled out together by MuJoCo's
threaded ``mujoco.rollout`` (the GIL released, one ``MjData`` per thread) instead of one ``twin run`` each.

An open-loop scenario's commands do not depend on the robots' state: every robot runs a duty program or a
replay (``openloop``, ``replay``), so the terminal volts of every physics step follow from the program, the
motor driver's saturation, quantisation and deadband and its actuator faults alone, as long as the battery
does not sag (``battery_internal_resistance_ohm`` 0), the radio is ideal (no delay, no loss, no link fault),
no watchdog is armed and nothing in the scene moves by itself (no moving obstacle, no UAV). Those are checked
(:class:`RolloutError`, naming the field and its value); under them :func:`openloop_controls` is what the
twin's loop applies (the same tick grid: a control tick's duty acts from that tick, a fault from the first
tick at or after its time) and the rollout steps the same compiled scene, so a world's states are the run's
(``tests/twin/sweep/test_rollout.py``: equal to a ``twin run``'s truth at every exposure).

It gives MuJoCo's full physics state of every world every ``every`` physics steps and writes no run
directory (no sensor chain, logs, metrics or plots): what a campaign over open-loop behaviour (top speed,
drift, slip across hardware spread) needs, at MuJoCo's speed. ``twin bench``'s ``batch_over_processes``
compares it with the same worlds as a ``twin sweep`` (one process per run).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

import mujoco
import numpy as np
from mujoco import rollout

from controllers.qgv import WHEELS
from twin.run.loop import fault_tick
from twin.run.runner import composed_scene, motor_driver
from twin.run.stations import make_station
from twin.scenario import OpenLoopCfg, ReplayCfg, Scenario
from twin.sweep.campaign import SweepArgs, campaign_design

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class RolloutError(ValueError):
    """A scenario whose commands depend on the state, which a rollout cannot replay."""


def _check(scn: Scenario, scenario_file: Path) -> None:
    def refuse(field: str, value: object, why: str) -> NoReturn:
        raise RolloutError(f"{scenario_file}: {field}: {value!r}: {why}, which an open-loop rollout cannot replay")

    if scn.plant != "mujoco":
        refuse("plant", scn.plant, "only the physics plant is rolled out")
    for i, r in enumerate(scn.robots):
        if not isinstance(r.controller, (OpenLoopCfg, ReplayCfg)):
            refuse(f"robots.{i}.controller.type", r.controller.type, "a closed-loop controller")
        if scn.hardware_of(r.name).battery_internal_resistance_ohm > 0.0:
            ohm = scn.hardware_of(r.name).battery_internal_resistance_ohm
            refuse(f"robots.{r.name}.hardware.battery_internal_resistance_ohm", ohm, "the battery sags with current")
    radio = scn.radio_params()
    if radio.delay_s > 0.0 or radio.loss_prob > 0.0 or radio.p_good_to_bad > 0.0:
        refuse("radio", (radio.delay_s, radio.loss_prob, radio.p_good_to_bad), "commands delayed or lost")
    for i, f in enumerate(scn.faults):
        if f.kind in ("radio_outage", "station_delay"):
            refuse(f"faults.{i}.kind", f.kind, "a link fault")
    if scn.watchdog_s is not None:
        refuse("watchdog_s", scn.watchdog_s, "a firmware watchdog")
    for i, o in enumerate(scn.obstacles):
        if o.moving:
            refuse(f"obstacles.{i}.velocity_m_s", o.velocity_m_s, "a scene that moves by itself")
    if scn.aerial is not None:
        refuse("aerial.uavs", [u.name for u in scn.aerial.uavs], "UAVs flown by their own controllers")


def openloop_controls(scn: Scenario, scenario_file: Path, model: mujoco.MjModel) -> np.ndarray:
    """The terminal volts [V] of every actuator at every physics step of ``scn``, (steps, ``model.nu``): the
    twin's loop's, tick by tick (module docstring)."""
    _check(scn, scenario_file)
    dt = scn.timing.physics_dt_s
    n_end, n_ctrl = round(scn.duration_s / dt), round(scn.timing.control_period_s / dt)
    controls = np.zeros((n_end, model.nu))
    for r in scn.robots:
        station, driver = make_station(r, scn, scenario_file), motor_driver(scn, r.name)
        columns = [model.actuator(f"{r.name}/{w}_motor").id for w in WHEELS]
        ticks = sorted(
            k for k in set(range(0, n_end, n_ctrl)) | {fault_tick(t, dt) for t in driver.fault_times()} if k < n_end
        )
        held = np.zeros(2)
        for tick, until in zip(ticks, [*ticks[1:], n_end]):  # the volts set at a tick hold until the next
            t = round(tick * dt, 9)
            if tick % n_ctrl == 0:
                held = np.asarray(station.step(t, np.zeros(2), np.zeros(2)).duty, dtype=float)
            controls[tick:until, columns] = driver.volts(held, t)
    return controls


def rollout_campaign(args: SweepArgs, every: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """The campaign's samples, with the values and seeds ``twin sweep`` would run, rolled out in this process
    on ``args.workers`` threads (:func:`rollout_scenarios`); a sample's world is its row of the states."""
    path, raw, design = campaign_design(args)
    samples = zip(design.values(), design.seeds())
    return rollout_scenarios(
        [Scenario.model_validate(design.scenario(raw, v, s)) for v, s in samples], path, args.workers, every
    )


def rollout_scenarios(
    scenarios: Sequence[Scenario], scenario_file: Path, nthread: int, every: int
) -> tuple[np.ndarray, np.ndarray]:
    """Roll out each scenario (one world each, e.g. a campaign's hardware variants of one scenario) on
    ``nthread`` threads: (times (K,) [s], states (worlds, K, nstate)), the full physics state after every
    ``every``-th physics step. The worlds must compile to models of the same sizes (``RolloutError``)."""
    models = [composed_scene(s, scenario_file)[1] for s in scenarios]
    sizes = {(m.nq, m.nv, m.nu, m.na, m.nbody, m.ngeom) for m in models}
    if len(sizes) > 1:
        raise RolloutError(f"{scenario_file}: the worlds' models differ in size {sorted(sizes)}: vary values only")
    controls = np.stack([openloop_controls(s, scenario_file, m) for s, m in zip(scenarios, models)])
    initial = np.empty((len(models), mujoco.mj_stateSize(models[0], STATE)))
    for m, row in zip(models, initial):
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        mujoco.mj_getState(m, d, row, STATE)
    datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
    states, _ = rollout.rollout(models, datas, initial, controls)
    dt = scenarios[0].timing.physics_dt_s
    times = np.arange(every, controls.shape[1] + 1, every) * dt
    return np.round(times, 9), states[:, every - 1 :: every]
