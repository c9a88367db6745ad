"""``twin import``: a "real" log made by the twin (hidden hardware, another seed), written as a Motive take
and a QUARC MAT file the way those tools write them (``lab_files``), round-trips to the ground truth
within the files' precision; the drive log's clock offset is recovered by cross-correlation; MCAP pose
streams (ROS 2 and Foxglove JSON) and plain CSV read; bad files exit 2 naming file, place and value, and
write nothing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import yaml

from controllers.qgv import WHEEL_RADIUS_M
from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import table_columns
from twin.real.timing import clock_offset
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

from .lab_files import (
    quarc_drive_matrix,
    write_foxglove_json_poses,
    write_mat_v4,
    write_motive_csv,
    write_ros2_poses,
)

HIDDEN = {"mass_kg": 12.4, "battery_v": 11.5, "gear_efficiency": 0.86}
BODIES = {"leader": "QGV_L", "f1": "QGV 1", "f2": "QGV 2"}
QUARC_CLOCK_S = 1.75  # QUARC's model time runs this far ahead of the take's


@pytest.fixture(scope="module")
def real_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The lab triangle on hardware that is not the nominal model, seed 7, 15 s."""
    root = tmp_path_factory.mktemp("real")
    raw = yaml.safe_load(Path("scenarios/ch3_exp2_triangle.yaml").read_text())
    raw.update(id="real_triangle", seed=7, duration_s=15, hardware=HIDDEN)
    path = root / "real.yaml"
    path.write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(path))
    return run_scenario(scn, p, root / "runs", plots=False).run_dir


