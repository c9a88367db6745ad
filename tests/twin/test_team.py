"""The team of chapter 3 in the loop: formation references from the leader's broadcast (team link)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from twin.runlog import table_columns
from twin.runner import run_scenario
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


def test_a_follower_does_not_avoid_its_own_leader() -> None:
    """ch3_exp3_cluttered's follower, 1 m behind-left of its leader (inside d_max): a scan hit on the
    leader (0.3 m from its q) is dropped, one on an obstacle on the other side is kept."""
    from twin.mocap import MocapSample
    from twin.robots import make_controller

    scn, path = load_scenario("ch3_exp3_cluttered")
    follower = make_controller(scn.robots[1], scn, path)
    follower.on_team_message(np.array([0.0, 1.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0]))  # leader at (1, 0)
    follower.on_measurement(MocapSample(robot=1, t_capture=0.0, t_arrival=0.0, x=0.0, y=0.0, z=0.0, yaw=0.0,
                                        valid=True, mean_error_m=0.0))
    follower.step(0.0, np.zeros(2), np.zeros(2))
    follower.on_range(np.array([0.72, math.radians(10.0), 0.8, math.radians(-60.0)]))  # left hit ≈ (0.71, 0.13)
    fields = follower.step(0.05, np.zeros(2), np.zeros(2)).fields
    assert math.isinf(fields["d_left"]) and math.isnan(fields["alpha_left"])
    assert fields["d_right"] == 0.8 and fields["w_c"] == 0.0  # the filter's output lags one period
    assert follower.avoidance.authority == pytest.approx((1.5 - 0.8) / 1.0)
