"""``twin bench``: performance figures measured side by side in one run (a benchmark, not a test); and
``fault_space``, the fault-tolerance matrix of the shipped FTCC teams (``python -m twin.bench.fault_space``).

Absolute times vary on shared machines; ratios measured in the same process, interleaved, are what to
compare. Each figure is the median of ``repeats`` interleaved repetitions.

- ``ch3_sim1_infinity_rtf``: real-time factor of the whole ch3_sim1_infinity loop on the physics plant
  (simulated seconds per wall second, one core), including controller, logging and sensors; and the same
  on the kinematic plant (``ch3_sim1_infinity_rtf_kinematic``).
- ``run_over_bare_mj_step``: the whole ``twin run ch3_sim1_infinity`` process (no video; interpreter start,
  imports, loop, metrics and plots) against that bare ``mj_step`` (below): what a user waits for.
- ``kinematic_over_physics_loop``: the loop's wall time on the ideal kinematic plant over that on physics.
- ``loop_over_bare_mj_step``: wall time of that loop divided by bare ``mj_step`` of the same compiled scene
  over the same motion (the run's own voltages replayed frame by frame: turning costs MuJoCo more solver
  iterations than driving straight, so a constant-voltage run would flatter the ratio).
- ``osqp_update_solve_us_median`` / ``_p99``: OSQP's q/l/u update + solve per control step, timed in
  the run (kept in ``metrics.json``, out of the deterministic logs).
- ``lmpc_step_us_median`` / ``nmpc_step_us_median`` / ``nmpc_over_lmpc_step``, ``lmpc_rmse_m`` /
  ``nmpc_rmse_m``: the thesis's FL + LMPC against the nonlinear MPC a user would pick instead (CasADi +
  IPOPT, ``controllers/tracking/nmpc.py``), both tracking ch3_sim1_infinity through the same physics twin in this
  run (one run each). The step time is the controller's own: a whole controller step (estimator,
  reference, optimisation, compensator, wheel map, logging fields), timed on a fresh controller fed the
  run's recorded inputs in their order (``_replayed_step_us``; it reproduces every duty of the run
  exactly), i.e. what the ground station computes, without the simulator in between; ``repeats``
  replays of each, LMPC and NMPC interleaved, the median of the passes' medians.
  ``*_step_in_loop_us_median`` / ``nmpc_over_lmpc_step_in_loop``: the same steps timed inside the twin's
  loop, where the MuJoCo steps, sensors and logs of each 50 ms period run between two controller calls
  and evict the caches: the LMPC's first ``solve`` of a period takes 40 µs there and 15 µs when repeated
  at once (measured), a cost of simulating on the same core, not of the controller; IPOPT's 1.5 ms of
  arithmetic hides it. ``lmpc_solve_us_median`` / ``nmpc_solve_us_median`` / ``nmpc_over_lmpc_solve``:
  the optimisation alone in the two runs (OSQP's update + solve of the LMPC's QP, eqs. 3.21–3.27; the
  IPOPT call of the NMPC); the rest of a step is the same Python for both.
- ``batch_processes_s``, ``batch_rollout_s``, ``batch_over_processes``: an open-loop campaign as one
  process per run and rolled out in one process by MuJoCo's threaded rollout (``twin.bench.batch``).
- ``scale_100_rtf``, ``scale_100_physics_share``, ``control_us_per_robot_step.n1|n5|n20|n100`` and
  ``control_cost_exponent``: 100 robots in real time, and how the control cost grows with the team
  (``twin.bench.scale``).
- ``render_fps_<size>``, ``encode_fps_<size>``, ``render_encode_fps_<size>`` (640x480, 1280x720): video
  frames per wall second drawn from that run's logs, encoded, and both together (``twin.outputs.video.render``; one
  pass of 150 frames each, default video options); ``bare_renderer_fps_<size>``: a bare ``mujoco.Renderer``
  loop over the same scene and states (pose, ``mj_forward``, ``update_scene``, ``render``), and
  ``render_over_bare_renderer`` = ``render_encode_fps_640x480`` / ``bare_renderer_fps_640x480``: how close
  ``twin render`` comes to the renderer's own limit.
- ``pso_compute_s``, ``pso_iterations``, ``pso_T_s``, ``pso_dt_s``, ``pso_feasible``, ``pso_min_distance_m``,
  ``pyswarms_*``, ``pyswarms_seeded_*``, ``de_*``, ``pso_speedup_vs_pyswarms``,
  ``pso_speedup_vs_pyswarms_seeded``, ``pso_speedup_vs_de``: the ch5_sim reconfiguration (its objective with
  the slots solved for, ``controllers.reconfiguration.plan``) solved by
  ``controllers.reconfiguration.pso`` (via ``reconfiguration.plan``), by pyswarms' GlobalBestPSO (from its own and
  from our initial swarm) and by scipy's differential_evolution on the same objective and budget, one
  run each (``twin.bench.pso.pso_figures``; pyswarms is skipped with a note when it is not installed);
  ``pso_T_over_best_peer`` and ``pso_speedup_vs_best_peer``: this PSO's final T over the best feasible
  peer's, and the fastest peer's compute time over this PSO's (``twin.bench.pso.best_peer_figures``).
- ``sweep_1_worker_s``, ``sweep_2_workers_s``, ``sweep_speedup_2_workers``: one campaign on one and on two
  workers (``twin.bench.sweep``).
- ``shadow_*``: ``twin shadow``'s proxy, round trips through it against direct ones and its own delay
  figure, and the cost of one prediction (``twin.bench.shadow``).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from twin.bench.batch import batch_figures
from twin.bench.controllers import controller_figures
from twin.bench.pso import pso_figures
from twin.bench.scale import scale_figures
from twin.bench.shadow import shadow_figures
from twin.bench.sweep import sweep_figures
from twin.outputs.progress import Progress, phase
from twin.outputs.runlog import table_columns
from twin.outputs.video.render import measure_fps
from twin.physics.scene import build_scene, compile_model
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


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


def _process_s(scenario: str, out: Path) -> float:
    """Wall time of the whole ``twin run SCENARIO`` process (plots, no video), start to exit."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "twin.cli", "run", scenario, "--out", str(out)], check=True, capture_output=True
    )
    return time.perf_counter() - start


