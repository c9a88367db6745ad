"""The per-robot ground station, driven as a real-robot I/O layer would drive it: synthetic mocap samples,
encoder readings and range scans in, duties out; no simulator."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from controllers.drive.low_level import InverseMotorMap
from controllers.drive.openloop import DutyProgram
from controllers.fault.ftcc import ParkingPath
from controllers.formation.avoidance import ImpedanceAvoidance
from controllers.formation.leader_follower import FormationSlot, FormationTrajectory
from controllers.qgv import DriverModel, MotorModel
from controllers.station.contract import (
    CONTROL_COLUMNS,
    KeepSlot,
    Lead,
    LeaderBroadcast,
    Park,
    PoseSample,
    RangeScan,
)
from controllers.station.robot import DutyStation, TrackingStation
from controllers.tracking.tracker import TrackerParams, TrajectoryTracker
from controllers.tracking.trajectory import Circle

ROOT = Path(__file__).resolve().parents[3]
TS = 0.05

# A closed loop with nothing of the twin: the station's own steady-state belief of the drive (duty → wheel
# speed) integrates an exact unicycle, mocap samples at 100 Hz. Run in a fresh interpreter in which
# ``mujoco`` and ``twin`` cannot be imported.
_STANDALONE = textwrap.dedent("""
    import math, sys
    sys.modules["mujoco"] = None
    sys.modules["twin"] = None
    import numpy as np
    from controllers.drive.low_level import InverseMotorMap, body_velocity
    from controllers.qgv import DriverModel, MotorModel
    from controllers.station.contract import PoseSample
    from controllers.station.robot import TrackingStation
    from controllers.tracking.tracker import TrackerParams, TrajectoryTracker
    from controllers.tracking.trajectory import Lissajous
    for name in ("mujoco", "twin"):
        try:
            __import__(name)
        except ImportError:
            pass
        else:
            raise SystemExit(name + " was importable")
    motor, driver = MotorModel(), DriverModel()
    reference = Lissajous(center_m=(1.1, 0.9), amplitude_m=(0.7, 0.7), period_s=30.0)
    station = TrackingStation(TrajectoryTracker(reference, TrackerParams(), InverseMotorMap(motor, driver)), 0.05)
    x, y, yaw, errors = 1.0, 0.7, math.radians(63.4), []
    for k in range(400):  # 20 s
        t = 0.05 * k
        out = station.step(t, np.zeros(2, dtype=np.int64), np.zeros(2))
        v, w = body_velocity(*motor.steady_state_speed(driver.voltage(out.duty)))
        for j in range(5):
            x, y, yaw = x + 0.01 * v * math.cos(yaw), y + 0.01 * v * math.sin(yaw), yaw + 0.01 * w
            tc = t + 0.01 * (j + 1)
            station.on_measurement(PoseSample(0, tc, tc, x, y, 0.0, yaw, True, 0.0))
        errors.append(math.hypot(x - reference.eval(t + 0.05)[0][0], y - reference.eval(t + 0.05)[0][1]))
    print(max(errors[200:]))
