"""Whole runs: determinism, logs from the lab chain, failure handling, killed runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from twin.cli import EXIT_FAILED, main
from twin.lab.mocap import MocapParams
from twin.outputs.runlog import read_events, table_columns
from twin.physics.plant import MujocoPlant
from twin.run.runner import run_scenario
from twin.scenario import Scenario, load_scenario, scenario_dict, scenario_path

TABLES = ("truth", "mocap", "control", "motors")


def _run(ref: str, out: Path, **overrides):
    scn, path = load_scenario(ref, overrides)
    return run_scenario(scn, path, out)


def test_run_directory_has_every_artifact(tmp_path: Path) -> None:
    outcome = _run("ch3_exp1_infinity", tmp_path, duration_s=6.0)
    d = outcome.run_dir
    for f in (
        "scenario.yaml",
        "scene.xml",
        "events.jsonl",
        "metrics.json",
        "plots/trajectory.png",
        "plots/states.png",
        "plots/mpc_cost.png",
        "plots/motors.png",
    ):
        assert (d / f).exists(), f
    m = json.loads((d / "metrics.json").read_text())
    for key in (
        "duration_s",
        "wall_s",
        "real_time_factor",
        "tracking_rmse_m",
        "max_tracking_error_m",
        "collisions",
        "mujoco_warnings",
        "mocap_dropouts",
    ):
        assert key in m, key
    assert m["duration_s"] == pytest.approx(6.0)
    # the resolved scenario reproduces the run: profiles expanded into parameters
    scn, _ = load_scenario(str(d / "scenario.yaml"))
    assert scn.mocap.latency_s == MocapParams.lab().latency_s
    # control rows at 20 Hz, truth at 100 Hz (t = 0 .. duration, both ends of the tick grid)
    assert len(table_columns(d, "control")["t"]) == 120
    assert len(table_columns(d, "truth")["t"]) == 601


def test_same_seed_identical_logs_other_seed_other_noise(tmp_path: Path) -> None:
    a = _run("ch3_exp1_infinity", tmp_path / "a", duration_s=3.0).run_dir
    b = _run("ch3_exp1_infinity", tmp_path / "b", duration_s=3.0).run_dir
    c = _run("ch3_exp1_infinity", tmp_path / "c", duration_s=3.0, seed=7).run_dir
    for name in TABLES:
        ta, tb = table_columns(a, name), table_columns(b, name)
        assert ta.keys() == tb.keys()
        for col in ta:
            same_nan = ta[col].dtype.kind == "f"
            assert np.array_equal(ta[col], tb[col], equal_nan=same_nan), f"{name}.{col}"
    assert (a / "events.jsonl").read_text() == (b / "events.jsonl").read_text()
    xa, xc = table_columns(a, "mocap")["x"], table_columns(c, "mocap")["x"]
    finite = np.isfinite(xa) & np.isfinite(xc)
    assert np.abs(xa[finite] - xc[finite]).max() > 1e-4  # different noise realisation


def test_mocap_logs_recover_latency_noise_and_dropouts(tmp_path: Path) -> None:
    """From the logs alone: latency by cross-correlation, noise std against truth, dropout fraction."""
    out = _run(
        "ch3_exp1_infinity",
        tmp_path,
        duration_s=30.0,
        mocap={"dropout_enter_prob": 0.01, "dropout_exit_prob": 0.2, "latency_s": 0.02, "pos_noise_std_m": 0.002},
    )
    params = load_scenario(str(out.run_dir / "scenario.yaml"))[0].mocap_params()
    truth, mocap = table_columns(out.run_dir, "truth"), table_columns(out.run_dir, "mocap")
    valid = mocap["valid"]
    # latency: align the measurement as received with the truth on the 10 ms grid. For signals of equal
    # energy the peak of the cross-correlation is the lag of least squared mismatch, which is sharp here
    # (the robot moves ~3 mm per frame) while a raw correlation peak is broad for smooth motion.
    grid = np.round(truth["t"] / 0.01).astype(int)
    arrive = np.round(mocap["t"][valid] / 0.01).astype(int)
    true_xy = np.full((grid.max() + 1, 2), np.nan)
    true_xy[grid] = np.column_stack([truth["x"], truth["y"]])
    meas_xy = np.column_stack([mocap["x"][valid], mocap["y"][valid]])
    lags = np.arange(0, 8)
    keep = arrive >= lags.max()
    mismatch = [np.nanmean((meas_xy[keep] - true_xy[arrive[keep] - k]) ** 2) for k in lags]
    assert lags[int(np.argmin(mismatch))] * 0.01 == pytest.approx(params.latency_s)
    # noise: measurement at exposure time minus truth at the same time
    idx = {round(t, 6): i for i, t in enumerate(truth["t"])}
    ti = np.array([idx[round(t, 6)] for t in mocap["t_capture"][valid]])
    err = mocap["x"][valid] - truth["x"][ti]
    n = len(err)
    assert np.std(err) == pytest.approx(params.pos_noise_std_m, rel=6 / np.sqrt(2 * n))
    # dropouts: stationary lost fraction enter/(enter+exit) = 4.76 %; bursts make samples correlated,
    # effective sample count ≈ n·(1−ρ)/(1+ρ) with ρ = 1 − enter − exit
    frac = 1 - valid.mean()
    p = params.lost_fraction
    rho = 1 - params.dropout_enter_prob - params.dropout_exit_prob
    sigma = np.sqrt(p * (1 - p) / len(valid) * (1 + rho) / (1 - rho))
    assert abs(frac - p) < 4 * sigma
    events = read_events(out.run_dir)
    assert sum(e["type"] == "mocap_dropout" for e in events) == out.metrics["mocap_dropouts"] > 0


def test_physics_divergence_is_detected_and_logs_are_kept(tmp_path: Path, monkeypatch, capsys) -> None:
    original = MujocoPlant.advance

    def corrupting_advance(self: MujocoPlant, nstep: int) -> None:
        if self.time >= 0.5:
            self.data.qvel[:] = np.nan  # what an exploding simulation looks like
        original(self, nstep)

    monkeypatch.setattr(MujocoPlant, "advance", corrupting_advance)
    out = tmp_path / "runs"
    assert main(["run", "ch3_sim1_infinity", "--duration", "2", "--out", str(out)]) == EXIT_FAILED
    d = out / "ch3_sim1_infinity"
    metrics = json.loads((d / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "MuJoCo warning" in metrics["failure"]
    assert metrics["duration_s"] == pytest.approx(0.5, abs=0.011)
    failed = [e for e in read_events(d) if e["type"] == "run_failed"]
    assert len(failed) == 1 and failed[0]["t"] == pytest.approx(0.51, abs=0.011)
    truth = table_columns(d, "truth")
    assert truth["t"].max() == pytest.approx(0.5, abs=0.011) and np.isfinite(truth["x"]).all()
    assert "ch3_sim1_infinity" in capsys.readouterr().err


class _Faulty:
    """A station that works until ``t_fail`` [s], then raises or commands NaN duty."""

    def __init__(self, inner, t_fail: float, how: str) -> None:
        self.inner, self.t_fail, self.how = inner, t_fail, how

    def __getattr__(self, name: str):
        return getattr(self.inner, name)

    def step(self, t, counts, speed):
        out = self.inner.step(t, counts, speed)
        if t >= self.t_fail and self.how == "raise":
            raise ZeroDivisionError("the user's controller divided by zero")
        if t >= self.t_fail:
            out.duty = np.array([np.nan, 0.1])
        return out


@pytest.mark.parametrize("how", ["raise", "nan"])
def test_a_failing_station_fails_the_run_and_keeps_the_logs(tmp_path: Path, how: str) -> None:
    """A station that raises (its traceback in the ``run_failed`` event) or commands a non-finite duty: the
    run stops there with ``status: failed``, every table logged up to that period."""
    scn, path = load_scenario("ch3_sim1_infinity", {"duration_s": 3.0})
    outcome = run_scenario(scn, path, tmp_path, station_hook=lambda _robot, station: _Faulty(station, 1.0, how))
    assert outcome.failed and outcome.metrics["status"] == "failed"
    (failed,) = [e for e in read_events(outcome.run_dir) if e["type"] == "run_failed"]
    assert failed["robot"] == "leader" and failed["t"] == pytest.approx(1.0, abs=0.011)
    if how == "raise":
        assert "ZeroDivisionError" in failed["reason"] and "divided by zero" in failed["traceback"]
    else:
        assert "not two finite numbers" in failed["reason"]
    truth = table_columns(outcome.run_dir, "truth")
    assert truth["t"].max() == pytest.approx(1.0, abs=0.011) and np.isfinite(truth["x"]).all()


def test_killed_run_leaves_readable_logs(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "twin.cli", "run", "ch3_sim1_infinity", "--duration", "600", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    truth_dir = out / "ch3_sim1_infinity" / "truth.parquet"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(truth_dir.glob("part-*.parquet"))) < 2:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert len(list(truth_dir.glob("part-*.parquet"))) >= 2
    for name in TABLES:
        table = pq.read_table(out / "ch3_sim1_infinity" / f"{name}.parquet")
        assert table.num_rows > 0
        t = table["t"].to_numpy()
        assert np.all(np.diff(t) >= 0)


@pytest.mark.parametrize("plant", ["kinematic", "mujoco"])
def test_replaying_a_runs_pwm_reproduces_its_trajectory(tmp_path: Path, write_scenario, plant: str) -> None:
    """The PWM in control.parquet is the whole input: replayed through the same plant and chain it
    drives the robot along the same path (ideal sensors, so nothing else is random)."""
    original = _run("ch3_sim1_infinity", tmp_path / "orig", duration_s=8.0, plant=plant).run_dir
    replay = write_scenario(
        "openloop_replay",
        name="replay.yaml",
        duration_s=8.0,
        plant=plant,
        robots=[
            {
                "name": "leader",
                "start": {"x_m": 1.0, "y_m": 0.7, "heading_deg": 63.43},
                "controller": {"type": "replay", "source": str(original)},
            }
        ],
    )
    scn, path = load_scenario(str(replay))
    replayed = run_scenario(scn, path, tmp_path / "replay").run_dir
    a, b = table_columns(original, "truth"), table_columns(replayed, "truth")
    assert np.array_equal(a["t"], b["t"])
    gap = np.hypot(a["x"] - b["x"], a["y"] - b["y"]).max()
    assert gap < 1e-9
    assert np.ptp(a["x"]) > 0.5  # the robot really went somewhere


def test_a_fault_off_the_tick_grid_acts_and_is_logged_at_the_next_tick(tmp_path: Path) -> None:
    """A campaign draws fault times anywhere: 3.1234 s acts from the 1 ms tick at 3.124 s, with its event."""
    raw = scenario_dict("openloop_step")
    raw.update(
        duration_s=4.0, faults=[{"robot": raw["robots"][0]["name"], "wheel": "left", "t_s": 3.1234, "kind": "outage"}]
    )
    outcome = run_scenario(Scenario.model_validate(raw), scenario_path("openloop_step"), tmp_path, plots=False)
    injected = [e for e in read_events(outcome.run_dir) if e["type"] == "fault_injected"]
    assert [e["t"] for e in injected] == [3.124]
    motors = table_columns(outcome.run_dir, "motors", raw["robots"][0]["name"])
    assert np.all(motors["volts_left"][motors["t"] > 3.124] == 0.0)