@pytest.fixture(scope="module")
def lab_files(real_run: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("files")
    take, mat = d / "take.csv", d / "leader.mat"
    write_motive_csv(real_run, take, BODIES)
    write_mat_v4(mat, {"qgv_log": quarc_drive_matrix(real_run, "leader", QUARC_CLOCK_S)})
    return take, mat


def _import(tmp_path: Path, *args: str) -> tuple[int, Path]:
    out = tmp_path / "imported"
    return main(["import", *args, "--out", str(out)]), out


def test_a_motive_take_and_a_quarc_log_round_trip_to_the_truth(
    lab_files: tuple[Path, Path], real_run: Path, tmp_path: Path
) -> None:
    take, mat = lab_files
    maps = [f"{robot}={body}" for robot, body in BODIES.items()]
    rows = ["leader.duty_left=1", "leader.duty_right=2", "leader.encoder_left=3", "leader.encoder_right=4"]
    code, out = _import(tmp_path, str(take), str(mat), "--map", *maps, "--rows", *rows)
    assert code == EXIT_OK
    for robot in BODIES:
        ref, got = table_columns(real_run, "mocap", robot), table_columns(out, "mocap", robot)
        np.testing.assert_array_equal(got["valid"], ref["valid"])
        assert (~got["valid"]).sum() > 0  # the lab profile loses frames: blank cells in the take
        ok = ref["valid"]
        t_ref = ref["t_capture"] - ref["t_capture"][0]
        np.testing.assert_allclose(got["t_capture"], t_ref, atol=1e-6)  # 6 decimals of seconds
        for k in ("x", "y", "z"):  # millimetres with 6 decimals
            np.testing.assert_allclose(got[k][ok], ref[k][ok], atol=1e-8)
        dyaw = np.angle(np.exp(1j * (got["yaw"][ok] - ref["yaw"][ok])))
        assert np.abs(dyaw).max() < 3e-6  # quaternion components to 1e-6
        assert np.isnan(got["x"][~ok]).all()
    source = json.loads((out / "source.json").read_text())
    offset = source["clock_offsets"]["leader.mat: qgv_log"]
    assert offset["method"] == "cross-correlation"
    # the encoders see the wheels, the capture the chassis, whose speed lags the rims' (tyre slip as the
    # robot launches): the offset found is the clock shift less that lag, measured here on the truth itself
    truth = table_columns(real_run, "truth", "leader")
    rim = WHEEL_RADIUS_M * (truth["wheel_speed_left"] + truth["wheel_speed_right"]) / 2
    lag = clock_offset(truth["t"], truth["v"], truth["t"], rim).offset_s
    assert 0.005 < lag < 0.05
    assert offset["offset_s"] == pytest.approx(-QUARC_CLOCK_S + lag, abs=0.01)  # one capture period
    ref, got = table_columns(real_run, "control", "leader"), table_columns(out, "control", "leader")
    np.testing.assert_allclose(got["t"] - ref["t"], offset["offset_s"] + QUARC_CLOCK_S, atol=1e-9)
    np.testing.assert_array_equal(got["duty_left"], ref["duty_left"])
    np.testing.assert_array_equal(got["encoder_right"], ref["encoder_right"])
    np.testing.assert_allclose(got["encoder_speed_left"][1:], ref["encoder_speed_left"][1:], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("order", ["XYZ", "ZXY"])
def test_a_take_exported_with_euler_angles_gives_the_same_headings(order: str, real_run: Path, tmp_path: Path) -> None:
    take = tmp_path / "euler.csv"
    write_motive_csv(real_run, take, {"leader": "QGV_L"}, units="Meters", rotation=order)
    code, out = _import(tmp_path, str(take), "--map", "leader=QGV_L")
    assert code == EXIT_OK
    ref, got = table_columns(real_run, "mocap", "leader"), table_columns(out, "mocap", "leader")
    ok = ref["valid"]
    dyaw = np.angle(np.exp(1j * (got["yaw"][ok] - ref["yaw"][ok])))
    assert np.abs(dyaw).max() < 1e-7  # degrees to 6 decimals: 1.7e-8 rad
    np.testing.assert_allclose(got["x"][ok], ref["x"][ok], atol=1e-6)  # metres to 6 decimals


def test_the_imported_run_replays_its_pwm_through_the_twin_from_the_first_measured_pose(
    lab_files: tuple[Path, Path], tmp_path: Path
) -> None:
    take, mat = lab_files
    rows = ["leader.duty_left=1", "leader.duty_right=2", "leader.encoder_left=3", "leader.encoder_right=4"]
    code, out = _import(tmp_path, str(take), str(mat), "--map", "leader=QGV_L", "f1=QGV 1", "f2=QGV 2", "--rows", *rows)
    assert code == EXIT_OK
    scn, path = load_scenario(str(out / "scenario.yaml"))
    assert [r.controller.type for r in scn.robots] == ["replay", "openloop", "openloop"]
    first = table_columns(out, "truth", "leader")
    assert (scn.robots[0].start.x_m, scn.robots[0].start.y_m) == pytest.approx((first["x"][0], first["y"][0]))
    replay = run_scenario(scn, path, tmp_path / "replay", plots=False).run_dir
    sim, meas = table_columns(replay, "truth", "leader"), first
    moved = np.hypot(np.diff(meas["x"]), np.diff(meas["y"])).sum()
    assert moved > 1.0
    travelled = np.hypot(np.diff(sim["x"]), np.diff(sim["y"])).sum()
    assert travelled == pytest.approx(moved, rel=0.15)  # the same PWM drives the nominal twin as far
    import mujoco

    assert mujoco.MjModel.from_xml_path(str(out / "scene.xml")).nq == 3 * 11  # for twin render
    assert main(["plot", str(out)]) == EXIT_OK
    assert (out / "plots" / "trajectory.png").exists()


def test_plain_csv_and_mcap_pose_streams_are_read(real_run: Path, tmp_path: Path) -> None:
    ref = table_columns(real_run, "mocap", "f1")
    ok = ref["valid"]
    t, x, y, yaw = (ref[k][ok] for k in ("t_capture", "x", "y", "yaw"))
    csv = tmp_path / "poses.csv"
    csv.write_text(
        "t,robot,x,y,yaw_deg\n" + "".join(f"{a},f1,{b},{c},{np.degrees(d)}\n" for a, b, c, d in zip(t, x, y, yaw))
    )
    ros, fox = tmp_path / "ros.mcap", tmp_path / "fox.mcap"
    write_ros2_poses(ros, "/optitrack/f1", t, x, y, yaw)
    write_foxglove_json_poses(fox, "/robots/f1", t, x, y, yaw)
    for i, file in enumerate((csv, ros, fox)):
        code = main(["import", str(file), "--out", str(tmp_path / f"out{i}")])
        assert code == EXIT_OK
        got = table_columns(tmp_path / f"out{i}", "mocap", "f1")
        np.testing.assert_allclose(got["t"], t - t[0], atol=1e-9)
        np.testing.assert_allclose(got["x"], x, atol=1e-9)
        np.testing.assert_allclose(np.angle(np.exp(1j * (got["yaw"] - yaw))), 0, atol=1e-9)


def test_mat_v5_files_read_too(real_run: Path, tmp_path: Path) -> None:
    write_motive_csv(real_run, tmp_path / "take.csv", {"leader": "leader"}, units="Meters")
    scipy.io.savemat(tmp_path / "drive.mat", {"data": quarc_drive_matrix(real_run, "leader", 0.0)}, format="5")
    code = main(
        [
            "import",
            str(tmp_path / "take.csv"),
            str(tmp_path / "drive.mat"),
            "--rows",
            "leader.duty_left=1",
            "leader.duty_right=2",
            "--clock-offset",
            "0",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    assert code == EXIT_OK
    got, ref = table_columns(tmp_path / "o", "control", "leader"), table_columns(real_run, "control", "leader")
    np.testing.assert_array_equal(got["duty_right"], ref["duty_right"])


def _broken_take(take: Path, tmp_path: Path, line: int, cell: int, new: str) -> Path:
    """The take with one cell (1-based line and column) replaced."""
    lines = take.read_bytes().decode().split("\r\n")
    cells = lines[line - 1].split(",")
    cells[cell - 1] = new
    lines[line - 1] = ",".join(cells)
    bad = tmp_path / "bad.csv"
    bad.write_bytes("\r\n".join(lines).encode())
    return bad


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("cell", "bad.csv: line 20, column 3 (QGV_L): value 'n/a' is not a number"),
        ("space", "bad.csv: line 1, Coordinate Space: value 'Local'"),
        ("duty", "(leader.duty_left): value 1.5 is outside the duty range"),
        ("row", "rows leader.duty_left: row 9 is not a signal row (1 … 4)"),
        ("unmapped", "rigid body 'QGV 1': name 'QGV 1' is not a robot name"),
    ],
)
def test_bad_files_exit_2_naming_file_place_and_value_and_write_nothing(
    case: str, message: str, lab_files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    take, mat = lab_files
    maps = ["--map", *(f"{r}={b}" for r, b in BODIES.items())]
    rows = ["--rows", "leader.duty_left=1", "leader.duty_right=2"]
    if case == "cell":
        files = [str(_broken_take(take, tmp_path, 20, 3, "n/a"))]
    elif case == "space":
        files = [str(_broken_take(take, tmp_path, 1, 22, "Local"))]
    elif case == "duty":
        m = scipy.io.loadmat(mat)["qgv_log"]
        m[1, 7] = 1.5
        write_mat_v4(tmp_path / "bad.mat", {"qgv_log": m})
        files = [str(take), str(tmp_path / "bad.mat")]
    elif case == "row":
        files, rows = [str(take), str(mat)], ["--rows", "leader.duty_left=9"]
    else:
        files, maps = [str(take)], ["--map", "leader=QGV_L"]
    code, out = _import(tmp_path, *files, *maps, *rows)
    assert code == EXIT_INVALID
    assert message in capsys.readouterr().err
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".imported")]
