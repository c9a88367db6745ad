"""Scene composition with MjSpec: an arena, N QGV robots attached with name prefixes, box obstacles.

Robot ``name`` is attached from ``models/qgv/qgv.xml`` with prefix ``"<name>/"`` (so its left wheel joint is
``leader/left_wheel``) on a frame at its initial pose. Obstacles are 1 × 1 m boxes by default: static ones
are world geoms, moving ones are mocap bodies whose pose the plant sets (``p(t) = center + velocity·t``).
The compiled scene is saved as ``scene.xml`` in the run directory with its meshes in ``assets/`` beside it
(relative paths), so that anyone can open the folder in MuJoCo wherever it is moved.
"""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.aerial.uav_carrier import FOOT_DROP_M
from controllers.qgv import WHEEL_RADIUS_M
from twin.physics.hardware import apply_hardware
from twin.scenario import HardwareCfg, ObstacleCfg, PolylineCfg, Scenario
from twin.scenario.arenas import ARENA_FILES
from twin.scenario.shipped import shipped

MODELS_DIR = shipped("models")
ROBOT_FILE = MODELS_DIR / "qgv" / "qgv.xml"
UAV_FILE = MODELS_DIR / "uav" / "uav.xml"
OBSTACLE_PREFIX = "obstacle/"
MESH_DIR = "assets"
"""Folder of a saved scene's meshes, next to its ``scene.xml``."""


@dataclass(frozen=True)
class RobotPlacement:
    """A robot to attach: its name (the prefix) and initial pose of its reference point."""

    name: str
    x_m: float
    y_m: float
    yaw_rad: float
    hardware: HardwareCfg | None = None
    """The robot's true hardware (None: the nominal robot file as it is)."""


