"""The run log: incremental Parquet tables and the JSON-lines event stream of a run directory.

Each table (``truth``, ``mocap``, ``control``, ``motors``, ``state``) is a Parquet *dataset directory*
(``truth.parquet/part-00000.parquet``, ...). Rows are buffered column-wise, in blocks (one row per
robot), and written as a new part every ``flush_rows`` rows or about every ``flush_interval_s`` of wall
time, whichever comes first. A part is written to a hidden temporary name and renamed, so a run killed
at any moment (even ``kill -9``) leaves only complete parts and ``pyarrow.parquet.read_table("truth.parquet")`` reads
everything logged up to the last flush. Events are appended to ``events.jsonl`` and flushed line by line.

The schema of every table is documented in ``docs/logs.md``.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

TABLES = ("truth", "mocap", "control", "motors", "state")
WIDE_TABLES = {"state": "s"}
"""Tables of one row per instant and many float columns, by name: their columns' prefix (:class:`WideTable`)."""

#: Columns of the tables logged at every motion-capture frame (one row per robot), in order.
FRAME_COLUMNS: dict[str, list[str]] = {
    "truth": ["x", "y", "z", "yaw", "vx", "vy", "v", "wz", "wheel_speed_left", "wheel_speed_right"],
    "motors": [
        "duty_left",
        "duty_right",
        "volts_left",
        "volts_right",
        "current_left",
        "current_right",
        "wheel_speed_left",
        "wheel_speed_right",
        "gamma_true_left",
        "gamma_true_right",
    ],
}


class Table:
    """A column-buffered table written as numbered Parquet parts in a dataset directory."""

    WRITE_OPTIONS: dict[str, Any] = {}
    """Keyword arguments of ``pyarrow.parquet.write_table`` for this kind of table."""

    def __init__(self, path: Path, flush_rows: int = 4000, flush_interval_s: float = 1.0) -> None:
        self.path = path
        self.path.mkdir(parents=True, exist_ok=True)
        self.flush_rows = flush_rows
        self.flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self._cols: dict[str, list[Any]] = {}
        self._sizes: list[int] = []
        self._rows = 0
        self._parts = 0
        self._tuples: list[tuple[Any, ...]] = []  # rows appended as tuples (``append_tuples``), columns ``_names``
        self._names: tuple[str, ...] = ()

    def append(self, block: dict[str, Any]) -> None:
        """Append a block of rows: each value is a scalar (broadcast) or a sequence of the block's length.

        Every block of a table must have the same keys in the same order (the first block fixes them).
        """
        n = next((len(v) for v in block.values() if isinstance(v, (np.ndarray, list, tuple))), 1)
        if not self._cols:
            self._cols = {k: [] for k in block}
        elif block.keys() != self._cols.keys():
            raise KeyError(f"{self.path.name}: columns {list(block)} differ from {list(self._cols)}")
        if self._names:
            raise KeyError(f"{self.path.name}: rows of this table are appended as tuples (append_tuples)")
        for k, v in block.items():
            self._cols[k].append(v)
        self._sizes.append(n)
        self._added(n)

    def append_tuples(self, columns: tuple[str, ...], rows: list[tuple[Any, ...]]) -> None:
        """Append rows given as tuples in the order of ``columns`` (the same for every call; no per-column lists
        on the hot path). The table is written exactly as if each row's values had been given to :meth:`append`."""
        if not self._names:
            if self._cols:
                raise KeyError(f"{self.path.name}: rows of this table are appended as blocks (append)")
            self._names = columns
        elif columns != self._names:
            raise KeyError(f"{self.path.name}: columns {list(columns)} differ from {list(self._names)}")
        self._tuples += rows
        self._added(len(rows))

    def _added(self, n: int) -> None:
        self._rows += n
        if self._rows >= self.flush_rows or time.monotonic() - self._last_flush > self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        self._last_flush = time.monotonic()
        if self._rows == 0:
            return
        table = self._arrow(np.asarray(self._sizes))
        final = self.path / f"part-{self._parts:05d}.parquet"
        tmp = self.path / f".{final.name}.tmp"  # hidden: dataset discovery skips it
        pq.write_table(table, tmp, **self.WRITE_OPTIONS)
        os.replace(tmp, final)
        self._parts += 1
        self._cols = {k: [] for k in self._cols}
        self._sizes = []
        self._tuples = []
        self._rows = 0

    def _arrow(self, sizes: np.ndarray) -> pa.Table:
        """The buffered blocks (or rows) as one Arrow table (``sizes``: each block's rows)."""
        if self._names:
            return _table({k: np.asarray(column) for k, column in zip(self._names, zip(*self._tuples), strict=True)})
        return _table({k: _column(v, sizes) for k, v in self._cols.items()})


