"""The run log's tables (``twin.outputs.runlog``): a wide table's blocks come back as its named columns, and
a table read again after another flush has the new rows (the reader's cache keys on the parts)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from twin.outputs.runlog import RunLog, read_table, table_columns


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
