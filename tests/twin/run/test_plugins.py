"""Plug-in controllers (``type: python``): found next to their scenario, driving a robot, failing as runs
fail, refused as bad input before anything is written, timed against their control period."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from controllers.station.contract import ControlStep, HoldDiagnosis, Park
from controllers.station.plugin import PluginStation
from controllers.tracking.trajectory import Circle
from twin.cli import EXIT_FAILED, EXIT_INVALID, main
from twin.outputs.runlog import read_events, table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def _scenario(folder: Path, controller: dict, duration_s: float = 3.0, **fields) -> Path:
    raw = {
        "id": "plugin",
        "description": "a plug-in controller",
        "duration_s": duration_s,
        "robots": [{"name": "leader", "start": {"x_m": 0.0, "y_m": 0.0}, "controller": controller}],
        **fields,
    }
    path = folder / "plugin.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _module(folder: Path, name: str, source: str) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.py").write_text(textwrap.dedent(source))


def _distance_to_square(x: np.ndarray, y: np.ndarray, half: float) -> np.ndarray:
    """Distance [m] from points to the boundary of the square |x|, |y| ≤ half."""
    ax, ay = np.abs(x), np.abs(y)
    inside = (ax <= half) & (ay <= half)
    outside = np.hypot(np.maximum(ax - half, 0.0), np.maximum(ay - half, 0.0))
    return np.where(inside, np.minimum(half - ax, half - ay), outside)


def test_the_pure_pursuit_example_from_a_temporary_folder_drives_the_square(tmp_path: Path) -> None:
    """The example copied elsewhere: its module is found next to its scenario. Pure pursuit cuts each 90°
    corner by less than half its look-ahead (0.15 m) and holds its cruise speed (one 8 m lap in 40 s)."""
    folder = tmp_path / "mine"
    folder.mkdir()
    for f in ("pure_pursuit.py", "pure_pursuit.yaml"):
        shutil.copy(EXAMPLES / f, folder / f)
    scn, path = load_scenario(str(folder / "pure_pursuit.yaml"))
    outcome = run_scenario(scn, path, tmp_path / "runs", plots=False)
    assert outcome.metrics["status"] == "ok" and outcome.metrics["collisions"] == 0
    truth = table_columns(outcome.run_dir, "truth", "leader")
    settled = truth["t"] >= 2.0
    d = _distance_to_square(truth["x"][settled], truth["y"][settled], 1.0)
    assert d.max() < 0.15 and np.sqrt(np.mean(d**2)) < 0.05
    travelled = np.hypot(np.diff(truth["x"][settled]), np.diff(truth["y"][settled])).sum()
    assert travelled / (truth["t"][-1] - 2.0) == pytest.approx(0.2, rel=0.05)
    control = table_columns(outcome.run_dir, "control", "leader")
    assert set(control["mpc_status"][control["t"] >= 1.0]) == {"pursuit"}


def test_a_plugin_that_raises_fails_the_run_with_its_traceback(tmp_path: Path) -> None:
    _module(
        tmp_path,
        "broken",
        """
        class Broken:
            def step(self, t, counts, speed):
                if t >= 1.0:
                    raise ZeroDivisionError("the plug-in's own bug")
                return (0.2, 0.2)

        def make(params):
            return Broken()
        """,
    )
    path = _scenario(tmp_path, {"type": "python", "factory": "broken:make"})
    assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-plots"]) == EXIT_FAILED
    run_dir = tmp_path / "runs" / "plugin"
    failed = [e for e in read_events(run_dir) if e["type"] == "run_failed"]
    assert len(failed) == 1 and failed[0]["robot"] == "leader" and failed[0]["t"] == pytest.approx(1.0)
    assert "ZeroDivisionError: the plug-in's own bug" in failed[0]["traceback"]
    assert str(tmp_path / "broken.py") in failed[0]["traceback"]
    assert len(table_columns(run_dir, "truth", "leader")["t"]) > 90  # the logs up to the failure are kept


@pytest.mark.parametrize(
    ("source", "factory", "message"),
    [
        ("", "nowhere:make", "cannot import 'nowhere'"),
        ("x = 1\n", "bad:make", "has no callable 'make'"),
        ("def make(params):\n    raise ValueError('speed_m_s missing')\n", "bad:make", "speed_m_s missing"),
        ("def make(params):\n    return object()\n", "bad:make", "has no step("),
    ],
)
def test_a_plugin_that_cannot_be_built_is_bad_input(tmp_path: Path, capsys, source, factory, message) -> None:
    if source:
        _module(tmp_path, "bad", source)
    path = _scenario(tmp_path, {"type": "python", "factory": factory, "params": {"speed": 1}})
    assert main(["run", str(path), "--out", str(tmp_path / "runs")]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert str(path) in err and "robots.0.controller.factory" in err and repr(factory) in err and message in err
    assert not (tmp_path / "runs").exists()


def test_two_folders_with_a_module_of_the_same_name_each_get_their_own(tmp_path: Path) -> None:
    duties = {}
    for duty in (0.3, -0.3):
        folder = tmp_path / f"d{duty}"
        _module(
            folder,
            "same_name",
            f"def make(params):\n    return type('C', (), {{'step': lambda *a: ({duty}, {duty})}})()\n",
        )
        path = _scenario(folder, {"type": "python", "factory": "same_name:make"}, duration_s=0.2)
        scn, p = load_scenario(str(path))
        run_dir = run_scenario(scn, p, folder / "runs", plots=False).run_dir
        duties[duty] = set(table_columns(run_dir, "control", "leader")["duty_left"])
    assert duties == {0.3: {0.3}, -0.3: {-0.3}}


SLOW_STEP = """
import time

