"""Progress that tells the truth: the phases of a long command (simulate, metrics, plots, video frames,
encode, samples, fits…), each with its own bar on a terminal, and one line each on stderr without one, so
that the logs of CI and of campaigns show where the time went.

    progress = Progress("ch3_sim1_infinity")
    with progress.phase("simulate", total=30.0, unit="sim s") as bar:
        bar.update(0.05)        # never past the total (no "clamping frac" warning)

A phase's line when it ends (no terminal): ``ch3_sim1_infinity: simulate 30/30 sim s in 12.3 s``; a phase
left by an exception says ``stopped at``. :func:`phase` is the same for code that may have no progress
(``None``: nothing shown). Library noise (solver iteration tables that print to standard output) goes
through :func:`quiet`, shown only with ``--verbose`` (:data:`VERBOSE`, set by ``twin``'s command line).
"""

from __future__ import annotations

import contextlib
import io
import sys
import time
from collections.abc import Iterator
from typing import Any, TextIO

VERBOSE = False
"""``twin … --verbose``: libraries' own output is shown (``quiet`` does nothing)."""


class Phase:
    """One phase: a bar on a terminal, else a line at its end."""

    def __init__(self, label: str, name: str, total: float | None, unit: str, stream: TextIO) -> None:
        self.label, self.name, self.total, self.unit, self.stream = label, name, total, unit, stream
        self.done, self.start = 0.0, time.perf_counter()
        self.bar: Any = None
        if stream.isatty():
            from tqdm import tqdm

            fmt = "{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} " + unit + " [{elapsed}<{remaining}]"
            self.bar = tqdm(
                total=total,
                desc=f"{label}: {name}",
                unit=unit or "it",
                file=stream,
                leave=True,
                bar_format=fmt if total else "{desc} [{elapsed}]",
            )

    def update(self, n: float = 1.0) -> None:
        """``n`` more done (clamped to the total)."""
        self.set(self.done + n)

    def set(self, done: float) -> None:
        """``done`` so far (clamped to the total)."""
        self.done = min(done, self.total) if self.total is not None else done
        if self.bar is not None:
            self.bar.update(self.done - self.bar.n)  # tqdm redraws at most every mininterval

    def close(self, stopped: bool) -> None:
        wall = time.perf_counter() - self.start
        if self.bar is not None:
            self.bar.close()
            return
        if self.total:
            count = f" {'stopped at ' if stopped else ''}{self.done:.4g}/{self.total:.4g} {self.unit}"
        else:
            count = " (stopped)" if stopped else ""
        print(f"{self.label}: {self.name}{count} in {wall:.1f} s", file=self.stream, flush=True)


class Progress:
    """The phases of one command's work on ``label`` (module docstring)."""

    def __init__(self, label: str, stream: TextIO | None = None) -> None:
        self.label, self.stream = label, stream or sys.stderr

    @contextlib.contextmanager
    def phase(self, name: str, total: float | None = None, unit: str = "") -> Iterator[Phase]:
        p = Phase(self.label, name, total, unit, self.stream)
        try:
            yield p
        except BaseException:
            p.close(stopped=True)
            raise
        p.close(stopped=False)


class _Silent:
    def update(self, n: float = 1.0) -> None:
        pass

    def set(self, done: float) -> None:
        pass


@contextlib.contextmanager
def phase(progress: Progress | None, name: str, total: float | None = None, unit: str = "") -> Iterator[Any]:
    """``progress.phase(…)``, or a phase nobody sees when there is no progress."""
    if progress is None:
        yield _Silent()
        return
    with progress.phase(name, total, unit) as p:
        yield p


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """What libraries print to standard output inside, hidden unless :data:`VERBOSE`."""
    if VERBOSE:
        yield
        return
    with contextlib.redirect_stdout(io.StringIO()):
        yield
