"""A twin that refuses the impossible: overlapping starts are bad input; a robot thrown off its wheels, tipped
over, out of the arena or faster than its motors makes the run ``invalid``; collision episodes carry their
severity; the gallery marks such runs."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from twin.outputs.gallery import build_gallery
from twin.outputs.runlog import read_events
from twin.physics.scene import build_scene, compile_model
from twin.physics.validator import RunValidator, ValidatorParams, top_speed_m_s
from twin.scenario import load_scenario

PARKED = {"type": "openloop", "steps": [{"t_s": 0.0, "duty": [0.0, 0.0]}]}


def _scenario(tmp_path: Path, name: str, robots: list[dict], **fields: object) -> Path:
    raw = {"id": name, "description": "validator test", "duration_s": 2.0, "arena": "field", "robots": robots, **fields}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _robot(name: str, x: float, y: float, heading_deg: float = 0.0, controller: dict = PARKED) -> dict:
    return {"name": name, "start": {"x_m": x, "y_m": y, "heading_deg": heading_deg}, "controller": controller}


def _twin(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "twin.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"},
    )


def test_robots_placed_too_close_are_refused_naming_both(tmp_path: Path) -> None:
    """Two QGVs (0.43 m wide over the tyres) 0.2 m apart side by side: exit 2, both robots and the depth named,
    nothing written."""
    path = _scenario(tmp_path, "too_close", [_robot("leader", 0.0, 0.0), _robot("f1", 0.0, 0.2)])
    proc = _twin("run", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stderr
    assert "'f1' and 'leader' overlap at t = 0" in proc.stderr and " mm" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_robot_inside_an_obstacle_is_refused(tmp_path: Path) -> None:
    path = _scenario(
        tmp_path, "in_box", [_robot("leader", 0.0, 0.0)], obstacles=[{"name": "box", "center_m": [0.2, 0.0]}]
    )
    proc = _twin("run", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "'leader' and 'obstacle/box' overlap" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_the_shipped_overlapping_start_is_refused_on_the_physics_plant(tmp_path: Path) -> None:
    """The thesis's §3.6.2 starts (0.25–0.30 m apart) run on the kinematic plant, as the thesis's simulations
    did; asked for on the physics plant they are refused."""
    proc = _twin("run", "ch3_sim2_triangle", "--plant", "mujoco", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "overlap at t = 0" in proc.stderr
    assert load_scenario("ch3_sim2_triangle")[0].plant == "kinematic"


def test_a_robot_driven_off_the_field_is_invalid(tmp_path: Path) -> None:
    """Full ahead from 1 m before the open field's edge (x = 100 m): the run finishes, but its status is
    invalid (exit 1) with one ``robot_left_arena`` event past the edge."""
    drive = {"type": "openloop", "steps": [{"t_s": 0.0, "duty": [0.6, 0.6]}]}
    path = _scenario(tmp_path, "off_edge", [_robot("leader", 99.0, 0.0, 0.0, drive)], duration_s=3.0)
    proc = _twin("run", str(path), "--out", str(tmp_path / "out"))
    run_dir = tmp_path / "out" / "off_edge"
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert proc.returncode == 1 and "invalid" in proc.stderr
    assert metrics["status"] == "invalid" and metrics["robot_left_arena"] == 1
    assert metrics["robot_flipped"] == metrics["robot_airborne"] == metrics["robot_overspeed"] == 0
    (left,) = [e for e in read_events(run_dir) if e["type"] == "robot_left_arena"]
    assert left["robot"] == "leader" and left["x_m"] > 100.0 and left["floor_half_extent_m"] == [100.0, 100.0]


def test_a_robot_tipped_over_by_a_moving_obstacle_is_invalid_and_filmed(tmp_path: Path) -> None:
    """A 1 × 1 m box at 3 m/s hits a parked robot side-on; with high-grip tyres (μ = 3 > half track / centre
    of mass height = 1.25) the wheels cannot slide away and the robot rolls over: ``robot_flipped`` (and the
    throw: airborne, faster than its motors), status invalid, the video rendered with the event captioned,
    and the gallery card marked.

    When it flips is chaotic: the box carries the robot along, hopping on its tyres, until one hop tips it.
    A 10 nm change of the box's start moves the flip between 0.40 and 1.74 s (MuJoCo 4.1.0; 0.44–1.49 s on
    4.2.0, whose native collision detection differs from 4.1's in the last bit: ``docs/decisions.md``, "MuJoCo
    4.2"), so the flip is asked for after the box's first contact and before the run ends, not in a window."""
    box = {"name": "box", "center_m": [0.0, 1.2], "velocity_m_s": [0.0, -3.0]}
    path = _scenario(tmp_path, "tipped", [_robot("leader", 0.0, 0.0)], obstacles=[box], tyre_floor_friction=3.0)
    proc = _twin("run", str(path), "--out", str(tmp_path / "out"), "--video")
    run_dir = tmp_path / "out" / "tipped"
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert proc.returncode == 1
    assert metrics["status"] == "invalid" and metrics["robot_flipped"] >= 1 and metrics["collisions"] >= 1
    events = read_events(run_dir)
    hit = next(e for e in events if e["type"] == "collision")
    flipped = next(e for e in events if e["type"] == "robot_flipped")
    # the box's near face (y = 0.7 m) reaches the tyre's outer face (y = 0.206 m) after 0.165 s at 3 m/s
    assert hit["b"] == "obstacle/box" and 0.15 <= hit["t"] <= 0.17
    assert flipped["tilt_deg"] > 30.0 and hit["t"] < flipped["t"] < 2.0
    assert (run_dir / "video.mp4").stat().st_size > 10_000
    page = build_gallery(tmp_path / "out").read_text()
    assert '<article id="tipped" class="invalid">' in page and "robot_flipped" in page


