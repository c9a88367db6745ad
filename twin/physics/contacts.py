"""Contacts between the entities of a scene: collision episodes and their severity, the robots' wheels on
the floor, and the overlaps of a scene at rest.

Entities are the robots (by name), the obstacles (``obstacle/<name>``) and the arena's walls (``wall``); the
floor (any plane) is not an entity, and a robot's contact with the floor is not a collision. A collision
*episode* between two entities starts at the first exposure where any of their geoms touch and ends at the
first exposure where none do; its severity is the largest normal contact force [N] and the deepest
penetration [m] MuJoCo reported for the pair at the exposures in between.

Between exposures every physics step is watched too, with no Python per step: the scene's contact sensors
(``twin.physics.scene.add_contact_sensors``, one per robot–entity pair, each with a history of the steps
since the last exposure) are read at each exposure. A contact that began and ended between two exposures
is an episode of its own (``t_start`` its first step in contact, ``t_end`` one step after its last, its
severity from the sensor: the largest-force contact's normal force and penetration); an episode that is
still in contact at the exposure starts at its first step in contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from twin.physics.scene import CONTACT_SENSOR_PREFIX, OBSTACLE_PREFIX

WHEEL_GEOMS = ("left_wheel_geom", "right_wheel_geom", "caster_wheel_geom")
"""A robot's geoms that roll on the floor (model card): a robot none of whose wheels touch it is airborne."""


def geom_entities(
    model: mujoco.MjModel, robot_names: list[str], riders: dict[str, str] | None = None
) -> list[str | None]:
    """Which entity each geom belongs to (module docstring; a UAV of ``riders`` is one too); None for the
    floor."""
    out: list[str | None] = []
    owners = [*robot_names, *(riders or {})]
    for g in range(model.ngeom):
        name = model.geom(g).name
        body = model.body(model.geom_bodyid[g]).name
        owner = next((r for r in owners if body.startswith(f"{r}/")), None)
        if owner is not None:
            out.append(owner)
        elif name.startswith(OBSTACLE_PREFIX):
            out.append(name)
        elif name == "floor" or model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            out.append(None)
        else:
            out.append("wall")
    return out


@dataclass
class Episode:
    """A collision episode between entities ``a`` < ``b`` (module docstring)."""

    a: str
    b: str
    t_start: float
    """First exposure in contact [s]."""
    t_end: float | None = None
    """First exposure out of contact [s] (None: still in contact when the run ended)."""
    max_force_n: float = 0.0
    max_depth_m: float = 0.0


@dataclass
class ContactReport:
    """What one exposure saw: the episodes that began and ended, and which robots stand on their wheels."""

    started: list[Episode]
    ended: list[Episode]
    on_floor: np.ndarray
    """(N,) True where at least one of the robot's wheels touches the floor."""


