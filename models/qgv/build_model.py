"""Generate the MuJoCo model of the Quanser QGV: ``qgv.xml`` and its visual meshes in ``assets/``.

Run from anywhere::

    python models/qgv/build_model.py            # rewrites models/qgv/qgv.xml and models/qgv/assets/*.stl
    python models/qgv/build_model.py --out DIR  # writes DIR/qgv.xml and DIR/assets/*.stl instead

The robot is a set of rigid parts. Each part is a closed, low-poly ``trimesh`` solid, described in the
frame of the MuJoCo body that carries it, with an assumed mass. The part's density is derived from that
mass and the solid's volume, and ``trimesh`` integrates the solid to give the body's centre of mass and
its inertia tensor about that centre. These are written as explicit ``<inertial pos mass fullinertia>``
elements, so the inertia of every body follows from the geometry on screen and a single mass figure.
The same solids are written as binary STL visual meshes. Collision uses primitives only (cylinders for
the drive wheels, a sphere for the caster wheel, a box for the chassis): they are the cheapest MuJoCo
collision pairs and keep the contact count at five on a floor.

Frames (docs/conventions.md, REP 103): the ``base`` body's origin is the reference point q of the thesis
(§2.3), the midpoint of the driven axle at wheel-centre height; x forward, y left, z up. The floor is at
z = -r = -0.078 m in this frame, and the robot is placed in the file at z = +0.078 m.

Every number carries its unit in its name and its source in the docstring under it: "thesis §2.7.1",
"thesis Table 4.1", or "assumption: why". models/qgv/README.md (the model card) tabulates them all.
The output is a pure function of the constants below: running the script twice gives identical bytes.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from controllers.qgv import (
    BATTERY_V,
    CASTER_AXIS_BEHIND_Q_M,
    CASTER_SWIVEL_DAMPING_NM_S,
    CASTER_TRAIL_M,
    HALF_AXLE_M,
    WHEEL_RADIUS_M,
    MotorModel,
)

HERE = Path(__file__).resolve().parent

# ---------------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Geometry:
    """Kinematic dimensions of the QGV, in metres, in the base frame (origin q, x forward, z up)."""

    wheel_radius_m: float = WHEEL_RADIUS_M
    """Drive-wheel radius r (``controllers.qgv``; thesis §2.7.1)."""
    axle_length_m: float = 2.0 * HALF_AXLE_M
    """Wheel-to-wheel distance 2h (``controllers.qgv``; thesis §2.7.1)."""
    wheel_width_m: float = 0.03
    """Drive-wheel tyre width w. Assumption: a typical 150 mm-class robot wheel. It sets the tyre's
    scrub (torsional friction) torque when the robot turns; see ``wheel_contact_halfwidth_m``."""
    wheel_contact_halfwidth_m: float = 0.0075
    """Half-length of the drive-wheel collision cylinder, w/4. A cylinder on a plane touches it at two
    rim points, one per cap, so they are 2·(w/4) = w/2 apart. Their sliding friction then resists the
    wheel's spin about the vertical with mu·N·w/4, the scrub torque of a uniformly loaded contact
    patch of width w (a full-width cylinder would double it and visibly stall slow turns)."""
    caster_offset_m: float = CASTER_AXIS_BEHIND_Q_M
    """Distance of the rear (caster) swivel axis behind the driven axle (``controllers.qgv``; §2.7.1)."""
    caster_trail_m: float = CASTER_TRAIL_M
    """Horizontal trail from the swivel axis back to the caster wheel's axle. Assumption: a common
    value for small swivel casters; any positive trail makes the caster self-aligning."""
    caster_radius_m: float = 0.03
    """Caster wheel radius. Assumption: small rear wheel that fits under a chassis whose underside is
    at axle height (see ``chassis_min_m``)."""
    caster_width_m: float = 0.02
    """Caster wheel width (visual and inertia only; the collision geom is a sphere). Assumption."""
    chassis_min_m: tuple[float, float, float] = (-0.38, -0.165, 0.0)
    """Chassis box, lower corner. Assumption: 0.48 x 0.33 x 0.06 m aluminium box whose underside is at
    axle height (0.078 m ground clearance), fitting between the wheels with 2 cm clearance and
    covering the caster."""
    chassis_max_m: tuple[float, float, float] = (0.10, 0.165, 0.06)
    """Chassis box, upper corner. Assumption (see ``chassis_min_m``)."""
    electronics_min_m: tuple[float, float, float] = (-0.30, -0.08, 0.06)
    """Battery/electronics block (battery, HiQ DAQ, Gumstix, radio), lower corner. Assumption."""
    electronics_max_m: tuple[float, float, float] = (-0.10, 0.08, 0.14)
    """Battery/electronics block, upper corner. Assumption."""
    turret_pos_m: tuple[float, float, float] = (0.0, 0.0, 0.06)
    """Manipulator mount on the chassis top, above q. Assumption: arm at the front, as on the QGV."""
    turret_radius_m: float = 0.05
    """Manipulator base turret radius. Assumption."""
    turret_height_m: float = 0.08
    """Manipulator base turret height. Assumption."""
    link1_length_m: float = 0.22
    """Upper arm length, held vertical (stowed pose). Assumption."""
    link1_section_m: float = 0.05
    """Upper arm square cross-section side. Assumption."""
    link2_length_m: float = 0.16
    """Forearm length, held horizontal and pointing forward (stowed pose). Assumption."""
    link2_section_m: float = 0.045
    """Forearm square cross-section side. Assumption."""
    gripper_size_m: tuple[float, float, float] = (0.06, 0.08, 0.09)
    """Gripper block (x, y, z extents), hanging below the forearm tip. Assumption."""


@dataclass(frozen=True)
class Masses:
    """Assumed part masses in kg (the thesis gives none; docs/decisions.md, "masses"). Total 11.4 kg: a heavy research
    platform with a 4-DOF arm; identifiable later from logs."""

    chassis_kg: float = 5.5
    """Frame, two motors with 40:1 gearboxes, wheel and caster mounts. Assumption."""
    electronics_kg: float = 2.6
    """12 V battery pack, HiQ DAQ, Gumstix, radio, housing. Assumption."""
    turret_kg: float = 0.9
    """Arm base with its joint-1 servo. Assumption."""
    link1_kg: float = 0.6
    """Upper arm with the joint-2/3 servos. Assumption."""
    link2_kg: float = 0.45
    """Forearm with the joint-4 servo. Assumption."""
    gripper_kg: float = 0.35
    """Gripper. Assumption."""
    wheel_kg: float = 0.40
    """One drive wheel (hub and rubber tyre). Assumption."""
    caster_fork_kg: float = 0.12
    """Caster swivel fork. Assumption."""
    caster_wheel_kg: float = 0.08
    """Caster wheel. Assumption."""


@dataclass(frozen=True)
class Contact:
    """Contact and passive-joint parameters. Assumptions (the thesis gives none); see the model card."""

    wheel_friction: tuple[float, float, float] = (0.9, 0.005, 0.0001)
    """Drive tyre on the lab floor: sliding, torsional (m), rolling (m). Sliding 0.9 is rubber on a
    sealed lab floor. condim 3, so only the sliding value acts; torsional scrub comes from the two
    cylinder edge contacts. The wheel geoms have priority 1, so these values hold on any floor."""
    caster_friction: tuple[float, float, float] = (0.6, 0.005, 0.0001)
    """Hard polyurethane caster wheel on the lab floor (sliding only, condim 3). Assumption."""
    collision_friction: tuple[float, float, float] = (0.5, 0.005, 0.0001)
    """Chassis box against obstacles and other robots (painted aluminium). Assumption."""
    solref_timeconst_s: float = 0.005
    """Contact time constant: 5 physics steps of 1 ms. MuJoCo needs >= 2 steps to stay stable; 5 keeps
    the contact well resolved and stiff (static sinkage ~0.01 mm under a drive wheel), where MuJoCo's
    20 ms default is a soft rubber pad."""
    solref_dampratio: float = 1.0
    """Contact damping ratio: critically damped, no bounce on landing."""
    solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    """Contact impedance: MuJoCo's default (d0, dwidth, width in m), kept on purpose."""
    swivel_damping_nms_per_rad: float = CASTER_SWIVEL_DAMPING_NM_S
    """Caster swivel bearing damping. Assumption: damps swivel shimmy; at a 5 rad/s swivel rate it
    costs 0.05 N·m, under 10 % of the self-aligning torque (mu_c·N_c·trail ~ 0.7 N·m)."""