def test_a_collision_episode_reports_its_force_and_depth(tmp_path: Path) -> None:
    """A robot driving into a static box: a ``collision`` when an episode starts and a ``collision_end`` when it
    ends (the last one still in contact at the end of the run) with the largest normal force at the exposures
    — the motors push: of the order of the tyres' traction, tens of newtons — and the deepest penetration,
    below a centimetre with the model's stiff contacts."""
    drive = {"type": "openloop", "steps": [{"t_s": 0.0, "duty": [0.5, 0.5]}]}
    path = _scenario(
        tmp_path,
        "push",
        [_robot("leader", 0.0, 0.0, 0.0, drive)],
        duration_s=3.0,
        obstacles=[{"name": "box", "center_m": [1.2, 0.0]}],
    )
    proc = _twin("run", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    events = read_events(tmp_path / "out" / "push")
    starts = [e for e in events if e["type"] == "collision"]
    ends = [e for e in events if e["type"] == "collision_end"]
    assert len(starts) == len(ends) >= 1  # the first touch may bounce off before the robot pushes
    assert all((s["a"], s["b"]) == (e["a"], e["b"]) == ("leader", "obstacle/box") for s, e in zip(starts, ends))
    assert [e["t_start"] for e in ends] == [s["t"] for s in starts]
    push = ends[-1]
    assert push["ongoing"] and push["duration_s"] > 1.0 and not any(e["ongoing"] for e in ends[:-1])
    assert 10.0 < push["max_force_n"] < 500.0 and 0.0 < push["max_depth_m"] < 0.01


@pytest.fixture(scope="module")
def field_model() -> mujoco.MjModel:
    scn, _ = load_scenario("ch3_sim3_static_obstacles")
    return compile_model(build_scene(scn))


def _state(k: int, n: int, **columns: float) -> dict[str, np.ndarray]:
    base = {"x": 0.0, "y": 0.0, "z": 0.078, "vx": 0.0, "vy": 0.0, "tilt": 0.0} | columns
    return {key: np.full((k, n), value) for key, value in base.items()}


def test_airborne_needs_a_tenth_of_a_second_off_the_floor(field_model: mujoco.MjModel) -> None:
    """Nine exposures (90 ms) with no wheel on the floor are a bounce, ten are a flight: one event, then none
    until the robot has landed and left the floor again."""
    v = RunValidator(field_model, ["leader", "f1", "f2"], 0.01)
    off = np.ones((30, 3), dtype=bool)
    off[:, 0] = np.r_[np.zeros(9, bool), np.ones(3, bool), np.zeros(12, bool), np.ones(6, bool)]  # a bounce, a flight
    events = v.check(np.arange(30) * 0.01, _state(30, 3), off)
    assert [(e[1], e[2]["robot"]) for e in events] == [("robot_airborne", "leader")]
    assert events[0][0] == pytest.approx(0.21)  # the 10th exposure of the flight from 0.12 s


def test_overspeed_is_against_the_motors_top_speed_with_hysteresis(field_model: mujoco.MjModel) -> None:
    """The limit is 1.25 × the no-load rim speed at the battery voltage (≈ 0.99 m/s, eqs. 4.3–4.4); a robot
    oscillating about the limit raises one event until it is back below the motors' top speed."""
    top = top_speed_m_s(field_model, "leader")
    assert top == pytest.approx(0.99, abs=0.01)
    v = RunValidator(field_model, ["leader", "f1", "f2"], 0.01, params=ValidatorParams())
    speeds = [1.3 * top, 1.2 * top, 1.3 * top, 0.9 * top, 1.3 * top]
    events = [
        e
        for k, s in enumerate(speeds)
        for e in v.check(np.array([0.01 * k]), _state(1, 3, vx=s), np.ones((1, 3), bool))
    ]
    assert [e[0] for e in events if e[2]["robot"] == "leader"] == [0.0, 0.04]
    assert events[0][2]["limit_m_s"] == pytest.approx(1.25 * top)
    assert all(e[1] == "robot_overspeed" for e in events)


def test_tilt_bound_is_below_the_static_tip_over_angle() -> None:
    """30° is below the QGV's smallest tip-over angle, forward over its axle: atan(e / h) with the centre of
    mass e = 0.110 m behind q and 0.160 m above the floor (model card)."""
    assert ValidatorParams().tilt_deg < math.degrees(math.atan(0.110 / 0.160))
