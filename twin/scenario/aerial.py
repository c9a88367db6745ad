"""Scenario schema, part 3: the UAV team and the fire of the UAV–WMR mission (thesis §3.5, §3.6.5;
``docs/fire_mission.md``)."""

from __future__ import annotations

from pydantic import Field, model_validator

from twin.scenario.strict import MAX_TIME_S, Strict, Time, Vec2

_Strict = Strict


class CameraCfg(_Strict):
    """Each UAV's downward camera: frame rate and image (``models/uav``'s camera ``down``)."""

    rate_hz: float = Field(default=5.0, gt=0, le=50)
    """Frames per second of each airborne UAV's camera [Hz]; its period a whole number of physics steps and of
    UAV control periods (``control_rate_hz``)."""
    width_px: int = Field(default=320, ge=32, le=1920)
    """Image width [px]."""
    height_px: int = Field(default=240, ge=32, le=1080)
    """Image height [px]."""
    fovy_deg: float = Field(default=60.0, gt=5, lt=150)
    """Vertical field of view [deg] (square pixels). Default 60° (assumption, model card models/uav/README.md)."""


class UavCfg(_Strict):
    """A UAV, the QGV that carries it, and its search slot in the UAV leader's frame (none: the leader)."""

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    """The UAV's name (lower case, digits, _), unique and not a robot's name."""
    carrier: str
    """The robot that carries the UAV on its landing pad, takes it to the search area and lands it at the end;
    one UAV per robot."""
    distance_m: float | None = Field(default=None, gt=0, le=100)
    """l_d: the search slot's distance from the UAV leader [m]; none (with ``angle_deg``): this UAV leads."""
    angle_deg: float | None = Field(default=None, ge=-360, le=360)
    """φ_d: the search slot's bearing, counter-clockwise from the UAV leader's heading (its search path's)
    [deg]; none (with ``distance_m``): this UAV leads."""
    altitude_offset_m: float = Field(default=0.0, ge=-20, le=20)
    """Height above the team's ``altitude_m`` [m]: UAVs at different heights never meet when their paths
    cross."""

    @model_validator(mode="after")
    def _slot(self) -> UavCfg:
        if (self.distance_m is None) != (self.angle_deg is None):
            raise ValueError("a slot needs both distance_m and angle_deg (neither: the UAV leader)")
        return self


class FireCfg(_Strict):
    """The fire (``controllers.aerial.fire_spread``): point ignition, head-fire rate, midflame wind."""

    ignition_m: Vec2
    """The point ignition (x, y) in the world frame [m]; it must lie on the floor."""
    head_rate_m_s: float = Field(gt=0, le=5)
    """R: the head fire's rate of spread [m/s] (a fuel model's output, here a scenario value)."""
    wind_m_s: float = Field(default=0.0, ge=0, le=40)
    """U: the midflame wind speed [m/s]; it sets the ellipse's length-to-breadth ratio (Anderson 1983), 1 with
    no wind."""
    wind_dir_deg: float = Field(default=0.0, ge=-360, le=360)
    """Where the wind blows to, counter-clockwise from x [deg]."""
    t_ignition_s: float = Field(default=0.0, ge=-MAX_TIME_S, le=MAX_TIME_S)
    """When the fire was lit, in run time [s]; negative: before the run starts."""
    front_width_m: float = Field(default=0.5, gt=0, le=10)
    """Width of the burning front drawn inside the perimeter, a ring around the charcoal burnt ground [m]."""


class AerialCfg(_Strict):
    """The UAVs' mission (Fig. 3.6 steps ii–iv and the return): when they take off, where they search, how
    long they watch the fire before the leader WMR plans their perimeter path, and how they follow it."""

    uavs: list[UavCfg] = Field(min_length=1, max_length=12)
    """The UAVs (1–12): exactly one without a slot, the UAV leader."""
    camera: CameraCfg = CameraCfg()
    """Every UAV's downward camera."""
    control_rate_hz: float = Field(default=200.0, gt=0, le=1000)
    """Rate of the UAVs' flight control and mission logic [Hz]; its period a whole number of physics steps."""
    takeoff_s: Time
    """When the UAVs take off from their carriers, in run time [s]."""
    altitude_m: float = Field(default=12.0, gt=1, le=100)
    """The team's flight altitude above the floor [m], to which each UAV adds its ``altitude_offset_m``."""
    climb_m_s: float = Field(default=1.0, gt=0, le=5)
    """Climb rate of the take-off, straight up off the pad [m/s]."""
    search_path_m: list[Vec2] = Field(min_length=1)
    """The UAV leader's search waypoints (x, y), world frame [m], flown from above its carrier at
    ``search_speed_m_s``; on the floor."""
    search_speed_m_s: float = Field(default=1.0, gt=0, le=5)
    """The UAV leader's ground speed along ``search_path_m`` [m/s]."""
    observe_s: float = Field(default=10.0, ge=0, le=MAX_TIME_S)
    """After the alarm, the UAVs ring the first detection this long before the first estimate [s]."""
    observe_radius_m: float = Field(default=4.0, gt=0, le=100)
    """Radius of the ring the UAVs fly round the first detection while they observe [m]."""
    perimeter_speed_m_s: float = Field(default=1.0, gt=0, le=5)
    """The UAVs' speed on the perimeter path when it is planned [m/s]; the path's parametric rate is then
    fixed, so the ground speed grows with the fire."""
    perimeter_standoff_m: float = Field(default=2.0, ge=0, le=50)
    """How far outside the predicted front the perimeter path runs [m] (the cameras keep the front in view)."""
    formation_angle_deg: float = Field(default=120.0, gt=0, le=360)
    """Spacing of the UAVs along the perimeter path [deg] (the thesis's 120° for three)."""
    replan_s: float = Field(default=10.0, gt=0, le=MAX_TIME_S)
    """The leader WMR re-estimates the fire and re-plans the perimeter path this often [s]."""
    track_s: float = Field(default=60.0, gt=0, le=MAX_TIME_S)
    """How long the team follows the perimeter before it returns to the carriers [s]."""

    @property
    def leader(self) -> UavCfg:
        return next(u for u in self.uavs if u.distance_m is None)

    @model_validator(mode="after")
    def _team(self) -> AerialCfg:
        names = [u.name for u in self.uavs]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise ValueError(f"uavs.{i}.name: {name!r} is used twice")
        carriers = [u.carrier for u in self.uavs]
        for i, c in enumerate(carriers):
            if c in carriers[:i]:
                raise ValueError(f"uavs.{i}.carrier: {c!r} already carries a UAV")
        leaders = [u.name for u in self.uavs if u.distance_m is None]
        if len(leaders) != 1:
            raise ValueError(f"uavs: exactly one UAV without a slot leads the search, got {leaders or 'none'}")
        return self