GEOMETRY = Geometry()
MASSES = Masses()
MOTOR = MotorModel()
"""The drive motor and gearbox of ``controllers.qgv`` (thesis Table 4.1; gear ratio an assumption there)."""
CONTACT = Contact()

CYLINDER_SECTIONS = 32
"""Facets around every cylinder: low poly (binary STL of 6.5 kB) with inertia within 0.7 % of a
true cylinder's."""

# ---------------------------------------------------------------------------------------------------
# Geometry and mass properties
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Part:
    """One rigid part: a closed solid in its body's frame (m) and its assumed mass (kg)."""

    body: str
    """Name of the MuJoCo body that carries the part (also the STL file stem)."""
    mesh: trimesh.Trimesh
    """Closed triangle mesh in the body frame, metres."""
    mass_kg: float
    """Assumed mass of the part."""
    material: str
    """Name of the visual material in qgv.xml."""


@dataclass(frozen=True)
class MassProperties:
    """Mass properties of one part, from ``trimesh`` at uniform density."""

    mass_kg: float
    """Mass, kg (equal to the part's assumed mass)."""
    com_m: np.ndarray
    """Centre of mass in the body frame, m, shape (3,)."""
    inertia_kgm2: np.ndarray
    """Inertia tensor about the centre of mass in body-frame axes, kg·m², shape (3, 3)."""
    density_kg_per_m3: float
    """Density that makes the solid's mass equal ``mass_kg``."""


