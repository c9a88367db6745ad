"""``twin sweep``: the design (distributions, keys, seeds), resuming a killed campaign, the local and Ray
backends agreeing row for row, acceptance criteria in runs and the report's pass-rate interval."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from scipy import stats

from twin.outputs.metrics import is_timing_key
from twin.run.runner import run_scenario
from twin.scenario import ScenarioError, load_scenario, scenario_dict
from twin.sweep.campaign import SweepArgs, run_sweep
from twin.sweep.design import expand, make_design, parse_distribution, set_value
from twin.sweep.report import wilson, write_report

VARY = ("mocap.pos_noise_std_m=uniform(0,0.004)", "robots.leader.hardware.mass_kg=normal(11.4,0.8)")


def test_distributions_map_the_unit_interval_through_their_inverse_cdf() -> None:
    assert parse_distribution("uniform(2, 4)", "k").value(0.25) == 2.5
    assert parse_distribution("normal(1, 0.5)", "k").value(0.975) == pytest.approx(1 + 0.5 * 1.959964, rel=1e-6)
    assert parse_distribution("loguniform(1, 100)", "k").value(0.5) == pytest.approx(10.0)
    choice = parse_distribution("choice(0.0, 0.01, lab)", "k")
    assert [choice.value(u) for u in (0.0, 0.4, 0.99)] == [0.0, 0.01, "lab"]
    for bad in ("uniform(3, 1)", "normal(0, -1)", "gauss(0, 1)", "choice()", "uniform(a, b)"):
        with pytest.raises(ScenarioError, match="--vary x"):
            parse_distribution(bad, "--vary x")


def test_keys_name_list_elements_by_index_name_or_star_and_create_what_is_missing() -> None:
    raw = scenario_dict("ch4_sim2_hungarian")
    assert expand(raw, "robots.*.hardware.mass_kg") == [
        f"robots.{n}.hardware.mass_kg" for n in ("leader", "f1", "f2", "f3", "f4")
    ]
    assert expand(raw, "faults.0.gamma") == ["faults.0.gamma"] and expand(raw, "mocap.latency_s") == ["mocap.latency_s"]
    set_value(raw, "robots.f2.hardware.battery_v", 11.1)
    set_value(raw, "faults.0.gamma", 0.3)
    assert raw["robots"][2]["hardware"] == {"battery_v": 11.1} and raw["faults"][0]["gamma"] == 0.3
    for bad, message in (("robots.f9.hardware.mass_kg", "no element named 'f9'"), ("faults.3.gamma", "beyond the 1")):
        with pytest.raises(ScenarioError, match=message):
            expand(raw, bad)


def test_the_same_arguments_draw_the_same_samples_and_seeds() -> None:
    raw = scenario_dict("ch3_sim1_infinity")
    a, b = (make_design(raw, list(VARY), 16, 5, "sobol") for _ in range(2))
    assert a.values() == b.values() and a.seeds() == b.seeds()
    assert a.seeds() == [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(5).spawn(16)]
    noise = [v["mocap.pos_noise_std_m"] for v in a.values()]
    assert 0 <= min(noise) and max(noise) < 0.004 and np.std(noise) > 0.001
    lhs = make_design(raw, list(VARY), 16, 5, "lhs").values()
    assert sorted(int(v["mocap.pos_noise_std_m"] / 0.004 * 16) for v in lhs) == list(range(16))  # one per stratum


def _rows(out: Path) -> list[dict]:
    rows = pq.read_table(out / "summary.parquet").to_pylist()
    return [{k: v for k, v in r.items() if not is_timing_key(k)} for r in rows]


def _sweep_cmd(out: Path, workers: int) -> list[str]:
    vary = [f"--vary={v}" for v in VARY]
    args = ["ch3_exp1_infinity", "--samples", "8", "--duration", "6", "--seed", "3", "--workers", str(workers)]
    return [sys.executable, "-m", "twin.cli", "sweep", *args, *vary, "--out", str(out)]


def test_a_killed_sweep_started_again_ends_with_the_rows_of_an_uninterrupted_one(tmp_path: Path) -> None:
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        _sweep_cmd(killed, 2), start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 240
    while len(list(killed.glob("runs/*/sample.json"))) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(30)
    finished_before = len(list(killed.glob("runs/*/sample.json")))
    assert 3 <= finished_before < 8 and not (killed / "summary.parquet").exists()
    first = {p.parent.name: p.stat().st_mtime_ns for p in killed.glob("runs/*/sample.json")}
    assert subprocess.run(_sweep_cmd(killed, 2), capture_output=True, timeout=300).returncode == 0
    again = {p.parent.name: p.stat().st_mtime_ns for p in killed.glob("runs/*/sample.json")}
    assert all(again[k] == t for k, t in first.items())  # the completed samples were skipped
    whole = tmp_path / "whole"
    assert subprocess.run(_sweep_cmd(whole, 1), capture_output=True, timeout=300).returncode == 0
    rows = _rows(killed)
    assert len(rows) == 8 and rows == _rows(whole)
    assert [r["sample"] for r in rows] == list(range(8)) and all(r["status"] == "ok" for r in rows)


def test_a_folder_of_another_campaign_is_refused(tmp_path: Path) -> None:
    args = SweepArgs("ch3_sim1_infinity", VARY, 1, duration_s=0.5, out=tmp_path, workers=1)
    run_sweep(args)
    with pytest.raises(ScenarioError, match="holds another campaign.*seed"):
        run_sweep(SweepArgs("ch3_sim1_infinity", VARY, 1, seed=9, duration_s=0.5, out=tmp_path, workers=1))


def test_the_ray_backend_gives_the_rows_of_the_local_one(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    common = {"scenario": "ch3_exp1_infinity", "vary": VARY, "samples": 4, "seed": 1, "duration_s": 6.0, "workers": 2}
    run_sweep(SweepArgs(**common, out=tmp_path / "local"))
    run_sweep(SweepArgs(**common, out=tmp_path / "ray", backend="ray"))
    assert _rows(tmp_path / "ray") == _rows(tmp_path / "local") and len(_rows(tmp_path / "local")) == 4


def test_twin_run_reports_the_scenarios_acceptance_criteria(tmp_path: Path) -> None:
    raw = yaml.safe_load(Path(load_scenario("ch3_exp1_infinity")[1]).read_text())
    raw.update(
        duration_s=8.0, acceptance={"tracking_rmse_m": {"max": 0.03}, "collisions": {"max": 0}, "nothing": {"min": 0}}
    )
    path = tmp_path / "acc.yaml"
    path.write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(path))
    m = run_scenario(scn, p, tmp_path / "runs", plots=False).metrics
    assert m["acceptance.tracking_rmse_m"] and m["acceptance.collisions"] and not m["acceptance.nothing"]
    assert m["acceptance_passed"] is False  # a metric the run does not have fails its criterion
    raw["acceptance"] = {"tracking_rmse_m": {"min": 0.5, "max": 0.1}}
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ScenarioError, match=r"acceptance\.tracking_rmse_m.*min \(0\.5\) is above max"):
        load_scenario(str(path))


def test_the_report_gives_the_pass_rate_with_its_wilson_interval(tmp_path: Path) -> None:
    rows = [
        {"sample": i, "acceptance_passed": i % 4 != 0, "tracking_rmse_m": 0.01 * i, "value.x": float(i)}
        for i in range(40)
    ]
    figures = write_report(
        rows, {"scenario": "s", "vary": ["x=uniform(0,1)"]}, ["tracking_rmse_m"], tmp_path / "r.html"
    )
    ci = stats.binomtest(30, 40).proportion_ci(method="wilson")
    assert figures["pass_rate"] == 0.75 and figures["pass_rate_ci95"] == pytest.approx([ci.low, ci.high])
    z, n, p = 1.959964, 40, 0.75  # the Wilson score interval by its formula
    centre, half = (
        (p + z * z / (2 * n)) / (1 + z * z / n),
        z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n),
    )
    assert wilson(30, 40) == pytest.approx((centre - half, centre + half), abs=1e-6)
    assert figures["spearman"]["tracking_rmse_m ~ value.x"] == pytest.approx(1.0)
    page = (tmp_path / "r.html").read_text()
    assert "30 / 40 passed" in page and page.count("<img") >= 2


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[3] / "campaigns").glob("*.yaml")), ids=str)
def test_the_campaign_scenarios_load_with_their_acceptance_criteria(path: Path) -> None:
    scn, _ = load_scenario(str(path))
    assert set(scn.acceptance) == {"false_alarms", "collisions"} and scn.robots and scn.ftcc is not None