class Slow:
    def step(self, t, counts, speed):
        if abs(t - 1.0) < 1e-9:
            time.sleep(0.08)  # longer than the 50 ms control period
            return (0.5, 0.5)
        return (0.0, 0.0)

def make(params):
    return Slow()
"""


@pytest.mark.parametrize("deadline", [False, True])
def test_a_step_longer_than_the_period_is_counted_and_dropped_under_a_deadline(tmp_path: Path, deadline) -> None:
    _module(tmp_path, "slow", SLOW_STEP)
    path = _scenario(tmp_path, {"type": "python", "factory": "slow:make", "deadline": deadline}, duration_s=2.0)
    scn, p = load_scenario(str(path))
    outcome = run_scenario(scn, p, tmp_path / "runs", plots=False)
    m = outcome.metrics
    assert m["control_overruns"] == 1 and m["control_step_us_max"] >= 80e3
    control = table_columns(outcome.run_dir, "control", "leader")
    late = control["t"] == 1.0
    assert control["duty_left"][late] == [0.5] and control["sent"][late] == [not deadline]
    applied = table_columns(outcome.run_dir, "motors", "leader")["duty_left"]
    missed = [e for e in read_events(outcome.run_dir) if e["type"] == "deadline_missed"]
    if deadline:  # the late command never reached the robot
        assert np.all(applied == 0.0) and len(missed) == 1 and missed[0]["step_s"] >= 0.08
    else:
        assert np.any(applied == 0.5) and not missed


SILENT_AFTER_1S = """
from controllers.station.contract import ControlStep

class Silent:
    def step(self, t, counts, speed):
        return ControlStep([0.6, 0.6], transmit=t < 1.0)

def make(params):
    return Silent()
"""


def test_the_firmware_watchdog_stops_the_motors_when_commands_stop(tmp_path: Path) -> None:
    """The last command goes out at t = 0.95 s; with a 0.3 s watchdog the motors get 0 V at 1.25 s and the
    robot rolls to a stop (back-EMF braking of the shorted motors and rolling friction)."""
    _module(tmp_path, "silent", SILENT_AFTER_1S)
    path = _scenario(tmp_path, {"type": "python", "factory": "silent:make"}, duration_s=3.0, watchdog_s=0.3)
    scn, p = load_scenario(str(path))
    outcome = run_scenario(scn, p, tmp_path / "runs", plots=False)
    stops = [e for e in read_events(outcome.run_dir) if e["type"] == "watchdog_stop"]
    assert [(s["t"], s["last_command_s"]) for s in stops] == [(pytest.approx(1.25), pytest.approx(0.95))]
    motors = table_columns(outcome.run_dir, "motors", "leader")
    assert np.all(motors["volts_left"][motors["t"] > 1.25] == 0.0)  # exposed at 1.25 s before the stop (loop order)
    assert np.all(motors["duty_left"][(motors["t"] > 0.05) & (motors["t"] < 1.25)] == 0.6)
    truth = table_columns(outcome.run_dir, "truth", "leader")
    assert truth["v"][truth["t"] == 1.2][0] > 0.3 and abs(truth["v"][-1]) < 0.01


def test_the_plugin_station_completes_what_a_controller_lacks() -> None:
    class OnlyStep:
        def step(self, t, counts, speed):
            return [0.1, -0.1]

    station = PluginStation(OnlyStep())
    out = station.step(0.0, np.zeros(2), np.zeros(2))
    assert isinstance(out, ControlStep) and out.duty.tolist() == [0.1, -0.1] and out.transmit
    assert station.broadcast(0.0) is None
    station.command(HoldDiagnosis(until_s=1.0))  # asks nothing of a controller without a diagnosis
    with pytest.raises(TypeError, match="no command"):
        station.command(Park(Circle((0.0, 0.0), 1.0, 1.0), 0.0, 0, 0.5))
    with pytest.raises(TypeError, match="no step"):
        PluginStation(object())
