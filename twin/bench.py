"""``twin bench``: performance figures measured side by side in one run (a benchmark, not a test).

Absolute times vary on shared machines; ratios measured in the same process, interleaved, are what to
compare. Each figure is the median of ``repeats`` interleaved repetitions.

- ``ch3_sim1_infinity_rtf``: real-time factor of the whole ch3_sim1_infinity loop on the physics plant
  (simulated seconds per wall second, one core), including controller, logging and sensors; and the same
  on the kinematic plant (``ch3_sim1_infinity_rtf_kinematic``).
- ``loop_over_bare_mj_step``: wall time of that loop divided by bare ``mj_step`` of the same compiled scene
  over the same motion (the run's own voltages replayed frame by frame: turning costs MuJoCo more solver
  iterations than driving straight, so a constant-voltage run would flatter the ratio).
- ``osqp_update_solve_us_median`` / ``_p99``: OSQP's q/l/u update + solve per control step, from the
  run's own ``control.parquet``.
- ``render_fps_<size>``, ``encode_fps_<size>``, ``render_encode_fps_<size>`` (640x480, 1280x720): video
  frames per wall second drawn from that run's logs, encoded, and both together (``twin.render``; one
  pass of 150 frames each, default video options).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from twin.render import measure_fps
from twin.runlog import table_columns
from twin.runner import run_scenario
from twin.scenario import load_scenario
from twin.scene import build_scene, compile_model


def _bare_mj_step_s(scenario: str, run_dir: Path) -> float:
    """Wall time of bare ``mj_step`` over the same motion: the same compiled scene driven by the run's own
    terminal voltages (``motors.parquet``, held over each 10 ms frame), no sensors, controller or logs."""
    scn, _ = load_scenario(scenario)
    model = compile_model(build_scene(scn))
    data = mujoco.MjData(model)
    motors = table_columns(run_dir, "motors")
    volts = np.column_stack([motors["volts_left"], motors["volts_right"]])
    nstep = round(np.diff(motors["t"][:2])[0] / model.opt.timestep)
    start = time.perf_counter()
    for v in volts[:-1]:
        data.ctrl[:] = v
        mujoco.mj_step(model, data, nstep=nstep)
    return time.perf_counter() - start


def run_bench(repeats: int = 3) -> dict[str, Any]:
    """Run every benchmark; print a table and return the figures as a flat dict."""
    scenario = "ch3_sim1_infinity"
    loops, bares, kin, solve = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            scn, path = load_scenario(scenario)
            outcome = run_scenario(scn, path, Path(tmp))
            loops.append(outcome.metrics["wall_s"])
            solve = [outcome.metrics["mpc_solve_us_median"], outcome.metrics["mpc_solve_us_p99"]]
            bares.append(_bare_mj_step_s(scenario, outcome.run_dir))
            scn_k, _ = load_scenario(scenario, {"plant": "kinematic"})
            kin.append(run_scenario(scn_k, path, Path(tmp)).metrics["wall_s"])
        duration = scn.duration_s
        video = measure_fps(outcome.run_dir)
    loop_s, bare_s, kin_s = float(np.median(loops)), float(np.median(bares)), float(np.median(kin))
    results: dict[str, Any] = {
        "ch3_sim1_infinity_rtf": duration / loop_s,
        "ch3_sim1_infinity_rtf_kinematic": duration / kin_s,
        "bare_mj_step_rtf": duration / bare_s,
        "loop_over_bare_mj_step": loop_s / bare_s,
        "osqp_update_solve_us_median": solve[0],
        "osqp_update_solve_us_p99": solve[1],
        **video,
        "repeats": repeats,
    }
    _print_table(results)
    return results


_TARGETS = {
    "ch3_sim1_infinity_rtf": "≥ 100",
    "loop_over_bare_mj_step": "≤ 1.3",
    "osqp_update_solve_us_median": "≤ 50",
    "render_encode_fps_640x480": "≥ 100",
}


def _print_table(results: dict[str, Any]) -> None:
    print(f"{'figure':36s} {'value':>12s}  target")
    for k, v in results.items():
        print(f"{k:36s} {v:12.3f}  {_TARGETS.get(k, '')}" if isinstance(v, float) else f"{k:36s} {v:>12}")