class ContactMonitor:
    """Collision episodes and wheel-floor contact of a team, read from an ``MjData`` once per exposure."""

    def __init__(self, model: mujoco.MjModel, robot_names: list[str], riders: dict[str, str] | None = None) -> None:
        """``riders``: UAV → the robot that carries it; a UAV resting on its carrier is no collision."""
        self.model = model
        entity = geom_entities(model, robot_names, riders)
        names = sorted({e for e in entity if e is not None})
        self._names = names
        self._riding = {
            (names.index(a), names.index(b)) for u, c in (riders or {}).items() for a, b in ((u, c), (c, u))
        }
        self._ids: list[int] = [-1 if e is None else names.index(e) for e in entity]
        wheel_robot = np.full(model.ngeom, -1)  # the robot whose wheel each geom is, −1 for any other geom
        for i, r in enumerate(robot_names):
            for g in WHEEL_GEOMS:
                wheel_robot[model.geom(f"{r}/{g}").id] = i
        self._wheels: list[int] = wheel_robot.tolist()
        self._n = len(robot_names)
        self._open: dict[tuple[int, int], Episode] = {}
        self._force = np.zeros(6)
        self._dt = float(model.opt.timestep)
        self._t_last = -np.inf
        self._sensor_pairs, self._times, self._values = self._history_index(model, robot_names, entity)
        # (S, n): where each sensor's history keeps its normal force (none without sensors)
        self._forces = self._values[..., 0] if self._sensor_pairs else np.zeros((0, 0), dtype=int)
        self._force_list = self._forces.reshape(-1)  # the same, flat: one gather and a list's max per exposure

    def _history_index(
        self, model: mujoco.MjModel, robot_names: list[str], entity: list[str | None]
    ) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
        """Each contact sensor's entity pair and the indices of its history's times (S, n) and values (S, n,
        dim) in ``mjData.history`` (layout: 2 header numbers, n times, n·dim values)."""
        pairs, times, values = [], [], []
        for s in range(model.nsensor):
            name = model.sensor(s).name
            if not name.startswith(CONTACT_SENSOR_PREFIX):
                continue
            a, b = name.removeprefix(CONTACT_SENSOR_PREFIX).split("|")
            other = b if b in robot_names else entity[model.geom(b).id]
            ia, ib = self._names.index(a), self._names.index(str(other))
            n, dim, adr = int(model.sensor_history[s, 0]), int(model.sensor_dim[s]), int(model.sensor_historyadr[s])
            pairs.append((min(ia, ib), max(ia, ib)))
            times.append(adr + 2 + np.arange(n))
            values.append(adr + 2 + n + np.arange(n * dim).reshape(n, dim))
        if not pairs:
            return [], np.zeros((0, 0), dtype=int), np.zeros((0, 0, 0), dtype=int)
        return pairs, np.array(times), np.array(values)

    def _on_grid(self, t: float) -> float:
        """A history timestamp (MuJoCo's accumulated time) on the tick grid, as the loop writes times."""
        return round(round(float(t) / self._dt) * self._dt, 9)

    def _between(self, data: mujoco.MjData, t: float) -> dict[tuple[int, int], tuple[float, float, float, float]]:
        """Pairs in contact at a physics step since the last exposure: (first step [s], last step [s], largest
        normal force [N], deepest penetration [m])."""
        if not self._sensor_pairs:
            return {}
        h = data.history
        if max(h[self._force_list].tolist()) <= 0.0:  # the usual exposure: nothing touched (a numpy any() costs more)
            return {}
        times, values = h[self._times], h[self._values]
        hit = (values[..., 0] > 0) & (times >= self._t_last - 1e-9) & (times < t - 1e-9)
        out: dict[tuple[int, int], tuple[float, float, float, float]] = {}
        for s in np.flatnonzero(hit.any(axis=1)).tolist():
            k = hit[s]
            first, last = self._on_grid(times[s][k].min()), self._on_grid(times[s][k].max())
            force, depth = float(values[s][k, 1].max()), float((-values[s][k, 4]).max())
            key = self._sensor_pairs[s]
            if key in out:
                f0, l0, fo, de = out[key]
                first, last, force, depth = min(first, f0), max(last, l0), max(force, fo), max(depth, de)
            out[key] = (first, last, force, depth)
        return out

    def update(self, data: mujoco.MjData, t: float) -> ContactReport:
        """The contacts of ``data`` at exposure time t [s]. Plain Python over the contact list: a team has a few
        contacts per robot, where each numpy call would cost more than the loop."""
        ids, wheel = self._ids, self._wheels
        on_floor = [False] * self._n
        pair = []
        for k, (a, b) in enumerate(data.contact.geom.tolist()):
            ea, eb = ids[a], ids[b]
            if ea < 0 or eb < 0:  # with the floor: a robot's wheel rolling on it?
                r = wheel[b] if ea < 0 else wheel[a]
                if r >= 0:
                    on_floor[r] = True
            elif ea != eb and (ea, eb) not in self._riding:
                pair.append(k)
        between = self._between(data, t)
        self._t_last = t
        if not self._open and not pair and not between:
            return ContactReport([], [], np.array(on_floor))
        now: dict[tuple[int, int], tuple[float, float]] = {}
        for k in pair:
            g1, g2 = data.contact.geom[k]
            key = (min(ids[g1], ids[g2]), max(ids[g1], ids[g2]))
            mujoco.mj_contactForce(self.model, data, int(k), self._force)
            force, depth = float(self._force[0]), float(-data.contact.dist[k])
            f, d = now.get(key, (0.0, 0.0))
            now[key] = (max(f, force), max(d, depth))
        new = sorted(set(now) - set(self._open))
        started = [Episode(self._names[a], self._names[b], between.get((a, b), (t,))[0]) for a, b in new]
        self._open.update(zip(new, started))
        brief = [  # began and ended between two exposures
            Episode(self._names[a], self._names[b], first, round(last + self._dt, 9), force, depth)
            for (a, b), (first, last, force, depth) in sorted(between.items())
            if (a, b) not in now and (a, b) not in self._open
        ]
        for key, (force, depth) in now.items():
            ep = self._open[key]
            ep.max_force_n, ep.max_depth_m = max(ep.max_force_n, force), max(ep.max_depth_m, depth)
        ended = [self._open.pop(key) for key in sorted(set(self._open) - set(now))]
        for ep in ended:
            ep.t_end = t
        return ContactReport(started + brief, ended + brief, np.array(on_floor))

    def still_open(self) -> list[Episode]:
        """The episodes in progress (at the end of a run), in pair order."""
        return [self._open[key] for key in sorted(self._open)]


@dataclass(frozen=True)
class Overlap:
    """Two entities whose geoms intersect in a scene at rest."""

    a: str
    b: str
    body_a: str
    body_b: str
    depth_m: float


OVERLAP_TOL_M = 1e-4
"""Penetration [m] below which geoms at rest count as touching, not overlapping (round-off of placement)."""


def overlaps(model: mujoco.MjModel, robot_names: list[str], riders: dict[str, str] | None = None) -> list[Overlap]:
    """Entity pairs whose collision geoms intersect by more than :data:`OVERLAP_TOL_M` in the model's initial
    configuration (MuJoCo's own collision detection), the deepest contact of each pair (a UAV of ``riders``
    is an entity of its own)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    entity = geom_entities(model, robot_names, riders)
    deepest: dict[tuple[str, str], Overlap] = {}
    for k in range(data.ncon):
        c = data.contact[k]
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        e1, e2 = entity[g1], entity[g2]
        if e1 is None or e2 is None or e1 == e2 or -c.dist <= OVERLAP_TOL_M:
            continue
        if e2 < e1:
            e1, e2, g1, g2 = e2, e1, g2, g1
        bodies = (model.body(model.geom_bodyid[g1]).name, model.body(model.geom_bodyid[g2]).name)
        found = Overlap(e1, e2, *bodies, float(-c.dist))
        if (e1, e2) not in deepest or found.depth_m > deepest[(e1, e2)].depth_m:
            deepest[(e1, e2)] = found
    return [deepest[key] for key in sorted(deepest)]
