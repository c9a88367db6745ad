"""The team of chapter 3 in the loop: formation references from the leader's broadcast (team link)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from twin.outputs.runlog import table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def _run(tmp_path: Path, **overrides):
    scn, path = load_scenario("ch3_sim2_triangle", {"plant": "kinematic", **overrides})
    return run_scenario(scn, path, tmp_path).metrics


def test_followers_hold_their_slots_from_the_broadcast(tmp_path: Path) -> None:
    """Ideal link, ideal unicycles: the slots of eqs. 3.36–3.39 are held to a fraction of a millimetre."""
    m = _run(tmp_path)
    for f in ("f1", "f2"):
        assert m[f"formation_distance_error_m.{f}"] < 0.002
        assert m[f"formation_angle_error_deg.{f}"] < 0.2
    assert m["tracking_rmse_m"] < 0.005


def test_followers_survive_a_slow_lossy_team_link(tmp_path: Path) -> None:
    """100 ms delay and 30 % loss on the leader's broadcast: the followers extrapolate the leader's last
    state (constant turn rate, exact on its circle), so the formation still holds within 1 cm / 1°."""
    m = _run(tmp_path, team_link={"delay_s": 0.1, "loss_prob": 0.3})
    for f in ("f1", "f2"):
        assert m[f"formation_distance_error_m.{f}"] < 0.01
        assert m[f"formation_angle_error_deg.{f}"] < 1.0


def test_followers_read_only_the_broadcast(tmp_path: Path) -> None:
    """A follower's reference is where the broadcast puts its slot: for f1 at 135°, behind-left of the
    leader's *estimated* pose; the leader is on its circle, f1 on the inner one (radius ≈ 0.74 m)."""
    scn, path = load_scenario("ch3_sim2_triangle", {"plant": "kinematic"})
    run_dir = run_scenario(scn, path, tmp_path).run_dir
    lead, f1 = table_columns(run_dir, "control", "leader"), table_columns(run_dir, "control", "f1")
    late = lead["t"] > 10
    slot = 0.5 * np.exp(1j * (np.unwrap(lead["yaw_ref"][late]) + math.radians(135)))
    expected = lead["x_est"][late] + 1j * lead["y_est"][late] + slot
    got = f1["x_ref"][late] + 1j * f1["y_ref"][late]
    assert np.abs(got - expected).max() < 0.01
    truth = table_columns(run_dir, "truth", "f1")
    radius = np.hypot(truth["x"], truth["y"])[truth["t"] > 10]
    assert radius.mean() == pytest.approx(math.sqrt(1 + 0.25 - 2 * 0.5 * math.cos(math.radians(45))), abs=0.01)
