"""The twin's true robot: hardware values that may differ from the nominal QGV the ground station believes.

``hardware:`` at the top of a scenario is the team's default; ``hardware:`` under a robot overrides it key by
key. Every key defaults to the nominal value (``controllers.qgv``, the model card ``models/qgv/README.md``),
so a scenario without ``hardware`` runs the nominal robot. The ground station keeps its nominal model
whatever is set here: its inverse motor map, its FDD's drive model and its estimates do not change. Each
robot's resolved values are written to the run's ``scenario.yaml``.

What each key does to the simulation (``twin.physics.hardware``, ``twin.lab``):

- ``mass_kg``: the chassis's mass (and its inertia, in proportion) is scaled so that the whole robot has
  this mass; ``payload_kg`` at ``payload_offset_m`` (robot frame from q: x forward, y left, z up) adds a
  point mass there, moving the centre of mass;
- ``battery_v`` (open-circuit) and ``battery_internal_resistance_ohm``: the driver's supply sags with the
  current it delivers, V = E − R_int·I (``twin.lab.motor_driver``);
- ``motor_resistance_ohm``, ``motor_torque_constant_nm_per_a`` (left, right): each dcmotor's R and K (MuJoCo
  uses one K for torque and back-EMF);
- ``gear_efficiency`` η: the wheel receives η × the lossless gearbox's torque at every speed. MuJoCo's dcmotor
  has a single motor constant, so η is carried by the winding: R/η gives exactly η·K·N·(V − K·N·ω)/R at the
  wheel (stall torque × η, same no-load speed); the reported current is then η × the motor's;
- ``wheel_coulomb_friction_nm``, ``wheel_viscous_friction_nm_s``: Coulomb (joint ``frictionloss``) and
  viscous (joint ``damping``) friction at each wheel axle, on top of the motor's own damping;
- ``tyre_friction`` (left, right): each drive tyre's sliding friction on the floor (the scenario's
  ``tyre_floor_friction``, if set, is the nominal value these default to);
- ``caster_swivel_damping_nm_s``; ``encoder_counts_per_rev`` (at the wheel);
- ``mocap_offset_m`` (x, y, robot frame): where the OptiTrack rigid body's pivot really is relative to q (a
  calibration error): the stream reports that point as q.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, field_validator, model_validator

from controllers.qgv import BATTERY_V, CASTER_SWIVEL_DAMPING_NM_S, ENCODER_COUNTS_PER_WHEEL_REV, MASS_KG, MotorModel
from twin.scenario.strict import Strict

NOMINAL_MOTOR = MotorModel()
NOMINAL_TYRE_FRICTION = 0.9
"""The drive tyres' sliding friction on the floor (models/qgv/qgv.xml, model card)."""


Resistance = Annotated[float, Field(ge=0.5, le=10.0)]
TorqueConstant = Annotated[float, Field(ge=0.005, le=0.1)]
Friction = Annotated[float, Field(ge=0.1, le=3.0)]
Offset = Annotated[float, Field(ge=-0.5, le=0.5)]
MarkerOffset = Annotated[float, Field(ge=-0.3, le=0.3)]


