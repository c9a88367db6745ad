"""``twin bench``: performance figures measured side by side in one run (a benchmark, not a test); and
``fault_space``, the fault-tolerance matrix of the shipped FTCC teams (``python -m twin.bench.fault_space``).

Absolute times vary about 3× on a shared machine from one day to the next; ratios measured in the same
process, their two sides timed in turn (A B A B …) and the median of the rounds' ratios taken
(``twin.bench.interleave``), are what to compare. The figures come in groups, each defined in its module's
docstring; ``twin bench --only KEY|GROUP …`` runs only the groups that give those keys (:data:`GROUPS`):

- ``loop``, ``run`` (``twin.bench.loop``): ch3_sim1_infinity's loop and whole ``twin run`` process against bare
  ``mj_step`` of the same motion, the kinematic plant's loop, the plots' wall time, OSQP's update + solve;
- ``controllers`` (``twin.bench.controllers``): FL + LMPC against the CasADi/IPOPT NMPC, in the loop and
  replayed;
- ``video`` (``twin.bench.video``): ``twin render``'s frames per second against a bare ``mujoco.Renderer``;
- ``pso`` (``twin.bench.pso``): the PSO reconfiguration against pyswarms and differential evolution;
- ``sweep``, ``campaign`` (``twin.bench.sweep``): a sweep on one and two workers, the FDD campaign's cost;
- ``scale`` (``twin.bench.scale``): 100 robots in real time, the control cost against the team size;
- ``batch`` (``twin.bench.batch``): an open-loop campaign as processes and as MuJoCo's threaded rollout;
- ``shadow`` (``twin.bench.shadow``): ``twin shadow``'s proxy against direct round trips, a prediction's cost.

Every run records ``machine`` (CPU, cores, Python, MuJoCo, date), ``repeats`` and the 1-minute load average
at its start and end (``load_start`` / ``load_end``: how busy the shared machine was).
"""

from __future__ import annotations

import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco

from twin.outputs.progress import Progress, phase

Group = Callable[[Path, int], dict[str, Any]]


