"""The twin's ground station, built from a scenario: one station per robot and the team executive.

A real lab would build the same objects (``controllers.station``) from its own configuration; here the
scenario's controller entries say which tracker, law, avoidance and diagnosis each robot runs, and its
``ftcc`` block configures the team executive.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from controllers.drive.low_level import InverseMotorMap
from controllers.drive.openloop import Chirp, DutyProgram, DutyReplay
from controllers.fault.fdd.monitor import DriveFaultMonitor, MonitorParams
from controllers.fault.fdd.thesis_monitor import ThesisFaultMonitor
from controllers.fault.ftcc import FTCCParams
from controllers.formation.avoidance import ImpedanceAvoidance, ImpedanceParams
from controllers.formation.leader_follower import FormationSlot, FormationTrajectory
from controllers.formation.nonlinear import NonlinearFormationController, NonlinearFormationParams
from controllers.qgv import DriverModel, MotorModel
from controllers.reconfiguration.footprint import REACH_M
from controllers.station.contact_watch import ContactWatch, ContactWatchParams
from controllers.station.contract import RobotStation
from controllers.station.moving_reconfiguration import TransitionParams
from controllers.station.planned_reconfiguration import PlanningParams
from controllers.station.robot import DutyStation, Tracker, TrackingStation
from controllers.station.team import TeamExecutive
from controllers.station.team_settings import ExecutiveParams, VirtualFault
from controllers.tracking.nmpc import NMPCParams, NonlinearMPCTracker
from controllers.tracking.tracker import TrackerParams, TrajectoryTracker
from controllers.tracking.trajectory import Trajectory
from twin.outputs.runlog import table_columns
from twin.run.plugins import load_factory, plugin_station
from twin.run.references import make_trajectory
from twin.scenario import (
    ExternalCfg,
    FormationCfg,
    FTCCCfg,
    OpenLoopCfg,
    PythonCfg,
    ReplayCfg,
    RobotCfg,
    Scenario,
    ScenarioError,
    TrackingCfg,
    resolve_relative,
)
from twin.scenario.arenas import floor


def _tracker(cfg: TrackingCfg | FormationCfg, scn: Scenario, trajectory: Trajectory) -> Tracker:
    """FL + LMPC (the thesis), the nonlinear-MPC peer with the same limits and I/O (``mpc: nonlinear``), or
    for a follower with ``law: nonlinear`` the chapter-5 law on its ``FormationTrajectory``."""
    motor_map = InverseMotorMap(MotorModel(), DriverModel())
    if isinstance(cfg, FormationCfg) and cfg.law == "nonlinear":
        assert isinstance(trajectory, FormationTrajectory)
        law = NonlinearFormationParams(
            k1=cfg.k1_per_s,
            k2=cfg.k2_per_s,
            lookahead_m=cfg.lookahead_m,
            Ts_s=scn.timing.control_period_s,
            v_max_m_s=cfg.v_max_m_s,
            w_max_rad_s=cfg.w_max_rad_s,
        )
        return NonlinearFormationController(trajectory, law, motor_map)
    if cfg.mpc == "nonlinear":
        nmpc = NMPCParams(
            Ts_s=scn.timing.control_period_s, v_max_m_s=cfg.v_max_m_s, w_max_rad_s=cfg.w_max_rad_s, reverse=cfg.reverse
        )
        return NonlinearMPCTracker(trajectory, nmpc, motor_map)
    params = TrackerParams(
        Ts_s=scn.timing.control_period_s,
        Q_diag=cfg.q_diag,
        R_diag=cfg.r_diag,
        horizon_pred=cfg.horizon_pred,
        horizon_ctrl=cfg.horizon_ctrl,
        accel_max_m_s2=cfg.accel_max_m_s2,
        v_max_m_s=cfg.v_max_m_s,
        w_max_rad_s=cfg.w_max_rad_s,
        terminal_cost=cfg.terminal_cost,
        reverse=cfg.reverse,
        velocity_source=cfg.velocity_source,
        xi_min_m_s=cfg.xi_min_m_s,
        discretisation=cfg.discretisation,
    )
    return TrajectoryTracker(trajectory, params, motor_map)


def _program(cfg: OpenLoopCfg) -> DutyProgram:
    steps = sorted(cfg.steps, key=lambda s: s.t_s)
    return DutyProgram(
        step_times_s=tuple(s.t_s for s in steps),
        step_duties=tuple(s.duty for s in steps),
        chirps=tuple(Chirp(c.wheel, c.t_start_s, c.t_end_s, c.f0_hz, c.f1_hz, c.amplitude) for c in cfg.chirps),
    )


def load_replay(cfg: ReplayCfg, robot: str, scenario_file: Path) -> DutyReplay:
    """Duty sequence from a CSV (t, duty_left, duty_right) or a run directory's ``control.parquet``."""
    src = resolve_relative(cfg.source, scenario_file)
    if src.is_dir():
        cols = table_columns(src, "control", cfg.robot or robot)
        if not cols or not len(cols["t"]):
            raise ScenarioError(
                f"{scenario_file}: controller.source: value {cfg.source!r}: "
                f"no control rows for robot {cfg.robot or robot!r}"
            )
        return DutyReplay(cols["t"], np.column_stack([cols["duty_left"], cols["duty_right"]]))
    try:
        data = np.genfromtxt(src, delimiter=",", names=True)
        return DutyReplay(
            np.atleast_1d(data["t"]),
            np.column_stack([np.atleast_1d(data["duty_left"]), np.atleast_1d(data["duty_right"])]),
        )
    except (ValueError, KeyError) as e:
        raise ScenarioError(
            f"{scenario_file}: controller.source: value {cfg.source!r}: "
            f"expected CSV columns t, duty_left, duty_right ({e})"
        ) from None


