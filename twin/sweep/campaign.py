"""Running a campaign: one run directory per sample, resumable, on a local process pool or a Ray cluster.

``DIR/sweep.json`` holds the campaign's arguments; ``DIR/runs/<sample>/`` each sample's run directory
(``<scenario id>/`` inside, as ``twin run`` writes it) and ``sample.json`` (its index, seed and values),
written last: a sample with it is complete, and a sweep started again with the same arguments skips it
(other arguments are refused: the folder belongs to one campaign). ``DIR/summary.parquet`` has one row
per sample: ``sample``, ``seed``, ``value.<key>`` for each varied key, ``error`` (a sample whose values
are not a valid scenario), and every key of its ``metrics.json`` (lists and mappings as JSON text).

Workers run :func:`run_sample` in their own process, forked from a fork server that imported the runner
once (no MuJoCo state and no threads in it, so a worker starts in milliseconds; ``spawn`` where there is no
fork server, on Windows: ``twin bench``'s ``sweep_speedup_2_workers`` went from 1.63 to 1.88); with Ray,
as tasks of one CPU each on the cluster at ``address`` (``ray.init(address=…)``), or on a local cluster
started for the campaign on the loopback address. Either way a sample's run depends only on its scenario
and seed, so the summary is the same for any backend and worker count (wall-clock keys aside:
``twin.outputs.metrics.is_timing_key``).
"""

from __future__ import annotations

import json
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from multiprocessing.context import BaseContext
from pathlib import Path
from typing import Any, Literal

import pyarrow as pa
import pyarrow.parquet as pq

from twin.scenario import ScenarioError, scenario_dict, scenario_path
from twin.sweep.design import Design, Sampler, make_design

Backend = Literal["local", "ray"]
SUMMARY, ARGUMENTS = "summary.parquet", "sweep.json"


@dataclass(frozen=True)
class SweepArgs:
    """The campaign (``twin sweep --help``); ``workers``, ``backend`` and ``address`` do not change it."""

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

    def campaign(self) -> dict[str, Any]:
        """What defines the campaign's results (written to ``sweep.json``)."""
        keep = ("scenario", "vary", "samples", "seed", "sampler", "duration_s")
        return {k: v for k, v in asdict(self).items() if k in keep} | {"vary": list(self.vary)}


def run_sample(
    scenario_file: str, raw: dict[str, Any], index: int, seed: int, values: dict[str, Any], out: str
) -> dict[str, Any]:
    """Run one sample into ``out/runs/<index>/`` and return its summary row (in a worker process)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from pydantic import ValidationError

    from twin.run.runner import composed_scene, run_scenario
    from twin.run.stations import check_controllers
    from twin.scenario import Scenario, format_validation_error

    sample_dir = Path(out) / "runs" / f"{index:05d}"
    row: dict[str, Any] = {"sample": index, "seed": seed, **{f"value.{k}": v for k, v in values.items()}}
    path = Path(scenario_file)
    try:
        scn = Scenario.model_validate(raw)
        composed_scene(scn, path)
        check_controllers(scn, path)
    except ValidationError as e:
        row["error"] = format_validation_error(path, e)
    except ScenarioError as e:
        row["error"] = str(e)
    else:
        row["error"] = ""
        row |= run_scenario(scn, path, sample_dir, plots=False).metrics
    sample_dir.mkdir(parents=True, exist_ok=True)
    (sample_dir / "row.json").write_text(json.dumps(row, sort_keys=True, default=str))
    (sample_dir / "sample.json").write_text(
        json.dumps({"sample": index, "seed": seed, "values": values}, sort_keys=True)
    )
    return row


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
    """Run (or finish) the campaign; write and return the summary rows in sample order."""
    path, raw, design = campaign_design(args)
    _claim(args)
    tasks = _tasks(design, raw, str(path), args.out)
    rows = {i: row for i, (_, _, _, seed, values, _) in tasks.items() if (row := _completed(args.out, i, seed, values))}
    todo = [tasks[i] for i in sorted(tasks) if i not in rows]
    progress(len(rows), args.samples)
    runner = _run_ray if args.backend == "ray" else _run_local
    for row in runner(todo, args):
        rows[row["sample"]] = row
        progress(len(rows), args.samples)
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


def _run_local(todo: list[tuple[Any, ...]], args: SweepArgs):  # noqa: ANN202 - a generator of rows
    if not todo:
        return
    context: BaseContext
    if "forkserver" in multiprocessing.get_all_start_methods():
        server = multiprocessing.get_context("forkserver")
        server.set_forkserver_preload(["twin.run.runner"])  # imported once; each worker forks from it
        context = server
    else:  # Windows
        context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=max(1, args.workers), mp_context=context) as pool:
        for future in as_completed([pool.submit(run_sample, *task) for task in todo]):
            yield future.result()


def _run_ray(todo: list[tuple[Any, ...]], args: SweepArgs):  # noqa: ANN202 - a generator of rows
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError as e:
        raise ScenarioError("--backend ray: Ray is not installed (pip install -e '.[ray]')") from e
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
            ray.init(address=args.address, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(run_sample)
        pending = [task.remote(*t) for t in todo]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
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