def _box(lower: tuple[float, float, float], upper: tuple[float, float, float]) -> trimesh.Trimesh:
    """Axis-aligned box between two corners (m)."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    box = trimesh.creation.box(extents=hi - lo)
    box.apply_translation((lo + hi) / 2.0)
    return box


def _cylinder_y(radius_m: float, width_m: float) -> trimesh.Trimesh:
    """Cylinder centred on the origin with its axis along y (a wheel on a y-axis hinge)."""
    cyl = trimesh.creation.cylinder(radius=radius_m, height=width_m, sections=CYLINDER_SECTIONS)
    cyl.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2.0, [1.0, 0.0, 0.0]))
    return cyl


def _caster_fork(g: Geometry) -> trimesh.Trimesh:
    """Swivel plate under the chassis plus two fork legs down to the caster axle (swivel frame)."""
    t, gap, leg = 0.006, g.caster_width_m / 2.0 + 0.004, 0.006
    x0, x1 = -g.caster_trail_m - 0.015, 0.015
    z_axle = -(g.wheel_radius_m - g.caster_radius_m)
    plate = _box((x0, -gap - leg, -t), (x1, gap + leg, 0.0))
    legs = [
        _box(
            (-g.caster_trail_m - 0.01, side * gap + (0.0 if side > 0 else -leg), z_axle),
            (-g.caster_trail_m + 0.01, side * gap + (leg if side > 0 else 0.0), -t),
        )
        for side in (1.0, -1.0)
    ]
    return trimesh.util.concatenate([plate, *legs])


def build_parts(g: Geometry = GEOMETRY, m: Masses = MASSES) -> dict[str, Part]:
    """All rigid parts of the QGV, keyed by body name, each in its own body's frame (see
    ``body_positions``)."""
    turret = trimesh.creation.cylinder(radius=g.turret_radius_m, height=g.turret_height_m, sections=CYLINDER_SECTIONS)
    turret.apply_translation((0.0, 0.0, g.turret_height_m / 2.0))
    s1, s2 = g.link1_section_m / 2.0, g.link2_section_m / 2.0
    gx, gy, gz = g.gripper_size_m
    parts = [
        Part("base", _box(g.chassis_min_m, g.chassis_max_m), m.chassis_kg, "chassis"),
        Part("electronics", _box(g.electronics_min_m, g.electronics_max_m), m.electronics_kg, "electronics"),
        Part("arm_turret", turret, m.turret_kg, "arm"),
        Part("arm_link1", _box((-s1, -s1, 0.0), (s1, s1, g.link1_length_m)), m.link1_kg, "arm"),
        Part("arm_link2", _box((-s1, -s2, -s2), (g.link2_length_m, s2, s2)), m.link2_kg, "arm"),
        Part("arm_gripper", _box((0.0, -gy / 2.0, -gz + s2), (gx, gy / 2.0, s2)), m.gripper_kg, "gripper"),
        Part("left_wheel", _cylinder_y(g.wheel_radius_m, g.wheel_width_m), m.wheel_kg, "tyre"),
        Part("right_wheel", _cylinder_y(g.wheel_radius_m, g.wheel_width_m), m.wheel_kg, "tyre"),
        Part("caster_swivel", _caster_fork(g), m.caster_fork_kg, "chassis"),
        Part("caster_wheel", _cylinder_y(g.caster_radius_m, g.caster_width_m), m.caster_wheel_kg, "tyre"),
    ]
    return {p.body: p for p in parts}


BODY_PARENT = {
    "base": None,
    "electronics": "base",
    "arm_turret": "base",
    "arm_link1": "arm_turret",
    "arm_link2": "arm_link1",
    "arm_gripper": "arm_link2",
    "left_wheel": "base",
    "right_wheel": "base",
    "caster_swivel": "base",
    "caster_wheel": "caster_swivel",
}
"""Kinematic tree of the bodies (all in the rest pose: every joint at zero)."""


def body_positions(g: Geometry = GEOMETRY) -> dict[str, tuple[float, float, float]]:
    """Position of each body's frame in its parent's frame (m). ``base`` is relative to the floor."""
    return {
        "base": (0.0, 0.0, g.wheel_radius_m),
        "electronics": (0.0, 0.0, 0.0),
        "arm_turret": g.turret_pos_m,
        "arm_link1": (0.0, 0.0, g.turret_height_m),
        "arm_link2": (0.0, 0.0, g.link1_length_m),
        "arm_gripper": (g.link2_length_m, 0.0, 0.0),
        "left_wheel": (0.0, g.axle_length_m / 2.0, 0.0),
        "right_wheel": (0.0, -g.axle_length_m / 2.0, 0.0),
        "caster_swivel": (-g.caster_offset_m, 0.0, g.chassis_min_m[2]),
        "caster_wheel": (-g.caster_trail_m, 0.0, -(g.wheel_radius_m - g.caster_radius_m) - g.chassis_min_m[2]),
    }


def mass_properties(part: Part) -> MassProperties:
    """Mass, centre of mass and inertia about it of a part at the uniform density matching its mass."""
    mesh = part.mesh.copy()
    if not mesh.is_volume:
        raise ValueError(f"part {part.body!r}: mesh is not a closed, consistently wound volume")
    density = part.mass_kg / mesh.volume
    mesh.density = density
    return MassProperties(
        mass_kg=float(mesh.mass),
        com_m=np.asarray(mesh.center_mass, float),
        inertia_kgm2=np.asarray(mesh.moment_inertia, float),
        density_kg_per_m3=float(density),
    )


# ---------------------------------------------------------------------------------------------------
# Derived quantities (printed for the model card, checked by the tests)
# ---------------------------------------------------------------------------------------------------


def no_load_wheel_speed_rad_s(voltage_v: float, motor: MotorModel = MOTOR) -> float:
    """Steady speed of a free wheel at terminal voltage V (rad/s), from the DC-motor equations.

    At steady state L·di/dt = 0 and J·dω/dt = 0, so with ω the wheel speed and N the gear ratio:
    N·K·(V - K·N·ω)/R = b·N²·ω, hence ω = K·V / ((R·b + K²)·N) (thesis eqs. 4.1-4.6).
    """
    n, k, r = motor.gear_ratio, motor.torque_const_nm_a, motor.resistance_ohm
    return k * voltage_v / ((r * motor.viscous_friction_nm_s + k * k) * n)


def stall_force_per_wheel_n(motor: MotorModel = MOTOR, g: Geometry = GEOMETRY) -> float:
    """Tractive force of one wheel at zero speed and full battery voltage, N: K·V/R·N/r."""
    return motor.torque_const_nm_a * BATTERY_V / motor.resistance_ohm * motor.gear_ratio / g.wheel_radius_m


def robot_centre_of_mass_m(parts: dict[str, Part], g: Geometry = GEOMETRY) -> tuple[float, np.ndarray]:
    """Total mass (kg) and centre of mass (m, base frame) of the whole robot in its rest pose."""
    rel = body_positions(g)
    origin: dict[str, np.ndarray] = {"base": np.zeros(3)}
    for body, parent in BODY_PARENT.items():
        if parent is not None:
            origin[body] = origin[parent] + np.asarray(rel[body])
    props = {name: mass_properties(part) for name, part in parts.items()}
    mass = sum(p.mass_kg for p in props.values())
    com = sum(p.mass_kg * (origin[name] + p.com_m) for name, p in props.items()) / mass
    return mass, com


def summary(
    parts: dict[str, Part],
    g: Geometry = GEOMETRY,
    motor: MotorModel = MOTOR,
    contact: Contact = CONTACT,
    gravity_m_s2: float = 9.81,
) -> str:
    """Markdown tables of the computed mass properties and derived quantities (for the model card)."""
    lines = [
        "| body | mass kg | density kg/m³ | CoM (body frame) m | Ixx, Iyy, Izz kg·m² | Ixy, Ixz, Iyz kg·m² |",
        "|---|---|---|---|---|---|",
    ]
    for name, part in parts.items():
        p = mass_properties(part)
        i = np.round(p.inertia_kgm2, 12) + 0.0  # drop the 1e-20 round-off of the faceted solids
        diagonal = ", ".join(f"{v:.4e}" for v in np.diag(i))
        off_diagonal = ", ".join(f"{v:.3g}" for v in (i[0, 1], i[0, 2], i[1, 2]))
        lines.append(
            f"| {name} | {p.mass_kg:.3f} | {p.density_kg_per_m3:.0f} | {_vec(p.com_m, 4)} | "
            f"{diagonal} | {off_diagonal} |"
        )
    mass, com = robot_centre_of_mass_m(parts, g)
    weight = mass * gravity_m_s2
    caster_x = -(g.caster_offset_m + g.caster_trail_m)  # caster contact, trailing for forward driving
    caster_load = weight * com[0] / caster_x  # moments about the axle
    drive_load = (weight - caster_load) / 2.0
    height = com[2] + g.wheel_radius_m
    k, r, n = motor.torque_const_nm_a, motor.resistance_ohm, motor.gear_ratio
    omega = no_load_wheel_speed_rad_s(BATTERY_V, motor)
    rows = [
        ("total mass", f"{mass:.2f} kg"),
        ("robot centre of mass (base frame)", f"({_vec(com, 3)}) m, {height:.3f} m above the floor"),
        ("static load per drive wheel / on the caster", f"{drive_load:.1f} N / {caster_load:.1f} N"),
        ("no-load wheel speed at 12 V", f"{omega:.2f} rad/s = {omega * g.wheel_radius_m:.3f} m/s"),
        ("stall force per wheel at 12 V (K·V/R·N/r)", f"{stall_force_per_wheel_n(motor, g):.1f} N"),
        ("tyre grip per wheel (mu·N)", f"{contact.wheel_friction[0] * drive_load:.1f} N"),
        ("electrical time constant L/R", f"{motor.inductance_h / r * 1e3:.4f} ms"),
        ("armature reflected to the wheel (I_m·N²)", f"{motor.rotor_inertia_kg_m2 * n**2:.3e} kg·m²"),
        ("viscous damping reflected to the wheel (b·N²)", f"{motor.viscous_friction_nm_s * n**2:.3e} N·m·s/rad"),
        ("back-EMF damping at the wheel, shorted motor (K²·N²/R)", f"{k * k * n**2 / r:.3f} N·m·s/rad"),
        ("braking deceleration that lifts the caster (g·(-x_G)/h_G)", f"{gravity_m_s2 * -com[0] / height:.2f} m/s²"),
        (
            "tyre scrub torque per wheel when turning (mu·N·w/4)",
            f"{contact.wheel_friction[0] * drive_load * g.wheel_width_m / 4.0:.3f} N·m",
        ),
    ]
    lines += ["", "| derived quantity | value |", "|---|---|", *(f"| {a} | {b} |" for a, b in rows)]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------------------


def _num(x: float, decimals: int) -> str:
    """Fixed-point number rounded to ``decimals``, trailing zeros stripped, no negative zero."""
    text = f"{round(float(x), decimals) + 0.0:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def _vec(values: tuple[float, ...] | np.ndarray, decimals: int = 6) -> str:
    return " ".join(_num(v, decimals) for v in values)


def _inertial(props: MassProperties) -> str:
    """``<inertial>`` element: pos (m, 1 µm), mass (kg, 1 mg), fullinertia (kg·m², 1e-12)."""
    i = props.inertia_kgm2
    full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
    return f'<inertial pos="{_vec(props.com_m)}" mass="{_num(props.mass_kg, 6)}" fullinertia="{_vec(full, 12)}"/>'


def render_xml(
    parts: dict[str, Part], g: Geometry = GEOMETRY, motor: MotorModel = MOTOR, contact: Contact = CONTACT
) -> str:
    """The MJCF text of qgv.xml for the given parts and parameters."""
    pos = body_positions(g)
    inertial = {name: _inertial(mass_properties(p)) for name, p in parts.items()}
    solref = _vec((contact.solref_timeconst_s, contact.solref_dampratio))
    solimp = _vec(contact.solimp)
    half_w = g.wheel_width_m / 2.0
    chassis_lo, chassis_hi = np.asarray(g.chassis_min_m), np.asarray(g.chassis_max_m)
    chassis_center, chassis_half = (chassis_lo + chassis_hi) / 2.0, (chassis_hi - chassis_lo) / 2.0
    # Stripe on the outer face of each wheel: purely visual, so videos show the wheel turning.
    stripe = f'size="{_num(g.wheel_radius_m * 0.8, 6)} 0.002 0.008"'
    wheel_size = f"{_num(g.wheel_radius_m, 6)} {_num(g.wheel_contact_halfwidth_m, 6)}"

    def mesh_geom(body: str) -> str:
        return f'<geom class="visual" mesh="{body}" material="{parts[body].material}"/>'

    def wheel(side: str, sign: float) -> str:
        return f"""
      <body name="{side}_wheel" pos="{_vec(pos[f"{side}_wheel"])}">
        {inertial[f"{side}_wheel"]}
        <joint name="{side}_wheel" type="hinge" axis="0 1 0"/>
        {mesh_geom(f"{side}_wheel")}
        <geom class="visual" type="box" {stripe} pos="0 {_num(sign * (half_w + 0.001), 6)} 0" material="stripe"/>
        <geom name="{side}_wheel_geom" class="wheel" size="{wheel_size}"/>
      </body>"""

    names = ", ".join(parts)
    return f"""<!--
  Quanser QGV (thesis §2.7.1): differential drive, two front drive wheels with DC motors
  (thesis Table 4.1), a passive rear swivel caster, and a 4-DOF manipulator carried as a rigid payload.
  GENERATED by models/qgv/build_model.py: do not edit; change the script and rerun it.
  Parameters, units and sources: models/qgv/README.md.
  Base frame origin = point q (midpoint of the driven axle, wheel-centre height); x forward, y left, z up.
  Bodies: {names}. Inertials are computed by trimesh from the visual solids and assumed masses.