def make_station(robot: RobotCfg, scn: Scenario, scenario_file: Path) -> RobotStation:
    """The ground-station software of one robot of ``scn`` (``ScenarioError`` for a plug-in that cannot be
    built, and for an ``external`` robot: only ``twin serve`` gives it a ground station)."""
    c = robot.controller
    key = f"robots.{scn.robot_names.index(robot.name)}.controller"
    if isinstance(c, PythonCfg):
        return plugin_station(c, scenario_file, key)
    if isinstance(c, ExternalCfg):
        raise ScenarioError(
            f"{scenario_file}: {key}.type: value 'external': this robot's ground station runs outside the twin; "
            "serve the scenario (twin serve) for it to connect"
        )
    Ts = scn.timing.control_period_s
    if isinstance(c, (TrackingCfg, FormationCfg)):
        formation: FormationTrajectory | None = None
        trajectory: Trajectory
        if isinstance(c, FormationCfg):
            slot = FormationSlot.from_degrees(c.distance_m, c.angle_deg)
            trajectory = formation = FormationTrajectory(slot, (robot.start.x_m, robot.start.y_m))
        else:
            trajectory = make_trajectory(c.trajectory)
        avoidance = ImpedanceAvoidance(Ts=Ts) if c.avoidance else None
        monitor = MonitorParams(filter=c.fdd_filter, baseline_samples=c.fdd_baseline_samples)
        fdd: DriveFaultMonitor | ThesisFaultMonitor | None = None
        if c.fdd:
            fdd = (ThesisFaultMonitor if c.fdd_model == "thesis" else DriveFaultMonitor)(MotorModel(), Ts, monitor)
        return TrackingStation(_tracker(c, scn, trajectory), Ts, avoidance, formation, fdd)
    if isinstance(c, OpenLoopCfg):
        return DutyStation(_program(c))
    return DutyStation(load_replay(c, robot.name, scenario_file))


def check_controllers(scn: Scenario, scenario_file: Path, external_ok: bool = False) -> None:
    """Refuse (``ScenarioError``) a plug-in whose factory cannot be found and, unless ``external_ok``
    (``twin serve``), an external robot, before a run writes anything (the factories are not called)."""
    for i, r in enumerate(scn.robots):
        c = r.controller
        if isinstance(c, PythonCfg):
            load_factory(c, scenario_file, f"robots.{i}.controller")
        elif isinstance(c, ExternalCfg) and not external_ok:
            make_station(r, scn, scenario_file)  # raises, naming the robot


