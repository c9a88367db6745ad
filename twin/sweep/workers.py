"""A campaign's local pool: worker processes that each run samples one after another, and the sample of a
worker that dies is run again.

``workers`` processes are forked from a fork server that imported the runner once (no MuJoCo state and
no threads in it, so a worker starts in milliseconds; ``spawn`` where there is no fork server, on
Windows). Each takes one sample at a time over its pipe, runs it (``twin.sweep.campaign.run_sample``) and
sends its row back. A worker that dies during a sample (SIGKILL, the kernel's OOM killer, a crash in a C
library) is replaced and its sample is run again, up to ``retries`` more times; then the sample's row is
an error naming how the worker ended (``worker died: killed by SIGKILL, 3 attempts``). Only pipes: nothing
here holds a semaphore, so a campaign killed outright leaves no resource-tracker warnings behind.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any

Task = tuple[Any, ...]
"""``run_sample``'s arguments: (scenario file, scenario mapping, index, seed, values, campaign folder)."""


def _context() -> Any:  # a forkserver or spawn context (BaseContext does not declare Process)
    if "forkserver" in multiprocessing.get_all_start_methods():
        server = multiprocessing.get_context("forkserver")
        server.set_forkserver_preload(["twin.run.runner"])  # imported once; each worker forks from it
        return server
    return multiprocessing.get_context("spawn")  # Windows


def _serve(conn: Connection, target: Callable[..., dict[str, Any]]) -> None:
    """A worker's life: run each task it is sent until it is sent None."""
    while (task := conn.recv()) is not None:
        conn.send(target(*task))


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection
    task: Task | None = None


def died(exitcode: int | None) -> str:
    """How a process ended, in words (a negative exit code is the signal that killed it)."""
    if exitcode is not None and exitcode < 0:
        return f"killed by {signal.Signals(-exitcode).name}"
    return f"exited with code {exitcode}"


def run_pool(
    todo: list[Task],
    workers: int,
    retries: int,
    target: Callable[..., dict[str, Any]],
    on_death: Callable[[Task, str], dict[str, Any]],
) -> Iterator[dict[str, Any]]:
    """Each task's row as it completes (module docstring); ``on_death(task, reason)`` is the row of a task
    whose workers died ``retries + 1`` times."""
    context = _context()
    queue: deque[Task] = deque(todo)
    deaths: dict[int, int] = {}
    pool: list[_Worker] = []

    def start() -> _Worker:
        parent, child = context.Pipe()
        process = context.Process(target=_serve, args=(child, target), daemon=True)
        process.start()
        child.close()
        return _Worker(process, parent)

    try:
        while queue or any(w.task is not None for w in pool):
            for w in pool:
                if w.task is None and queue:
                    w.task = queue.popleft()
                    w.conn.send(w.task)
            while queue and len(pool) < max(1, workers):
                pool.append(w := start())
                w.task = queue.popleft()
                w.conn.send(w.task)
            busy = [w for w in pool if w.task is not None]
            ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
            for w in busy:
                if w.conn in ready:
                    try:
                        row = w.conn.recv()
                    except (EOFError, OSError):  # died while sending: as dead as any other way
                        pass
                    else:
                        w.task = None
                        yield row
                        continue
                if w.process.sentinel in ready or w.conn in ready:
                    w.process.join()
                    task, reason = w.task, died(w.process.exitcode)
                    assert task is not None
                    pool.remove(w)
                    w.conn.close()
                    deaths[task[2]] = deaths.get(task[2], 0) + 1
                    if deaths[task[2]] > retries:
                        yield on_death(task, f"worker died: {reason}, {deaths[task[2]]} attempts")
                    else:
                        queue.appendleft(task)
    finally:
        for w in pool:
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in pool:
            w.process.join(timeout=5)
            if w.process.is_alive():
                w.process.kill()
                w.process.join()
            w.conn.close()
