"""The plot worker (``twin.outputs.plots.worker``): a run's plots drawn by the worker are the files ``twin plot``
draws from the same logs, byte for byte, and a worker that fails says so in one line."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from twin.cli import main
from twin.outputs.plots.figures import make_plots
from twin.outputs.plots.worker import PlotError, PlotWorker
from twin.run.references import references
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def test_the_workers_plots_are_the_ones_twin_plot_draws(tmp_path: Path) -> None:
    scn, path = load_scenario("ch3_exp3_cluttered", {"duration_s": 2.0})
    run_dir = run_scenario(scn, path, tmp_path, plots=True).run_dir
    drawn = {p.name: p.read_bytes() for p in sorted((run_dir / "plots").glob("*.png"))}
    assert {"trajectory.png", "states.png", "motors.png", "formation.png"} <= set(drawn)
    shutil.rmtree(run_dir / "plots")
    assert main(["plot", str(run_dir)]) == 0
    assert {p.name: p.read_bytes() for p in sorted((run_dir / "plots").glob("*.png"))} == drawn
    # and the plots the run drew in its own process before there was a worker: from the scenario in memory,
    # not the run directory's scenario.yaml read back in another process
    shutil.rmtree(run_dir / "plots")
    make_plots(run_dir, scn, references(scn))
    assert {p.name: p.read_bytes() for p in sorted((run_dir / "plots").glob("*.png"))} == drawn


def test_a_worker_that_fails_raises_a_plot_error(tmp_path: Path) -> None:
    worker = PlotWorker()
    worker.draw(tmp_path / "not_a_run")
    with pytest.raises(PlotError, match="exit status 1"):
        worker.wait()
    cancelled = PlotWorker()
    cancelled.cancel()  # a run that raised before its logs closed: nothing drawn, no error
    assert cancelled._proc.returncode == 0