def _table(columns: dict[str, np.ndarray]) -> pa.Table:
    return pa.table({k: arrow_array(v) for k, v in columns.items()})


def arrow_array(values: np.ndarray) -> pa.Array:
    """A 1-D numpy column as the Arrow array ``pyarrow.array`` makes of it, for the dtypes the logs hold (float,
    integer, bool, str: no nulls), built from its buffers with ``pyarrow.Array.from_buffers``. ``pyarrow.array``'s
    first call imports pandas where it is installed (0.25–0.4 s, to check for pandas objects), which a run's
    logs never hold; any other dtype goes to ``pyarrow.array``."""
    values = np.ascontiguousarray(values)
    n, kind = len(values), values.dtype.kind
    if kind in "fiu" and values.dtype.byteorder in "=|":
        return pa.Array.from_buffers(pa.from_numpy_dtype(values.dtype), n, [None, pa.py_buffer(values)])
    if kind == "b":
        return pa.Array.from_buffers(pa.bool_(), n, [None, pa.py_buffer(np.packbits(values, bitorder="little"))])
    if kind == "U":
        encoded = [s.encode() for s in values.tolist()]
        offsets = np.zeros(n + 1, dtype=np.int32)
        np.cumsum([len(b) for b in encoded], out=offsets[1:])
        return pa.Array.from_buffers(pa.string(), n, [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(encoded))])
    return pa.array(values)


def _column(values: list[Any], sizes: np.ndarray) -> np.ndarray:
    """One column from its per-block values: scalars are repeated over their block's rows."""
    if not any(isinstance(v, (np.ndarray, list, tuple)) for v in values):
        col = np.asarray(values)
        return col if np.all(sizes == 1) else np.repeat(col, sizes)
    arrays = [np.asarray(v) for v in values]
    if all(a.ndim == 1 for a in arrays):
        return np.concatenate(arrays)
    return np.concatenate([np.broadcast_to(a, (n,)) for a, n in zip(arrays, sizes)])


class FrameTable(Table):
    """A table of fixed float columns sampled for every robot at once (truth, motors at 100 Hz).

    ``append_frames(t, values)`` takes K frames of an (N, C) array each: no per-row Python objects on the
    hot path. With ``decode`` the frames are raw records (K, N, W) and ``decode`` of all the frames buffered
    (M, N, W) gives the columns by name at the flush: the arithmetic of a second of frames in one call each.
    Written exactly like :class:`Table` (same parts, same reader).
    """

    def __init__(
        self,
        path: Path,
        robots: list[str],
        columns: list[str],
        flush_rows: int = 4000,
        flush_interval_s: float = 1.0,
        decode: Decode | None = None,
    ) -> None:
        super().__init__(path, flush_rows, flush_interval_s)
        self.robots = np.asarray(robots)
        self.columns = list(columns)
        self.decode = decode

    def append_frames(self, t: np.ndarray, values: np.ndarray) -> None:
        """Append K frames: times (K,) [s] and values (K, N, C) in the order of ``columns`` (or raw records,
        with ``decode``); one row per frame and robot, frame-major; the columns are built at the flush."""
        self.append({"t": t, "values": values})  # one row per frame and robot: ``_added`` counts them

    def _added(self, n: int) -> None:
        super()._added(n * len(self.robots))

    def _arrow(self, sizes: np.ndarray) -> pa.Table:
        frames = np.concatenate(self._cols["values"])
        if self.decode is None:
            values = frames.reshape(-1, len(self.columns))
            columns = {c: values[:, j] for j, c in enumerate(self.columns)}
        else:
            named = self.decode(frames)
            columns = {c: named[c].reshape(-1) for c in self.columns}
        robots = np.tile(self.robots, len(frames))
        return _table({"t": np.repeat(np.concatenate(self._cols["t"]), len(self.robots)), "robot": robots, **columns})


Decode = Callable[[np.ndarray], dict[str, np.ndarray]]
"""Raw frame records (M, N, W) → named columns (M, N) (:class:`FrameTable`)."""


