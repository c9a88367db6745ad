"""``twin export RUN --motive-csv FILE --quarc-mat FILE``: a run written as the lab writes it imports back
with the map and rows the export prints; a 120 Hz take (its Time column truncated to whole milliseconds,
as Motive 2.x writes it) gives frame times at frame / 120 and speeds equal to the simulated robot's within
0.5 %; a MAT v7.3 (HDF5) log written by hdf5storage reads as its v5 twin; bad requests exit 2, writing
nothing."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import table_columns
from twin.real.lab_export import quarc_matrix
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


@pytest.fixture(scope="module")
def run120(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The lab's ∞ at 120 Hz motion capture (a 1/1200 s physics step, so that 1/120 s is a whole number of
    them), 5 s, the lab's sensors, hidden hardware."""
    root = tmp_path_factory.mktemp("run120")
    raw = yaml.safe_load(Path("scenarios/ch3_exp1_infinity.yaml").read_text())
    raw.update(id="take120", seed=41, duration_s=5, hardware={"mass_kg": 12.2, "battery_v": 11.3})
    raw["timing"] = {**raw.get("timing", {}), "physics_dt_s": 1.0 / 1200}
    raw["mocap"] = {**raw.get("mocap", {}), "rate_hz": 120.0}
    (root / "s.yaml").write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(root / "s.yaml"))
    return run_scenario(scn, p, root / "runs", plots=False).run_dir


def _export_and_import(run: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> tuple[Path, Path]:
    take, mat = tmp_path / "take.csv", tmp_path / "robot.mat"
    assert main(["export", str(run), "--motive-csv", str(take), "--quarc-mat", str(mat)]) == EXIT_OK
    printed = capsys.readouterr().out
    maps = re.search(r"--map (.*)\)", printed).group(1).split()
    rows = re.search(r"--rows (.*)\)", printed).group(1).split()
    out = tmp_path / "imported"
    assert main(["import", str(take), str(mat), "--map", *maps, "--rows", *rows, "--out", str(out)]) == EXIT_OK
    return take, out


def test_a_120_hz_take_imports_at_frame_over_rate_with_true_speeds(
    run120: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    take, out = _export_and_import(run120, tmp_path, capsys)
    lines = take.read_text().splitlines()
    assert lines[0].startswith("Format Version,1.23,") and "Export Frame Rate,120.000000" in lines[0]
    assert [line.split(",")[1] for line in lines[8:11]] == ["0.008000", "0.016000", "0.025000"]  # truncated
    ref, got = table_columns(run120, "mocap", "leader"), table_columns(out, "mocap", "leader")
    np.testing.assert_array_equal(got["valid"], ref["valid"])
    np.testing.assert_allclose(got["t_capture"], np.arange(len(ref["t"])) / 120.0, rtol=0, atol=1e-12)
    ok = ref["valid"]
    np.testing.assert_allclose(got["x"][ok], ref["x"][ok], rtol=0, atol=1e-9)  # mm to 6 decimals
    truth, speeds = table_columns(run120, "truth", "leader"), table_columns(out, "truth", "leader")
    # the simulated robot's speed at each imported frame's exposure, against the speed the take implies
    v_true = np.interp(speeds["t"] + ref["t_capture"][0], truth["t"], truth["v"])
    moving = np.abs(v_true) > 0.05
    slope = float(np.sum(speeds["v"][moving] * v_true[moving]) / np.sum(v_true[moving] ** 2))
    assert slope == pytest.approx(1.0, abs=0.005), slope
    drive_ref, drive_got = table_columns(run120, "motors", "leader"), table_columns(out, "motors", "leader")
    np.testing.assert_allclose(drive_got["volts_left"][1:], drive_ref["volts_left"][1:-1], rtol=0, atol=1e-12)


def test_a_mat_v7_3_log_reads_as_its_v5_twin(run120: Path, tmp_path: Path) -> None:
    hdf5storage = pytest.importorskip("hdf5storage")
    from twin.real.formats.quarc_mat import read_quarc_mat

    matrix, fields = quarc_matrix(run120, "leader")
    rows = {"leader": {f: i + 1 for i, f in enumerate(fields)}}
    v73 = tmp_path / "log73.mat"
    hdf5storage.savemat(str(v73), {"data": matrix}, format="7.3", matlab_compatible=True)
    assert v73.read_bytes()[:19] == b"MATLAB 7.3 MAT-file"
    (track,) = read_quarc_mat(v73, rows)
    np.testing.assert_array_equal(track.t, matrix[0])
    for j, f in enumerate(fields):
        np.testing.assert_array_equal(track.signals[f], matrix[j + 1])


def test_an_export_that_cannot_be_written_exits_2_and_writes_nothing(
    run120: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    existing = tmp_path / "there.csv"
    existing.write_text("x")
    fresh = tmp_path / "new.mat"
    assert main(["export", str(run120), "--quarc-mat", str(fresh), "--motive-csv", str(existing)]) == EXIT_INVALID
    assert "there.csv: exists" in capsys.readouterr().err and not fresh.exists()
    assert main(["export", str(tmp_path), "--motive-csv", str(tmp_path / "a.csv")]) == EXIT_INVALID
    assert "not a run directory" in capsys.readouterr().err and not (tmp_path / "a.csv").exists()
    assert main(["export", str(run120)]) == EXIT_INVALID
    assert "name a file to write" in capsys.readouterr().err


def test_the_sample_in_examples_imports_as_the_sim_to_real_commands_give_it(tmp_path: Path) -> None:
    """``examples/lab/`` (``tools/make_lab_sample.py``): the import line of docs/sim_to_real.md, as pasted."""
    rows = [f"leader.{f}={i + 1}" for i, f in enumerate(("duty_left", "duty_right", "volts_left", "volts_right"))]
    rows += [f"leader.{f}={i + 5}" for i, f in enumerate(("current_left", "current_right"))]
    rows += [f"leader.{f}={i + 7}" for i, f in enumerate(("wheel_speed_left", "wheel_speed_right"))]
    lab = Path("examples/lab")
    out = tmp_path / "take1"
    args = ["import", str(lab / "take.csv"), str(lab / "robot.mat"), "--map", "leader=QGV1", "--out", str(out)]
    assert main([*args, "--rows", *rows]) == EXIT_OK
    mocap, motors = table_columns(out, "mocap", "leader"), table_columns(out, "motors", "leader")
    assert len(mocap["t"]) == 3000 and mocap["valid"].mean() > 0.95 and np.isfinite(motors["volts_left"][1:]).all()
    offset = yaml.safe_load((out / "source.json").read_text())["clock_offsets"]["robot.mat: data"]
    assert offset["method"] == "cross-correlation" and abs(offset["offset_s"]) < 0.05
