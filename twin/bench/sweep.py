"""``twin bench``'s campaign figures: a sweep on one worker and on two, in turn, and the FDD campaign's cost.

``sweep_1_worker_s`` / ``sweep_2_workers_s``: wall time of ``twin sweep`` (local process pool, its fork
server's start included) of ``samples`` whole lab ∞ runs (30 s) with the OptiTrack noise varied, the two
timed in turn round after round (``twin.bench.interleave``); ``sweep_speedup_2_workers`` the median of the
rounds' ratios (target ≥ 1.8 on two cores).

``campaign_over_bare_mj_step``: the wall time of a 32-sample local sweep of ``campaigns/fdd_lab_fault_free.yaml``
(the lab's three-robot FDD team, 32 s, the realistic hardware spread of docs/sweep.md, seed 100), 2 workers,
no plots, per sample and per core (wall × workers / samples), over bare ``mj_step`` of the samples' own
physics (``twin.bench.loop.BareReplay`` of every sample's run, their mean, replayed on as many processes at
once as the sweep ran: both sides share the machine alike); ``campaign_samples_per_hour_2_workers`` the same
campaign's throughput. The campaign is one 32-sample sweep (a minute or more), then its replays: its two
sides are timed once each, one after the other.
"""

from __future__ import annotations

import multiprocessing
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from twin.bench.interleave import median, paired_ratio, rounds
from twin.bench.loop import BareReplay
from twin.sweep.campaign import SweepArgs, run_sweep

SPREAD = (
    "robots.*.hardware.battery_v=uniform(11.4,12.6)",
    "robots.*.hardware.motor_resistance_ohm=uniform(1.957,2.163)",
    "robots.*.hardware.motor_torque_constant_nm_per_a=uniform(0.022325,0.024675)",
    "robots.*.hardware.mass_kg=uniform(10.26,12.54)",
    "robots.*.hardware.gear_efficiency=uniform(0.80,0.95)",
    "robots.*.hardware.tyre_friction=uniform(0.6,1.0)",
)
"""docs/sweep.md's realistic spread (``$SPREAD``): every robot its own draw."""
CAMPAIGN = "fdd_lab_fault_free"
"""campaigns/fdd_lab_fault_free.yaml, by its id (found from any folder)."""


def _sweep_s(args: SweepArgs) -> float:
    """Wall time [s] of the whole sweep, from an empty folder (a sweep resumes what a folder holds); a sweep
    whose samples did not all run to the end is no figure (``RuntimeError`` naming the first)."""
    shutil.rmtree(args.out, ignore_errors=True)
    start = time.perf_counter()
    rows = run_sweep(args)
    wall = time.perf_counter() - start
    bad = [r for r in rows if r.get("error") or r.get("status") != "ok"]
    if bad or len(rows) != args.samples:
        why = f"sample {bad[0]['sample']}: {bad[0].get('error') or bad[0].get('status')}" if bad else "not all ran"
        raise RuntimeError(f"bench sweep of {args.scenario}: {why}")
    return wall


def sweep_figures(tmp: Path, repeats: int = 3, samples: int = 8) -> dict[str, float]:
    def args(workers: int) -> SweepArgs:
        vary = ("mocap.pos_noise_std_m=uniform(0,0.003)",)
        return SweepArgs("ch3_exp1_infinity", vary, samples, seed=1, out=tmp / f"sweep_{workers}", workers=workers)

    side = rounds([("1", lambda: _sweep_s(args(1))), ("2", lambda: _sweep_s(args(2)))], repeats)
    return {
        "sweep_1_worker_s": median(side["1"]),
        "sweep_2_workers_s": median(side["2"]),
        "sweep_speedup_2_workers": paired_ratio(side["1"], side["2"]),
    }


def campaign_figures(tmp: Path, samples: int = 32, workers: int = 2) -> dict[str, float]:
    args = SweepArgs(CAMPAIGN, SPREAD, samples, seed=100, out=tmp / "campaign", workers=workers)
    wall = _sweep_s(args)
    runs = [str(next((args.out / "runs" / f"{i:05d}").glob("*/scenario.yaml")).parent) for i in range(samples)]
    context = multiprocessing.get_context(
        "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    )
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:  # as many at once as the sweep ran
        bare = list(pool.map(_replay_s, runs))
    return {
        "campaign_wall_s": wall,
        "campaign_bare_mj_step_s_per_sample": sum(bare) / samples,
        "campaign_over_bare_mj_step": (wall * workers / samples) / (sum(bare) / samples),
        "campaign_samples_per_hour_2_workers": samples * 3600.0 / wall,
    }


def _replay_s(run_dir: str) -> float:
    """Bare ``mj_step`` of one sample's run [s] (in a worker of the replays' pool)."""
    return BareReplay(Path(run_dir)).seconds()