-->
<mujoco model="qgv">
  <compiler angle="radian" autolimits="true" meshdir="assets"/>
  <!-- 1 ms physics step; implicitfast integrates joint and actuator damping implicitly; elliptic cones
       give isotropic Coulomb friction for wheel slip (same option in scene.xml and the arenas). -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="qgv">
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <!-- Robot collision geoms collide with the floor, world obstacles and other robots (contype =
           conaffinity = 1); the robot's own bodies are kept apart by <contact><exclude> and MuJoCo's
           parent-child filter. priority 1: the robot's friction and solref govern its floor contacts. -->
      <default class="collision">
        <geom group="3" contype="1" conaffinity="1" condim="3" density="0" priority="1"
              friction="{_vec(contact.collision_friction)}" solref="{solref}" solimp="{solimp}"/>
        <default class="wheel">
          <geom type="cylinder" zaxis="0 1 0" friction="{_vec(contact.wheel_friction)}"/>
        </default>
        <default class="caster">
          <geom type="sphere" friction="{_vec(contact.caster_friction)}"/>
        </default>
      </default>
      <!-- Table 4.1 motor, motor-side values; MuJoCo reflects damping and armature by gear^2.
           ctrl = terminal voltage (V); act = armature current (A). -->
      <dcmotor resistance="{_num(motor.resistance_ohm, 6)}"
               motorconst="{_num(motor.torque_const_nm_a, 6)} {_num(motor.back_emf_v_s_rad, 6)}"
               inductance="{motor.inductance_h:.3e} 0" damping="{motor.viscous_friction_nm_s:.4e}"
               armature="{motor.rotor_inertia_kg_m2:.2e}" gear="{_num(motor.gear_ratio, 6)}"
               ctrllimited="true" ctrlrange="{_num(-BATTERY_V, 6)} {_num(BATTERY_V, 6)}"/>
    </default>
  </default>

  <asset>
    <material name="chassis" rgba="0.35 0.37 0.40 1"/>
    <material name="electronics" rgba="0.12 0.12 0.14 1"/>
    <material name="arm" rgba="0.95 0.60 0.10 1"/>
    <material name="gripper" rgba="0.25 0.25 0.28 1"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
    <material name="stripe" rgba="0.9 0.9 0.9 1"/>
{chr(10).join(f'    <mesh name="{name}" file="{name}.stl"/>' for name in parts)}
  </asset>

  <worldbody>
    <body name="base" childclass="qgv" pos="{_vec(pos["base"])}">
      <freejoint name="root"/>
      {inertial["base"]}
      <site name="ref" pos="0 0 0" size="0.01" group="4"/>
      {mesh_geom("base")}
      <!-- Chassis bumper for robot-robot and robot-obstacle contacts; its underside is 0.078 m above
           the floor, so it never touches the floor. -->
      <geom name="chassis_geom" class="collision" type="box" pos="{_vec(chassis_center)}" size="{_vec(chassis_half)}"/>
      <body name="electronics" pos="{_vec(pos["electronics"])}">
        {inertial["electronics"]}
        {mesh_geom("electronics")}
      </body>
      <!-- 4-DOF manipulator held in its stowed pose: fixed links, no joints (rigid payload). -->
      <body name="arm_turret" pos="{_vec(pos["arm_turret"])}">
        {inertial["arm_turret"]}
        {mesh_geom("arm_turret")}
        <body name="arm_link1" pos="{_vec(pos["arm_link1"])}">
          {inertial["arm_link1"]}
          {mesh_geom("arm_link1")}
          <body name="arm_link2" pos="{_vec(pos["arm_link2"])}">
            {inertial["arm_link2"]}
            {mesh_geom("arm_link2")}
            <body name="arm_gripper" pos="{_vec(pos["arm_gripper"])}">
              {inertial["arm_gripper"]}
              {mesh_geom("arm_gripper")}
            </body>
          </body>
        </body>
      </body>{wheel("left", 1.0)}{wheel("right", -1.0)}
      <!-- Passive swivel caster, {_num(g.caster_offset_m, 6)} m behind the axle, trail {_num(g.caster_trail_m, 6)} m.
           Swivel damping {_num(contact.swivel_damping_nms_per_rad, 6)} N·m·s/rad (assumption: damps shimmy). -->
      <body name="caster_swivel" pos="{_vec(pos["caster_swivel"])}">
        {inertial["caster_swivel"]}
        <joint name="caster_swivel" type="hinge" axis="0 0 1" damping="{_num(contact.swivel_damping_nms_per_rad, 6)}"/>
        {mesh_geom("caster_swivel")}
        <body name="caster_wheel" pos="{_vec(pos["caster_wheel"])}">
          {inertial["caster_wheel"]}
          <joint name="caster_wheel" type="hinge" axis="0 1 0"/>
          {mesh_geom("caster_wheel")}
          <geom name="caster_wheel_geom" class="caster" size="{_num(g.caster_radius_m, 6)}"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The caster wheel is the chassis's grandchild, so MuJoCo's parent-child filter misses it. -->
    <exclude body1="base" body2="caster_wheel"/>
  </contact>

  <actuator>
    <dcmotor name="left_motor" class="qgv" joint="left_wheel"/>
    <dcmotor name="right_motor" class="qgv" joint="right_wheel"/>
  </actuator>
</mujoco>
"""


def write_model(out_dir: Path = HERE) -> list[Path]:
    """Write ``out_dir/qgv.xml`` and ``out_dir/assets/<body>.stl``; return the paths written."""
    parts = build_parts()
    assets = out_dir / "assets"
    assets.mkdir(parents=True, exist_ok=True)
    written = []
    for name, part in parts.items():
        path = assets / f"{name}.stl"
        path.write_bytes(part.mesh.export(file_type="stl"))
        written.append(path)
    xml_path = out_dir / "qgv.xml"
    xml_path.write_text(render_xml(parts), encoding="utf-8")
    written.append(xml_path)
    return written


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: regenerate the model, then print the mass-property and derived-quantity
    tables that models/qgv/README.md quotes (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE, help="output folder (default: %(default)s)")
    args = parser.parse_args(argv)
    for path in write_model(args.out):
        print(f"wrote {path}")
    print()
    print(summary(build_parts()))


if __name__ == "__main__":
    main()
