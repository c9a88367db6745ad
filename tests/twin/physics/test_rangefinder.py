"""On-board range sensing with MuJoCo rays (thesis Assumption 3.1): geometry of the closest-obstacle scan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twin.physics.plant import MujocoPlant
from twin.physics.rangefinder import RangeFinder, RangeFinderParams
from twin.physics.scene import RobotPlacement, build_spec, compile_model
from twin.scenario import ObstacleCfg

PARAMS = RangeFinderParams()
RESOLUTION_RAD = 2 * PARAMS.half_fov_rad / PARAMS.n_rays  # 1°


def _settled(robots: list[RobotPlacement], obstacles: list[ObstacleCfg] = (), arena: str = "field") -> MujocoPlant:
    """The scene after 0.2 s at rest (the robots have settled on their wheels)."""
    model = compile_model(build_spec(arena, robots, obstacles=list(obstacles)))
    plant = MujocoPlant(model, [r.name for r in robots], list(obstacles))
    plant.advance(200)
    return plant


def _ray_box_distance(origin: np.ndarray, angle: float, lo: np.ndarray, hi: np.ndarray) -> float:
    """Distance along a 2-D ray to an axis-aligned box (slab method); inf if it misses."""
    d = np.array([math.cos(angle), math.sin(angle)])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - origin) / d, (hi - origin) / d
    t_near, t_far = np.max(np.minimum(t1, t2)), np.min(np.maximum(t1, t2))
    return float(t_near) if t_far >= t_near >= 0.0 else math.inf


def _expected_side(plant: MujocoPlant, box: ObstacleCfg, left: bool) -> tuple[float, float]:
    """Closest hit from q over the fan's rays on one side, by ray–box geometry (not MuJoCo)."""
    x, y, _, yaw = plant.poses()[0]
    q = np.array([x, y])
    sensor = q + PARAMS.sensor_forward_m * np.array([math.cos(yaw), math.sin(yaw)])
    center, half = np.array(box.center_m), np.array(box.size_m) / 2
    best = (math.inf, math.nan)
    for a in PARAMS.ray_angles_rad[(PARAMS.ray_angles_rad > 0) == left]:
        t = _ray_box_distance(sensor, yaw + a, center - half, center + half)
        if t <= PARAMS.max_range_m:
            rel = sensor + t * np.array([math.cos(yaw + a), math.sin(yaw + a)]) - q
            d = float(np.hypot(*rel))
            if d < best[0]:
                best = (d, math.atan2(rel[1], rel[0]) - yaw)
    return best


def _box_closest_point(q: np.ndarray, box: ObstacleCfg) -> np.ndarray:
    center, half = np.array(box.center_m), np.array(box.size_m) / 2
    return np.clip(q, center - half, center + half)


@pytest.mark.parametrize("moving", [False, True])
def test_box_to_the_front_right_is_reported_on_the_right_at_its_distance(moving: bool) -> None:
    yaw = 0.4
    fwd, left = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
    center = 2.0 * fwd - 1.5 * left
    box = ObstacleCfg(name="box", center_m=tuple(center), velocity_m_s=(1e-9, 0.0) if moving else (0.0, 0.0))
    plant = _settled([RobotPlacement("leader", 0.0, 0.0, yaw)], [box])
    d_left, a_left, d_right, a_right = RangeFinder(plant.model, ["leader"]).scan(plant.data)[0]
    assert d_left == math.inf and math.isnan(a_left)
    # MuJoCo's rays against the analytic ray–box intersection, measured from q
    exp_d, exp_a = _expected_side(plant, box, left=False)
    assert d_right == pytest.approx(exp_d, abs=1e-6) and a_right == pytest.approx(exp_a, abs=1e-6)
    # and against the box's true closest point (a corner here), within the fan's resolution
    x, y, _, yaw_q = plant.poses()[0]
    rel = _box_closest_point(np.array([x, y]), box) - [x, y]
    true_d, true_a = float(np.hypot(*rel)), math.atan2(rel[1], rel[0]) - yaw_q
    assert true_d <= d_right <= true_d + true_d * RESOLUTION_RAD
    assert true_a < 0.0 and abs(a_right - true_a) <= RESOLUTION_RAD