class WideTable(Table):
    """A table of ``t`` and many float columns ``<prefix>000``, ``<prefix>001``, … (the scene's state: one
    per ``qpos`` entry), appended as (K, C) blocks: one array per block on the hot path, not C columns.
    Written without per-column dictionaries and statistics (real numbers, read whole by the renderer: they
    would only cost; 40 % of a flush of 1700 columns, measured)."""

    WRITE_OPTIONS = {"use_dictionary": False, "write_statistics": False}

    def __init__(self, path: Path, prefix: str, flush_rows: int = 4000, flush_interval_s: float = 1.0) -> None:
        super().__init__(path, flush_rows, flush_interval_s)
        self.prefix = prefix

    def append_rows(self, t: np.ndarray, values: np.ndarray) -> None:
        """Append K rows: times (K,) [s] and values (K, C)."""
        self.append({"t": t, "values": values})

    def _arrow(self, sizes: np.ndarray) -> pa.Table:
        values = np.concatenate(self._cols["values"])
        columns = {f"{self.prefix}{j:03d}": values[:, j] for j in range(values.shape[1])}
        return _table({"t": np.concatenate(self._cols["t"]), **columns})


class EventLog:
    """``events.jsonl``: one JSON object per line with ``t`` (simulated s) and ``type``."""

    def __init__(self, path: Path) -> None:
        self._f = path.open("w", encoding="utf-8")
        self.counts: Counter[str] = Counter()

    def emit(self, t: float, type_: str, **fields: Any) -> None:
        rec = {"t": round(float(t), 9), "type": type_, **{k: _jsonable(v) for k, v in fields.items()}}
        self._f.write(json.dumps(rec, sort_keys=False) + "\n")
        self._f.flush()
        self.counts[type_] += 1

    def close(self) -> None:
        self._f.close()


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    return v


class RunLog:
    """All tables and the event stream of one run directory."""

    def __init__(
        self,
        run_dir: Path,
        robots: list[str],
        frame_columns: dict[str, list[str]],
        flush_rows: int = 4000,
        flush_interval_s: float = 1.0,
        decode: Decode | None = None,
    ) -> None:
        """``frame_columns`` names the tables written frame-wise (:class:`FrameTable`) and their columns,
        ``decode`` the function that gives them from raw frame records (None: frames are the columns)."""
        self.run_dir = run_dir
        self._flush = (flush_rows, flush_interval_s)
        self.tables: dict[str, Table] = {}
        for name in TABLES:
            path = run_dir / f"{name}.parquet"
            if name in frame_columns:
                self.tables[name] = FrameTable(path, robots, frame_columns[name], flush_rows, flush_interval_s, decode)
            elif name in WIDE_TABLES:
                self.tables[name] = WideTable(path, WIDE_TABLES[name], flush_rows, flush_interval_s)
            else:
                self.tables[name] = Table(path, flush_rows, flush_interval_s)
        self.events = EventLog(run_dir / "events.jsonl")

    def append_frames(self, table: str, t: np.ndarray, values: np.ndarray) -> None:
        frames = self.tables[table]
        if not isinstance(frames, FrameTable):
            raise KeyError(f"{table} is not a frame table")
        frames.append_frames(t, values)

    def append_rows(self, table: str, t: np.ndarray, values: np.ndarray) -> None:
        rows = self.tables[table]
        if not isinstance(rows, WideTable):
            raise KeyError(f"{table} is not a wide table")
        rows.append_rows(t, values)

    def append(self, table: str, block: dict[str, Any]) -> None:
        """Append rows to ``table``; a table other than the run's own (``TABLES``) is created on first use
        (``commands``, a served run's received commands)."""
        if table not in self.tables:
            self.tables[table] = Table(self.run_dir / f"{table}.parquet", *self._flush)
        self.tables[table].append(block)

    def append_row_tuples(self, table: str, columns: tuple[str, ...], rows: list[tuple[Any, ...]]) -> None:
        """Append rows given as tuples (``Table.append_tuples``) to one of the run's tables."""
        if rows:
            self.tables[table].append_tuples(columns, rows)

    def event(self, t: float, type_: str, **fields: Any) -> None:
        self.events.emit(t, type_, **fields)

    def flush(self) -> None:
        for t in self.tables.values():
            t.flush()

    def close(self) -> None:
        self.flush()
        self.events.close()