def run_bench(repeats: int = 3, progress: Progress | None = None) -> dict[str, Any]:
    """Run every benchmark; print a table and return the figures as a flat dict (each section a phase of
    ``progress``)."""
    scenario = "ch3_sim1_infinity"
    loops, bares, kin, solve, processes = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        with phase(progress, "loop", repeats, "repeats") as bar:
            for _ in range(repeats):
                scn, path = load_scenario(scenario)
                outcome = run_scenario(scn, path, Path(tmp))
                loops.append(outcome.metrics["wall_s"])
                solve = [outcome.metrics["mpc_solve_us_median"], outcome.metrics["mpc_solve_us_p99"]]
                bares.append(_bare_mj_step_s(scenario, outcome.run_dir))
                scn_k, _ = load_scenario(scenario, {"plant": "kinematic"})
                kin.append(run_scenario(scn_k, path, Path(tmp)).metrics["wall_s"])
                processes.append(_process_s(scenario, Path(tmp) / "process"))
                bar.update()
        duration = scn.duration_s
        with phase(progress, "video"):
            video = measure_fps(outcome.run_dir)
        with phase(progress, "controllers"):
            controllers = controller_figures(Path(tmp), repeats)
        with phase(progress, "pso"):
            pso = pso_figures(Path(tmp))
        with phase(progress, "sweep"):
            sweep = sweep_figures(Path(tmp))
        with phase(progress, "scale"):
            scale = scale_figures(Path(tmp))
        with phase(progress, "batch"):
            batch = batch_figures(Path(tmp))
        with phase(progress, "shadow"):
            shadow = shadow_figures()
    loop_s, bare_s, kin_s = float(np.median(loops)), float(np.median(bares)), float(np.median(kin))
    results: dict[str, Any] = {
        "ch3_sim1_infinity_rtf": duration / loop_s,
        "ch3_sim1_infinity_rtf_kinematic": duration / kin_s,
        "bare_mj_step_rtf": duration / bare_s,
        "loop_over_bare_mj_step": loop_s / bare_s,
        "run_over_bare_mj_step": float(np.median(processes)) / bare_s,
        "kinematic_over_physics_loop": kin_s / loop_s,
        "osqp_update_solve_us_median": solve[0],
        "osqp_update_solve_us_p99": solve[1],
        **controllers,
        **pso,
        **video,
        "render_over_bare_renderer": video["render_encode_fps_640x480"] / video["bare_renderer_fps_640x480"],
        **sweep,
        **scale,
        **batch,
        **shadow,
        "repeats": repeats,
        "machine": machine(),
    }
    _print_table(results)
    return results


def machine() -> str:
    """The machine a bench ran on: CPU model, cores, Python and MuJoCo versions, UTC date."""
    cpu = next(
        (line.split(":", 1)[1].strip() for line in _cpuinfo().splitlines() if line.startswith("model name")),
        platform.processor() or platform.machine(),
    )
    day = time.strftime("%Y-%m-%d", time.gmtime())
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, MuJoCo {mujoco.__version__}, {day}"


def _cpuinfo() -> str:
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return ""


TARGETS = {
    "ch3_sim1_infinity_rtf": "≥ 100",
    "loop_over_bare_mj_step": "≤ 1.3",
    "run_over_bare_mj_step": "≤ 2.5",
    "kinematic_over_physics_loop": "≤ 0.1",
    "osqp_update_solve_us_median": "≤ 50",
    "render_encode_fps_640x480": "≥ 100",
    "render_over_bare_renderer": "≥ 0.9",
    "nmpc_over_lmpc_step": "≥ 50",
    "nmpc_over_lmpc_step_in_loop": "≥ 50",
    "nmpc_over_lmpc_solve": "≥ 50",
    "pso_compute_s": "≤ 0.3",
    "pso_T_over_best_peer": "≤ 1.0",
    "pso_speedup_vs_best_peer": "≥ 5",
    "sweep_speedup_2_workers": "≥ 1.8",
    "scale_100_rtf": "≥ 1",
    "control_cost_exponent": "≤ 1.1",
    "batch_over_processes": "< 1",
    "shadow_proxy_delay_us_p99": "≤ 1000",
    "shadow_prediction_rtf": "≥ 5",
}


def _print_table(results: dict[str, Any]) -> None:
    print(f"{'figure':36s} {'value':>12s}  target")
    for k, v in results.items():
        print(f"{k:36s} {v:12.3f}  {TARGETS.get(k, '')}" if isinstance(v, float) else f"{k:36s} {v!s:>12}")
