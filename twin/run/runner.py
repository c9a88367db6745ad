"""Runs one validated scenario into its run directory: scene, plant, chains, loop, logs, metrics, plots.

Run directory (``<out>/<scenario-id>/``): ``scenario.yaml`` (fully resolved: profiles expanded into their
parameters, seed and plant included; loading it again reproduces the run), ``scene.xml``, the Parquet
tables, ``events.jsonl``, ``metrics.json``, ``plots/`` and, when asked for, ``video.mp4``. A run that
fails (physics diverged) keeps its logs, records a ``run_failed`` event and ``"status": "failed"`` in
``metrics.json``; one that finishes with a validator event (``twin.physics.validator``: a robot airborne,
flipped, out of the arena or too fast) has ``"status": "invalid"``. A scene whose bodies overlap at t = 0
is refused before anything is written (:func:`composed_scene`).
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import mujoco
import numpy as np

from controllers.qgv import WHEELS
from controllers.station.contract import LEADER_BROADCAST_WIDTH, RobotStation
from twin.lab.encoders import EncoderParams, Encoders
from twin.lab.mocap import MotionCapture
from twin.lab.motor_driver import Fault, FaultKind, MotorDriver, MotorDriverParams
from twin.lab.radio import RadioLink
from twin.lab.rng import component_rng
from twin.lab.sensor_faults import RobotFaults, SensorFault
from twin.outputs.metrics import acceptance, compute_metrics
from twin.outputs.plots.worker import PlotWorker
from twin.outputs.progress import Progress, phase
from twin.outputs.runlog import FRAME_COLUMNS, RunLog
from twin.physics.contacts import overlaps
from twin.physics.plant import KinematicPlant, MujocoPlant, Plant
from twin.physics.rangefinder import RangeFinder
from twin.physics.scene import build_scene, compile_model, save_scene
from twin.physics.validator import VALIDATOR_EVENTS, RunValidator
from twin.run.chain import LoopIO, RobotChain
from twin.run.exposures import record_columns
from twin.run.guard import GuardedStation
from twin.run.loop import MultiRateLoop
from twin.run.references import references
from twin.run.stations import make_contact_watch, make_executive, make_station
from twin.scenario import FormationCfg, PythonCfg, RobotCfg, Scenario, ScenarioError
from twin.scenario.resolved import scenario_yaml

StationHook = Callable[[RobotCfg, RobotStation], RobotStation]
"""``run_scenario``'s ``station_hook``: (the robot's scenario entry, its station) → the station to run."""


@dataclass
class RunOutcome:
    run_dir: Path
    metrics: dict[str, Any]

    @property
    def failed(self) -> bool:
        """The run failed (physics diverged) or is invalid (a validator event): not a result to trust."""
        return self.metrics.get("status") != "ok"


def motor_driver(scn: Scenario, robot: str) -> MotorDriver:
    """The robot's motor driver: its battery (hardware) and its actuator faults."""
    hw = scn.hardware_of(robot)
    params = MotorDriverParams(battery_v=hw.battery_v, internal_resistance_ohm=hw.battery_internal_resistance_ohm)
    return MotorDriver(params, _faults(scn, robot))


def _faults(scn: Scenario, robot: str) -> list[Fault]:
    """The robot's actuator faults, for its motor driver."""
    return [
        Fault(
            wheel=WHEELS.index(f.wheel),
            t_start_s=f.t_s,
            kind=cast(FaultKind, f.kind),
            gamma=f.gamma,
            stuck_duty=f.stuck_duty,
            t_end_s=f.t_end_s,
        )
        for f in scn.faults
        if f.robot == robot and f.actuator and f.wheel is not None
    ]


def _sensor_faults(scn: Scenario, robot: str) -> RobotFaults | None:
    """The robot's sensor and link faults (None without any)."""
    faults = [
        SensorFault(
            kind=f.kind,
            t_start_s=f.t_s,
            t_end_s=f.t_end_s,
            wheel=None if f.wheel is None else WHEELS.index(f.wheel),
            prob=f.prob,
            offset_m=f.offset_m,
            offset_yaw_rad=math.radians(f.offset_yaw_deg),
            delay_s=f.delay_s,
        )
        for f in scn.faults
        if f.robot == robot and not f.actuator
    ]
    return RobotFaults(faults, component_rng(scn.seed, f"sensor_faults/{robot}")) if faults else None


def _prepare_dir(run_dir: Path) -> None:
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)


