"""Sweep workers that die, and workers that live long: a worker SIGKILLed during a sample, on the local pool
and on Ray, is replaced and the sample run again (the rows equal an undisturbed campaign's); past the retry
limit the sample is an error naming the signal; a campaign joins a cluster started with ``ray start
--head`` on 127.0.0.1 through Ray Client (``ray://``); a worker's peak memory after 200 samples is within
10 % of its peak after 20 (``worker.peak_rss_mib``)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from twin.outputs.metrics import is_timing_key
from twin.sweep.campaign import SweepArgs, run_sweep

VARY = ("mocap.pos_noise_std_m=uniform(0,0.004)", "robots.leader.hardware.mass_kg=uniform(10.5,12.5)")
COMMON = {"scenario": "ch3_exp1_infinity", "vary": VARY, "samples": 4, "seed": 2, "duration_s": 3.0}


def _rows(out: Path) -> list[dict]:
    return [
        {k: v for k, v in r.items() if not is_timing_key(k)} for r in pq.read_table(out / "summary.parquet").to_pylist()
    ]


def _sweep(out: Path, *extra: str) -> subprocess.Popen:
    args = ["--samples", str(COMMON["samples"]), "--seed", str(COMMON["seed"]), "--duration", str(COMMON["duration_s"])]
    cmd = [sys.executable, "-m", "twin.cli", "sweep", COMMON["scenario"], *args, *[f"--vary={v}" for v in VARY]]
    return subprocess.Popen(
        [*cmd, "--out", str(out), *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _kill_during_a_sample(out: Path, proc: subprocess.Popen, sample: int = 0, not_pid: int | None = None) -> int:
    """SIGKILL the process running ``sample`` (its ``worker.json``, written as the sample starts) while the
    sample is still running; return its pid."""
    started, done = out / "runs" / f"{sample:05d}" / "worker.json", out / "runs" / f"{sample:05d}" / "sample.json"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            pid = int(json.loads(started.read_text())["pid"])
        except (OSError, ValueError):
            pid = None
        if pid is not None and pid != not_pid and pid != proc.pid and not done.exists():
            os.kill(pid, signal.SIGKILL)
            return pid
        time.sleep(0.02)
    raise AssertionError(f"sample {sample} never ran: {proc.communicate(timeout=30)}")


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    out = tmp_path_factory.mktemp("whole")
    run_sweep(SweepArgs(**COMMON, out=out, workers=2))  # type: ignore[arg-type]
    return _rows(out)


def test_a_local_worker_killed_during_a_sample_is_replaced_and_the_rows_are_an_undisturbed_campaigns(
    tmp_path: Path, undisturbed: list[dict]
) -> None:
    killed = tmp_path / "killed"
    proc = _sweep(killed, "--workers", "2")
    _kill_during_a_sample(killed, proc)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    rows = _rows(killed)
    assert rows == undisturbed and len(rows) == 4 and all(r["error"] is None for r in rows)
    assert "Traceback" not in err and "leaked semaphore" not in err


def test_a_sample_whose_worker_dies_past_the_retry_limit_is_an_error_naming_the_signal(tmp_path: Path) -> None:
    out = tmp_path / "s"
    proc = _sweep(out, "--workers", "1", "--retries", "1")
    first = _kill_during_a_sample(out, proc)
    _kill_during_a_sample(out, proc, not_pid=first)  # its second attempt
    _, err = proc.communicate(timeout=300)
    rows = pq.read_table(out / "summary.parquet").to_pylist()
    assert proc.returncode == 1 and rows[0]["error"] == "worker died: killed by SIGKILL, 2 attempts"
    assert [r["error"] for r in rows[1:]] == [None] * 3 and rows[1]["status"] == "ok"
    assert "1 of 4 samples errored" in err and "sample 0: worker died: killed by SIGKILL" in err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_campaign_joins_a_ray_cluster_through_ray_client_and_outlives_a_killed_worker(
    tmp_path: Path, undisturbed: list[dict]
) -> None:
    """``ray start --head`` on 127.0.0.1 (its own temp folder and free ports, ~10 s), joined at
    ``ray://127.0.0.1:PORT``; a Ray worker SIGKILLed during a sample; Ray runs the task again and the rows
    are the undisturbed local campaign's. The cluster is stopped by its process group (``ray stop`` would
    stop every Ray of the machine, other users' too)."""
    pytest.importorskip("ray.util.client")
    pytest.importorskip("grpc")  # the ray extra's ray[client]
    client = _free_port()
    ports = [f"--{k}={_free_port()}" for k in ("port", "dashboard-agent-listen-port", "dashboard-agent-grpc-port")]
    ports += [f"--{k}={_free_port()}" for k in ("runtime-env-agent-port", "metrics-export-port")]
    ray_cli = Path(sys.executable).with_name("ray")
    head = [
        str(ray_cli),
        "start",
        "--head",
        "--block",
        "--node-ip-address=127.0.0.1",
        f"--ray-client-server-port={client}",
    ]
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # short: Ray's socket paths must fit 107 bytes
    head += ["--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp}"]
    said = Path(temp) / "ray_start.log"
    with open(said, "w") as log:
        cluster = subprocess.Popen([*head, *ports], start_new_session=True, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and cluster.poll() is None and "Ray runtime started" not in said.read_text():
            time.sleep(0.2)
        for attempt in range(2):  # a cluster just started may not take its first client yet (a loaded machine)
            joined = tmp_path / f"joined{attempt}"
            proc = _sweep(joined, "--backend", "ray", "--address", f"ray://127.0.0.1:{client}")
            try:
                _kill_during_a_sample(joined, proc)
            except AssertionError:
                if proc.returncode == 2 and attempt == 0:
                    continue
                raise
            _, err = proc.communicate(timeout=300)
            break
    finally:
        _stop(cluster)
        shutil.rmtree(temp, ignore_errors=True)
    assert proc.returncode == 0, err
    assert _rows(joined) == undisturbed


def _stop(cluster: subprocess.Popen) -> None:
    """Every process of the cluster (its process group: ``ray start`` and what it started), at once."""
    try:
        os.killpg(cluster.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    cluster.wait(10)


def test_a_workers_memory_stays_flat_over_200_samples(tmp_path: Path) -> None:
    """200 samples of 0.1 s of ``openloop_step`` (the cheapest run: ~0.3 s a sample, a minute in all) on one
    worker: its peak RSS (the summary's column) after the 200th sample is within 10 % of its peak after the
    20th."""
    vary = ("robots.*.hardware.mass_kg=uniform(10.5,12.5)", "robots.*.hardware.battery_v=uniform(11.4,12.6)")
    args = SweepArgs("openloop_step", vary, 200, seed=5, duration_s=0.1, out=tmp_path, workers=1)
    rows = run_sweep(args)
    by_count = {r["worker.samples"]: r["worker.peak_rss_mib"] for r in rows}
    assert sorted(by_count) == list(range(1, 201)) and all(r["error"] is None for r in rows)
    assert by_count[200] <= 1.10 * by_count[20], (by_count[20], by_count[200])
