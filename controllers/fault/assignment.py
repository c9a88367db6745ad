"""Task re-assignment after a severe fault (thesis §4.2.1 graph theory, §4.2.2 optimal assignment).

Graph theory (§4.2.1, Desai et al. 1999). The control graph of N robots is the N × N adjacency
matrix G with G[i, j] = 1 for an edge from robot i to robot j (j's controller follows i); edges go
from a lower to a higher label (Remark 4.2). A reconfiguration to the graph H is the transition
T = H − G: −1 an edge to break, +1 an edge to establish. The faulty robot stays in the matrices
with no edges (its row and column of H are zero). All single-fault reconfigurations are embedded in
advance (Remark 4.3): ``embedded_reconfigurations``.

Optimal assignment (§4.2.2, eqs. 4.35–4.37). The healthy followers are assigned one-to-one to the
slots of the new formation, minimising the summed Euclidean distance follower → slot, with the
Hungarian algorithm (``scipy.optimize.linear_sum_assignment``). Positions and slots must be in the
same frame; the thesis's §4.3.2 cost matrix uses the leader's frame (followers at their slots).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from controllers.formation.leader_follower import FormationSlot


def adjacency(edges: Iterable[tuple[str, str]], names: Sequence[str]) -> np.ndarray:
    """N × N adjacency matrix (int) of a control graph: 1 at (i, j) for each edge (names[i], names[j]).

    Raises ValueError for an edge that violates Remark 4.2 (from a higher to a lower label).
    """
    index = {name: k for k, name in enumerate(names)}
    G = np.zeros((len(names), len(names)), dtype=int)
    for src, dst in edges:
        i, j = index[src], index[dst]
        if i >= j:
            raise ValueError(f"edge {src}→{dst} goes from a higher to a lower label (Remark 4.2)")
        G[i, j] = 1
    return G


def reconfiguration(G: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Transition matrix T = H − G (§4.2.1): −1 edge to break, +1 edge to establish, 0 unchanged."""
    return np.asarray(H, dtype=int) - np.asarray(G, dtype=int)


@dataclass(frozen=True)
class Reconfiguration:
    """An embedded reconfiguration for the failure of one robot (Remark 4.3)."""

    failed: str
    """The robot that leaves the formation."""
    leader: str
    """The leader of the new formation."""
    slots: dict[str, FormationSlot]
    """New slot (l_d, φ_d) of every healthy follower in the new leader's frame."""
    G: np.ndarray
    """Adjacency matrix before the fault."""
    H: np.ndarray
    """Adjacency matrix after the fault (the failed robot's row and column are zero)."""

    @property
    def T(self) -> np.ndarray:
        """T = H − G."""
        return reconfiguration(self.G, self.H)


def embedded_reconfigurations(names: Sequence[str], slots: Mapping[str, FormationSlot]) -> dict[str, Reconfiguration]:
    """The single-robot-fault reconfigurations of a star formation led by names[0] (§4.2.1, §4.3.1).

    Before the fault every follower follows the leader (l–ψ control). Rule (§4.3.1 fixes the leader
    case: "the first follower will replace the leader, and the third follower will replace the first
    one"; the follower cases are our generalisation of it):
    - the leader fails: the first follower becomes the leader and takes the leader's place;
    - a slot is vacated (the promoted follower's, or a failed follower's): the last healthy follower
      moves into it, so the formation keeps its front; if the last follower itself failed nobody moves;
    - the other followers keep their slots; every healthy follower then follows the new leader.
    """
    names = list(names)
    leader, followers = names[0], names[1:]
    G = adjacency([(leader, f) for f in followers], names)
    result: dict[str, Reconfiguration] = {}
    for failed in names:
        if failed == leader:
            new_leader, vacated = followers[0], followers[0]
        else:
            new_leader, vacated = leader, failed
        healthy = [f for f in followers if f not in (failed, new_leader)]
        new_slots = {f: slots[f] for f in healthy}
        if healthy and names.index(healthy[-1]) > names.index(vacated):
            new_slots[healthy[-1]] = slots[vacated]
        H = adjacency([(new_leader, f) for f in healthy], names)
        result[failed] = Reconfiguration(failed, new_leader, new_slots, G, H)
    return result


def _column(n_followers: int) -> np.ndarray:
    return np.array([[-float(k), 0.0] for k in range(1, n_followers + 1)])


def _line(n_followers: int) -> np.ndarray:
    """Abreast, alternating right (y < 0) and left of the leader: y = −1, +1, −2, +2, ..."""
    return np.array([[0.0, (-1.0) ** (k + 1) * ((k + 2) // 2)] for k in range(n_followers)])


FORMATION_LIBRARY: dict[int, dict[str, np.ndarray]] = {
    2: {"column": _column(1), "line": _line(1)},
    3: {"triangle": np.array([[-1.0, -1.0], [-1.0, 1.0]]), "column": _column(2), "line": _line(2)},
    4: {"diamond": np.array([[-1.0, -1.0], [-1.0, 1.0], [-2.0, 0.0]]), "column": _column(3), "line": _line(3)},
    5: {"V": np.array([[-1.0, -1.0], [-1.0, 1.0], [-2.0, -2.0], [-2.0, 2.0]]), "column": _column(4), "line": _line(4)},
    6: {
        "triangle": np.array([[-1.0, -1.0], [-1.0, 1.0], [-2.0, -2.0], [-2.0, 0.0], [-2.0, 2.0]]),
        "column": _column(5),
        "line": _line(5),
    },
}
"""Fig. 4.6's formations for 2–6 robots: follower slots (n_robots − 1, 2) in the leader's frame.

Keyed by robot count (leader included), then shape name. Unit spacing: multiply by the spacing [m]
(``formation_slots``). The leader sits at the origin, x forward, y left; right-hand slots first.
The figure prints no coordinates. What the thesis fixes: the 4-robot diamond is §4.3.2's
S1 [−2, −2], S2 [−2, 2], S3 [−4, 0] (spacing 2 m) and the 5-robot V is §4.3.2's initial formation
(2√2 m @225°/135°, 4√2 m @225°/135°). The 3-robot triangle is ch3's (behind-right, behind-left).
Assumptions (ours): the 6-robot filled triangle, and the column and line shapes for every count.
"""


def formation_slots(n_robots: int, shape: str, spacing_m: float) -> np.ndarray:
    """Slots (n_robots − 1, 2) [m] of the library shape in the leader's frame, scaled by spacing_m."""
    return FORMATION_LIBRARY[n_robots][shape] * spacing_m


def cost_matrix(robot_xy: np.ndarray, slot_xy: np.ndarray) -> np.ndarray:
    """c_ij = ‖robot_i − slot_j‖ [m] (Definition 4.1), shape (n_robots, n_slots)."""
    r, s = np.asarray(robot_xy, dtype=float), np.asarray(slot_xy, dtype=float)
    return np.linalg.norm(r[:, None, :] - s[None, :, :], axis=-1)


def assign_slots(robot_xy: np.ndarray, slot_xy: np.ndarray) -> np.ndarray:
    """Slot index per robot minimising the total distance (eqs. 4.35–4.37, Hungarian algorithm).

    robot_xy (n, 2), slot_xy (m, 2) in the same frame [m]. With n > m the robots left without a
    slot get −1; with n < m some slots stay empty.
    """
    from scipy.optimize import linear_sum_assignment  # here: scipy.optimize costs ~0.3 s to import (-X importtime)

    rows, cols = linear_sum_assignment(cost_matrix(robot_xy, slot_xy))
    slots = np.full(len(robot_xy), -1, dtype=int)
    slots[rows] = cols
    return slots
