"""The bound's σ is a claim about the horizon error: on a calibrated robot the error is Rayleigh-distributed
with that σ per axis. Checked on the shadow's predictions of a twin run of the worn robot in the lab's
sensors (noise, latency, dropouts, radio delay and loss), fed as the live shadow is fed (poses at their
arrival, commands and telemetry at the control ticks); the bound's multiple k and the alarm's window were
tuned on other seeds (``tools/shadow_campaign.py``), not on this one (seed 41)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from twin.lab.motor_driver import MotorDriver, MotorDriverParams
from twin.outputs.runlog import table_columns
from twin.real.shadow.alarm import AlarmParams, GapAlarm
from twin.real.shadow.bound import BoundModel, calibration_term, intervals
from twin.real.shadow.engine import RobotShadow, ShadowEngine
from twin.real.shadow.history import RobotHistory
from twin.real.shadow.predictor import RobotTwin
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

from .conftest import FITTED, worn_lab


def _feed(run: Path, engine: ShadowEngine, robot: RobotShadow) -> list[dict]:
    """The run's logs in arrival order into ``engine``: OptiTrack samples (valid ones, at their arrival),
    telemetry at each control tick (encoder speeds, the battery's terminal volts the served robot reports:
    E − R_int·Σ a·i at the tick's exposure) and the duties sent then."""
    mocap, control = table_columns(run, "mocap", "leader"), table_columns(run, "control", "leader")
    motors = table_columns(run, "motors", "leader")
    hw = robot.twin.hardware
    driver = MotorDriver(MotorDriverParams(hw.battery_v, internal_resistance_ohm=hw.battery_internal_resistance_ohm))
    feed: list[tuple[float, int, tuple]] = []
    for t, tc, x, y, yaw, ok in zip(
        mocap["t"], mocap["t_capture"], mocap["x"], mocap["y"], mocap["yaw"], mocap["valid"]
    ):
        if ok:
            feed.append((t, 0, (tc, x, y, yaw)))
    for k, t in enumerate(control["t"]):
        m = min(np.searchsorted(motors["t"], t), len(motors["t"]) - 1)
        held = np.array([motors["duty_left"][m], motors["duty_right"][m]])
        volts = driver.supply_v(held, np.array([motors["current_left"][m], motors["current_right"][m]]))
        speeds = (control["encoder_speed_left"][k], control["encoder_speed_right"][k])
        feed.append((t, 1, (t, np.array([*speeds, volts]))))
        if control["sent"][k]:
            feed.append((t, 2, (t, np.array([control["duty_left"][k], control["duty_right"][k]]))))
    rows = []
    for _, kind, values in sorted(feed, key=lambda f: (f[0], f[1])):
        h = robot.history
        (h.add_pose, h.add_telemetry, h.add_command)[kind](*values)
        rows += engine.step(newest_only=False)[0]
    return rows


def test_the_calibrated_horizon_error_is_rayleigh_with_the_propagated_sigma(tmp_path: Path) -> None:
    scn, path = load_scenario(str(worn_lab(tmp_path, seed=41)), {"duration_s": 16.0})
    run = run_scenario(scn, path, tmp_path / "run", plots=False).run_dir
    hw, mp = scn.hardware_of("leader"), scn.mocap_params()
    c, parts = calibration_term(hw, scn.arena, 1.0, intervals(FITTED))
    bound = BoundModel(mp.pos_noise_std_m, mp.yaw_noise_std_rad, 1.0 / mp.rate_hz, AlarmParams().k, c, parts)
    twin = RobotTwin(hw, scn.arena, 1.0 / mp.rate_hz, scn.radio_params().delay_s)
    robot = RobotShadow(
        "leader", twin, RobotHistory(scn.timing.control_period_s), bound, GapAlarm("leader", AlarmParams())
    )
    rows = _feed(run, ShadowEngine([robot], 1.0), robot)
    ratio = np.array([r["error_m"] / r["sigma_m"] for r in rows])
    # every prediction due was run or counted unmeasured (a dropout), and the run ones are the rows
    assert len(ratio) >= 60 and robot.counts["run"] == len(rows) and robot.counts["unmeasured"] <= 0.05 * len(rows)
    # Rayleigh(1): median √(2 ln 2) = 1.18, P(> 3) = 1.1 %, P(> k = 4) = 0.03 %
    assert 0.8 < float(np.median(ratio)) < 1.8 and np.mean(ratio > 3.0) <= 0.05 and not robot.alarm.raised
    # the calibration's intervals move the reference drive's end by well under the capture's noise
    assert 0 < max(parts.values()) < 1e-3 and math.isfinite(c)
