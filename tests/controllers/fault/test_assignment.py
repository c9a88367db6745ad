"""Re-assignment (§4.2.1 graph theory, §4.2.2 Hungarian algorithm) against the thesis's §4.3 numbers."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from controllers.fault.assignment import (
    FORMATION_LIBRARY,
    adjacency,
    assign_slots,
    cost_matrix,
    embedded_reconfigurations,
    formation_slots,
    reconfiguration,
)
from controllers.formation.leader_follower import FormationSlot

NAMES = ["leader", "f1", "f2", "f3"]
SIM1_SLOTS = {  # §4.3.1 diamond
    "f1": FormationSlot.from_degrees(5 * math.sqrt(2), 225),
    "f2": FormationSlot.from_degrees(5 * math.sqrt(2), 135),
    "f3": FormationSlot.from_degrees(5, 180),
}


def test_sim1_leader_failure_matrices():
    """§4.3.1: G, H and T = H − G exactly as printed; F1 leads, F3 takes F1's place."""
    reconf = embedded_reconfigurations(NAMES, SIM1_SLOTS)["leader"]
    G = np.array([[0, 1, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
    H = np.array([[0, 0, 0, 0], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0]])
    T = np.array([[0, -1, -1, -1], [0, 0, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(reconf.G, G)
    np.testing.assert_array_equal(reconf.H, H)
    np.testing.assert_array_equal(reconf.T, T)
    assert reconf.leader == "f1"
    assert reconf.slots == {"f2": SIM1_SLOTS["f2"], "f3": SIM1_SLOTS["f1"]}


@pytest.mark.parametrize(
    ("failed", "moved"),
    [("f1", {"f2": "f2", "f3": "f1"}), ("f2", {"f1": "f1", "f3": "f2"}), ("f3", {"f1": "f1", "f2": "f2"})],
)
def test_sim1_follower_failures(failed, moved):
    """A failed follower's column is cleared (edge broken, T = −1 there); the last follower fills its slot."""
    reconf = embedded_reconfigurations(NAMES, SIM1_SLOTS)[failed]
    k = NAMES.index(failed)
    assert reconf.leader == "leader"
    assert not reconf.H[k].any() and not reconf.H[:, k].any()
    expected_T = np.zeros((4, 4), dtype=int)
    expected_T[0, k] = -1
    np.testing.assert_array_equal(reconf.T, expected_T)
    assert reconf.slots == {f: SIM1_SLOTS[src] for f, src in moved.items()}


def test_adjacency_rejects_edges_against_remark_4_2():
    with pytest.raises(ValueError):
        adjacency([("f2", "f1")], NAMES)
    np.testing.assert_array_equal(reconfiguration(np.eye(2, k=1), np.zeros((2, 2))), -np.eye(2, k=1))


# §4.3.2: F1, F3, F4 at their 5-robot V slots in the leader's frame, at the decision time.
SIM2_ROBOTS = np.array([[-2.0, -2.0], [-4.0, -4.0], [-4.0, 4.0]])
SIM2_SLOTS = np.array([[-2.0, -2.0], [-2.0, 2.0], [-4.0, 0.0]])


def test_sim2_cost_matrix_and_assignment():
    """The printed cost matrix [[0, 4, 2√2], [2√2, 2√10, 4], [2√10, 2√2, 4]] and F1→S1, F3→S3, F4→S2."""
    r2, r10 = math.sqrt(2), math.sqrt(10)
    expected = np.array([[0, 4, 2 * r2], [2 * r2, 2 * r10, 4], [2 * r10, 2 * r2, 4]])
    np.testing.assert_allclose(cost_matrix(SIM2_ROBOTS, SIM2_SLOTS), expected, atol=1e-12)
    np.testing.assert_array_equal(assign_slots(SIM2_ROBOTS, SIM2_SLOTS), [0, 2, 1])
    # The library's 4-robot diamond at 2 m spacing is exactly §4.3.2's S1–S3,
    # and its 5-robot V at 2 m holds the followers' pre-fault slots (F1, F2, F3, F4).
    np.testing.assert_array_equal(formation_slots(4, "diamond", 2.0), SIM2_SLOTS)
    np.testing.assert_array_equal(formation_slots(5, "V", 2.0)[[0, 2, 3]], SIM2_ROBOTS)


def test_sim2_assignment_in_world_frame():
    """Distances, hence the assignment, are invariant to the leader's pose (world vs leader frame)."""
    yaw, origin = math.pi / 3, np.array([12.0, 7.0])
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    robots_world, slots_world = origin + SIM2_ROBOTS @ rot.T, origin + SIM2_SLOTS @ rot.T
    np.testing.assert_array_equal(assign_slots(robots_world, slots_world), [0, 2, 1])


def test_hungarian_matches_brute_force():
    """The assignment's total distance equals the minimum over all permutations (n ≤ 6, seeded)."""
    rng = np.random.default_rng(42)
    for n in range(1, 7):
        for _ in range(5):
            robots, slots = rng.uniform(-5, 5, (n, 2)), rng.uniform(-5, 5, (n, 2))
            c = cost_matrix(robots, slots)
            best = min(sum(c[i, p[i]] for i in range(n)) for p in itertools.permutations(range(n)))
            assigned = assign_slots(robots, slots)
            assert sorted(assigned) == list(range(n))  # one robot per slot (eq. 4.37)
            assert c[np.arange(n), assigned].sum() == pytest.approx(best, abs=1e-12)


def test_more_robots_than_slots_leaves_one_out():
    assert list(assign_slots(np.array([[0.0, 0.0], [10.0, 0.0]]), np.array([[9.0, 0.0]]))) == [-1, 0]


def test_library_shapes():
    """Every shape for n robots has n − 1 distinct slots, none at the leader's origin."""
    for n, shapes in FORMATION_LIBRARY.items():
        for name, slots in shapes.items():
            assert slots.shape == (n - 1, 2), name
            assert len({tuple(s) for s in slots}) == n - 1, name
            assert np.min(np.linalg.norm(slots, axis=1)) >= 1.0, name
