"""Progress that tells the truth (``twin.outputs.progress``): a line per phase on stderr without a terminal (what
``twin run`` writes), bars that never run past their total on one, and library output hidden unless
``--verbose``."""

from __future__ import annotations

import io
import re
import warnings
from pathlib import Path

import pytest

from twin.cli import EXIT_OK, main
from twin.outputs import progress as progress_module
from twin.outputs.progress import Progress, quiet


def test_twin_run_without_a_terminal_writes_a_line_per_phase(tmp_path: Path, capsys) -> None:
    assert main(["run", "ch3_sim1_infinity", "--duration", "0.5", "--no-plots", "--out", str(tmp_path)]) == EXIT_OK
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2, lines
    assert re.fullmatch(r"ch3_sim1_infinity: simulate 0\.5/0\.5 sim s in \d+\.\d s", lines[0])
    assert re.fullmatch(r"ch3_sim1_infinity: metrics in \d+\.\d s", lines[1])


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_bar_is_clamped_to_its_total_and_a_phase_left_by_an_error_says_where_it_stopped() -> None:
    term, log = _Terminal(), io.StringIO()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # tqdm's "clamping frac to range [0, 1]" would raise here
        with Progress("x", term).phase("simulate", 1.0, "sim s") as bar:
            for _ in range(30):
                bar.update(0.05)  # 1.5 sim s of updates on a 1 s bar
            assert bar.done == 1.0
    assert "100%" in term.getvalue()
    with pytest.raises(RuntimeError), Progress("x", log).phase("simulate", 2.0, "sim s") as bar:
        bar.update(0.5)
        raise RuntimeError("diverged")
    assert re.fullmatch(r"x: simulate stopped at 0\.5/2 sim s in \d+\.\d s\n", log.getvalue())


def test_library_output_is_hidden_unless_verbose(capsys, monkeypatch) -> None:
    with quiet():
        print("   Iteration     Total nfev        Cost")
    assert capsys.readouterr().out == ""
    monkeypatch.setattr(progress_module, "VERBOSE", True)
    with quiet():
        print("   Iteration     Total nfev        Cost")
    assert "Iteration" in capsys.readouterr().out
