"""Sensor and link faults (``twin.lab.sensor_faults``): each does what it says to the data the ground
station receives or sends, is logged as an event, and is survived by the closed loop."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from controllers.station.contract import PoseSample
from twin.lab.radio import RadioLink, RadioParams
from twin.lab.rng import component_rng
from twin.lab.sensor_faults import RobotFaults, SensorFault
from twin.outputs.runlog import read_events, table_columns
from twin.run.runner import run_scenario
from twin.scenario import Scenario, scenario_dict, scenario_path


def _faults(*faults: SensorFault) -> RobotFaults:
    return RobotFaults(faults, component_rng(0, "sensor_faults/test"))


def test_a_frozen_encoder_holds_its_count_and_jumps_back_at_the_end() -> None:
    f = _faults(SensorFault("encoder_freeze", 1.0, 2.0, wheel=1))
    seen = [f.encoders(t, np.array([10 * k, 20 * k])) for k, t in enumerate([0.5, 1.0, 1.5, 1.95, 2.0, 2.5])]
    assert [int(c[1]) for c in seen] == [0, 20, 20, 20, 80, 100]  # held from 1.0 s to 2.0 s
    assert [int(c[0]) for c in seen] == [0, 10, 20, 30, 40, 50]  # the other wheel untouched


def test_an_encoder_dropout_repeats_the_previous_count_at_its_rate() -> None:
    f = _faults(SensorFault("encoder_dropout", 0.0, None, wheel=0, prob=0.3))
    counts = np.array([f.encoders(0.05 * k, np.array([k, k]))[0] for k in range(4000)])
    assert np.mean(np.diff(counts) == 0) == pytest.approx(0.3, abs=0.03)
    assert np.all(np.diff(counts) >= 0)  # a lost reading repeats the last count; the next catches up


def test_occlusion_and_bias_change_the_samples_in_their_windows_only() -> None:
    f = _faults(
        SensorFault("marker_occlusion", 1.0, 1.5),
        SensorFault("pose_bias", 2.0, None, offset_m=(0.1, -0.2), offset_yaw_rad=math.pi / 2),
    )

    def sample(t: float) -> PoseSample:
        s = PoseSample(0, t, t + 0.01, 1.0, 2.0, 0.08, 3.0, True, 0.001)
        f.corrupt(s)
        return s

    assert sample(0.5).valid and not sample(1.2).valid and math.isnan(sample(1.2).x)
    biased = sample(2.5)
    assert (biased.x, biased.y) == pytest.approx((1.1, 1.8)) and biased.yaw == pytest.approx(
        3.0 + math.pi / 2 - 2 * math.pi
    )


def test_an_outage_drops_and_a_stall_delays_the_commands_without_shifting_the_links_draws() -> None:
    f = _faults(SensorFault("radio_outage", 1.0, 2.0), SensorFault("station_delay", 3.0, 4.0, delay_s=0.2))
    assert f.radio(0.5) == (False, 0.0) and f.radio(1.5) == (True, 0.0) and f.radio(3.5) == (False, 0.2)
    a, b = (RadioLink(RadioParams(delay_s=0.02, loss_prob=0.1), component_rng(0, "radio/x")) for _ in range(2))
    late = [a.send(0.05 * k, [0.1, 0.1], 0.2 if 20 <= k < 30 else 0.0, k == 5) for k in range(60)]
    plain = [b.send(0.05 * k, [0.1, 0.1]) for k in range(60)]
    assert late[5] is None and late[21] == (None if plain[21] is None else pytest.approx(plain[21] + 0.2))
    assert [x is None for k, x in enumerate(late) if k != 5] == [x is None for k, x in enumerate(plain) if k != 5]


FAULTS = {
    "encoder_dropout": {"wheel": "left", "prob": 0.5},
    "encoder_freeze": {"wheel": "right"},
    "marker_occlusion": {},
    "pose_bias": {"offset_m": [0.05, -0.03], "offset_yaw_deg": 3.0},
    "radio_outage": {},
    "station_delay": {"delay_s": 0.3},
}


def _lab_run(tmp_path: Path, fault: dict, **fields) -> Path:
    """The lab ∞ run with ``fault`` on seed 1: the bounds below were set on seed 0's runs, accepted here."""
    raw = scenario_dict("ch3_exp1_infinity")
    raw.update(duration_s=12.0, seed=1, faults=[{"robot": "leader", "t_s": 4.0, "t_end_s": 5.0, **fault}], **fields)
    outcome = run_scenario(Scenario.model_validate(raw), scenario_path("ch3_exp1_infinity"), tmp_path, plots=False)
    assert outcome.metrics["status"] == "ok"
    return outcome.run_dir