def test_box_on_the_left_is_reported_on_the_left() -> None:
    box = ObstacleCfg(name="box", center_m=(0.5, 1.6))
    plant = _settled([RobotPlacement("leader", 0.0, 0.0, 0.0)], [box])
    d_left, a_left, d_right, _ = RangeFinder(plant.model, ["leader"]).scan(plant.data)[0]
    assert d_right == math.inf
    assert d_left == pytest.approx(_expected_side(plant, box, left=True)[0], abs=1e-6)
    assert d_left == pytest.approx(1.1, abs=0.01) and a_left == pytest.approx(math.pi / 2, abs=0.1)  # face y = 1.1


def test_robot_ahead_is_seen_and_does_not_see_the_one_behind() -> None:
    """f1 1.5 m ahead: the leader sees f1's chassis rear face (0.38 m behind f1's q) straight ahead."""
    plant = _settled([RobotPlacement("leader", 0.0, 0.0, 0.0), RobotPlacement("f1", 1.5, 0.0, 0.0)])
    rf = RangeFinder(plant.model, ["leader", "f1"])
    scan = rf.scan(plant.data)
    rear_face = plant.poses()[1, 0] - 0.38 - plant.poses()[0, 0]
    assert scan[0, 0] == pytest.approx(rear_face, abs=2e-3) and scan[0, 2] == pytest.approx(rear_face, abs=2e-3)
    assert abs(scan[0, 1]) < RESOLUTION_RAD and abs(scan[0, 3]) < RESOLUTION_RAD
    assert np.all(scan[1, [0, 2]] == math.inf)
    raw = rf.raw(plant.data)
    f1_geoms = {plant.model.geom(int(g)).name for g in raw.geom_id[0][raw.detected[0]]}
    assert f1_geoms <= {"f1/chassis_geom", "f1/left_wheel_geom", "f1/right_wheel_geom"} and f1_geoms


def test_nothing_within_range_and_never_itself() -> None:
    """Alone in the field, driving a turn: no ray of the fan ever hits the robot's own geoms; a box 5 m away
    is beyond the 4 m range."""
    plant = _settled([RobotPlacement("leader", 0.0, 0.0, 0.0)], [ObstacleCfg(name="far", center_m=(5.6, 0.0))])
    rf = RangeFinder(plant.model, ["leader"])
    plant.set_volts(0, np.array([4.0, 8.0]))
    for _ in range(10):
        plant.advance(100)
        raw = rf.raw(plant.data)
        assert not np.any(raw.geom_id >= 0)
        assert np.all(rf.scan(plant.data)[0, [0, 2]] == math.inf)


def test_walls_count_only_with_see_arena() -> None:
    """Lab arena, robot at the centre facing +x: the east wall's inner face is 3.0 m from q."""
    plant = _settled([RobotPlacement("leader", 0.0, 0.0, 0.0)], arena="lab")
    assert np.all(RangeFinder(plant.model, ["leader"]).scan(plant.data)[0, [0, 2]] == math.inf)
    scan = RangeFinder(plant.model, ["leader"], RangeFinderParams(see_arena=True)).scan(plant.data)[0]
    assert scan[0] == pytest.approx(3.0, abs=2e-3) and scan[2] == pytest.approx(3.0, abs=2e-3)


def test_a_sensor_inside_the_wheels_reach_is_rejected() -> None:
    """From q itself the ±100° rays would cross the robot's own wheels: the constructor refuses."""
    model = compile_model(build_spec("field", [RobotPlacement("leader", 0.0, 0.0, 0.0)]))
    with pytest.raises(ValueError, match="own geom"):
        RangeFinder(model, ["leader"], RangeFinderParams(sensor_forward_m=0.0))
