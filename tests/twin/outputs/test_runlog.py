"""The run log's tables (``twin.outputs.runlog``): a wide table's blocks come back as its named columns, a
table read again after another flush has the new rows (the reader's cache keys on the parts), and a run's
tables are written and read as pyarrow itself would, without pandas."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa

from twin.outputs.runlog import RunLog, arrow_array, read_table, table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def test_a_wide_tables_blocks_are_its_columns(tmp_path: Path) -> None:
    log = RunLog(tmp_path, ["leader"], {})
    values = np.arange(5 * 1200, dtype=float).reshape(5, 1200)
    log.append_rows("state", np.array([0.0, 0.01]), values[:2])
    log.append_rows("state", np.array([0.02, 0.03, 0.04]), values[2:])
    log.close()
    state = table_columns(tmp_path, "state")
    assert list(state)[:3] == ["t", "s000", "s001"] and len(state) == 1201
    np.testing.assert_array_equal(state["t"], [0.0, 0.01, 0.02, 0.03, 0.04])
    np.testing.assert_array_equal(np.column_stack([state[f"s{j:03d}"] for j in range(1200)]), values)


def test_a_table_read_again_after_a_flush_has_the_new_rows(tmp_path: Path) -> None:
    log = RunLog(tmp_path, ["leader", "f1"], {})
    log.append("mocap", {"t": [0.0, 0.0], "robot": ["leader", "f1"], "x": [1.0, 2.0]})
    log.flush()
    assert read_table(tmp_path, "mocap").num_rows == 2
    assert read_table(tmp_path, "mocap") is read_table(tmp_path, "mocap"), "unchanged parts are read once"
    log.append("mocap", {"t": [0.01, 0.01], "robot": ["leader", "f1"], "x": [1.5, 2.5]})
    log.close()
    np.testing.assert_array_equal(table_columns(tmp_path, "mocap", "f1")["x"], [2.0, 2.5])
    assert read_table(tmp_path, "nothing").num_rows == 0


_SAME_AS_PYARROW = """
import sys, numpy as np
from twin.outputs.runlog import TABLES, table_columns
run_dir, robots = sys.argv[1], sys.argv[2:]
ours = {(t, r): table_columns(run_dir, t, r) for t in TABLES for r in ([None] if t == "state" else [None, *robots])}
assert "pandas" not in sys.modules, "reading a run imported pandas"
import pyarrow.compute as pc, pyarrow.parquet as pq
for (name, robot), columns in ours.items():
    table = pq.read_table(f"{run_dir}/{name}.parquet")
    if robot is not None:
        table = table.filter(pc.equal(table["robot"], robot))
    theirs = {c: table[c].to_numpy(zero_copy_only=False) for c in table.column_names}
    assert list(columns) == list(theirs), name
    for c, a in columns.items():
        b = theirs[c]
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), (name, c)
print(len(ours))
"""


def test_a_runs_logs_are_written_and_read_as_pyarrow_does_without_importing_pandas(tmp_path: Path) -> None:
    """A lab team's run (three robots, FDD, strings, bools, ints, NaN): every table read back by ``table_columns``
    (whole and per robot) equals pyarrow's own dataset reader and ``to_numpy``, in a process that never imports
    pandas (0.25–0.4 s of a run's start where pandas is installed)."""
    scn, path = load_scenario("ch4_exp1_severe", {"duration_s": 1.0})
    run_scenario(scn, path, tmp_path, plots=False)
    code = [sys.executable, "-c", _SAME_AS_PYARROW, str(tmp_path / scn.id), *scn.robot_names]
    proc = subprocess.run(code, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) == 4 * (1 + len(scn.robot_names)) + 1


def test_columns_become_the_arrays_pyarrow_makes_of_them() -> None:
    cases = [
        np.array([1.5, np.nan, -np.inf]),
        np.arange(7),
        np.arange(3, dtype=np.int32),
        np.arange(10.0)[::3],
        np.array([True, False, True] * 5),
        np.array(["leader", "f1", "ü"]),
        np.zeros(0),
        np.zeros(0, dtype="<U1"),
    ]
    for values in cases:
        ours, theirs = arrow_array(values), pa.array(values)
        ours.validate(full=True)
        assert ours.type == theirs.type and ours.null_count == 0
        a, b = ours.to_numpy(zero_copy_only=False), theirs.to_numpy(zero_copy_only=False)
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
