"""Teams of many robots: the ``scale_100`` scenario's team and ``twin bench``'s scale figures.

The team is twenty five-robot formations sharing the field (issue 17): formation ``g`` has a leader on its
own 4 m circle at 0.075 rad/s (0.3 m/s, eqs. 3.46–3.47; the outer followers then need 0.42 m/s of their
0.5; the circles' centres on a 5 × 4 grid 20 m apart, each leader starting at another phase) and four
followers in a V behind it (1.2 m and 2.4 m at 150° and 210°, eqs. 3.36–3.39), each starting on its slot.
``scenarios/scale_100.yaml``'s robots are ``team(100)`` (``tools/write_scale_scenario.py`` writes them in;
``tests/twin/bench/test_scale.py`` keeps the two equal).

- ``scale_100_rtf``: real-time factor of the ``scale_100`` loop (physics plant, the lab's sensor, radio
  and driver chain; an estimator and an LMPC per robot, no FDD), one core.
- ``scale_100_physics_share``: the part of that loop's wall time spent advancing the physics (the plant's
  ``advance``: ``mj_step`` and its warning check).
- ``control_us_per_robot_step.n<N>`` for N = 1, 5, 20, 100 (``team(N)`` on the kinematic plant: the
  plant does not enter the control cost) and ``control_cost_exponent``: b of a least-squares fit of
  N · c(N) ∝ N^b, the stations' whole control cost per period against the team size (linear: b = 1).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np

from twin.physics.plant import MujocoPlant
from twin.run.runner import run_scenario
from twin.scenario import Scenario, load_scenario

GROUP_SIZE = 5
GRID_COLUMNS, GRID_SPACING_M = 5, 20.0
CIRCLE_RADIUS_M, CIRCLE_RATE_RAD_S = 4.0, 0.075
SLOTS = ((1.2, 150.0), (1.2, 210.0), (2.4, 150.0), (2.4, 210.0))
"""The followers' slots in a formation: (distance m, angle deg counter-clockwise from the leader's heading)."""
TEAM_SIZES = (1, 5, 20, 100)


def team(n_robots: int) -> list[dict[str, Any]]:
    """The robots of an ``n_robots`` team (1, or a multiple of five up to 100) as scenario entries."""
    if not (n_robots == 1 or (n_robots % GROUP_SIZE == 0 and 0 < n_robots <= 100)):
        raise ValueError(f"a scale team has 1 robot or a multiple of {GROUP_SIZE} up to 100, not {n_robots}")
    groups = max(1, n_robots // GROUP_SIZE)
    robots: list[dict[str, Any]] = []
    for g in range(groups):
        row, column = divmod(g, GRID_COLUMNS)
        centre = (GRID_SPACING_M * (column - 2), GRID_SPACING_M * (row - 1.5))
        phase = 2.0 * math.pi * g / 20
        x = centre[0] + CIRCLE_RADIUS_M * math.cos(phase)
        y = centre[1] + CIRCLE_RADIUS_M * math.sin(phase)
        heading = phase + math.pi / 2
        leader = f"g{g:02d}_leader"
        robots.append(
            {
                "name": leader,
                "start": _pose(x, y, heading),
                "controller": {
                    "type": "trajectory_tracking",
                    "trajectory": {
                        "type": "circle",
                        "center_m": [centre[0], centre[1]],
                        "radius_m": CIRCLE_RADIUS_M,
                        "angular_rate_rad_s": CIRCLE_RATE_RAD_S,
                        "phase_rad": round(phase, 6),
                    },
                },
            }
        )
        for k, (distance, angle) in enumerate(SLOTS[: min(n_robots, GROUP_SIZE) - 1], start=1):
            bearing = heading + math.radians(angle)
            robots.append(
                {
                    "name": f"g{g:02d}_f{k}",
                    "start": _pose(x + distance * math.cos(bearing), y + distance * math.sin(bearing), heading),
                    "controller": {"type": "formation", "leader": leader, "distance_m": distance, "angle_deg": angle},
                }
            )
    return robots


def _pose(x: float, y: float, heading_rad: float) -> dict[str, float]:
    return {"x_m": round(x, 4), "y_m": round(y, 4), "heading_deg": round(math.degrees(heading_rad), 4)}


def _kinematic_team(n_robots: int, duration_s: float) -> Scenario:
    return Scenario.model_validate(
        {
            "id": f"scale_{n_robots}",
            "description": "bench team",
            "duration_s": duration_s,
            "plant": "kinematic",
            "arena": "field",
            "robots": team(n_robots),
        }
    )


def cost_exponent(sizes: list[int], us_per_robot_step: list[float]) -> float:
    """b of the least-squares line log(N · c) = a + b log N over the team sizes N and their per-robot-step
    control costs c: how the whole team's control cost per period grows with N."""
    n = np.asarray(sizes, dtype=float)
    return float(np.polyfit(np.log(n), np.log(n * np.asarray(us_per_robot_step)), 1)[0])


def scale_figures(tmp: Path, duration_s: float = 10.0, repeats: int = 1) -> dict[str, float]:
    """``scale_100`` for ``duration_s`` on the physics plant, ``repeats`` times (the medians), timed with and
    without its ``mj_step``s, and the control cost of the 1-, 5-, 20- and 100-robot teams (5 s each, kinematic)."""
    physics = {"s": 0.0}
    advance = MujocoPlant.advance

    def timed(plant: MujocoPlant, nstep: int) -> None:
        start = time.perf_counter()
        advance(plant, nstep)
        physics["s"] += time.perf_counter() - start

    scn, path = load_scenario("scale_100", {"duration_s": duration_s})
    rtf, share = [], []
    for _ in range(repeats):
        physics["s"] = 0.0
        with mock.patch.object(MujocoPlant, "advance", timed):
            metrics = run_scenario(scn, path, tmp / "scale_100", plots=False).metrics
        rtf.append(metrics["real_time_factor"])
        share.append(physics["s"] / metrics["wall_s"])
    out = {"scale_100_rtf": float(np.median(rtf)), "scale_100_physics_share": float(np.median(share))}
    costs = []
    for n in TEAM_SIZES:
        costs.append(
            run_scenario(_kinematic_team(n, 5.0), path, tmp / f"team{n}", plots=False).metrics["control_step_us_median"]
        )
        out[f"control_us_per_robot_step.n{n}"] = costs[-1]
    out["control_cost_exponent"] = cost_exponent(list(TEAM_SIZES), costs)
    return out
