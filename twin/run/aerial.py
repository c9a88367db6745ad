"""The UAVs of a run (the scenario's ``aerial`` block), flown in the same physics as the robots that carry
them: the loop's :class:`twin.run.chain.AerialTeam`.

Every control period (``aerial.control_rate_hz``) it reads each UAV's state and its carrier's pad from the
plant (the UAV's own navigation is taken as exact: no GPS or INS error is modelled), hands the mission
(``controllers.aerial.fire_mission``) what it knows, and sets the rotors' thrusts from each UAV's geometric flight
controller (``controllers.aerial.quadrotor``). Every camera period it renders the downward camera of each UAV in
the air (``twin.outputs.video.onboard_camera``, the world's fire drawn from its spread model by
``twin.physics.fire``) and passes what ``controllers.aerial.fire_detection`` finds in the pixels to the mission.

Logged: the ``uav`` table (one row per UAV every ``LOG_PERIOD_S``: time, UAV, position, velocity,
reference, phase, rotor thrusts) and the mission's events (``uav_takeoff``, ``uav_airborne``,
``search_start``, ``fire_detected``, ``fire_alarm``, ``fire_estimate``, ``uav_return``, ``uav_landed``).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from controllers.aerial.fire_detection import PinholeCamera, detect_fire
from controllers.aerial.fire_mission import AIRBORNE, FireMission, MissionPlan, UavPhase, UavSpec, UavView
from controllers.aerial.quadrotor import FlightState, QuadrotorController
from controllers.formation.leader_follower import FormationSlot
from twin.outputs.runlog import RunLog
from twin.outputs.video.onboard_camera import OnboardCameras
from twin.physics.fire import fire_geoms, fire_of
from twin.physics.plant import MujocoPlant
from twin.physics.scene import pad_top_offset_m
from twin.scenario import Scenario

LOG_PERIOD_S = 0.05


def mission_plan(scn: Scenario) -> tuple[MissionPlan, list[UavSpec]]:
    a = scn.aerial
    assert a is not None
    plan = MissionPlan(
        takeoff_s=a.takeoff_s,
        altitude_m=a.altitude_m,
        climb_m_s=a.climb_m_s,
        search_path_m=tuple(a.search_path_m),
        search_speed_m_s=a.search_speed_m_s,
        observe_s=a.observe_s,
        observe_radius_m=a.observe_radius_m,
        perimeter_speed_m_s=a.perimeter_speed_m_s,
        perimeter_standoff_m=a.perimeter_standoff_m,
        formation_angle_rad=math.radians(a.formation_angle_deg),
        replan_s=a.replan_s,
        track_s=a.track_s,
        link_delay_s=scn.team_link_params().delay_s,
    )
    specs = [
        UavSpec(
            u.name,
            u.carrier,
            None
            if u.distance_m is None or u.angle_deg is None
            else FormationSlot.from_degrees(u.distance_m, u.angle_deg),
            u.altitude_offset_m,
        )
        for u in a.uavs
    ]
    return plan, specs


def carrier_pad(model: mujoco.MjModel, data: mujoco.MjData, base: int) -> tuple[np.ndarray, np.ndarray]:
    """The landing pad's top centre [m] and its velocity [m/s], world, of the carrier whose base body is ``base``."""
    arm = data.xmat[base].reshape(3, 3) @ pad_top_offset_m()
    v6 = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, base, v6, 0)
    return data.xpos[base] + arm, v6[3:] + np.cross(v6[:3], arm)


def flight_state(data: mujoco.MjData, qposadr: int, dofadr: int) -> FlightState:
    """A UAV's state from its free joint: position, world velocity, rotation, body angular velocity."""
    q, v, j, k = data.qpos, data.qvel, qposadr, dofadr
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, q[j + 3 : j + 7])
    return FlightState(q[j : j + 3].copy(), v[k : k + 3].copy(), rot.reshape(3, 3), v[k + 3 : k + 6].copy())