class HardwareCfg(Strict):
    """One robot's true hardware (module docstring); the bounds keep to what a QGV-class robot can be."""

    mass_kg: float = Field(default=MASS_KG, ge=5.0, le=30.0)
    """The whole robot's mass without payload [kg]: the chassis's mass (and its inertia, in proportion) is
    scaled to give it. Default 11.4 kg (model card models/qgv/README.md)."""
    payload_kg: float = Field(default=0.0, ge=0.0, le=10.0)
    """A point mass carried at ``payload_offset_m`` [kg], moving the centre of mass; at most half the robot."""
    payload_offset_m: tuple[Offset, Offset, Offset] = (0.0, 0.0, 0.1)
    """Where the payload sits relative to q, robot frame (x forward, y left, z up) [m]."""
    battery_v: float = Field(default=BATTERY_V, ge=6.0, le=16.0)
    """Open-circuit voltage E of the battery [V]. Default 12 V (assumption: docs/decisions.md, "drive")."""
    battery_internal_resistance_ohm: float = Field(default=0.0, ge=0.0, le=1.0)
    """R_int of the battery [Ω]: the driver's supply sags with the current it delivers, V = E − R_int·I
    (``twin.lab.motor_driver``). Default 0 Ω: a stiff supply."""
    motor_resistance_ohm: tuple[Resistance, Resistance] = (NOMINAL_MOTOR.resistance_ohm,) * 2
    """Each drive motor's winding resistance R (left, right) [Ω]; one number sets both. Default 2.06 Ω
    (thesis Table 4.1)."""
    motor_torque_constant_nm_per_a: tuple[TorqueConstant, TorqueConstant] = (NOMINAL_MOTOR.torque_const_nm_a,) * 2
    """Each drive motor's constant K (left, right) [N·m/A], used by MuJoCo for both torque and back-EMF; one
    number sets both. Default 0.0235 N·m/A (thesis Table 4.1)."""
    gear_efficiency: float = Field(default=1.0, ge=0.3, le=1.0)
    """η (0.3–1): the wheel receives η × the lossless gearbox's torque at every speed, carried by the winding
    as R/η (stall torque × η, same no-load speed; the reported current is η × the motor's). Default 1."""
    wheel_coulomb_friction_nm: float = Field(default=0.0, ge=0.0, le=2.0)
    """Coulomb friction at each wheel axle (joint ``frictionloss``), on top of the motor's own damping [N·m]."""
    wheel_viscous_friction_nm_s: float = Field(default=0.0, ge=0.0, le=1.0)
    """Viscous friction at each wheel axle (joint ``damping``), on top of the motor's own damping [N·m·s/rad]."""
    tyre_friction: tuple[Friction, Friction] = (NOMINAL_TYRE_FRICTION,) * 2
    """Each drive tyre's sliding friction coefficient on the floor (left, right); one number sets both.
    Default the scenario's ``tyre_floor_friction`` if set, else 0.9 (model card, assumption)."""
    caster_swivel_damping_nm_s: float = Field(default=CASTER_SWIVEL_DAMPING_NM_S, ge=0.0, le=1.0)
    """Viscous damping of the rear caster's swivel joint [N·m·s/rad]. Default 0.01 (assumption: damps shimmy;
    ``controllers.qgv``)."""
    encoder_counts_per_rev: float = Field(default=ENCODER_COUNTS_PER_WHEEL_REV, ge=100.0, le=1e7)
    """The wheel encoders' counts per wheel revolution. Default 163 840 (assumption: a 1024-line motor-shaft
    encoder in quadrature behind the 40:1 gear)."""
    mocap_offset_m: tuple[MarkerOffset, MarkerOffset] = (0.0, 0.0)
    """Where the OptiTrack rigid body's pivot really is relative to q (x, y), robot frame [m]: a calibration
    error; the stream reports that point as q."""

    @field_validator("motor_resistance_ohm", "motor_torque_constant_nm_per_a", "tyre_friction", mode="before")
    @classmethod
    def _both_wheels(cls, v: Any) -> Any:
        """One number for a per-wheel pair means both wheels (``twin sweep`` draws one per robot)."""
        return (v, v) if isinstance(v, int | float) and not isinstance(v, bool) else v

    @model_validator(mode="after")
    def _payload_on_board(self) -> HardwareCfg:
        if self.payload_kg > 0.5 * self.mass_kg:
            raise ValueError(f"payload_kg: {self.payload_kg} kg is more than half the robot ({self.mass_kg} kg)")
        return self

    @property
    def nominal(self) -> bool:
        return self == HardwareCfg()


def merged(team: HardwareCfg | None, robot: HardwareCfg | None, tyre_floor_friction: float | None) -> HardwareCfg:
    """One robot's hardware: the scenario's ``tyre_floor_friction`` (if any) as the tyres' default, then the
    keys the team default sets, then the keys the robot sets."""
    raw: dict[str, Any] = {}
    if tyre_floor_friction is not None:
        raw["tyre_friction"] = (tyre_floor_friction, tyre_floor_friction)
    for cfg in (team, robot):
        if cfg is not None:
            raw.update(cfg.model_dump(include=cfg.model_fields_set))
    return HardwareCfg.model_validate(raw)
