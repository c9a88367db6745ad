"""``twin compare``: agrees with evo's APE and RPE on the same pair to 1e-6 m; finds a clock offset and a
planar misalignment it was given; splits the error at the reference's events; bad input exits 2."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from evo.core import metrics
from evo.core.trajectory import PoseTrajectory3D

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import read_table
from twin.real.compare import compare_runs
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def _run(root: Path, name: str, seed: int, hardware: dict | None = None) -> Path:
    raw = yaml.safe_load(Path("scenarios/ch3_exp1_infinity.yaml").read_text())
    raw.update(id=name, seed=seed, duration_s=12)
    if hardware:
        raw["hardware"] = hardware
    path = root / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(path))
    return run_scenario(scn, p, root / "runs", plots=False).run_dir


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("cmp")
    return _run(root, "nominal", 1), _run(root, "heavier", 2, {"mass_kg": 13.0, "battery_v": 11.4})


def _evo(t: np.ndarray, pose: np.ndarray) -> PoseTrajectory3D:
    xyz = np.column_stack([pose[:, :2], np.zeros(len(t))])
    quat = np.column_stack([np.cos(pose[:, 2] / 2), np.zeros((len(t), 2)), np.sin(pose[:, 2] / 2)])
    return PoseTrajectory3D(positions_xyz=xyz, orientations_quat_wxyz=quat, timestamps=t)


def test_ape_and_rpe_agree_with_evo_on_the_same_pair(pair: tuple[Path, Path]) -> None:
    ref_dir, cand_dir = pair
    ours, aligned = compare_runs(ref_dir, cand_dir, "se2")
    _, raw = compare_runs(ref_dir, cand_dir, "none")
    x, r = raw["leader"], ours["robots"]["leader"]
    ref, est = _evo(x.t, x.ref), _evo(x.t, x.est)
    est.align(ref, correct_scale=False)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    assert r["ape"]["trans_rmse_m"] == pytest.approx(ape.get_statistic(metrics.StatisticsType.rmse), abs=1e-6)
    assert r["ape"]["trans_max_m"] == pytest.approx(ape.get_statistic(metrics.StatisticsType.max), abs=1e-6)
    assert r["ape"]["trans_rmse_m"] > 1e-3  # a real gap, not two copies
    rate = round(1.0 / float(np.median(np.diff(x.t))))
    for key, delta, unit in (("rpe_per_m", 1.0, metrics.Unit.meters), ("rpe_per_s", rate, metrics.Unit.frames)):
        for relation, field in (
            (metrics.PoseRelation.translation_part, "trans_rmse_m"),
            (metrics.PoseRelation.rotation_angle_deg, "rot_rmse_deg"),
        ):
            rpe = metrics.RPE(relation, delta=delta, delta_unit=unit, all_pairs=False, pairs_from_reference=True)
            rpe.process_data((_evo(x.t, x.ref), _evo(x.t, x.est)))
            assert r[key][field] == pytest.approx(rpe.get_statistic(metrics.StatisticsType.rmse), abs=1e-6)
    assert r["rpe_per_m"]["pairs"] >= 2  # 12 s of the ∞ is about 2.6 m of path
    np.testing.assert_allclose(aligned["leader"].ref, x.ref)


def _shifted_copy(run: Path, out: Path, dt: float, theta: float, shift: tuple[float, float]) -> Path:
    """The run with its clock late by ``dt`` and its frame rotated by ``theta`` and shifted."""
    shutil.copytree(run, out)
    truth = read_table(run, "truth").to_pydict()
    c, s = math.cos(theta), math.sin(theta)
    x, y = np.array(truth["x"]), np.array(truth["y"])
    truth["x"], truth["y"] = (c * x - s * y + shift[0]).tolist(), (s * x + c * y + shift[1]).tolist()
    truth["yaw"] = (np.array(truth["yaw"]) + theta).tolist()
    truth["t"] = (np.array(truth["t"]) + dt).tolist()
    shutil.rmtree(out / "truth.parquet")
    (out / "truth.parquet").mkdir()
    pq.write_table(pa.table(truth), out / "truth.parquet" / "part-00000.parquet")
    return out


def test_a_clock_offset_and_a_rotated_frame_are_found(pair: tuple[Path, Path], tmp_path: Path) -> None:
    ref_dir = pair[0]
    moved = _shifted_copy(ref_dir, tmp_path / "moved", 0.734, math.radians(10.0), (0.3, -0.2))
    res, _ = compare_runs(ref_dir, moved, "se2")
    assert res["time_offset"]["offset_s"] == pytest.approx(-0.734, abs=1e-3)
    assert res["alignment"]["theta_deg"] == pytest.approx(-10.0, abs=0.01)
    assert res["robots"]["leader"]["ape"]["trans_rmse_m"] < 1e-3
    assert res["robots"]["leader"]["frechet_m"] < 1e-3
    unaligned, _ = compare_runs(ref_dir, moved, "none")
    assert unaligned["robots"]["leader"]["ape"]["trans_rmse_m"] > 0.1
    same, _ = compare_runs(ref_dir, ref_dir, "none")
    assert same["robots"]["leader"]["ape"]["trans_rmse_m"] == pytest.approx(0.0, abs=1e-12)
    assert same["robots"]["leader"]["residuals"]["duty_left"]["rmse"] == 0.0


def test_the_cli_writes_the_report_and_splits_errors_at_events(
    pair: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    ref_dir, cand_dir = pair
    ref = tmp_path / "ref"
    shutil.copytree(ref_dir, ref)
    with open(ref / "events.jsonl", "a") as f:
        f.write(json.dumps({"t": 6.0, "type": "fault_injected", "robot": "leader"}) + "\n")
    assert main(["compare", str(ref), str(cand_dir), str(ref_dir), "--out", str(tmp_path / "cmp")]) == EXIT_OK
    out = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    phases = out["candidates"][0]["robots"]["leader"]["phases"]
    assert [p["phase"] for p in phases] == ["start", "fault_injected"]
    assert phases[1]["t_start_s"] == 6.0
    residuals = out["candidates"][0]["robots"]["leader"]["residuals"]
    assert {"duty_left", "encoder_speed_right", "current_left", "volts_right"} <= set(residuals)
    for name in ("paths.png", "error.png", "report.html"):
        assert (tmp_path / "cmp" / name).stat().st_size > 1000
    assert main(["compare", str(ref), str(tmp_path), "--out", str(tmp_path / "bad")]) == EXIT_INVALID
    assert "not a run directory" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
