"""``twin import`` on real Motive exports from public repositories (``tests/data/real/sources.json``:
versions 1.21 and 1.24, 120 and 240 Hz, metres and millimetres, quaternions and Euler angles): every pose
equals this test's own parse of the file (pandas, the columns read off the header by hand, the axis map
and yaw written out here), the frame times are frame / export rate, and the speeds match the positions'
central differences over the true frame period within 0.5 %."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import table_columns

from .external import SOURCES, motive_take

TAKES = {e["file"]: e for e in SOURCES["motive"]}
SCALE = {"Meters": 1.0, "Millimeters": 0.001}


def _own_parse(path: Path, entry: dict) -> dict[str, np.ndarray]:
    """Frames, twin-frame positions and yaw of the file's body, without the importer's code."""
    cols = entry["columns"]
    raw = pd.read_csv(path, skiprows=entry["first_data_line"] - 1, header=None, encoding_errors="replace")
    frame = raw[0].to_numpy(float)
    pos = raw[cols["position"]].to_numpy(float) * SCALE[entry["units"]]
    rot = raw[cols["rotation"]].to_numpy(float)
    if entry["rotation"] == "Quaternion":
        qx, qy, qz, qw = (rot / np.linalg.norm(rot, axis=1, keepdims=True)).T  # written to 6 decimals
        r00, r20 = 1 - 2 * (qy**2 + qz**2), 2 * (qx * qz - qy * qw)
        alive = np.linalg.norm(np.nan_to_num(rot), axis=1) > 0.5
    else:  # XYZ about the moving axes: R = Rx(a) Ry(b) Rz(c)
        a, b, c = np.radians(rot).T
        r00, r20 = np.cos(b) * np.cos(c), np.sin(a) * np.sin(c) - np.cos(a) * np.sin(b) * np.cos(c)
        alive = np.ones(len(frame), bool)
    valid = np.isfinite(pos).all(axis=1) & np.isfinite(rot).all(axis=1) & alive
    valid &= ~(np.all(pos == 0, axis=1) & np.all(rot[:, :3] == 0, axis=1))  # Motive 3: not yet tracked
    # Motive is Y-up: the twin's (x, y, z) = (X, −Z, Y); its R = P R_M Pᵀ has R00 = R_M00, R10 = −R_M20
    out = {"frame": frame, "x": pos[:, 0], "y": -pos[:, 2], "z": pos[:, 1], "yaw": np.arctan2(-r20, r00)}
    out["valid"] = valid
    if "mean_error" in cols:
        out["mean_error"] = raw[cols["mean_error"]].to_numpy(float) * SCALE[entry["units"]]
    return out


@pytest.fixture(scope="module", params=sorted(TAKES))
def imported(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, Path]:
    entry = TAKES[request.param]
    take = motive_take(entry)
    out = tmp_path_factory.mktemp("real") / "run"
    (body, robot), *_ = entry["bodies"].items()
    assert main(["import", str(take), "--map", f"{robot}={body}", "--out", str(out)]) == EXIT_OK
    return entry, take, out


def test_every_pose_equals_an_independent_parse_at_frame_over_rate(imported: tuple[dict, Path, Path]) -> None:
    entry, take, out = imported
    own = _own_parse(take, entry)
    robot = next(iter(entry["bodies"].values()))
    got = table_columns(out, "mocap", robot)
    np.testing.assert_array_equal(got["valid"], own["valid"])
    t = own["frame"] / entry["rate_hz"]
    np.testing.assert_allclose(got["t_capture"], t - t[0], rtol=0, atol=1e-12)
    ok = own["valid"]
    for k in ("x", "y", "z"):
        np.testing.assert_allclose(got[k][ok], own[k][ok], rtol=0, atol=1e-12)
    assert np.abs(np.angle(np.exp(1j * (got["yaw"][ok] - own["yaw"][ok])))).max() < 1e-9
    if "mean_error" in own:  # 1.21 calls it 'Error Per Marker'
        np.testing.assert_allclose(got["mean_error_m"][ok], own["mean_error"][ok], rtol=0, atol=1e-15)
        assert np.isfinite(got["mean_error_m"][ok]).all()


def test_speeds_match_the_positions_over_the_true_frame_period(imported: tuple[dict, Path, Path]) -> None:
    entry, _, out = imported
    robot = next(iter(entry["bodies"].values()))
    mocap, truth = table_columns(out, "mocap", robot), table_columns(out, "truth", robot)
    valid = mocap["valid"]
    k = np.flatnonzero(valid[1:-1] & valid[:-2] & valid[2:]) + 1  # both neighbours captured
    period = 1.0 / entry["rate_hz"]
    fd = np.column_stack([(mocap[a][k + 1] - mocap[a][k - 1]) / (2 * period) for a in ("x", "y")])
    row = {round(ti, 9): i for i, ti in enumerate(truth["t"])}
    idx = [row[round(ti, 9)] for ti in mocap["t"][k]]
    v = np.column_stack([truth["vx"][idx], truth["vy"][idx]])
    if not entry["moving"]:
        assert np.hypot(*v.T).max() < 0.01 and np.hypot(*fd.T).max() < 0.05  # at rest, within its noise
        return
    slope = float(np.sum(fd * v) / np.sum(v * v))  # fd = slope·v + noise
    assert slope == pytest.approx(1.0, abs=0.005), slope
    speed = np.hypot(*v.T)
    assert speed.max() > 0.3  # the body moved: the check has something to check


def test_a_frame_rate_the_time_column_contradicts_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """A copy of a real take whose header claims 100 Hz (the only cell changed): its frames would be
    10 ms apart, its Time column says 8.3 ms."""
    entry = TAKES["gliderstudio_V4_throw_003.csv"]
    text = motive_take(entry).read_text()
    wrong = tmp_path / "wrong_rate.csv"
    wrong.write_text(text.replace("Export Frame Rate,120.000000", "Export Frame Rate,100.000000", 1))
    out = tmp_path / "run"
    assert main(["import", str(wrong), "--map", "glider=V4Glider", "--out", str(out)]) == EXIT_INVALID
    err = capsys.readouterr().err.strip()
    assert "column 2 (Time)" in err and "frame 1 at 100 Hz is at 0.010000 s" in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_an_unmapped_real_body_name_is_refused_with_the_map_to_give(
    capsys: pytest.CaptureFixture, tmp_path: Path
) -> None:
    take = motive_take(TAKES["hmv-s16_sample_optitrack_take.csv"])
    assert main(["import", str(take), "--out", str(tmp_path / "run")]) == EXIT_INVALID
    assert "--map ROBOT=Rigid Body 1" in capsys.readouterr().err