def read_table(run_dir: Path, name: str) -> pa.Table:
    """Read a table of a (finished or killed) run; an empty table if nothing was flushed. The metrics and
    plots read a table once per robot: the same parts are read from disk once (:func:`_read_parts`)."""
    read = _read(run_dir, name)
    return pa.table({}) if read is None else read.table


def _read(run_dir: Path, name: str) -> _Read | None:
    path = Path(run_dir) / f"{name}.parquet"
    parts = sorted(path.glob("part-*.parquet")) if path.exists() else []
    if not parts:
        return None
    return _read_parts(path.resolve(), tuple((p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in parts))


class _Read:
    """A table as read (Arrow, immutable) and, made on first use, its numpy columns (read-only: shared by every
    caller) and each robot's rows."""

    def __init__(self, table: pa.Table) -> None:
        self.table = table
        self._columns: dict[str, np.ndarray] | None = None
        self._rows: dict[str, np.ndarray] | None = None

    def columns(self) -> dict[str, np.ndarray]:
        if self._columns is None:
            self._columns = {c: numpy_column(self.table[c]) for c in self.table.column_names}
            for values in self._columns.values():
                values.flags.writeable = False
        return self._columns

    def rows(self, robot: str) -> np.ndarray:
        """Indices of ``robot``'s rows, in table order."""
        if self._rows is None:
            robots = self.columns()["robot"]
            order = np.argsort(robots, kind="stable")  # each robot's rows stay in table order
            names, starts = np.unique(robots[order], return_index=True)
            self._rows = dict(zip(names.tolist(), np.split(order, starts[1:]), strict=True))
        return self._rows.get(robot, np.zeros(0, dtype=np.intp))


@functools.lru_cache(maxsize=4)
def _read_parts(path: Path, parts: tuple[tuple[str, int, int], ...]) -> _Read:
    """The dataset at ``path``, its parts read in name order (``pyarrow.parquet.read_table`` of the folder reads
    the same rows; its dataset module imports pandas, :func:`arrow_array`), cached on the parts' names, sizes
    and modification times (a part written or replaced since is another key; Arrow tables are immutable, so
    sharing one is safe)."""
    parts_read = [pq.ParquetFile(path / name).read() for name, _, _ in parts]
    return _Read(pa.concat_tables(parts_read, promote_options="default"))


def table_columns(run_dir: Path, name: str, robot: str | None = None) -> dict[str, np.ndarray]:
    """A table of a run as numpy columns (strings as objects; the whole table's are read-only), optionally only
    the rows of one robot (new arrays)."""
    read = _read(run_dir, name)
    if read is None:
        return {}
    columns = read.columns()
    if robot is None or not read.table.num_rows:
        return dict(columns)
    rows = read.rows(robot)
    return {c: v[rows] for c, v in columns.items()}


def table_robots(run_dir: Path, name: str) -> list[str]:
    """The robots a table of a run has rows of, in the order of their first rows (none: no such table)."""
    columns = table_columns(run_dir, name)
    return list(dict.fromkeys(columns["robot"].tolist())) if columns else []


def numpy_column(column: pa.ChunkedArray) -> np.ndarray:
    """An Arrow column as ``to_numpy(zero_copy_only=False)`` gives it (numbers and bools as their dtype, strings
    as objects), read from its buffers for the null-free columns the logs hold (``to_numpy`` imports pandas
    where it is installed, :func:`arrow_array`); any other goes to ``to_numpy``."""
    kind = column.type
    plain = pa.types.is_floating(kind) or pa.types.is_integer(kind) or kind in _BOOL_STR
    if column.null_count or not plain or not column.num_chunks:
        return column.to_numpy(zero_copy_only=False)
    if pa.types.is_string(kind):
        return np.array(column.to_pylist(), dtype=object)
    if pa.types.is_boolean(kind):
        chunks = [
            np.unpackbits(np.frombuffer(c.buffers()[1], np.uint8), bitorder="little")[c.offset : c.offset + len(c)]
            for c in column.chunks
        ]
        return np.concatenate(chunks).astype(bool)
    return np.concatenate([np.from_dlpack(c) for c in column.chunks])


_BOOL_STR = (pa.bool_(), pa.string())


def read_events(run_dir: Path) -> list[dict[str, Any]]:
    path = Path(run_dir) / "events.jsonl"
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        if line.strip():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:  # the last line of a killed run may be cut
                break
    return out
