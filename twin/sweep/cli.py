"""``twin sweep``'s command line (``twin.cli`` adds it): the arguments, the campaign with its progress, the
verdict on stdout and what went wrong on stderr (``docs/sweep.md``)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from twin.outputs.progress import Progress
from twin.scenario import ScenarioError, load_scenario

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2


def add_parser(sub: Any) -> None:
    """``twin sweep``'s arguments (``docs/sweep.md``)."""
    s = sub.add_parser("sweep", help="a robustness campaign: many runs with varied values (docs/sweep.md)")
    s.add_argument("scenario", metavar="SCENARIO", help="scenario id (twin list) or YAML file")
    s.add_argument("--samples", type=int, required=True, metavar="N", help="runs in the campaign (required)")
    s.add_argument(
        "--vary",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=DIST",
        help="repeatable, the keys accumulate (each at most once): uniform(a,b), normal(mean,std), loguniform(a,b), "
        "each with an optional step=s (a grid), or choice(v1,v2,...); e.g. robots.*.hardware.mass_kg=uniform(10.3,12.5)"
        ", mocap.latency_s=uniform(0.005,0.02,step=0.001) (docs/sweep.md; default: none, every sample its own seed)",
    )
    s.add_argument(
        "--seed", type=int, default=0, help="the campaign seed: samples and run seeds derive from it (default 0)"
    )
    s.add_argument(
        "--sampler", choices=("sobol", "lhs"), default="sobol", help="scipy.stats.qmc engine (default sobol)"
    )
    s.add_argument(
        "--duration",
        type=float,
        dest="duration_s",
        metavar="S",
        help="simulated seconds of each run (default: the scenario's duration_s)",
    )
    s.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel runs (default: the cores)")
    s.add_argument(
        "--backend", choices=("local", "ray"), default="local", help="a process pool here, or Ray (default local)"
    )
    s.add_argument("--address", help="Ray: the cluster to join (default: start a local one on 127.0.0.1)")
    s.add_argument("--out", type=Path, default=Path("sweeps"), help="campaign folder (default sweeps/)")
    s.add_argument("--max-errors", type=int, metavar="N", help="stop once N samples errored (default: never)")
    s.add_argument(
        "--retries", type=int, default=2, metavar="N", help="runs again of a sample whose worker died (default 2)"
    )
    s.add_argument("--check", action="store_true", help="validate every sample and exit, writing nothing")


def run(args: argparse.Namespace) -> int:
    """``twin sweep``: exit 0 when every sample ran, 1 when some errored or were not run, 2 on bad input."""
    from twin.sweep.campaign import SUMMARY, SweepArgs, campaign_design, run_sweep
    from twin.sweep.checks import check_samples
    from twin.sweep.report import write_report

    sweep = SweepArgs(
        args.scenario,
        tuple(args.vary),
        args.samples,
        args.seed,
        args.sampler,
        args.duration_s,
        args.out,
        args.workers,
        args.backend,
        args.address,
        args.max_errors,
        max(0, args.retries),
    )
    try:
        scn, _ = load_scenario(args.scenario)
        path, raw, design = campaign_design(sweep)
        check_samples(design, raw, path)  # before any progress is shown: bad input is one line
        if args.check:
            print(f"{scn.id}: {args.samples} samples, every one a valid scenario")
            return EXIT_OK
        progress = Progress(f"sweep {scn.id}")
        with progress.phase("samples", float(args.samples), "samples") as bar:
            rows = run_sweep(sweep, lambda done, _total: bar.set(done))
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    with progress.phase("report"):
        figures = write_report(rows, sweep.campaign(), list(scn.acceptance), args.out / "report.html")
    low, high = figures["pass_rate_ci95"]
    ran, errors = figures["ran"], figures["errors"]
    verdict = (
        f"passed {figures['passed']} of the {ran} that ran ({figures['pass_rate']:.1%}, 95 % CI {low:.1%}–{high:.1%})"
        if scn.acceptance and ran
        else "no acceptance criteria in the scenario"
        if ran
        else "none ran"
    )
    print(f"{scn.id}: {len(rows)} samples → {args.out / SUMMARY}, {args.out / 'report.html'}; {verdict}")
    if len(rows) < args.samples:
        left = args.samples - len(rows)
        print(
            f"error: {scn.id}: stopped after {errors} errors (--max-errors {args.max_errors}): {left} samples not run",
            file=sys.stderr,
        )
    if errors:
        sample, first = figures["first_errors"][0]
        print(
            f"error: {scn.id}: {errors} of {len(rows)} samples errored (no result, neither passed nor failed); "
            f"sample {sample}: {first}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return EXIT_OK
