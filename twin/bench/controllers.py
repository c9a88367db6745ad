"""``twin bench``'s controller figures: the thesis's FL + LMPC against the CasADi/IPOPT NMPC on the same
run, each controller's own step replayed on its run's recorded inputs, and the distributed LMPC's cost
per robot-step for teams of 1, 5 and 20 (the package docstring lists the keys)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from controllers.station.contract import (
    ControlStep,
    LeaderBroadcast,
    PoseSample,
    RangeScan,
    RobotStation,
    StationCommand,
)
from twin.bench.interleave import median, paired_ratio, rounds
from twin.run.runner import run_scenario
from twin.run.stations import make_station
from twin.scenario import RobotCfg, Scenario, load_scenario


def _with_controller(scn: Scenario, **fields: Any) -> Scenario:
    """The scenario with ``fields`` set in every robot's controller (e.g. ``mpc="nonlinear"``)."""
    raw = scn.model_dump()
    for robot in raw["robots"]:
        robot["controller"].update(fields)
    return Scenario.model_validate(raw)


class _RecordingStation:
    """A robot's station with every call the loop makes kept, in order, with its arguments and, for
    ``step``, the duty it returned (``_replayed_step_us``).

    Arguments are kept by reference, not copied (a copy would be timed as part of the loop's step): the
    loop hands each call fresh objects, which the replay confirms by reproducing every duty exactly."""

    def __init__(self, inner: RobotStation) -> None:
        self.inner = inner
        self.calls: list[tuple[str, tuple[Any, ...]]] = []
        self.duties: list[np.ndarray] = []

    def on_measurement(self, sample: PoseSample) -> None:
        self.calls.append(("on_measurement", (sample,)))
        self.inner.on_measurement(sample)

    def on_range(self, scan: RangeScan) -> None:
        self.calls.append(("on_range", (scan,)))
        self.inner.on_range(scan)

    def on_team_message(self, message: LeaderBroadcast) -> None:
        self.calls.append(("on_team_message", (message,)))
        self.inner.on_team_message(message)

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        self.calls.append(("broadcast", (t,)))
        return self.inner.broadcast(t)

    def command(self, order: StationCommand) -> None:
        self.calls.append(("command", (order,)))
        self.inner.command(order)

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        self.calls.append(("step", (t, encoder_counts, encoder_speed)))
        out = self.inner.step(t, encoder_counts, encoder_speed)
        self.duties.append(out.duty)
        return out


def _replayed_step_us(record: _RecordingStation, fresh: RobotStation) -> list[float]:
    """Wall time [µs] of each ``step`` of ``fresh`` (a new controller for the same robot) fed the recorded
    calls in their order, without the simulator in between. Raises RuntimeError unless every duty equals
    the run's: the replay is then the very computation the run made."""
    step_us = []
    duties = iter(record.duties)
    for name, args in record.calls:
        if name != "step":
            getattr(fresh, name)(*args)
            continue
        start = time.perf_counter()
        out = fresh.step(*args)
        step_us.append((time.perf_counter() - start) * 1e6)
        if not np.array_equal(out.duty, next(duties)):
            raise RuntimeError(f"replay diverged from the run at t = {args[0]:.3f} s")
    return step_us


def _recorded_run(scn: Scenario, path: Path, out_root: Path) -> tuple[dict[str, Any], _RecordingStation]:
    """Run ``scn`` with every robot's station recorded: (the run's metrics, the first robot's recording)."""
    records: list[_RecordingStation] = []

    def record(_robot: RobotCfg, station: RobotStation) -> RobotStation:
        records.append(_RecordingStation(station))
        return records[-1]

    return run_scenario(scn, path, out_root, station_hook=record, plots=False).metrics, records[0]


def controller_figures(tmp: Path, repeats: int) -> dict[str, Any]:
    """FL + LMPC against the CasADi/IPOPT NMPC on ch3_sim1_infinity through the same physics twin: the runs
    interleaved (LMPC, NMPC, LMPC, …; ``twin.bench.interleave``), the in-loop ratio the median of the rounds'
    ratios; the first round's recorded steps replayed ``repeats`` times, interleaved, each on a fresh
    controller (median of the passes' medians)."""
    scn, path = load_scenario("ch3_sim1_infinity")
    scn_n = _with_controller(scn, mpc="nonlinear")
    runs: dict[str, list[tuple[dict[str, Any], _RecordingStation]]] = {"lmpc": [], "nmpc": []}

    def run(name: str, s: Scenario) -> float:
        runs[name].append(_recorded_run(s, path, tmp / name))
        return float(runs[name][-1][0]["control_step_us_median"])

    side = rounds([("lmpc", lambda: run("lmpc", scn)), ("nmpc", lambda: run("nmpc", scn_n))], repeats)
    passes: dict[str, list[float]] = {"lmpc": [], "nmpc": []}
    for _ in range(repeats):
        for name, s in (("lmpc", scn), ("nmpc", scn_n)):
            record = runs[name][0][1]
            passes[name].append(float(np.median(_replayed_step_us(record, make_station(s.robots[0], s, path)))))
    lmpc, nmpc = runs["lmpc"][0][0], runs["nmpc"][0][0]
    lmpc_step, nmpc_step = median(passes["lmpc"]), median(passes["nmpc"])
    lmpc_solve = [m["mpc_solve_us_median"] for m, _ in runs["lmpc"]]
    nmpc_solve = [m["mpc_solve_us_median"] for m, _ in runs["nmpc"]]
    return {
        "lmpc_step_us_median": lmpc_step,
        "nmpc_step_us_median": nmpc_step,
        "nmpc_over_lmpc_step": paired_ratio(passes["nmpc"], passes["lmpc"]),
        "lmpc_step_in_loop_us_median": median(side["lmpc"]),
        "nmpc_step_in_loop_us_median": median(side["nmpc"]),
        "nmpc_over_lmpc_step_in_loop": paired_ratio(side["nmpc"], side["lmpc"]),
        "lmpc_solve_us_median": median(lmpc_solve),
        "nmpc_solve_us_median": median(nmpc_solve),
        "nmpc_over_lmpc_solve": paired_ratio(nmpc_solve, lmpc_solve),
        "lmpc_rmse_m": lmpc["tracking_rmse_m"],
        "nmpc_rmse_m": nmpc["tracking_rmse_m"],
    }
