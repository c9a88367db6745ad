"""The run validator: events for states a physics twin must never present as valid results.

Checked at every motion-capture exposure (in batches at the control ticks, vectorised over exposures and
robots), for each robot:

- ``robot_airborne``: none of its wheels (the two drive wheels and the caster) touches the floor for longer
  than ``airborne_s`` (0.1 s: the free fall of a 5 cm drop, ½·g·t² = 4.9 cm, while a wheel bouncing off a
  contact or an obstacle's edge leaves the floor for a few milliseconds);
- ``robot_flipped``: its body tilts more than ``tilt_deg`` from upright (30°, below its smallest static
  tip-over angle, atan(0.110 / 0.160) = 34.5° forward over the axle, from the centre of mass of the model
  card; on the flat floor a driving robot tilts by well under a degree);
- ``robot_left_arena``: its reference point q is outside the arena's floor (the floor plane's extent; a
  MuJoCo plane is infinite for contacts, so a thrown robot would otherwise roll on beyond the drawn floor);
- ``robot_overspeed``: its planar speed exceeds ``overspeed_factor`` (1.25) times the fastest its motors can
  drive it, the no-load rim speed at full battery voltage (eqs. 4.3–4.4 at steady state, from the compiled
  ``<dcmotor>``): only an impact or an interpenetration throws a robot faster.

Each event is raised once per episode, when the condition starts to hold, and names the robot, the time and
the quantity; an episode ends when the robot is back on its wheels, upright within half the tilt bound,
inside the floor, or below its motors' top speed (the hysteresis keeps a robot pushed at about the limit
from raising an event per exposure). A run with any of them has ``status: invalid`` (``twin.run.runner``). The
kinematic plant has no contacts and cannot tip, so only the arena and speed checks apply to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

VALIDATOR_EVENTS = ("robot_airborne", "robot_flipped", "robot_left_arena", "robot_overspeed")
"""Event types of the validator, also the ``metrics.json`` keys that count them."""


@dataclass(frozen=True)
class ValidatorParams:
    """Thresholds of the validator (module docstring for their reasons)."""

    airborne_s: float = 0.1
    tilt_deg: float = 30.0
    overspeed_factor: float = 1.25


def floor_extent(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(centre (2,), half extents (2,)) [m] of the arena's floor: its largest plane geom."""
    planes = np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
    g = planes[np.argmax(model.geom_size[planes, 0] * model.geom_size[planes, 1])]
    return model.geom_pos[g, :2].copy(), model.geom_size[g, :2].copy()


def top_speed_m_s(model: mujoco.MjModel, robot: str) -> float:
    """The fastest the motors drive robot ``robot`` [m/s]: r·K·V/(R·b + K²)/G at the battery voltage."""
    act = model.actuator(f"{robot}/left_motor")
    volts = float(act.ctrlrange[1])
    k, r_a, b = float(act.gainprm[1]), float(act.gainprm[0]), float(model.actuator_damping[act.id])
    wheel = k * volts / (r_a * b + k * k) / float(act.gear[0])
    return float(model.geom(f"{robot}/left_wheel_geom").size[0]) * wheel


class RunValidator:
    """Stateful checks of the module docstring over the exposures of one run."""

    def __init__(
        self,
        model: mujoco.MjModel,
        robot_names: list[str],
        period_s: float,
        contacts: bool = True,
        params: ValidatorParams = ValidatorParams(),
    ) -> None:
        self.names = list(robot_names)
        self.params = params
        self.contacts = contacts
        self.center, self.half = floor_extent(model)
        self.limit = np.array([params.overspeed_factor * top_speed_m_s(model, r) for r in self.names])
        self._airborne_frames = max(1, math.ceil(params.airborne_s / period_s - 1e-9))
        n = len(self.names)
        self._off_floor = np.zeros(n, dtype=int)  # consecutive exposures with no wheel on the floor
        self._active = {kind: np.zeros(n, dtype=bool) for kind in VALIDATOR_EVENTS}
        self._clear = True  # no episode in progress and no robot off the floor

    def check(
        self, t: np.ndarray, state: dict[str, np.ndarray], on_floor: np.ndarray
    ) -> list[tuple[float, str, dict[str, Any]]]:
        """Events for K exposures at times t (K,): ``state`` holds (K, N) arrays x, y, z [m], vx, vy [m/s] and
        tilt [rad] of every robot's q; ``on_floor`` (K, N) whether a wheel touches the floor."""
        p = self.params
        speed = np.hypot(state["vx"], state["vy"])
        dx, dy = np.abs(state["x"] - self.center[0]), np.abs(state["y"] - self.center[1])
        bound = math.radians(p.tilt_deg)
        usual = on_floor & (speed <= self.limit) & (dx <= self.half[0]) & (dy <= self.half[1])
        if self.contacts:
            usual &= state["tilt"] <= bound
        if self._clear and usual.all():
            return []  # the usual batch: every robot on its wheels, upright, inside, within its speed
        self._clear = False
        airborne = np.zeros(on_floor.shape, dtype=bool)
        if self.contacts and (self._off_floor.any() or not on_floor.all()):  # the usual batch: all on the floor
            for k in range(len(t)):
                self._off_floor = np.where(on_floor[k], 0, self._off_floor + 1)
                airborne[k] = self._off_floor >= self._airborne_frames
        elif self.contacts:
            self._off_floor[:] = 0
        outside = (dx > self.half[0]) | (dy > self.half[1])
        tilted = state["tilt"] if self.contacts else np.zeros_like(speed)
        limits = {  # (the condition starts, the episode is over): the hysteresis of the module docstring
            "robot_airborne": (airborne, on_floor),
            "robot_flipped": (tilted > bound, tilted < bound / 2.0),
            "robot_left_arena": (outside, ~outside),
            "robot_overspeed": (speed > self.limit, speed < self.limit / p.overspeed_factor),
        }
        events = []
        for kind, (begins, over) in limits.items():
            active = self._active[kind]
            if not active.any() and not begins.any():
                continue  # the usual batch: nothing to report, nothing to end
            for k in range(len(t)):
                starts = begins[k] & ~active
                active = (active | begins[k]) & ~over[k]
                for i in np.flatnonzero(starts):
                    events.append(
                        (float(t[k]), kind, {"robot": self.names[i], **self._quantity(kind, state, k, int(i))})
                    )
            self._active[kind] = active
        events.sort(key=lambda e: e[0])  # in time order across the kinds
        self._clear = not self._off_floor.any() and not any(a.any() for a in self._active.values())
        return events

    def _quantity(self, kind: str, s: dict[str, np.ndarray], k: int, i: int) -> dict[str, Any]:
        if kind == "robot_airborne":
            return {"z_m": float(s["z"][k, i]), "off_floor_s": self.params.airborne_s}
        if kind == "robot_flipped":
            return {"tilt_deg": math.degrees(float(s["tilt"][k, i])), "bound_deg": self.params.tilt_deg}
        if kind == "robot_left_arena":
            return {"x_m": float(s["x"][k, i]), "y_m": float(s["y"][k, i]), "floor_half_extent_m": self.half.tolist()}
        return {"speed_m_s": float(np.hypot(s["vx"][k, i], s["vy"][k, i])), "limit_m_s": float(self.limit[i])}