def make_contact_watch(scn: Scenario) -> ContactWatch | None:
    """The ground station's contact watch, for a team with an FDD (None without, or with the gate off)."""
    fdd = any(getattr(r.controller, "fdd", False) for r in scn.robots)
    if not fdd or not scn.fdd_contact_gate_m:
        return None
    return ContactWatch(scn.robot_names, ContactWatchParams(distance_m=scn.fdd_contact_gate_m))


def make_executive(scn: Scenario, contact: ContactWatch | None = None) -> TeamExecutive | None:
    """The team executive of the scenario's ``ftcc`` block (None without one); ``contact``: the run's
    contact watch, whose windows the executive decides on no alarm in."""
    cfg = scn.ftcc
    if cfg is None:
        return None
    leader = scn.robots[0].controller
    assert isinstance(leader, TrackingCfg), "the scenario schema requires a trajectory-tracking leader"
    slots = {
        r.name: FormationSlot.from_degrees(r.controller.distance_m, r.controller.angle_deg)
        for r in scn.robots
        if isinstance(r.controller, FormationCfg)
    }
    v = cfg.virtual_fault
    params = ExecutiveParams(
        ftcc=FTCCParams(
            method=cfg.method,
            new_slots_m=scn.ftcc_slots(),
            recoordination=cfg.recoordination,
            diagnosis_window_s=cfg.diagnosis_window_s,
            mirror=cfg.mirror,
        ),
        park_distance_m=cfg.park_distance_m,
        park_speed_m_s=cfg.park_speed_m_s,
        done_tolerance_m=cfg.done_tolerance_m,
        done_timeout_s=cfg.done_timeout_s,
        reconfiguration=cfg.reconfiguration,
        transition=_transition(scn, cfg),
        avoidance_range_m=ImpedanceParams().d_max_m
        if any(getattr(r.controller, "avoidance", False) for r in scn.robots)
        else 0.0,
        planning=_planning(scn, cfg),
        settle_s=cfg.pso_settle_s,
        virtual_fault=None if v is None else VirtualFault(v.robot, v.slot_m, v.t_s, v.wheel, v.gamma, v.parked_at_m),
    )
    return TeamExecutive(scn.robot_names, slots, make_trajectory(leader.trajectory), params, contact)


def _floor_for_q(scn: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where a robot's q may stop on the scenario's floor [m]: its extent less ``footprint.REACH_M``."""
    fl = floor(scn.arena)
    return fl.center_m, (fl.half_m[0] - REACH_M, fl.half_m[1] - REACH_M)


def _transition(scn: Scenario, cfg: FTCCCfg) -> TransitionParams:
    """The checked transition on the move: the scenario's ramp speed, its floor and its end."""
    center, half = _floor_for_q(scn)
    speeds = {
        r.name: r.controller.v_max_m_s for r in scn.robots if isinstance(r.controller, TrackingCfg | FormationCfg)
    }
    return TransitionParams(
        speed_m_s=cfg.transition_speed_m_s,
        speed_limits_m_s=speeds,
        end_s=scn.duration_s,
        floor_center_m=center,
        floor_half_m=half,
    )


def _planning(scn: Scenario, cfg: FTCCCfg) -> PlanningParams:
    """The planned reconfiguration's problem: the scenario's PSO settings and its static obstacles
    (circumradius of each box)."""
    return PlanningParams(
        intervals=cfg.pso_intervals,
        safety_distance_m=cfg.pso_safety_distance_m,
        seed=scn.seed,
        clearance=cfg.pso_clearance,
        body_margin_m=cfg.pso_body_margin_m,
        static_obstacles=tuple(
            (o.center_m[0], o.center_m[1], 0.5 * math.hypot(*o.size_m)) for o in scn.obstacles if not o.moving
        ),
    )
