"""The scale team (``twin.bench.scale``): the shipped ``scale_100`` is ``team(100)``, every team is twenty or
fewer V formations with each follower on its slot, the cost exponent is the slope it claims, and 100 robots
on the physics plant at the 2 ms step hold their formations without a collision or a MuJoCo warning."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from twin.bench.scale import SLOTS, cost_exponent, team
from twin.run.runner import run_scenario
from twin.scenario import SCENARIO_DIR, load_scenario


def test_the_shipped_scenario_is_the_generated_team() -> None:
    shipped = yaml.safe_load((SCENARIO_DIR / "scale_100.yaml").read_text())
    assert shipped["robots"] == team(100)
    scn, _ = load_scenario("scale_100")
    assert len(scn.robots) == 100 and scn.plant == "mujoco" and scn.timing.physics_dt_s == 0.002


@pytest.mark.parametrize("n", [1, 5, 20, 100])
def test_each_follower_starts_on_its_slot_behind_its_own_leader(n: int) -> None:
    robots = {r["name"]: r for r in team(n)}
    assert len(robots) == n
    followers = [r for r in robots.values() if r["controller"]["type"] == "formation"]
    assert len(followers) == n - max(1, n // 5)
    for f in followers:
        c = f["controller"]
        leader = robots[c["leader"]]
        assert leader["name"].split("_")[0] == f["name"].split("_")[0], "a follower's leader is its group's"
        assert (c["distance_m"], c["angle_deg"]) in SLOTS
        heading = math.radians(leader["start"]["heading_deg"])
        bearing = heading + math.radians(c["angle_deg"])
        lx, ly = leader["start"]["x_m"], leader["start"]["y_m"]
        assert f["start"]["x_m"] == pytest.approx(lx + c["distance_m"] * math.cos(bearing), abs=1e-4)
        assert f["start"]["y_m"] == pytest.approx(ly + c["distance_m"] * math.sin(bearing), abs=1e-4)


def test_a_team_is_one_robot_or_whole_formations() -> None:
    with pytest.raises(ValueError, match="multiple of 5"):
        team(7)


def test_the_cost_exponent_is_the_slope_of_the_whole_teams_cost() -> None:
    sizes = [1, 5, 20, 100]
    assert cost_exponent(sizes, [70.0] * 4) == pytest.approx(1.0)
    assert cost_exponent(sizes, [70.0 * n**0.25 for n in sizes]) == pytest.approx(1.25)


def test_a_hundred_robots_hold_their_formations(tmp_path: Path) -> None:
    """4 s of scale_100 as shipped (physics at 2 ms, the lab's sensors) on seed 3: every follower's RMS distance
    and angle errors from 2 s within the project's formation bound (0.1 m, 5°; measured ≤ 7.4 cm, ≤ 2.6°), no
    collision, no MuJoCo warning. The circles' rate was chosen on seed 0 (the outer followers within their
    0.5 m/s); no choice was made on seed 3."""
    scn, path = load_scenario("scale_100", {"duration_s": 4.0, "seed": 3})
    m = run_scenario(scn, path, tmp_path, plots=False).metrics
    assert m["status"] == "ok" and m["collisions"] == 0 and m["mujoco_warnings"] == 0
    distance = [v for k, v in m.items() if k.startswith("formation_distance_error_m.")]
    angle = [v for k, v in m.items() if k.startswith("formation_angle_error_deg.")]
    assert len(distance) == len(angle) == 80
    assert np.max(distance) < 0.1 and np.max(angle) < 5.0
    assert m["min_robot_distance_m"] > 1.0
