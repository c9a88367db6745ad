"""The references a scenario's robots track, as trajectories (``controllers.tracking.trajectory``): what the
stations follow, and what the metrics and plots compare the robots with (a module of its own, light to import:
the plot worker needs the references and none of the controllers)."""

from __future__ import annotations

import numpy as np

from controllers.tracking.trajectory import Circle, Lissajous, Polyline, Trajectory
from twin.scenario import (
    CircleCfg,
    ControllerCfg,
    ExternalCfg,
    LissajousCfg,
    PolylineCfg,
    PythonCfg,
    Scenario,
    TrackingCfg,
    TrajectoryCfg,
)


def make_trajectory(cfg: TrajectoryCfg) -> Trajectory:
    if isinstance(cfg, LissajousCfg):
        return Lissajous(center_m=cfg.center_m, amplitude_m=cfg.amplitude_m, period_s=cfg.period_s)
    if isinstance(cfg, CircleCfg):
        return Circle(
            center_m=cfg.center_m,
            radius_m=cfg.radius_m,
            angular_rate_rad_s=cfg.angular_rate_rad_s,
            phase_rad=cfg.phase_rad,
        )
    assert isinstance(cfg, PolylineCfg)
    return Polyline(
        corners_m=np.array(cfg.corners_m, dtype=float),
        speed_m_s=cfg.speed_m_s,
        blend_radius_m=cfg.blend_radius_m,
        closed=cfg.closed,
    )


def trajectory_of(cfg: ControllerCfg) -> Trajectory | None:
    """The reference a controller tracks (for metrics and plots), or None for open-loop controllers."""
    reference = cfg.trajectory if isinstance(cfg, TrackingCfg | PythonCfg | ExternalCfg) else None
    return None if reference is None else make_trajectory(reference)


def references(scn: Scenario) -> dict[str, Trajectory]:
    """Each robot's reference (robots without one left out)."""
    return {r.name: t for r in scn.robots if (t := trajectory_of(r.controller)) is not None}