def composed_scene(scn: Scenario, scenario_file: Path) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    """The scenario's scene, refused (``ScenarioError``) if its bodies overlap at t = 0 on the physics plant:
    MuJoCo would push them apart with huge contact forces, which is not physics."""
    spec = build_scene(scn)
    model = compile_model(spec)
    if scn.plant == "mujoco":
        for o in overlaps(model, scn.robot_names, riders(scn)):
            raise ScenarioError(
                f"{scenario_file}: robots: {o.a!r} and {o.b!r} overlap at t = 0 (bodies {o.body_a} and {o.body_b} "
                f"intersect by {1000 * o.depth_m:.0f} mm): move the start poses apart"
            )
    return spec, model


def build_plant(scn: Scenario, spec: mujoco.MjSpec, model: mujoco.MjModel, run_dir: Path) -> Plant:
    save_scene(spec, run_dir / "scene.xml")
    if scn.plant == "kinematic":
        starts = np.array([[r.start.x_m, r.start.y_m, r.start.heading_rad] for r in scn.robots])
        return KinematicPlant(model, scn.robot_names, starts, scn.obstacles)
    return MujocoPlant(model, scn.robot_names, scn.obstacles, riders(scn))


def riders(scn: Scenario) -> dict[str, str]:
    """Each UAV and the robot that carries it (none without ``aerial``)."""
    return {} if scn.aerial is None else {u.name: u.carrier for u in scn.aerial.uavs}


def run_scenario(
    scn: Scenario,
    scenario_file: Path,
    out_root: Path,
    progress: Progress | None = None,
    video: bool = False,
    station_hook: StationHook | None = None,
    plots: bool = True,
    io: LoopIO | None = None,
    stations: dict[str, RobotStation] | None = None,
) -> RunOutcome:
    """Run ``scn`` into ``out_root/<id>/`` and return its metrics; with ``video``, render ``video.mp4``
    from the logs at the end (also of a failed run, up to its failure). ``station_hook(robot, station)``
    returns the station the loop uses for that robot (``twin bench`` wraps them to record their inputs);
    ``stations`` gives the station of some robots instead of the scenario (``twin serve``: the external
    ones), and ``io`` the world outside the process that the loop serves (``twin.run.chain.LoopIO``).
    A plug-in controller that cannot be built raises ``ScenarioError`` before anything is written."""
    hook = station_hook or (lambda _robot, station: station)
    spec, model = composed_scene(scn, scenario_file)  # refuses an impossible start before anything is written
    given = stations or {}
    built = {
        r.name: hook(r, given[r.name] if r.name in given else make_station(r, scn, scenario_file)) for r in scn.robots
    }
    run_dir = Path(out_root) / scn.id
    worker = PlotWorker() if plots else None  # imports matplotlib while the loop runs
    try:
        outcome = _run(scn, scenario_file, (spec, model), run_dir, built, progress, io, worker)
    except BaseException:
        if worker is not None:
            worker.cancel()
        raise
    try:
        if video:  # imported here: OpenCV and the renderer cost seconds a run without a video never needs
            from twin.outputs.video.render import RenderOptions, render_run

            render_run(run_dir, RenderOptions(), progress=None if progress is None else progress.label)
    finally:  # the plots are drawn meanwhile; a failed video still waits for them, failed plots keep the video
        if worker is not None:
            with phase(progress, "plots"):
                worker.wait()
    return outcome


