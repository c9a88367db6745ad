"""``twin identify``: on a "real" log made by the twin with hidden hardware (not the nominal values, another
seed, the lab's sensors) and written as a Motive take and a QUARC MAT file, every fitted value is recovered
within the accuracy ``ACCURACY`` states, with a finite interval, and the calibrated twin replays the log's
segments at least 5× closer than the nominal twin; a scenario applies the file with ``calibration:``.
Whether the intervals hold the truth at their rate is the coverage campaign's question
(``tools/identify_coverage.py``, ``docs/identify_coverage.md``): they do not, everywhere."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.scenario import load_scenario

from .lab_files import quarc_robot_matrix, write_mat_v4, write_motive_csv

ETA = 0.86
HIDDEN = {
    "mass_kg": 12.6,
    "battery_v": 11.5,
    "battery_internal_resistance_ohm": 0.08,
    "gear_efficiency": ETA,
    "wheel_coulomb_friction_nm": 0.03,
}
TRUE = {  # what the fit can see: the twin's drive carries η as R/η (docs/decisions.md)
    "mass_kg": 12.6,
    "battery_v": 11.5,
    "battery_internal_resistance_ohm": 0.08,
    "motor_resistance_ohm": [2.06 / ETA] * 2,
    "motor_torque_constant_nm_per_a": [0.0235] * 2,
    "wheel_coulomb_friction_nm": 0.03,
}
ACCURACY = {
    "mass_kg": 0.03,
    "wheel_coulomb_friction_nm": 0.10,
    "motor_resistance_ohm": 0.02,
    "motor_torque_constant_nm_per_a": 0.005,
    "battery_v": 1e-6,
    "battery_internal_resistance_ohm": 1e-6,
}
"""Relative error each value is recovered within on these two takes (30 s, this worn robot): pins of seeds 11
and 53, not a claim for any robot. On 40 hidden robots drawn at random (20 s takes, seeds 2021-2060) the mass
came within 3 % on 23 (RMS 3.7-3.9 %, worst 8.7 %) and a wheel friction near 0 has no useful relative error;
what holds there is the intervals' coverage (docs/identify_coverage.md)."""
TUNED_SEED, UNTUNED_SEED = 11, 53
"""The pre-fit's pairing and the whole-robot fit's segments were chosen on seed 11's take (and the pre-fit
checked on 23 and 37); seed 53's take was used by nothing but this acceptance."""


def _import_take(root: Path, seed: int) -> Path:
    from twin.run.runner import run_scenario

    raw = yaml.safe_load(Path("scenarios/ch3_exp1_infinity.yaml").read_text())
    raw.update(id="lab_take", seed=seed, hardware=HIDDEN)
    (root / "real.yaml").write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(root / "real.yaml"))
    real = run_scenario(scn, p, root / "runs", plots=False).run_dir
    write_motive_csv(real, root / "take.csv", {"leader": "QGV1"})
    matrix, rows = quarc_robot_matrix(real, "leader")
    write_mat_v4(root / "robot.mat", {"hiq": matrix})
    out = root / "imported"
    args = ["import", str(root / "take.csv"), str(root / "robot.mat"), "--map", "leader=QGV1", "--out", str(out)]
    assert main([*args, "--rows", *(f"leader.{k}={v}" for k, v in rows.items())]) == EXIT_OK
    return out


@pytest.fixture(scope="module")
def imported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _import_take(tmp_path_factory.mktemp("ident"), TUNED_SEED)


@pytest.mark.parametrize("seed", [TUNED_SEED, UNTUNED_SEED])
def test_identification_recovers_the_hidden_hardware_and_closes_the_gap(
    seed: int, imported: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    take = imported if seed == TUNED_SEED else _import_take(tmp_path, seed)
    cal = tmp_path / "calibration.yaml"
    capsys.readouterr()
    assert main(["identify", str(take), "--out", str(cal)]) == EXIT_OK
    shown = capsys.readouterr()  # the identify phase's line; no solver iteration table without --verbose
    assert "nfev" not in shown.out and "Iteration" not in shown.out and "leader: identify in" in shown.err
    res = yaml.safe_load(cal.read_text())["robots"]["leader"]
    for key, truth in TRUE.items():
        f = res["fitted"][key]
        value, truth_ = np.atleast_1d(f["value"]), np.atleast_1d(truth)
        ci = np.atleast_1d(f["ci95_total"])
        assert np.all(np.abs(value - truth_) <= ACCURACY[key] * np.abs(truth_)), (key, value, truth_)
        assert np.all(np.isfinite(ci) & (ci > 0)) and f["identifiable"], (key, f)
    assert abs(res["drive_clock_shift_s"]["value"]) < 0.02  # the same simulated clock, less the import's estimate
    assert res["hardware"]["gear_efficiency"] == 1.0
    rmse = res["segment_rmse_m"]
    assert rmse["nominal"] >= 5 * rmse["calibrated"], rmse
    scn_file = tmp_path / "calibrated.yaml"
    raw = yaml.safe_load(Path("scenarios/ch3_exp1_infinity.yaml").read_text())
    scn_file.write_text(yaml.safe_dump(raw | {"calibration": "calibration.yaml"}))
    scn, _ = load_scenario(str(scn_file))
    hw = scn.hardware_of("leader")
    assert hw.mass_kg == pytest.approx(res["hardware"]["mass_kg"])
    assert hw.motor_resistance_ohm == pytest.approx(tuple(res["hardware"]["motor_resistance_ohm"]))


def test_what_identification_cannot_do_is_refused(
    imported: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "c.yaml"
    assert main(["identify", str(imported), "--params", "gear_efficiency", "--out", str(out)]) == EXIT_INVALID
    assert "only as R/η" in capsys.readouterr().err
    assert main(["identify", str(tmp_path), "--out", str(out)]) == EXIT_INVALID
    assert "not a run directory" in capsys.readouterr().err
    scn_file = tmp_path / "s.yaml"
    scn_file.write_text(
        yaml.safe_dump(
            {**yaml.safe_load(Path("scenarios/ch3_sim1_infinity.yaml").read_text()), "calibration": "x.yaml"}
        )
    )
    (tmp_path / "x.yaml").write_text(yaml.safe_dump({"robots": {"f9": {"hardware": {"mass_kg": 12.0}}}}))
    assert main(["run", str(scn_file), "--out", str(tmp_path / "runs")]) == EXIT_INVALID
    assert "robot 'f9' is not in the scenario" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "runs").exists()


def test_twin_gap_runs_the_whole_chain(imported: Path, tmp_path: Path) -> None:
    out = tmp_path / "gap"
    assert main(["gap", str(imported), "--scenario", "ch3_exp1_infinity", "--out", str(out)]) == EXIT_OK
    gap = json.loads((out / "gap.json").read_text())
    rmse = gap["identification"]["leader"]["segment_rmse_m"]
    assert rmse["nominal"] >= 5 * rmse["calibrated"]
    ape = gap["ape_rmse_m"]
    assert ape["replay_calibrated"] < ape["replay_nominal"]  # the same PWM, open loop, on the fitted robot
    assert set(ape) == {"replay_nominal", "replay_calibrated", "rerun_nominal", "rerun_calibrated"}
    for f in ("calibration.yaml", "report.html", "compare/report.html", "compare/paths.png"):
        assert (out / f).exists()
