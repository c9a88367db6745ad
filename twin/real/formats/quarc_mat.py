"""MAT files written by QUARC's To Host File (or To File) blocks → drive tracks.

Such a file holds one matrix whose row 0 is the time [s] and whose every other row is one signal, one
column per sample (the block's "Array" layout), in MAT version 4 or 5 (``scipy.io.loadmat`` reads both)
or 7.3, as Simulink writes large logs: an HDF5 file (``h5py``, the ``mat73`` extra) whose datasets hold
the variables column-major, so a matrix reads transposed and is turned back (``MATLAB_class`` double or
single; MATLAB's own ``#refs#`` and ``#subsystem#`` groups are skipped). Which row is which is the lab
model's wiring, so it is given: ``rows`` maps a robot to ``{field: row}``, the fields of
:data:`~twin.real.formats.tracks.DRIVE_FIELDS` (duty in [−1, 1], encoder counts, wheel speed [rad/s],
volts [V], current [A]).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.io

from twin.real.formats.tracks import DRIVE_FIELDS, DriveTrack, LogFormatError


def read_quarc_mat(path: Path, rows: dict[str, dict[str, int]], variable: str | None = None) -> list[DriveTrack]:
    """One drive track per robot of ``rows`` from the file's matrix ``variable`` (default: its only one)."""
    if not rows:
        raise LogFormatError(path, "rows", "no mapping: say which rows hold what (--rows ROBOT.FIELD=ROW)")
    try:
        content = scipy.io.loadmat(path)
    except NotImplementedError:  # v7.3: HDF5
        content = _read_v73(path)
    except (ValueError, TypeError, OSError) as e:
        raise LogFormatError(path, "header", f"not a MAT v4/v5/v7.3 file ({e})") from None
    matrices = {k: v for k, v in content.items() if not k.startswith("__") and getattr(v, "ndim", 0) == 2}
    if variable is None:
        if len(matrices) != 1:
            raise LogFormatError(path, "variable", f"{sorted(matrices)}: name the one to read (--mat-variable)")
        variable = next(iter(matrices))
    if variable not in matrices:
        raise LogFormatError(path, f"variable {variable!r}", f"not in the file (it has {sorted(matrices)})")
    m = np.asarray(matrices[variable], dtype=float)
    if m.shape[0] < 2:
        raise LogFormatError(path, f"variable {variable!r}", f"shape {m.shape}: expected time in row 0, signals below")
    t = m[0]
    bad = np.flatnonzero(~np.isfinite(t) | (np.diff(t, prepend=-np.inf) <= 0))
    if bad.size:
        raise LogFormatError(path, f"{variable}[0, {bad[0]}] (time)", f"value {float(t[bad[0]])!r} is not increasing")
    tracks = []
    for robot, fields in rows.items():
        signals = {}
        for field, row in fields.items():
            where = f"rows {robot}.{field}"
            if field not in DRIVE_FIELDS:
                raise LogFormatError(path, where, f"unknown field {field!r}: expected one of {list(DRIVE_FIELDS)}")
            if not 1 <= row < m.shape[0]:
                raise LogFormatError(path, where, f"row {row} is not a signal row (1 … {m.shape[0] - 1})")
            values = m[row]
            bad = np.flatnonzero(~np.isfinite(values) | ((np.abs(values) > 1.0 + 1e-9) & field.startswith("duty")))
            if bad.size:
                v = float(values[bad[0]])
                problem = "is outside the duty range [-1, 1]" if np.isfinite(v) else "is not finite"
                raise LogFormatError(path, f"{variable}[{row}, {bad[0]}] ({robot}.{field})", f"value {v!r} {problem}")
            signals[field] = values
        tracks.append(DriveTrack(robot, t, signals, f"{path.name}: {variable}"))
    return tracks


def _read_v73(path: Path) -> dict[str, np.ndarray]:
    """The numeric 2-D variables of a MAT v7.3 (HDF5) file, in MATLAB's row × column order."""
    try:
        import h5py
    except ImportError:
        raise LogFormatError(path, "header", "MAT v7.3 (HDF5) needs h5py: pip install -e '.[mat73]'") from None
    out: dict[str, np.ndarray] = {}
    try:
        with h5py.File(path, "r") as f:
            for name, item in f.items():
                if name.startswith("#") or not isinstance(item, h5py.Dataset):
                    continue
                kind = item.attrs.get("MATLAB_class", b"")
                kind = kind.decode() if isinstance(kind, bytes) else str(kind)
                if kind in ("double", "single") and item.ndim == 2:
                    out[name] = np.asarray(item, dtype=float).T
    except OSError as e:
        raise LogFormatError(path, "header", f"not a MAT v7.3 (HDF5) file ({e})") from None
    return out