def _loop(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.loop import loop_figures

    return loop_figures(tmp, repeats)


def _run(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.loop import run_figures

    return run_figures(tmp, repeats)


def _controllers(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.controllers import controller_figures

    return controller_figures(tmp, repeats)


def _video(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.video import measure_fps
    from twin.run.runner import run_scenario
    from twin.scenario import load_scenario

    scn, path = load_scenario("ch3_sim1_infinity")
    video = measure_fps(run_scenario(scn, path, tmp / "video", plots=False).run_dir, repeats=repeats)
    return {**video, "render_over_bare_renderer": video["render_over_bare_renderer_640x480"]}


def _pso(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.pso import pso_figures

    return pso_figures(tmp)


def _sweep(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.sweep import sweep_figures

    return sweep_figures(tmp, repeats)


def _campaign(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.sweep import campaign_figures

    return campaign_figures(tmp)


def _scale(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.scale import scale_figures

    return scale_figures(tmp, repeats=repeats)


def _batch(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.batch import batch_figures

    return batch_figures(tmp)


def _shadow(tmp: Path, repeats: int) -> dict[str, Any]:
    from twin.bench.shadow import shadow_figures

    return shadow_figures()


GROUPS: dict[str, tuple[Group, tuple[str, ...]]] = {
    "loop": (
        _loop,
        (
            "ch3_sim1_infinity_rtf",
            "ch3_sim1_infinity_rtf_kinematic",
            "bare_mj_step_rtf",
            "loop_over_bare_mj_step",
            "kinematic_over_physics_loop",
            "osqp_update_solve_us_median",
            "osqp_update_solve_us_p99",
        ),
    ),
    "run": (_run, ("run_s", "run_with_plots_s", "run_over_bare_mj_step", "plots_added_s")),
    "controllers": (
        _controllers,
        (
            "lmpc_step_us_median",
            "nmpc_step_us_median",
            "nmpc_over_lmpc_step",
            "lmpc_step_in_loop_us_median",
            "nmpc_step_in_loop_us_median",
            "nmpc_over_lmpc_step_in_loop",
            "lmpc_solve_us_median",
            "nmpc_solve_us_median",
            "nmpc_over_lmpc_solve",
            "lmpc_rmse_m",
            "nmpc_rmse_m",
        ),
    ),
    "video": (
        _video,
        tuple(
            f"{k}_{size}"
            for size in ("640x480", "1280x720")
            for k in ("render_fps", "encode_fps", "render_encode_fps", "bare_renderer_fps", "render_over_bare_renderer")
        )
        + ("render_over_bare_renderer",),
    ),
    "pso": (
        _pso,
        ("pso_compute_s", "pso_T_s", "pso_T_over_best_peer", "pso_speedup_vs_best_peer", "de_T_s", "de_compute_s"),
    ),
    "sweep": (_sweep, ("sweep_1_worker_s", "sweep_2_workers_s", "sweep_speedup_2_workers")),
    "campaign": (
        _campaign,
        (
            "campaign_wall_s",
            "campaign_bare_mj_step_s_per_sample",
            "campaign_over_bare_mj_step",
            "campaign_samples_per_hour_2_workers",
        ),
    ),
    "scale": (
        _scale,
        (
            "scale_100_rtf",
            "scale_100_physics_share",
            "control_cost_exponent",
            *(f"control_us_per_robot_step.n{n}" for n in (1, 5, 20, 100)),
        ),
    ),
    "batch": (_batch, ("batch_processes_s", "batch_rollout_s", "batch_over_processes")),
    "shadow": (
        _shadow,
        (
            "shadow_direct_rtt_us_median",
            "shadow_proxy_rtt_us_median",
            "shadow_proxy_added_rtt_us_median",
            "shadow_proxy_delay_us_median",
            "shadow_proxy_delay_us_p99",
            "shadow_prediction_ms",
            "shadow_prediction_rtf",
        ),
    ),
}
"""Each group of figures: the function that measures it (a temporary folder, the rounds of each ratio) and
the keys it gives (what ``--only`` matches)."""


def groups_for(only: list[str] | None) -> list[str]:
    """The groups that give the keys or groups named in ``only`` (all of them when None), in bench order;
    ValueError naming what no group gives."""
    if not only:
        return list(GROUPS)
    unknown = [k for k in only if k not in GROUPS and not any(k in keys for _, keys in GROUPS.values())]
    if unknown:
        raise ValueError(f"--only: no bench group gives {', '.join(map(repr, unknown))} (groups: {', '.join(GROUPS)})")
    return [g for g, (_, keys) in GROUPS.items() if g in only or any(k in keys for k in only)]


def run_bench(repeats: int = 3, only: list[str] | None = None, progress: Progress | None = None) -> dict[str, Any]:
    """Run the chosen groups (all by default, each a phase of ``progress``); print a table and return the
    figures as a flat dict."""
    chosen = groups_for(only)
    results: dict[str, Any] = {"load_start": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        for name in chosen:
            (Path(tmp) / name).mkdir()
            with phase(progress, name):
                results.update(GROUPS[name][0](Path(tmp) / name, repeats))
    results.update(load_end=os.getloadavg()[0], repeats=repeats, groups=",".join(chosen), machine=machine())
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
    "plots_added_s": "≤ 1.0",
    "kinematic_over_physics_loop": "≤ 0.2",
    "osqp_update_solve_us_median": "≤ 50",
    "render_encode_fps_640x480": "≥ 100",
    "render_over_bare_renderer": "≥ 0.9",
    "nmpc_over_lmpc_step": "≥ 50",
    "lmpc_step_in_loop_us_median": "≤ 50",
    "nmpc_over_lmpc_step_in_loop": "≥ 50",
    "nmpc_over_lmpc_solve": "≥ 50",
    "pso_compute_s": "≤ 0.3",
    "pso_T_over_best_peer": "≤ 1.0",
    "pso_speedup_vs_best_peer": "≥ 5",
    "sweep_speedup_2_workers": "≥ 1.8",
    "campaign_over_bare_mj_step": "≤ 1.6",
    "scale_100_rtf": "≥ 1.2",
    "control_cost_exponent": "≤ 1.1",
    "batch_over_processes": "< 1",
}


def _print_table(results: dict[str, Any]) -> None:
    print(f"{'figure':36s} {'value':>12s}  target")
    for k, v in results.items():
        print(f"{k:36s} {v:12.3f}  {TARGETS.get(k, '')}" if isinstance(v, float) else f"{k:36s} {v!s:>12}")