def _run(
    scn: Scenario,
    scenario_file: Path,
    scene: tuple[mujoco.MjSpec, mujoco.MjModel],
    run_dir: Path,
    built: dict[str, RobotStation],
    progress: Any,
    io: LoopIO | None,
    worker: PlotWorker | None,
) -> RunOutcome:
    """``run_scenario`` from its run directory on: the loop, its logs (handed to the plot ``worker`` as they
    close) and its metrics."""
    spec, model = scene
    _prepare_dir(run_dir)
    (run_dir / "scenario.yaml").write_text(scenario_yaml(scn, scenario_file))
    plant = build_plant(scn, spec, model, run_dir)
    hw = {r.name: scn.hardware_of(r.name) for r in scn.robots}
    chains = [
        RobotChain(
            name=r.name,
            station=GuardedStation(r.name, built[r.name], lambda: plant.time),
            radio=RadioLink(scn.radio_params(), component_rng(scn.seed, f"radio/{r.name}")),
            driver=motor_driver(scn, r.name),
            encoders=Encoders(EncoderParams(counts_per_rev=hw[r.name].encoder_counts_per_rev)),
            leader=None if (lead := scn.leader_of(r.name)) is None else scn.robot_names.index(lead),
            team_link=None
            if lead is None
            else RadioLink(
                scn.team_link_params(),
                component_rng(scn.seed, f"team/{r.name}"),
                initial_payload=np.zeros(LEADER_BROADCAST_WIDTH),
            ),
            deadline=isinstance(r.controller, PythonCfg) and r.controller.deadline,
            faults=_sensor_faults(scn, r.name),
        )
        for r in scn.robots
    ]
    avoiding = [r for r in scn.robots if getattr(r.controller, "avoidance", False)]
    rangefinder = RangeFinder(plant.model, scn.robot_names) if avoiding else None
    pivots = np.array([hw[r.name].mocap_offset_m for r in scn.robots])
    mocap = MotionCapture(scn.mocap_params(), len(chains), component_rng(scn.seed, "mocap"), pivots)
    log = RunLog(run_dir, scn.robot_names, FRAME_COLUMNS, decode=record_columns)
    watch = make_contact_watch(scn)
    executive = make_executive(scn, watch)
    validator = RunValidator(plant.model, scn.robot_names, mocap.period_s, contacts=scn.plant == "mujoco")
    aerial = None
    if scn.aerial is not None:
        from twin.run.aerial import UavTeam

        assert isinstance(plant, MujocoPlant)
        aerial = UavTeam(scn, plant, run_dir, log)
    loop = MultiRateLoop(
        plant,
        chains,
        mocap,
        log,
        scn.timing.control_period_s,
        scn.duration_s,
        None,  # the progress bar: the "simulate" phase's, below
        rangefinder,
        executive,
        validator,
        watch,
        scn.watchdog_s,
        io,
        aerial,
    )
    try:
        with phase(progress, "simulate", scn.duration_s, "sim s") as bar:
            loop.progress = bar
            result = loop.run()
    finally:
        if aerial is not None:
            aerial.close()
        log.close()
    if worker is not None:
        worker.draw(run_dir)  # the plots are drawn while the metrics are computed
    trajectories = references(scn)
    metrics: dict[str, Any] = {
        "status": "failed" if result.failed else "ok",
        "scenario": scn.id,
        "plant": scn.plant,
        "sensors": scn.sensors,
        "seed": scn.seed,
        "duration_s": result.sim_time_s,
        "wall_s": result.wall_s,
        "real_time_factor": result.sim_time_s / result.wall_s if result.wall_s > 0 else float("inf"),
        "mujoco_warnings": int(getattr(plant, "warnings", 0)),
    }
    if result.failed:
        metrics["failure"], metrics["failure_source"] = result.failed, result.failure_source
    if result.solve_us:  # wall-clock timings live in metrics.json only, so the logs stay deterministic
        metrics["mpc_solve_us_median"] = float(np.median(result.solve_us))
        metrics["mpc_solve_us_p99"] = float(np.percentile(result.solve_us, 99))
    if executive is not None:
        metrics.update(executive.wall_metrics)
    if io is not None:
        metrics.update(io.metrics())
    if result.step_us:  # per robot and period
        metrics["control_step_us_median"] = float(np.median(result.step_us))
        metrics["control_step_us_max"] = float(np.max(result.step_us))
    metrics["control_overruns"] = result.overruns
    with phase(progress, "metrics"):
        metrics.update(_metrics(scn, run_dir, trajectories))
    if metrics["status"] == "ok" and any(metrics[kind] for kind in VALIDATOR_EVENTS):
        metrics["status"] = "invalid"  # the run finished, but what it shows is not physics
    if scn.acceptance:
        metrics.update(acceptance(metrics, scn.acceptance))
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    return RunOutcome(run_dir, metrics)


def _metrics(scn: Scenario, run_dir: Path, trajectories: dict[str, Any]) -> dict[str, Any]:
    """The metrics computed from the run's logs (``twin.outputs.metrics``; the fire mission's too)."""
    formations = {
        r.name: (r.controller.leader, r.controller.distance_m, math.radians(r.controller.angle_deg))
        for r in scn.robots
        if isinstance(r.controller, FormationCfg)
    }
    metrics: dict[str, Any] = {}
    metrics.update(
        compute_metrics(
            run_dir,
            scn.robot_names,
            trajectories,
            scn.metrics.tracking_from_s,
            formations,
            scn.metrics.formation_from_s,
            scn.obstacles,
            scn.metrics.after_decision_s,
        )
    )
    if scn.aerial is not None:
        from twin.outputs.fire.metrics import fire_metrics
        from twin.physics.fire import fire_of

        metrics.update(fire_metrics(run_dir, scn, fire_of(scn)))
    return metrics
