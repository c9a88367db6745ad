"""``twin bench``'s campaign figure: the same sweep on one worker and on two, side by side.

``sweep_1_worker_s`` / ``sweep_2_workers_s``: wall time of ``twin sweep`` (local process pool, ``spawn``
start included) of ``samples`` whole lab ∞ runs (30 s) with the OptiTrack noise varied; ``sweep_speedup_2_workers``
their ratio (issue 17's target ≥ 1.8 on two cores).
"""

from __future__ import annotations

import time
from pathlib import Path

from twin.sweep.campaign import SweepArgs, run_sweep


def sweep_figures(tmp: Path, samples: int = 8) -> dict[str, float]:
    walls = {}
    for workers in (1, 2):
        args = SweepArgs(
            "ch3_exp1_infinity",
            ("mocap.pos_noise_std_m=uniform(0,0.003)",),
            samples,
            seed=1,
            duration_s=None,
            out=tmp / f"sweep_{workers}",
            workers=workers,
        )
        start = time.perf_counter()
        run_sweep(args)
        walls[workers] = time.perf_counter() - start
    return {
        "sweep_1_worker_s": walls[1],
        "sweep_2_workers_s": walls[2],
        "sweep_speedup_2_workers": walls[1] / walls[2],
    }
