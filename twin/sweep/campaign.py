"""Running a campaign: one run directory per sample, resumable, on a local process pool or a Ray cluster.

``DIR/sweep.json`` holds the campaign's arguments; ``DIR/runs/<sample>/`` each sample's run directory
(``<scenario id>/`` inside, as ``twin run`` writes it), ``worker.json`` (the process running it, written
first) and ``sample.json`` (its index, seed and values), written last: a sample with it is complete, and a
sweep started again with the same arguments skips it (other arguments are refused: the folder belongs to
one campaign). ``DIR/summary.parquet`` has one row per sample: ``sample``, ``seed``, ``value.<key>`` for each
varied key, ``error`` (null, or the first line of why the sample has no result), every key of its
``metrics.json`` (lists and mappings as JSON text), and ``worker.peak_rss_mib`` / ``worker.samples``: the
peak resident memory [MiB] of the process that ran it and how many samples that process had run.

Every sample is validated before anything runs (``twin.sweep.checks``). A sample *errors* (it is neither a
pass nor a fail) when it cannot run (its scene overlaps, a plug-in cannot be built), when a station breaks
the ground-station contract (a ``run_failed`` event naming the method), when the run raises, or when its
worker dies more than ``retries`` times; physics that diverges is a result (status failed), not an error.
``max_errors`` stops the campaign once that many samples errored (a broken design).

Workers: the local pool (``twin.sweep.workers``), or Ray tasks of one CPU each on the cluster at
``address`` (``ray.init(address=…)``, ``ray://`` through Ray Client), or on a local cluster started for the
campaign on the loopback address; Ray runs a task again where its worker died (``max_retries``). Either
way a sample's run depends only on its scenario and seed, so the summary is the same for any backend and
worker count (machine keys aside: ``twin.outputs.metrics.is_timing_key``).
"""

from __future__ import annotations

import json
import logging
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Generator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import pyarrow as pa
import pyarrow.parquet as pq

from twin.outputs import progress as progress_output
from twin.scenario import ScenarioError, scenario_dict, scenario_path
from twin.sweep.checks import check_samples
from twin.sweep.design import Design, Sampler, make_design
from twin.sweep.workers import Task, run_pool

Backend = Literal["local", "ray"]
SUMMARY, ARGUMENTS = "summary.parquet", "sweep.json"


@dataclass(frozen=True)
class SweepArgs:
    """The campaign (``twin sweep --help``); ``workers``, ``backend``, ``address``, ``max_errors`` and
    ``retries`` do not change its results."""

    scenario: str
    vary: tuple[str, ...]
    samples: int
    seed: int = 0
    sampler: Sampler = "sobol"
    duration_s: float | None = None
    out: Path = Path("sweep")
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    backend: Backend = "local"
    address: str | None = None
    max_errors: int | None = None
    retries: int = 2

    def campaign(self) -> dict[str, Any]:
        """What defines the campaign's results (written to ``sweep.json``)."""
        keep = ("scenario", "vary", "samples", "seed", "sampler", "duration_s")
        return {k: v for k, v in asdict(self).items() if k in keep} | {"vary": list(self.vary)}


_SAMPLES_RUN = 0  # samples this process has run (a worker's count)


def run_sample(
    scenario_file: str, raw: dict[str, Any], index: int, seed: int, values: dict[str, Any], out: str
) -> dict[str, Any]:
    """Run one sample into ``out/runs/<index>/`` and return its summary row (in a worker process)."""
    global _SAMPLES_RUN
    os.environ.setdefault("MPLBACKEND", "Agg")
    from pydantic import ValidationError

    from twin.run.runner import composed_scene, run_scenario
    from twin.run.stations import check_controllers
    from twin.scenario import Scenario, format_validation_error

    sample_dir = Path(out) / "runs" / f"{index:05d}"
    sample_dir.mkdir(parents=True, exist_ok=True)
    (sample_dir / "worker.json").write_text(json.dumps({"pid": os.getpid()}))
    row = _row(index, seed, values)
    path = Path(scenario_file)
    try:
        scn = Scenario.model_validate(raw)
        composed_scene(scn, path)
        check_controllers(scn, path)
        metrics = run_scenario(scn, path, sample_dir, plots=False).metrics
    except ValidationError as e:
        row["error"] = format_validation_error(path, e).splitlines()[0]
    except ScenarioError as e:
        row["error"] = str(e).splitlines()[0]
    except Exception:  # the twin's own bug: the sample has no result; its traceback is kept beside it
        (sample_dir / "traceback.txt").write_text(traceback.format_exc())
        row["error"] = f"the run raised {traceback.format_exc().strip().splitlines()[-1]} (traceback.txt)"
    else:
        row |= metrics
        if metrics["status"] == "failed" and metrics.get("failure_source") != "physics":
            row["error"] = f"run failed: {metrics.get('failure', '')}".splitlines()[0]
    _SAMPLES_RUN += 1
    row |= {"worker.samples": _SAMPLES_RUN, "worker.peak_rss_mib": _peak_rss_mib()}
    (sample_dir / "row.json").write_text(json.dumps(row, sort_keys=True, default=str))
    (sample_dir / "sample.json").write_text(
        json.dumps({"sample": index, "seed": seed, "values": values}, sort_keys=True)
    )
    return row


def _row(index: int, seed: int, values: dict[str, Any]) -> dict[str, Any]:
    return {"sample": index, "seed": seed, **{f"value.{k}": v for k, v in values.items()}, "error": None}


def _peak_rss_mib() -> float | None:
    """This process's peak resident memory [MiB] (None where the OS does not say: Windows)."""
    try:
        import resource
    except ImportError:
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1 << 20) if sys.platform == "darwin" else peak / 1024  # bytes on macOS, KiB on Linux