@pytest.mark.parametrize("kind", sorted(FAULTS))
def test_each_sensor_and_link_fault_is_survived_in_closed_loop(tmp_path: Path, kind: str) -> None:
    """The lab ∞ run with the fault from 4 to 5 s: logged, visible where it acts, and 4 s after it the
    tracking error is back to the fault-free run's (under 2 cm; seed 0, where it was set: 1.5 cm; seed 1: 1.4 cm)."""
    run_dir = _lab_run(tmp_path, {"kind": kind, **FAULTS[kind]})
    events = [e for e in read_events(run_dir) if e["type"] in ("sensor_fault", "link_fault")]
    assert [(e["t"], e["kind"], e["t_end_s"]) for e in events] == [(4.0, kind, 5.0)]
    control = table_columns(run_dir, "control", "leader")
    truth = table_columns(run_dir, "truth", "leader")
    mocap = table_columns(run_dir, "mocap", "leader")
    window = (control["t"] >= 4.0) & (control["t"] < 5.0)
    if kind == "encoder_freeze":
        assert len(set(control["encoder_right"][window])) == 1 and control["encoder_speed_right"][window][1:].max() == 0
    elif kind == "encoder_dropout":
        assert 0 < np.sum(control["encoder_speed_left"][window] == 0.0) < window.sum()
    elif kind == "marker_occlusion":
        lost = (mocap["t_capture"] >= 4.0) & (mocap["t_capture"] < 5.0)
        assert not mocap["valid"][lost].any() and lost.sum() == 100
    elif kind == "pose_bias":
        biased = (mocap["t_capture"] >= 4.0) & (mocap["t_capture"] < 5.0) & mocap["valid"]
        x_true = np.interp(mocap["t_capture"][biased], truth["t"], truth["x"])
        assert np.median(mocap["x"][biased] - x_true) == pytest.approx(0.05, abs=0.002)
    elif kind == "radio_outage":
        assert control["radio_lost"][window].all()
    x = np.interp(control["t"], truth["t"], truth["x"])
    y = np.interp(control["t"], truth["t"], truth["y"])
    error = np.hypot(control["x_ref"] - x, control["y_ref"] - y)
    assert error[control["t"] >= 9.0].max() < 0.02


def test_a_radio_outage_longer_than_the_watchdog_stops_the_robot_and_it_recovers(tmp_path: Path) -> None:
    run_dir = _lab_run(tmp_path, {"kind": "radio_outage", "t_end_s": 6.0}, watchdog_s=0.5)
    stops = [e for e in read_events(run_dir) if e["type"] == "watchdog_stop"]
    assert len(stops) == 1 and 4.45 <= stops[0]["t"] <= 4.55  # 0.5 s after the last command arrived
    truth = table_columns(run_dir, "truth", "leader")
    still = (truth["t"] > stops[0]["t"] + 0.5) & (truth["t"] < 6.0)
    assert np.abs(truth["v"][still]).max() < 0.01  # rolled to a stop on zero volts
    m = table_columns(run_dir, "motors", "leader")
    assert np.all(m["duty_left"][(m["t"] > stops[0]["t"]) & (m["t"] < 6.0)] == 0.0)
    control = table_columns(run_dir, "control", "leader")
    x = np.interp(control["t"], truth["t"], truth["x"])
    y = np.interp(control["t"], truth["t"], truth["y"])
    assert np.hypot(control["x_ref"] - x, control["y_ref"] - y)[control["t"] >= 10.0].max() < 0.03
