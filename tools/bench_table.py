"""README's speed table from one ``twin bench --out bench.json``: every key with a target, its value, the
target and whether it is met, the figures that explain them (``CONTEXT``), then the machine the run was on.

    .venv/bin/python tools/bench_table.py bench.json
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from twin.bench import TARGETS


def met(value: float, target: str) -> bool:
    match = re.fullmatch(r"([≤≥<]) ?([0-9.]+)", target)
    assert match is not None, f"a target is an operator and a number, not {target!r}"
    op, bound = match.groups()
    return {"≤": value <= float(bound), "≥": value >= float(bound), "<": value < float(bound)}[op]


def shown(value: float, target: str) -> str:
    """The value to three significant digits, or as many more as it takes for the printed number to be on the
    same side of the target as the value (1.00036 against ≤ 1.0 prints 1.0004, not 1)."""
    for digits in range(3, 10):
        text = f"{value:.{digits}g}"
        if met(float(text), target) == met(value, target):
            return text
    return repr(value)


CONTEXT = (
    "ch3_sim1_infinity_rtf_kinematic",
    "bare_mj_step_rtf",
    "lmpc_step_us_median",
    "nmpc_step_us_median",
    "lmpc_step_in_loop_us_median",
    "nmpc_step_in_loop_us_median",
    "lmpc_rmse_m",
    "nmpc_rmse_m",
    "pso_T_s",
    "de_T_s",
    "de_compute_s",
    "pyswarms_seeded_T_s",
    "pyswarms_seeded_compute_s",
    "bare_renderer_fps_640x480",
    "render_fps_640x480",
    "sweep_1_worker_s",
    "sweep_2_workers_s",
    "campaign_samples_per_hour_2_workers",
    "run_s",
    "run_scenario_cpu_over_bare_mj_step_cpu",
    "scale_100_physics_share",
    "control_us_per_robot_step.n1",
    "control_us_per_robot_step.n100",
    "batch_processes_s",
    "batch_rollout_s",
    "shadow_proxy_added_rtt_us_median",
    "shadow_proxy_delay_us_p99",
    "shadow_prediction_rtf",
)
"""Keys without a target that README shows beside the targets (docs: ``twin.bench``'s docstring)."""


if __name__ == "__main__":
    bench = json.loads(Path(sys.argv[1]).read_text())
    print("| `twin bench` key | value | target | met |\n|---|---|---|---|")
    for key, target in TARGETS.items():
        if key in bench:
            verdict = "yes" if met(bench[key], target) else "no"
            print(f"| `{key}` | {shown(bench[key], target)} | {target} | {verdict} |")
    for key in CONTEXT:
        if key in bench:
            print(f"| `{key}` | {bench[key]:.4g} | | |")
    print(f"\nOne run on {bench['machine']}.")