def yaw_quat(yaw: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``yaw`` about the world z axis."""
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def _child_spec(path: Path, parent: mujoco.MjSpec) -> mujoco.MjSpec:
    """A model file to attach to ``parent``, with the parent's physics step (``MjSpec.attach`` keeps the
    parent's and warns about every child whose file says another)."""
    spec = mujoco.MjSpec.from_file(str(path))
    spec.option.timestep = parent.option.timestep
    return spec


def _robot_spec(hardware: HardwareCfg | None, parent: mujoco.MjSpec) -> mujoco.MjSpec:
    """A fresh robot spec (one per attachment) with absolute mesh paths, so a saved scene reloads, and the
    robot's hardware written in (``twin.physics.hardware``)."""
    spec = _child_spec(ROBOT_FILE, parent)
    mesh_dir = (ROBOT_FILE.parent / spec.meshdir).resolve()
    for mesh in spec.meshes:
        mesh.file = str(mesh_dir / mesh.file)
    if hardware is not None:
        apply_hardware(spec, hardware)
    return spec


def build_spec(
    arena: str,
    robots: list[RobotPlacement],
    obstacles: Sequence[ObstacleCfg] = (),
    physics_dt_s: float = 0.001,
    tyre_floor_friction: float | None = None,
) -> mujoco.MjSpec:
    """Compose the scene: arena + robots (prefix ``name/``) + obstacles (prefix ``obstacle/``).

    ``tyre_floor_friction`` sets the drive tyres' sliding friction coefficient of the robots placed without
    their own hardware (the robot's contact geoms have priority over the floor, so their coefficient is the
    contact's).
    """
    spec = mujoco.MjSpec.from_file(str(ARENA_FILES[arena]))
    spec.option.timestep = physics_dt_s
    for r in robots:
        frame = spec.worldbody.add_frame(pos=[r.x_m, r.y_m, 0.0], quat=yaw_quat(r.yaw_rad))
        hardware = r.hardware
        if hardware is None and tyre_floor_friction is not None:
            hardware = HardwareCfg(tyre_friction=(tyre_floor_friction, tyre_floor_friction))
        spec.attach(_robot_spec(hardware, spec), frame=frame, prefix=f"{r.name}/")
    for o in obstacles:
        _add_obstacle(spec, o)
    return spec


PAD_CENTRE_M = (-0.2, 0.0, 0.42)
"""The landing pad's centre in a carrier's base frame [m]: over the electronics, above the arm."""
PAD_HALF_SIZE_M = (0.22, 0.20, 0.004)
PAD_MASS_KG = 0.4


def pad_top_offset_m() -> np.ndarray:
    """The pad's top centre in the carrier's base frame [m]."""
    return np.array([PAD_CENTRE_M[0], PAD_CENTRE_M[1], PAD_CENTRE_M[2] + PAD_HALF_SIZE_M[2]])


def add_landing_pad(spec: mujoco.MjSpec, robot: str) -> None:
    """Mount a landing pad on robot ``robot``'s base (a carrier of a UAV, ``models/qgv/README.md``): a
    0.44 × 0.40 m plate of 0.4 kg on a mast over the electronics block, its top 0.502 m above the floor."""
    base = spec.body(f"{robot}/base")
    pad = base.add_geom()
    pad.name, pad.type = f"{robot}/pad", mujoco.mjtGeom.mjGEOM_BOX
    pad.size, pad.pos, pad.mass = list(PAD_HALF_SIZE_M), list(PAD_CENTRE_M), PAD_MASS_KG
    pad.contype = pad.conaffinity = 1
    pad.friction = [1.0, 0.005, 0.0001]
    pad.rgba = [0.85, 0.85, 0.80, 1.0]
    mast = base.add_geom()
    mast.name, mast.type = f"{robot}/pad_mast", mujoco.mjtGeom.mjGEOM_CYLINDER
    bottom = 0.14  # the electronics block's top
    mast.size = [0.015, (PAD_CENTRE_M[2] - bottom) / 2, 0.0]
    mast.pos = [PAD_CENTRE_M[0], 0.0, (PAD_CENTRE_M[2] + bottom) / 2]
    mast.contype = mast.conaffinity = 0
    mast.density, mast.group, mast.rgba = 0.0, 2, [0.3, 0.3, 0.32, 1.0]


def add_uav(spec: mujoco.MjSpec, name: str, pos: Sequence[float], yaw_rad: float = 0.0) -> None:
    """Attach ``models/uav/uav.xml`` as ``name/`` with its body origin (the centre of mass) at ``pos`` [m]
    (0.085 m above a surface it stands on)."""
    frame = spec.worldbody.add_frame(pos=[pos[0], pos[1], pos[2] - FOOT_DROP_M], quat=yaw_quat(yaw_rad))
    spec.attach(_child_spec(UAV_FILE, spec), frame=frame, prefix=f"{name}/")


def _add_obstacle(spec: mujoco.MjSpec, o: ObstacleCfg) -> None:
    half = [o.size_m[0] / 2, o.size_m[1] / 2, o.height_m / 2]
    name = f"{OBSTACLE_PREFIX}{o.name}"
    parent = spec.worldbody
    pos = [o.center_m[0], o.center_m[1], o.height_m / 2]
    if o.moving:
        parent = spec.worldbody.add_body(name=name, pos=pos, mocap=True)
        pos = [0.0, 0.0, 0.0]
    parent.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        pos=pos,
        rgba=[0.75, 0.35, 0.2, 1.0],
        friction=[0.6, 0.005, 0.0001],
    )


CONTACT_SENSOR_PREFIX = "contact:"
"""Name prefix of the per-step contact sensors (``contact:<entity a>|<geom or robot b>``)."""
MAX_PAIR_SENSOR_ROBOTS = 12
"""Teams up to this size get a contact sensor per entity pair; larger ones are watched at the exposures only
(the sensors scan every contact at every step: N² of them would cost more than the physics)."""
_FOUND_FORCE_DIST = (1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)) | (
    1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)
)
_FOUND_FORCE_DIST |= 1 << int(mujoco.mjtConDataField.mjCONDATA_DIST)
_MAXFORCE = 2  # the contact sensor's "maxforce" reduction: its slot holds the pair's largest-force contact


