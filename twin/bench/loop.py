"""``twin bench``'s loop and whole-run figures for ch3_sim1_infinity, and bare ``mj_step`` of a run's motion.

Every ratio's sides are timed in turn, round after round (``twin.bench.interleave``):

- ``loop_figures``: the loop on the physics plant (``run_scenario``'s ``wall_s``), bare ``mj_step`` over the
  same motion (:func:`bare_mj_step_s`) and the loop on the kinematic plant; beside them, the CPU time of the
  whole in-process run (set-up, loop, metrics) over the bare steps' (``run_scenario_cpu_over_bare_mj_step_cpu``:
  what a neighbour's load does not inflate);
- ``run_figures``: the whole ``twin run ch3_sim1_infinity --no-plots`` process (interpreter start to exit),
  bare ``mj_step``, and the same process with its five plots (``plots_added_s``: the plots' extra wall time).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from twin.bench.interleave import median, paired_ratio, rounds
from twin.outputs.runlog import table_columns
from twin.physics.scene import build_scene, compile_model
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

SCENARIO = "ch3_sim1_infinity"


class BareReplay:
    """Bare ``mj_step`` over a run's motion: the run's compiled scene (from its resolved ``scenario.yaml``)
    driven by the run's own terminal voltages (``motors.parquet``, every robot's: those an exposure logs were
    applied since the exposure before), no sensors, controller or logs: with an ideal radio the run's own
    motion, bit for bit (tested). Turning costs MuJoCo more solver iterations than driving straight, so a
    constant-voltage run would flatter the loop's ratio."""

    def __init__(self, run_dir: Path) -> None:
        scn, _ = load_scenario(str(run_dir / "scenario.yaml"))
        self.model = compile_model(build_scene(scn))
        motors = table_columns(run_dir, "motors")
        t = np.unique(motors["t"])
        n = len(scn.robots)
        actuators = [[self.model.actuator(f"{r.name}/{w}_motor").id for w in ("left", "right")] for r in scn.robots]
        self._ids = np.array(actuators).reshape(-1)
        volts = np.column_stack([motors["volts_left"], motors["volts_right"]])  # frame-major, robot rows
        self._volts = volts.reshape(len(t), n * 2)
        self._nstep = round((t[1] - t[0]) / self.model.opt.timestep)
        self.cpu_s: list[float] = []
        """CPU time [s] of each replay (``seconds``)."""
        self.final: mujoco.MjData | None = None
        """The scene's state at the end of the last replay."""

    def seconds(self) -> float:
        """Wall time [s] of one replay from the scene's initial state (its CPU time in ``cpu_s``)."""
        model, data = self.model, mujoco.MjData(self.model)
        ids, nstep = self._ids, self._nstep
        start, cpu = time.perf_counter(), time.process_time()
        for v in self._volts[1:]:  # an exposure logs the volts applied since the one before
            data.ctrl[ids] = v
            mujoco.mj_step(model, data, nstep=nstep)
        wall = time.perf_counter() - start
        self.cpu_s.append(time.process_time() - cpu)
        self.final = data
        return wall


def bare_mj_step_s(run_dir: Path) -> float:
    """Wall time [s] of bare ``mj_step`` over the run in ``run_dir`` (:class:`BareReplay`)."""
    return BareReplay(run_dir).seconds()


def loop_figures(tmp: Path, repeats: int) -> dict[str, Any]:
    """ch3_sim1_infinity's loop on physics, bare ``mj_step`` and the loop on the kinematic plant, in turn."""
    scn, path = load_scenario(SCENARIO)
    scn_k, _ = load_scenario(SCENARIO, {"plant": "kinematic"})
    runs: list[dict[str, Any]] = []
    cpu: list[float] = []  # CPU time of each physics run [s] (set-up and metrics included)

    def loop() -> float:
        start = time.process_time()
        runs.append(run_scenario(scn, path, tmp / "loop", plots=False).metrics)
        cpu.append(time.process_time() - start)
        if runs[-1]["status"] != "ok":
            raise RuntimeError(f"bench loop: {SCENARIO}: {runs[-1]['status']}: {runs[-1].get('failure', '')}")
        return float(runs[-1]["wall_s"])

    def kinematic() -> float:
        return float(run_scenario(scn_k, path, tmp / "kinematic", plots=False).metrics["wall_s"])

    loop()  # warm: the first run imports and compiles what the timed rounds share
    bare = BareReplay(tmp / "loop" / scn.id)
    side = rounds([("loop", loop), ("bare", bare.seconds), ("kinematic", kinematic)], repeats)
    duration = scn.duration_s
    return {
        "ch3_sim1_infinity_rtf": duration / median(side["loop"]),
        "ch3_sim1_infinity_rtf_kinematic": duration / median(side["kinematic"]),
        "bare_mj_step_rtf": duration / median(side["bare"]),
        "loop_over_bare_mj_step": paired_ratio(side["loop"], side["bare"]),
        "kinematic_over_physics_loop": paired_ratio(side["kinematic"], side["loop"]),
        "run_scenario_cpu_over_bare_mj_step_cpu": paired_ratio(cpu[1:], bare.cpu_s),
        "osqp_update_solve_us_median": median([m["mpc_solve_us_median"] for m in runs[1:]]),
        "osqp_update_solve_us_p99": median([m["mpc_solve_us_p99"] for m in runs[1:]]),
    }


def process_s(scenario: str, out: Path, plots: bool) -> float:
    """Wall time [s] of the whole ``twin run SCENARIO`` process (no video), start to exit."""
    flag = "--plots" if plots else "--no-plots"
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "twin.cli", "run", scenario, "--out", str(out), flag], check=True, capture_output=True
    )
    return time.perf_counter() - start


def run_figures(tmp: Path, repeats: int) -> dict[str, Any]:
    """The whole ``twin run`` process without and with plots against bare ``mj_step``, in turn."""
    scn, path = load_scenario(SCENARIO)
    bare = BareReplay(run_scenario(scn, path, tmp / "run_motion", plots=False).run_dir)
    side = rounds(
        [
            ("run", lambda: process_s(SCENARIO, tmp / "run", plots=False)),
            ("bare", bare.seconds),
            ("plots", lambda: process_s(SCENARIO, tmp / "run_plots", plots=True)),
        ],
        repeats,
    )
    return {
        "run_s": median(side["run"]),
        "run_with_plots_s": median(side["plots"]),
        "run_over_bare_mj_step": paired_ratio(side["run"], side["bare"]),
        "plots_added_s": median([p - r for p, r in zip(side["plots"], side["run"])]),
    }