class UavTeam:
    """Flies a scenario's UAVs in a run (module docstring); close it to stop its camera worker."""

    def __init__(self, scn: Scenario, plant: MujocoPlant, run_dir: Path, log: RunLog) -> None:
        a = scn.aerial
        assert a is not None
        self.m, self.d, self.log = plant.model, plant.data, log
        self.n_ticks = round(1.0 / (a.control_rate_hz * plant.dt))
        self._every_frame = max(1, round(1.0 / (a.camera.rate_hz * plant.dt)) // self.n_ticks)
        self._every_log = max(1, round(LOG_PERIOD_S / (self.n_ticks * plant.dt)))
        self._k = 0
        plan, specs = mission_plan(scn)
        self.mission = FireMission(plan, specs)
        self.names = [u.name for u in a.uavs]
        joints = [self.m.joint(f"{n}/root") for n in self.names]
        self._qpos = [j.qposadr[0] for j in joints]
        self._dof = [j.dofadr[0] for j in joints]
        self._rotors = [[self.m.actuator(f"{n}/rotor{i}").id for i in range(1, 5)] for n in self.names]
        self._carrier = [self.m.body(f"{u.carrier}/base").id for u in a.uavs]
        self._camera = [self.m.camera(f"{n}/down").id for n in self.names]
        self.controllers = {n: QuadrotorController() for n in self.names}
        starts = {r.name: r.start.heading_rad for r in scn.robots}
        self._yaw = {u.name: float(starts[u.carrier]) for u in a.uavs}  # as they stand on the pads
        self.fire = fire_of(scn)  # the world's fire: drawn for the cameras, never read by the mission
        assert scn.fire is not None  # fire_of refused a scenario without one
        self._front_m = scn.fire.front_width_m
        cam = a.camera
        self.pinhole = PinholeCamera(cam.width_px, cam.height_px, cam.fovy_deg)
        self.cameras = OnboardCameras(run_dir / "scene.xml", cam.width_px, cam.height_px)

    def close(self) -> None:
        self.cameras.close()

    def step(self, t: float) -> None:
        states = [flight_state(self.d, q, v) for q, v in zip(self._qpos, self._dof)]
        views = {}
        for i, (name, s) in enumerate(zip(self.names, states)):
            pad, pad_v = carrier_pad(self.m, self.d, self._carrier[i])
            views[name] = UavView(s.position, s.velocity, pad, pad_v)
        if self._k % self._every_frame == 0:
            self._look(t)
        refs = self.mission.step(t, views)
        heading = self.mission.search_heading(t)
        for i, (name, s) in enumerate(zip(self.names, states)):
            ref = refs[name]
            if heading is not None:
                self._yaw[name] = heading
            thrust = (
                self.controllers[name](s, ref.position_m, self._yaw[name], ref.velocity_m_s) if ref.rotors_on else 0.0
            )
            self.d.ctrl[self._rotors[i]] = thrust
        for event in self.mission.events:
            self.log.event(event[0], event[1], **event[2])
        self.mission.events.clear()
        if self._k % self._every_log == 0:
            self._log(t, states, refs)
        self._k += 1

    def _look(self, t: float) -> None:
        """Render every airborne UAV's camera and pass what it sees to the mission."""
        geoms = fire_geoms(self.fire, t, self._front_m)
        for i, name in enumerate(self.names):
            if self.mission.phase(name) not in AIRBORNE:
                continue
            image = self.cameras.capture(f"{name}/down", self.d.qpos, self.d.mocap_pos, geoms)
            c = self._camera[i]
            det = detect_fire(image, self.pinhole, self.d.cam_xpos[c].copy(), self.d.cam_xmat[c].reshape(3, 3).copy())
            if det is not None:
                self.mission.detection(t, name, det)

    def _log(self, t: float, states: list[FlightState], refs: dict) -> None:
        n = len(self.names)
        pos = np.array([s.position for s in states])
        vel = np.array([s.velocity for s in states])
        ref = np.array([refs[name].position_m for name in self.names])
        thrust = np.array([self.d.ctrl[r] for r in self._rotors])
        block = {"t": [t] * n, "uav": list(self.names), "phase": [self.mission.phase(u).value for u in self.names]}
        for k, axis in enumerate("xyz"):
            block[axis] = pos[:, k]
            block[f"v{axis}"] = vel[:, k]
            block[f"ref_{axis}"] = ref[:, k]
        for k in range(4):
            block[f"thrust{k + 1}"] = thrust[:, k]
        self.log.append("uav", block)


__all__ = ["UavPhase", "UavTeam", "carrier_pad", "flight_state", "mission_plan"]
