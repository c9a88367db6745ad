"""``twin import`` on damaged lab files: Hypothesis mutations (truncated, bytes flipped, a column dropped) of a
valid Motive CSV take, a QUARC MAT drive log and MCAP pose streams (ROS 2 CDR and Foxglove JSON). Every
import exits 2 with one line naming the file and writes nothing, or imports poses equal to the undamaged
file's wherever the damage did not reach (a flipped digit is another valid number: no reader can tell)."""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

from .lab_files import quarc_drive_matrix, write_foxglove_json_poses, write_mat_v4, write_motive_csv, write_ros2_poses

BODY, TOPIC = "QGV_L", "/optitrack/leader"
ROWS = ["leader.duty_left=1", "leader.duty_right=2", "leader.encoder_left=3", "leader.encoder_right=4"]
SETTINGS = settings(max_examples=60, print_blob=False, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    """The lab's ∞ run, 2 s, written as the lab's tools write it."""
    root = tmp_path_factory.mktemp("fuzz")
    scn, p = load_scenario("ch3_exp1_infinity", {"duration_s": 2.0})
    run = run_scenario(scn, p, root / "runs", plots=False).run_dir
    write_motive_csv(run, root / "take.csv", {"leader": BODY})
    write_mat_v4(root / "drive.mat", {"qgv_log": quarc_drive_matrix(run, "leader", 0.0)})
    m = table_columns(run, "mocap", "leader")
    ok = m["valid"]
    write_ros2_poses(root / "ros.mcap", TOPIC, m["t_capture"][ok], m["x"][ok], m["y"][ok], m["yaw"][ok])
    write_foxglove_json_poses(root / "fox.mcap", TOPIC, m["t_capture"][ok], m["x"][ok], m["y"][ok], m["yaw"][ok])
    return {name: (root / name).read_bytes() for name in ("take.csv", "drive.mat", "ros.mcap", "fox.mcap")}


def _import(folder: Path, contents: dict[str, bytes]) -> tuple[int, str, Path]:
    """``twin import`` of the files (written into ``folder``) with the options their kind needs."""
    paths = []
    for name, data in contents.items():
        (folder / name).write_bytes(data)
        paths.append(str(folder / name))
    if "take.csv" in contents:
        args = [*paths, "--map", f"leader={BODY}"]
    else:
        args = [*paths, "--map", f"leader={TOPIC}"]
    if "drive.mat" in contents:
        args += ["--rows", *ROWS, "--clock-offset", "0"]
    out, err = folder / "imported", io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["import", *args, "--out", str(out)])
    return code, err.getvalue(), out


def _poses(run: Path) -> dict[float, tuple[float, float, float]]:
    """Valid poses by the log's own time (the run's t from the import's time origin)."""
    c = table_columns(run, "mocap", "leader")
    t0 = json.loads((run / "source.json").read_text())["time_origin_s"]
    rows = zip(c["t"], c["x"], c["y"], c["yaw"], c["valid"])
    return {round(float(t) + t0, 6): (x, y, yaw) for t, x, y, yaw, v in rows if v}


@st.composite
def damage(draw: st.DrawFn, data: bytes, columns: bool) -> tuple[bytes, int]:
    """(damaged bytes, offset from which the damage may have changed what a reader reads)."""
    kinds = ["truncate", "flip"] + (["drop_column"] if columns else [])
    kind = draw(st.sampled_from(kinds))
    event(f"damage: {kind}")
    if kind == "truncate":
        cut = draw(st.integers(0, len(data) - 1))
        return data[:cut], cut
    if kind == "flip":
        where = sorted(draw(st.lists(st.integers(0, len(data) - 1), min_size=1, max_size=4, unique=True)))
        out = bytearray(data)
        for i in where:
            out[i] ^= draw(st.integers(1, 255))
        return bytes(out), where[0]
    lines = data.decode().split("\r\n")
    width = len(lines[3].split(","))  # the Type row
    drop = draw(st.integers(0, width - 1))
    cut = [",".join(c for k, c in enumerate(line.split(",")) if k != drop) if "," in line else line for line in lines]
    return "\r\n".join(cut).encode(), 0


_REFERENCES: dict[tuple[str, ...], dict[float, tuple[float, float, float]]] = {}


def _reference(files: dict[str, bytes], names: tuple[str, ...]) -> dict[float, tuple[float, float, float]]:
    """The poses of the undamaged files' import (once per set of files)."""
    if names not in _REFERENCES:
        with tempfile.TemporaryDirectory() as tmp:
            code, err, out = _import(Path(tmp), {k: files[k] for k in names})
            assert code == EXIT_OK, err
            _REFERENCES[names] = _poses(out)
    return _REFERENCES[names]


def _check(files: dict[str, bytes], mutated: str, damaged: bytes, offset: int, others: tuple[str, ...]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        reference = _reference(files, (mutated, *others))
        (folder / "damaged").mkdir()
        code, err, out = _import(folder / "damaged", {mutated: damaged} | {k: files[k] for k in others})
        event(f"exit {code}")
        assert code in (EXIT_OK, EXIT_INVALID), err
        if code == EXIT_INVALID:
            lines = err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
            assert mutated in lines[0], lines[0]
            assert sorted(p.name for p in (folder / "damaged").iterdir()) == sorted([mutated, *others])
            return
        got = _poses(out)
        if mutated.endswith(".csv"):  # a text line: the frames before the damaged line are intact
            intact = damaged[:offset].count(b"\r\n") - 7  # the metadata, blank and five header lines
            keep = sorted(reference)[: max(0, intact)]
        elif mutated.endswith(".mat"):  # poses come from the take alone
            keep = sorted(reference)
        else:
            keep = []  # records are binary: what was read must still be what was written, or refused
        assert all(got.get(t) == reference[t] for t in keep)
        assert all(
            np.allclose(got[t], reference[t], atol=1e-9) for t in got if t in reference and mutated.endswith(".mcap")
        )


def _fuzz(name: str, others: tuple[str, ...] = (), columns: bool = False) -> Callable[..., None]:
    @SETTINGS
    @given(st.data())
    def test(files: dict[str, bytes], data: st.DataObject) -> None:
        damaged, offset = data.draw(damage(files[name], columns))
        _check(files, name, damaged, offset, others)

    return test


test_a_damaged_motive_take_is_refused_in_one_line_or_read_where_intact = _fuzz("take.csv", columns=True)
test_a_damaged_quarc_mat_is_refused_in_one_line_or_leaves_the_poses_intact = _fuzz("drive.mat", ("take.csv",))
test_a_damaged_ros2_mcap_is_refused_in_one_line_or_read_as_written = _fuzz("ros.mcap")
test_a_damaged_foxglove_mcap_is_refused_in_one_line_or_read_as_written = _fuzz("fox.mcap")