def add_contact_sensors(spec: mujoco.MjSpec, robots: Sequence[str], nsample: int, uavs: Sequence[str] = ()) -> None:
    """One MuJoCo contact sensor per pair of a robot and another robot, an obstacle or a wall (``found``,
    the contact force and penetration of the pair's largest-force contact), each with a history of
    ``nsample`` physics steps: read at every exposure, they show contacts that begin and end between two
    exposures, with no Python per step (``twin.physics.contacts``). The geoms of ``uavs`` are no walls:
    their contacts are seen at the exposures."""
    if len(robots) > MAX_PAIR_SENSOR_ROBOTS:
        return
    prefixes = tuple(f"{r}/" for r in (*robots, *uavs))
    others = [  # walls and obstacles: every named geom but the floor and the robots' own
        g.name
        for g in spec.geoms
        if g.name
        and g.type != mujoco.mjtGeom.mjGEOM_PLANE
        and (g.contype or g.conaffinity)  # a visual geom touches nothing
        and not g.name.startswith(prefixes)
    ]
    targets: list[tuple[str, mujoco.mjtObj, str]] = []
    for i, a in enumerate(robots):
        targets += [(a, mujoco.mjtObj.mjOBJ_XBODY, f"{b}/base") for b in robots[i + 1 :]]
        targets += [(a, mujoco.mjtObj.mjOBJ_GEOM, g) for g in others]
    for a, reftype, ref in targets:
        spec.add_sensor(
            name=f"{CONTACT_SENSOR_PREFIX}{a}|{ref.removesuffix('/base')}",
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_XBODY,
            objname=f"{a}/base",
            reftype=reftype,
            refname=ref,
            intprm=[_FOUND_FORCE_DIST, _MAXFORCE, 1],
            nsample=nsample,
        )


def build_scene(scn: Scenario) -> mujoco.MjSpec:
    """The scene of a validated scenario."""
    placements = []
    for r in scn.robots:
        hw = scn.hardware_of(r.name)
        placements.append(
            RobotPlacement(r.name, r.start.x_m, r.start.y_m, r.start.heading_rad, None if hw.nominal else hw)
        )
    spec = build_spec(scn.arena, placements, scn.obstacles, scn.timing.physics_dt_s)
    uavs = [] if scn.aerial is None else [u.name for u in scn.aerial.uavs]
    if scn.aerial is not None:
        for u in scn.aerial.uavs:  # each UAV stands on its carrier's pad (the fire mission)
            start = next(r.start for r in scn.robots if r.name == u.carrier)
            add_landing_pad(spec, u.carrier)
            c, s = math.cos(start.heading_rad), math.sin(start.heading_rad)
            dx, dy, dz = pad_top_offset_m()
            top = (start.x_m + c * dx - s * dy, start.y_m + s * dx + c * dy, WHEEL_RADIUS_M + dz)  # q at axle height
            add_uav(spec, u.name, [top[0], top[1], top[2] + FOOT_DROP_M], start.heading_rad)
            spec.camera(f"{u.name}/down").fovy = scn.aerial.camera.fovy_deg
    if scn.fire is not None:
        from twin.physics.fire import add_fire, fire_of
        from twin.physics.forest import add_forest, mission_tracks

        centre, a, _ = fire_of(scn).ellipse(scn.duration_s)
        starts = [np.array([r.start.x_m, r.start.y_m]) for r in scn.robots]
        trajectory = getattr(scn.robots[0].controller, "trajectory", None)
        path = np.array(trajectory.corners_m) if isinstance(trajectory, PolylineCfg) else starts[0][None]
        add_forest(spec, mission_tracks(path, starts), centre, a)
        add_fire(spec)
    if scn.plant == "mujoco":
        steps = round(1.0 / (scn.mocap_params().rate_hz * scn.timing.physics_dt_s))
        add_contact_sensors(spec, scn.robot_names, steps, uavs)
    return spec


def compile_model(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """Compile and configure for instability *detection*: MuJoCo's silent auto-reset is disabled."""
    model = spec.compile()
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    return model


def save_scene(spec: mujoco.MjSpec, path: Path) -> None:
    """Write the composed scene to ``path`` with every mesh file copied into ``assets/`` beside it and named
    relative to it: the folder loads and renders wherever it is moved, whatever becomes of the checkout."""
    root = ET.fromstring(spec.to_xml())
    copied: dict[Path, str] = {}
    for mesh in root.iter("mesh"):
        source = mesh.get("file")
        if source is None:
            continue
        src = Path(source)
        if src not in copied:
            name = src.name if src.name not in copied.values() else f"{len(copied)}_{src.name}"
            (path.parent / MESH_DIR).mkdir(exist_ok=True)
            shutil.copyfile(src, path.parent / MESH_DIR / name)
            copied[src] = name
        mesh.set("file", f"{MESH_DIR}/{copied[src]}")
    ET.indent(root, space="  ")
    path.write_text(ET.tostring(root, encoding="unicode") + "\n")
