"""Scenario schema, part 3: the UAV team and the fire of the UAV–WMR mission (thesis §3.5, §3.6.5;
``docs/fire_mission.md``)."""

from __future__ import annotations

from pydantic import Field, model_validator

from twin.scenario.robots import MAX_TIME_S, Time, Vec2, _Strict


class CameraCfg(_Strict):
    """Each UAV's downward camera: frame rate and image (``models/uav``'s camera ``down``)."""

    rate_hz: float = Field(default=5.0, gt=0, le=50)
    width_px: int = Field(default=320, ge=32, le=1920)
    height_px: int = Field(default=240, ge=32, le=1080)
    fovy_deg: float = Field(default=60.0, gt=5, lt=150)


class UavCfg(_Strict):
    """A UAV, the QGV that carries it, and its search slot in the UAV leader's frame (none: the leader)."""

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    carrier: str
    distance_m: float | None = Field(default=None, gt=0, le=100)
    angle_deg: float | None = Field(default=None, ge=-360, le=360)
    altitude_offset_m: float = Field(default=0.0, ge=-20, le=20)
    """Above the team's altitude [m]: UAVs at different heights never meet when their paths cross."""

    @model_validator(mode="after")
    def _slot(self) -> UavCfg:
        if (self.distance_m is None) != (self.angle_deg is None):
            raise ValueError("a slot needs both distance_m and angle_deg (neither: the UAV leader)")
        return self


class FireCfg(_Strict):
    """The fire (``controllers.fire_spread``): point ignition, head-fire rate, midflame wind."""

    ignition_m: Vec2
    head_rate_m_s: float = Field(gt=0, le=5)
    wind_m_s: float = Field(default=0.0, ge=0, le=40)
    wind_dir_deg: float = Field(default=0.0, ge=-360, le=360)
    """Where the wind blows to, counter-clockwise from x [deg]."""
    t_ignition_s: float = Field(default=0.0, ge=-MAX_TIME_S, le=MAX_TIME_S)
    front_width_m: float = Field(default=0.5, gt=0, le=10)


class AerialCfg(_Strict):
    """The UAVs' mission (Fig. 3.6 steps ii–iv and the return): when they take off, where they search, how
    long they watch the fire before the leader WMR plans their perimeter path, and how they follow it."""

    uavs: list[UavCfg] = Field(min_length=1, max_length=12)
    camera: CameraCfg = CameraCfg()
    control_rate_hz: float = Field(default=200.0, gt=0, le=1000)
    takeoff_s: Time
    altitude_m: float = Field(default=12.0, gt=1, le=100)
    climb_m_s: float = Field(default=1.0, gt=0, le=5)
    search_path_m: list[Vec2] = Field(min_length=1)
    """The UAV leader's search waypoints, flown from above its carrier at ``search_speed_m_s``."""
    search_speed_m_s: float = Field(default=1.0, gt=0, le=5)
    observe_s: float = Field(default=10.0, ge=0, le=MAX_TIME_S)
    """After the alarm, the UAVs ring the first detection this long before the first estimate."""
    observe_radius_m: float = Field(default=4.0, gt=0, le=100)
    perimeter_speed_m_s: float = Field(default=1.0, gt=0, le=5)
    perimeter_standoff_m: float = Field(default=2.0, ge=0, le=50)
    formation_angle_deg: float = Field(default=120.0, gt=0, le=360)
    """Spacing of the UAVs along the perimeter path (the thesis's 120° for three)."""
    replan_s: float = Field(default=10.0, gt=0, le=MAX_TIME_S)
    track_s: float = Field(default=60.0, gt=0, le=MAX_TIME_S)
    """How long the team follows the perimeter before it returns to the carriers."""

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