""")


def test_station_drives_a_robot_with_mujoco_and_twin_unimportable() -> None:
    """The station package imports and closes the loop without the simulator: after 10 s on the thesis's
    ∞ path (§3.6.1) the tracking error stays below 1 cm (Euler-integrated unicycle at 10 ms)."""
    proc = subprocess.run([sys.executable, "-c", _STANDALONE], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert float(proc.stdout.strip()) < 0.01


def _follower(avoidance: bool = False) -> TrackingStation:
    motor_map = InverseMotorMap(MotorModel(), DriverModel())
    formation = FormationTrajectory(FormationSlot.from_degrees(1.0, 135.0), (0.0, 0.0))
    tracker = TrajectoryTracker(formation, TrackerParams(), motor_map)
    return TrackingStation(tracker, TS, ImpedanceAvoidance(Ts=TS) if avoidance else None, formation)


def _sample(t: float, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, valid: bool = True) -> PoseSample:
    return PoseSample(1, t, t, x, y, 0.0, yaw, valid, 0.0)


def test_a_follower_does_not_avoid_its_own_leader() -> None:
    """A follower 1 m behind-left of its leader (inside d_max, as in §3.7.3): a scan hit on the leader
    (0.3 m from its q) is dropped, one on an obstacle on the other side is kept."""
    follower = _follower(avoidance=True)
    follower.on_team_message(LeaderBroadcast(0.0, 1.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0))  # leader at (1, 0)
    follower.on_measurement(_sample(0.0))
    follower.step(0.0, np.zeros(2), np.zeros(2))
    follower.on_range(RangeScan(0.72, math.radians(10.0), 0.8, math.radians(-60.0)))  # left hit ≈ (0.71, 0.13)
    fields = follower.step(0.05, np.zeros(2), np.zeros(2)).fields
    assert math.isinf(fields.d_left) and math.isnan(fields.alpha_left)
    assert fields.d_right == 0.8 and fields.w_c == 0.0  # the filter's output lags one period
    assert follower.avoidance is not None and follower.avoidance.authority == pytest.approx((1.5 - 0.8) / 1.0)


def test_station_waits_for_a_valid_sample_and_reports_its_estimate() -> None:
    """Zero duty and no estimate until the first valid sample; then every field of the log schema has a
    value of its type, and the step carries the station's pose estimate."""
    station = _follower()
    idle = station.step(0.0, np.zeros(2), np.zeros(2))
    assert idle.fields.mpc_status == "waiting_for_mocap" and not idle.duty.any() and idle.estimate is None
    station.on_measurement(_sample(0.01, valid=False))
    assert station.step(0.05, np.zeros(2), np.zeros(2)).estimate is None
    station.on_team_message(LeaderBroadcast(0.05, 1.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0))
    station.on_measurement(_sample(0.06, 0.3, -0.2, 0.1))
    out = station.step(0.1, np.zeros(2), np.zeros(2))
    assert out.estimate is not None and out.estimate[0] == pytest.approx(0.3, abs=0.02)
    assert len(out.fields) == len(CONTROL_COLUMNS) and math.isfinite(out.fields.x_ref)
    message = station.broadcast(0.1)
    assert message is not None and message.t_s == 0.1 and message.x_m == out.estimate[0]


def test_leader_broadcast_travels_as_floats_and_back() -> None:
    msg = LeaderBroadcast(1.5, 0.1, -0.2, 0.3, 0.25, -0.05, 0.2, 0.01, -0.02)
    assert LeaderBroadcast.from_array(msg.as_array()) == msg and msg.as_array().dtype == np.float64


def test_park_then_zero_duty_and_lead_stops_following() -> None:
    """``Park``: tracks the exit path, then from ``parked_from_s`` on commands exactly zero duty; ``Lead``:
    the promoted follower tracks the given trajectory and ignores its old leader's broadcasts."""
    parked = _follower()
    parked.on_measurement(_sample(0.0))
    parked.command(Park(ParkingPath((0.0, 0.0), (0.5, 0.0), 0.1, 0.0), parked_from_s=0.2, wheel=1, gamma_hat=0.8))
    moving = parked.step(0.05, np.zeros(2), np.zeros(2))
    assert moving.duty[1] > moving.duty[0] > 0.0  # the 80 %-lossy right motor is driven 5× harder
    for t in (0.2, 0.25):
        out = parked.step(t, np.zeros(2), np.zeros(2))
        assert out.fields.mpc_status == "parked" and not out.duty.any()
    leader = _follower()
    mission = Circle(center_m=(0.0, 1.0), radius_m=1.0, angular_rate_rad_s=0.25, phase_rad=-math.pi / 2)
    leader.command(Lead(mission))
    leader.on_team_message(LeaderBroadcast(0.0, 5.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    leader.on_measurement(_sample(0.0))
    fields = leader.step(0.0, np.zeros(2), np.zeros(2)).fields
    np.testing.assert_allclose([fields.x_ref, fields.y_ref], mission.eval(0.0)[0])
    with pytest.raises(TypeError, match="follower"):
        leader.command(KeepSlot(FormationSlot.from_degrees(1.0, 180.0)))


def test_duty_station_plays_its_program_and_refuses_orders() -> None:
    station = DutyStation(DutyProgram(step_times_s=(0.0, 1.0), step_duties=((0.2, 0.2), (0.4, -0.4))))
    assert station.step(1.05, np.zeros(2), np.zeros(2)).duty.tolist() == [0.4, -0.4]
    assert station.broadcast(1.05) is None
    with pytest.raises(TypeError):
        station.command(Lead(Circle()))


def test_every_control_column_is_documented() -> None:
    """``docs/logs.md`` describes every column a station logs (the schema and its documentation in step)."""
    text = (ROOT / "docs" / "logs.md").read_text()
    table = text[text.index("### control.parquet") : text.index("### motors.parquet")]
    documented = {
        name.strip() for row in table.splitlines()[3:] if row.startswith("|") for name in row.split("|")[1].split(",")
    }
    assert set(CONTROL_COLUMNS) <= documented, set(CONTROL_COLUMNS) - documented
