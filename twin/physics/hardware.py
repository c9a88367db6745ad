"""A robot's true hardware (``twin.scenario.hardware``) written into its MjSpec before it is attached.

The nominal robot file is left as it is; each attachment gets a fresh spec, so every robot of a team can
differ. What each value changes is documented with :class:`twin.scenario.hardware.HardwareCfg`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.qgv import WHEELS
from twin.scenario import HardwareCfg

PAYLOAD_RADIUS_M = 0.05
"""The payload is a solid sphere of this radius [m] (its inertia, 2/5·m·r²); it has no collision geometry."""


def robot_mass_kg(spec: mujoco.MjSpec) -> float:
    """The robot's total mass [kg]: every body of its spec."""
    return float(sum(b.mass for b in spec.bodies if b.name != "world"))


def apply_hardware(spec: mujoco.MjSpec, hw: HardwareCfg) -> None:
    """Write ``hw`` into the robot's ``spec`` (one robot's, not yet attached)."""
    base = spec.body("base")
    extra = hw.mass_kg - robot_mass_kg(spec)
    if abs(extra) > 1e-9:  # the part masses' float sum is not exactly the nominal total
        scale = (base.mass + extra) / base.mass
        base.mass *= scale
        base.fullinertia = np.asarray(base.fullinertia) * scale
        base.inertia = np.asarray(base.inertia) * scale
    if hw.payload_kg > 0.0:
        i = 0.4 * hw.payload_kg * PAYLOAD_RADIUS_M**2
        payload = base.add_body(name="payload", pos=list(hw.payload_offset_m), mass=hw.payload_kg, inertia=[i, i, i])
        payload.ipos = [0.0, 0.0, 0.0]  # its mass at the body's origin (left unset, the compiler put it at 2 × pos)
        payload.explicitinertial = True
    for k, wheel in enumerate(WHEELS):
        joint = spec.joint(f"{wheel}_wheel")
        joint.frictionloss = hw.wheel_coulomb_friction_nm
        joint.damping[0] = hw.wheel_viscous_friction_nm_s
        spec.geom(f"{wheel}_wheel_geom").friction[0] = hw.tyre_friction[k]
        motor = spec.actuator(f"{wheel}_motor")
        inductance_h = motor.dynprm[0] * motor.gainprm[0]  # dynprm[0] is the electrical time constant L/R
        resistance = hw.motor_resistance_ohm[k] / hw.gear_efficiency  # η carried by the winding (module doc)
        motor.gainprm[0] = resistance
        motor.gainprm[1] = hw.motor_torque_constant_nm_per_a[k]
        motor.dynprm[0] = inductance_h / resistance
    spec.joint("caster_swivel").damping[0] = hw.caster_swivel_damping_nm_s
