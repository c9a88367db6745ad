"""A run's plots drawn by a worker process started with the run (``twin run``, ``run_scenario(plots=True)``).

The worker (``python -m twin.outputs.plots.worker``) imports matplotlib and the plot modules while the run's
loop goes on, then waits for one line on its standard input: the run directory, sent when the logs close.
It draws ``twin.outputs.plots.figures.make_plots`` of the directory (the scenario and references from its
``scenario.yaml``, as ``twin plot RUN_DIR`` does) while the run computes its metrics, prints the files it
wrote as one JSON line and exits. An empty line (a run that wrote nothing to plot) ends it without drawing.
The figures are those ``twin plot`` draws from the same logs, byte for byte: the same code on the same files.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path


class PlotError(RuntimeError):
    """The plot worker failed: its exit status and the last line it wrote to standard error."""


class PlotWorker:
    """The worker process of one run: :meth:`start` it before the loop, :meth:`draw` the run once its logs
    close, :meth:`wait` for its figures."""

    def __init__(self) -> None:
        env = {**os.environ, "MPLBACKEND": os.environ.get("MPLBACKEND", "Agg")}
        self._proc = subprocess.Popen(
            [sys.executable, "-m", __name__],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )

    def draw(self, run_dir: Path) -> None:
        """Hand the worker the run directory whose logs have just closed (it starts drawing at once)."""
        self._close_input(f"{run_dir}\n")

    def _close_input(self, line: str) -> None:
        stdin, self._proc.stdin = self._proc.stdin, None  # closed: ``communicate`` must not flush it
        if stdin is not None:
            try:
                stdin.write(line)
                stdin.close()
            except BrokenPipeError:  # the worker died: ``wait`` reports how
                pass

    def wait(self) -> list[Path]:
        """The files the worker wrote; PlotError if it failed."""
        out, err = self._proc.communicate()
        if self._proc.returncode != 0:
            last = err.strip().splitlines()[-1] if err.strip() else "no message"
            raise PlotError(f"drawing the plots failed (plot worker exit status {self._proc.returncode}): {last}")
        return [Path(p) for p in json.loads(out.strip().splitlines()[-1])]

    def cancel(self) -> None:
        """End the worker without drawing (the run raised before its logs closed)."""
        self._close_input("\n")
        self._proc.communicate()


def draw(run_dir: Path) -> list[Path]:
    """Every plot of the run in ``run_dir`` from its logs and ``scenario.yaml`` (``ScenarioError`` if that
    file is not a valid scenario): the files written."""
    from twin.outputs.plots.figures import make_plots
    from twin.run.references import references
    from twin.scenario import load_scenario

    scn, _ = load_scenario(str(run_dir / "scenario.yaml"))
    return make_plots(run_dir, scn, references(scn))


def _main() -> None:
    import twin.outputs.plots.figures  # noqa: F401 - the imports that overlap the run's loop

    line = sys.stdin.readline().strip()
    print(json.dumps([str(p) for p in draw(Path(line))] if line else []))
    sys.stdout.flush()
    os._exit(0)  # no interpreter teardown: the run waits for this process to end (twin.cli.entry)


if __name__ == "__main__":
    _main()