def _died(task: Task, reason: str) -> dict[str, Any]:
    """The row of a sample whose workers died every time it ran (not marked complete: a resumed campaign
    tries it again)."""
    _, _, index, seed, values, _ = task
    return _row(index, seed, values) | {"error": reason}


def _completed(out: Path, index: int, seed: int, values: dict[str, Any]) -> dict[str, Any] | None:
    sample_dir = out / "runs" / f"{index:05d}"
    try:
        done = json.loads((sample_dir / "sample.json").read_text())
        row = json.loads((sample_dir / "row.json").read_text())
    except (OSError, ValueError):
        return None
    return row if done == {"sample": index, "seed": seed, "values": values} else None


def _claim(args: SweepArgs) -> None:
    """Refuse a folder that holds another campaign; record this one's arguments."""
    args.out.mkdir(parents=True, exist_ok=True)
    record = args.out / ARGUMENTS
    campaign = args.campaign()
    if record.exists():
        previous = json.loads(record.read_text())
        if previous != campaign:
            changed = sorted(k for k in campaign if previous.get(k) != campaign[k])
            raise ScenarioError(f"{args.out}: holds another campaign ({', '.join(changed)} differ): use another --out")
    record.write_text(json.dumps(campaign, indent=2) + "\n")


def run_sweep(args: SweepArgs, progress: Callable[[int, int], None] = lambda done, total: None) -> list[dict[str, Any]]:
    """Run (or finish) the campaign; write and return the summary rows in sample order (fewer than
    ``args.samples`` when ``max_errors`` stopped it). Every sample is checked first (``ScenarioError``,
    nothing written)."""
    path, raw, design = campaign_design(args)
    check_samples(design, raw, path)
    _claim(args)
    tasks = _tasks(design, raw, str(path), args.out)
    rows = {i: row for i, (_, _, _, seed, values, _) in tasks.items() if (row := _completed(args.out, i, seed, values))}
    todo = [tasks[i] for i in sorted(tasks) if i not in rows]
    progress(len(rows), args.samples)
    runner = _run_ray if args.backend == "ray" else _run_local
    errors = sum(1 for r in rows.values() if r.get("error"))
    results = runner(todo, args)
    try:
        for row in results:
            rows[row["sample"]] = row
            progress(len(rows), args.samples)
            errors += bool(row.get("error"))
            if args.max_errors is not None and errors >= args.max_errors:
                break
    finally:
        results.close()
    ordered = [rows[i] for i in sorted(rows)]
    write_summary(ordered, args.out / SUMMARY)
    return ordered


def campaign_design(args: SweepArgs) -> tuple[Path, dict[str, Any], Design]:
    """The campaign's scenario file, its mapping (``--duration`` applied) and its design."""
    raw = scenario_dict(args.scenario)
    if args.duration_s is not None:
        raw["duration_s"] = args.duration_s
    return scenario_path(args.scenario), raw, make_design(raw, list(args.vary), args.samples, args.seed, args.sampler)


def _tasks(design: Design, raw: dict[str, Any], path: str, out: Path) -> dict[int, tuple[Any, ...]]:
    values, seeds = design.values(), design.seeds()
    return {
        i: (path, design.scenario(raw, values[i], seeds[i]), i, seeds[i], values[i], str(out))
        for i in range(design.samples)
    }


def _run_local(todo: list[Task], args: SweepArgs) -> Generator[dict[str, Any], None, None]:
    yield from run_pool(todo, args.workers, args.retries, run_sample, _died)


def _run_ray(todo: list[Task], args: SweepArgs) -> Generator[dict[str, Any], None, None]:
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
        from ray.exceptions import RayError
    except ImportError as e:
        raise ScenarioError("--backend ray: Ray is not installed (pip install -e '.[ray]')") from e
    if not progress_output.VERBOSE:  # Ray's own INFO lines and warnings (what its error then says again)
        logging.getLogger("ray").setLevel(logging.WARNING)
        warnings.filterwarnings("ignore", category=UserWarning, module=r"ray\.")
    started = not ray.is_initialized()
    if started:
        if args.address is None:  # a local cluster for this campaign, on the loopback address
            ray.init(
                num_cpus=max(1, args.workers),
                include_dashboard=False,
                _node_ip_address="127.0.0.1",
                log_to_driver=False,
            )
        else:
            try:
                ray.init(address=args.address, log_to_driver=False)
            except (ConnectionError, ValueError, RuntimeError) as e:
                raise ScenarioError(f"--address: value {args.address!r}: cannot join the cluster: {e}") from None
    try:
        task = ray.remote(num_cpus=1, max_retries=args.retries, retry_exceptions=False)(run_sample)
        pending = {task.remote(*t): t for t in todo}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            t = pending.pop(done[0])
            try:
                yield ray.get(done[0])
            except RayError as e:  # the worker (or its node) died on every attempt
                reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                yield _died(t, f"worker died: {type(e).__name__}: {reason}, {args.retries + 1} attempts")
    finally:
        if started:
            ray.shutdown()


def _column(values: list[Any]) -> pa.Array:
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.bool_())
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.int64())
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())
    return pa.array(
        [None if v is None else v if isinstance(v, str) else json.dumps(v, sort_keys=True) for v in values],
        type=pa.string(),
    )


def write_summary(rows: list[dict[str, Any]], path: Path) -> None:
    """``summary.parquet``: one row per sample, the union of every row's keys (missing: null), sorted
    columns after ``sample``, ``seed``, the varied values and ``error``."""
    keys = sorted({k for row in rows for k in row})
    first = ["sample", "seed", *[k for k in keys if k.startswith("value.")], "error"]
    order = [k for k in first if k in keys] + [k for k in keys if k not in first]
    table = pa.table({k: _column([row.get(k) for row in rows]) for k in order})
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)
