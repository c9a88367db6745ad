"""``twin bench``'s open-loop campaign figure: the same worlds as one process per run and in one process.

``batch_processes_s``: ``twin sweep`` (local process pool, two workers) of ``samples`` runs of ``openloop_step``
(30 s of PWM steps and chirps) with each sample's mass and tyre friction drawn; ``batch_rollout_s``: the same
samples (the same values and seeds) rolled out on two threads by ``twin.sweep.rollout.rollout_campaign``;
``batch_over_processes`` = ``batch_rollout_s`` / ``batch_processes_s``. The rollout's states are the runs'
physics (tested); what it leaves out is the rest of a run (sensor chain, logs, metrics): the ratio is what
that costs a campaign that only needs the physics.
"""

from __future__ import annotations

import time
from pathlib import Path

from twin.sweep.campaign import SweepArgs, run_sweep
from twin.sweep.rollout import rollout_campaign

VARY = ("robots.*.hardware.mass_kg=uniform(10.26,12.54)", "robots.*.hardware.tyre_friction=uniform(0.6,1.0)")


def batch_figures(tmp: Path, samples: int = 8) -> dict[str, float]:
    args = SweepArgs("openloop_step", VARY, samples, seed=1, out=tmp / "batch_sweep", workers=2)
    start = time.perf_counter()
    run_sweep(args)
    processes_s = time.perf_counter() - start
    start = time.perf_counter()
    rollout_campaign(args)
    rollout_s = time.perf_counter() - start
    return {
        "batch_processes_s": processes_s,
        "batch_rollout_s": rollout_s,
        "batch_over_processes": rollout_s / processes_s,
    }
