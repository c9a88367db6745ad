"""``twin bench``: performance figures measured side by side in one run (a benchmark, not a test).

Absolute times vary on shared machines; ratios measured in the same process, interleaved, are what to
compare. Each figure is the median of ``repeats`` interleaved repetitions.

- ``ch3_sim1_infinity_rtf``: real-time factor of the whole ch3_sim1_infinity loop on the physics plant
  (simulated seconds per wall second, one core), including controller, logging and sensors; and the same
  on the kinematic plant (``ch3_sim1_infinity_rtf_kinematic``).
- ``loop_over_bare_mj_step``: wall time of that loop divided by bare ``mj_step`` of the same compiled scene
  over the same motion (the run's own voltages replayed frame by frame: turning costs MuJoCo more solver
  iterations than driving straight, so a constant-voltage run would flatter the ratio).
- ``osqp_update_solve_us_median`` / ``_p99``: OSQP's q/l/u update + solve per control step, timed in
  the run (kept in ``metrics.json``, out of the deterministic logs).
- ``lmpc_step_us_median`` / ``nmpc_step_us_median`` / ``nmpc_over_lmpc_step``, ``lmpc_rmse_m`` /
  ``nmpc_rmse_m``: the thesis's FL + LMPC against the nonlinear MPC a user would pick instead (CasADi +
  IPOPT, ``controllers/nmpc.py``), both tracking ch3_sim1_infinity through the same physics twin in this
  run (one run each). The step time is the controller's own: a whole controller step (estimator,
  reference, optimisation, compensator, wheel map, logging fields), timed on a fresh controller fed the
  run's recorded inputs in their order (``_replayed_step_us``; it reproduces every duty of the run
  exactly), i.e. what the ground station computes, without the simulator in between; ``repeats``
  replays of each, LMPC and NMPC interleaved, the median of the passes' medians.
  ``*_step_in_loop_us_median`` / ``nmpc_over_lmpc_step_in_loop``: the same steps timed inside the twin's
  loop, where the MuJoCo steps, sensors and logs of each 50 ms period run between two controller calls
  and evict the caches: the LMPC's first ``solve`` of a period takes 40 µs there and 15 µs when repeated
  at once (measured), a cost of simulating on the same core, not of the controller; IPOPT's 1.5 ms of
  arithmetic hides it. ``lmpc_solve_us_median`` / ``nmpc_solve_us_median`` / ``nmpc_over_lmpc_solve``:
  the optimisation alone in the two runs (OSQP's update + solve of the LMPC's QP, eqs. 3.21–3.27; the
  IPOPT call of the NMPC); the rest of a step is the same Python for both.
- ``control_us_per_robot_step.n1|n5|n20``: the distributed LMPC's control wall time per robot and period
  for a leader and 0, 4, 19 followers (kinematic plant: the plant does not enter the control cost).
- ``render_fps_<size>``, ``encode_fps_<size>``, ``render_encode_fps_<size>`` (640x480, 1280x720): video
  frames per wall second drawn from that run's logs, encoded, and both together (``twin.outputs.render``; one
  pass of 150 frames each, default video options).
- ``pso_compute_s``, ``pso_iterations``, ``pso_T_s``, ``pso_dt_s``, ``pso_feasible``, ``pso_min_distance_m``,
  ``pyswarms_*``, ``pyswarms_seeded_*``, ``de_*``, ``pso_speedup_vs_pyswarms``,
  ``pso_speedup_vs_pyswarms_seeded``, ``pso_speedup_vs_de``: the ch5_sim reconfiguration solved by
  ``controllers.pso`` (via ``reconfiguration.plan``), by pyswarms' GlobalBestPSO (from its own and
  from our initial swarm) and by scipy's differential_evolution on the same objective and budget, one
  run each (``_pso_figures``; pyswarms is skipped with a note when it is not installed).
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from controllers.station.contract import (
    ControlStep,
    LeaderBroadcast,
    PoseSample,
    RangeScan,
    RobotStation,
    StationCommand,
)
from controllers.station.team import PAUSE_RAMP_S
from twin.outputs.render import measure_fps
from twin.outputs.runlog import read_events, table_columns
from twin.physics.scene import build_scene, compile_model
from twin.runner import run_scenario
from twin.scenario import RobotCfg, Scenario, load_scenario
from twin.stations import make_station


def _bare_mj_step_s(scenario: str, run_dir: Path) -> float:
    """Wall time of bare ``mj_step`` over the same motion: the same compiled scene driven by the run's own
    terminal voltages (``motors.parquet``, held over each 10 ms frame), no sensors, controller or logs."""
    scn, _ = load_scenario(scenario)
    model = compile_model(build_scene(scn))
    data = mujoco.MjData(model)
    motors = table_columns(run_dir, "motors")
    volts = np.column_stack([motors["volts_left"], motors["volts_right"]])
    nstep = round(np.diff(motors["t"][:2])[0] / model.opt.timestep)
    start = time.perf_counter()
    for v in volts[:-1]:
        data.ctrl[:] = v
        mujoco.mj_step(model, data, nstep=nstep)
    return time.perf_counter() - start


def _with_controller(scn: Scenario, **fields: Any) -> Scenario:
    """The scenario with ``fields`` set in every robot's controller (e.g. ``mpc="nonlinear"``)."""
    raw = scn.model_dump()
    for robot in raw["robots"]:
        robot["controller"].update(fields)
    return Scenario.model_validate(raw)


def _team(n: int, duration_s: float = 5.0) -> Scenario:
    """A leader on a 10 m circle in the open field and n − 1 followers in a V behind it (1.2 m rows,
    slots at 150° and 210°), each starting on its slot: the distributed LMPC's cost per robot-step."""
    leader = {
        "name": "leader",
        "start": {"x_m": 10.0, "y_m": 0.0, "heading_deg": 90.0},
        "controller": {
            "type": "trajectory_tracking",
            "trajectory": {"type": "circle", "radius_m": 10.0, "angular_rate_rad_s": 0.03},
        },
    }
    robots = [leader]
    for k in range(1, n):
        distance, angle = 1.2 * ((k + 1) // 2), 150.0 if k % 2 else 210.0
        bearing = math.radians(90.0 + angle)
        robots.append(
            {
                "name": f"f{k}",
                "start": {
                    "x_m": 10.0 + distance * math.cos(bearing),
                    "y_m": distance * math.sin(bearing),
                    "heading_deg": 90.0,
                },
                "controller": {"type": "formation", "distance_m": distance, "angle_deg": angle},
            }
        )
    return Scenario.model_validate(
        {
            "id": f"team_{n}",
            "description": "bench team",
            "duration_s": duration_s,
            "plant": "kinematic",
            "arena": "field",
            "robots": robots,
        }
    )


class _RecordingStation:
    """A robot's station with every call the loop makes kept, in order, with its arguments and, for
    ``step``, the duty it returned (``_replayed_step_us``).

    Arguments are kept by reference, not copied (a copy would be timed as part of the loop's step): the
    loop hands each call fresh objects, which the replay confirms by reproducing every duty exactly."""

    def __init__(self, inner: RobotStation) -> None:
        self.inner = inner
        self.calls: list[tuple[str, tuple[Any, ...]]] = []
        self.duties: list[np.ndarray] = []

    def on_measurement(self, sample: PoseSample) -> None:
        self.calls.append(("on_measurement", (sample,)))
        self.inner.on_measurement(sample)

    def on_range(self, scan: RangeScan) -> None:
        self.calls.append(("on_range", (scan,)))
        self.inner.on_range(scan)

    def on_team_message(self, message: LeaderBroadcast) -> None:
        self.calls.append(("on_team_message", (message,)))
        self.inner.on_team_message(message)

    def broadcast(self, t: float) -> LeaderBroadcast | None:
        self.calls.append(("broadcast", (t,)))
        return self.inner.broadcast(t)

    def command(self, order: StationCommand) -> None:
        self.calls.append(("command", (order,)))
        self.inner.command(order)

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        self.calls.append(("step", (t, encoder_counts, encoder_speed)))
        out = self.inner.step(t, encoder_counts, encoder_speed)
        self.duties.append(out.duty)
        return out


def _replayed_step_us(record: _RecordingStation, fresh: RobotStation) -> list[float]:
    """Wall time [µs] of each ``step`` of ``fresh`` (a new controller for the same robot) fed the recorded
    calls in their order, without the simulator in between. Raises RuntimeError unless every duty equals
    the run's: the replay is then the very computation the run made."""
    step_us = []
    duties = iter(record.duties)
    for name, args in record.calls:
        if name != "step":
            getattr(fresh, name)(*args)
            continue
        start = time.perf_counter()
        out = fresh.step(*args)
        step_us.append((time.perf_counter() - start) * 1e6)
        if not np.array_equal(out.duty, next(duties)):
            raise RuntimeError(f"replay diverged from the run at t = {args[0]:.3f} s")
    return step_us


def _recorded_run(scn: Scenario, path: Path, out_root: Path) -> tuple[dict[str, Any], _RecordingStation]:
    """Run ``scn`` with every robot's station recorded: (the run's metrics, the first robot's recording)."""
    records: list[_RecordingStation] = []

    def record(_robot: RobotCfg, station: RobotStation) -> RobotStation:
        records.append(_RecordingStation(station))
        return records[-1]

    return run_scenario(scn, path, out_root, station_hook=record).metrics, records[0]


def _controller_figures(tmp: Path, repeats: int) -> dict[str, Any]:
    """FL + LMPC against the CasADi/IPOPT NMPC on ch3_sim1_infinity through the same physics twin (the
    controller steps replayed ``repeats`` times, interleaved, each a fresh controller: median of the
    passes' medians), and the distributed LMPC's control wall time per robot-step for teams of 1, 5, 20."""
    scn, path = load_scenario("ch3_sim1_infinity")
    runs = {"lmpc": (scn, *_recorded_run(scn, path, tmp / "lmpc"))}
    scn_n = _with_controller(scn, mpc="nonlinear")
    runs["nmpc"] = (scn_n, *_recorded_run(scn_n, path, tmp / "nmpc"))
    passes: dict[str, list[float]] = {"lmpc": [], "nmpc": []}
    for _ in range(repeats):
        for name, (s, _, record) in runs.items():
            passes[name].append(float(np.median(_replayed_step_us(record, make_station(s.robots[0], s, path)))))
    lmpc, nmpc = runs["lmpc"][1], runs["nmpc"][1]
    lmpc_step, nmpc_step = float(np.median(passes["lmpc"])), float(np.median(passes["nmpc"]))
    out: dict[str, Any] = {
        "lmpc_step_us_median": lmpc_step,
        "nmpc_step_us_median": nmpc_step,
        "nmpc_over_lmpc_step": nmpc_step / lmpc_step,
        "lmpc_step_in_loop_us_median": lmpc["control_step_us_median"],
        "nmpc_step_in_loop_us_median": nmpc["control_step_us_median"],
        "nmpc_over_lmpc_step_in_loop": nmpc["control_step_us_median"] / lmpc["control_step_us_median"],
        "lmpc_solve_us_median": lmpc["mpc_solve_us_median"],
        "nmpc_solve_us_median": nmpc["mpc_solve_us_median"],
        "nmpc_over_lmpc_solve": nmpc["mpc_solve_us_median"] / lmpc["mpc_solve_us_median"],
        "lmpc_rmse_m": lmpc["tracking_rmse_m"],
        "nmpc_rmse_m": nmpc["tracking_rmse_m"],
    }
    for n in (1, 5, 20):
        out[f"control_us_per_robot_step.n{n}"] = run_scenario(_team(n), path, tmp / f"team{n}").metrics[
            "control_step_us_median"
        ]
    return out


def reconfiguration_problem(
    scenario: str, out_root: Path
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float, dict[str, Any]]:
    """The chapter-5 problem ``twin run SCENARIO`` solves: ``(pose0, targets, obstacles, n, D, event)``.

    The scenario is run until its plan is made (its first fault, a margin for the detection, the diagnosis
    window, the pause ramp and the settling time) and the problem is read from its ``reconfiguration``
    event: the followers' estimated start poses, their slots around the stopped leader, the fixed robots,
    and the scenario's n and D. Raises RuntimeError if the run made no plan."""
    scn, path = load_scenario(scenario)
    ftcc = scn.ftcc
    if ftcc is None or ftcc.reconfiguration != "pso":
        raise RuntimeError(f"{scenario}: no CPTD + PSO reconfiguration (ftcc.reconfiguration: pso)")
    onsets = [f.t_s for f in scn.faults] + ([ftcc.virtual_fault.t_s] if ftcc.virtual_fault else [])
    t_plan = min(onsets) + 2.0 + ftcc.diagnosis_window_s + PAUSE_RAMP_S + ftcc.pso_settle_s + 1.0
    scn, _ = load_scenario(scenario, {"duration_s": min(scn.duration_s, t_plan)})
    run_dir = run_scenario(scn, path, out_root).run_dir
    event = next((e for e in read_events(run_dir) if e["type"] == "reconfiguration"), None)
    if event is None:
        raise RuntimeError(f"{scenario}: no reconfiguration event by t = {t_plan:.2f} s")
    return (
        np.array(event["start_poses"]),
        np.array(event["targets_m"]),
        np.array(event["obstacles_m"]),
        ftcc.pso_intervals,
        ftcc.pso_safety_distance_m,
        event,
    )


def _pso_figures(tmp: Path) -> dict[str, Any]:
    """The ch5_sim_pso reconfiguration (``reconfiguration_problem``: the problem the scenario's own run
    solves) solved in this process by this PSO (``reconfiguration.plan``, default parameters, seed 0, as in
    the run: ``pso_plan_equals_run`` says it found the run's plan), by pyswarms' GlobalBestPSO and by scipy's
    differential_evolution on the same objective and budget.

    Fair comparison: the same objective object (time-scaled, ``reconfiguration`` docstring), the same
    swarm (300 particles, c1 = c2 = 2, w 0.9 → 0.4 linearly: pyswarms' ``lin_variation`` can only
    ramp over its whole run, ours ramps over 50 iterations and holds 0.4), walls on the bounds
    (pyswarms "nearest"; it takes one scalar velocity clamp for all coordinates, so none), and the
    budget k_max = 2000 iterations; pyswarms runs all of them (no ftol stop, so its time to our cost is
    not cut short by a stop rule). pyswarms runs twice: ``pyswarms_*`` from its own uniform swarm
    (eq. 5.50, as a user would run it), ``pyswarms_seeded_*`` from exactly our initial swarm (same
    uniform draws plus ``arc_particles``), which isolates the loop from the seeding. DE: popsize
    round(300 / dimensions), up to 2000 generations, tol = 0 (no early stop), no polishing, seeded.
    Times are wall clock of each whole call.
    ``*_time_to_pso_cost_s``: wall time until that optimiser's best cost first was ≤ our final cost
    (+1e-9 relative), or its whole run when it never got there (``*_reached_pso_cost`` False).
    ``pso_speedup_vs_pyswarms`` = pyswarms_time_to_pso_cost_s / pso_compute_s (likewise ``_seeded``,
    ``_de``), inf when that optimiser never reached our cost. ``*_violation_s``: penalty part of the
    cost (cost − n·Δt of the time-scaled design, 0 when feasible); ``*_min_distance_m``: smallest pair
    or robot–fixed-robot distance at 0.01 s steps (``ReconfigurationPlan.min_distance_m``). "Reached"
    compares costs only: a penalised (infeasible) point whose cost is ≤ ours counts.
    """
    from scipy.optimize import differential_evolution

    from controllers.cptd import design_bounds, sample_along, time_scaled, unpack
    from controllers.pso import PSOParams
    from controllers.reconfiguration import arc_particles, make_objective, plan

    pose0, targets, obstacles, n, D, event = reconfiguration_problem("ch5_sim_pso", tmp)
    m = len(pose0)
    params = PSOParams()
    lower, upper = design_bounds(m, n)
    cost = make_objective(pose0, targets, n, D, obstacles=obstacles)

    def min_distance(x: np.ndarray) -> float:
        v, w, dt = unpack(time_scaled(x, lower, upper), m, n)
        pos = sample_along(pose0, v, w, np.full(m, dt), max(1, math.ceil(float(dt) / 0.01)))
        i, j = np.triu_indices(m, 1)
        return float(
            min(
                np.linalg.norm(pos[i] - pos[j], axis=-1).min(),
                np.linalg.norm(pos[:, :, None] - obstacles, axis=-1).min(),
            )
        )

    def figures(name: str, x: np.ndarray, c: float) -> dict[str, Any]:
        dt = float(unpack(time_scaled(x, lower, upper), m, n)[2])
        return {
            f"{name}_cost": c,
            f"{name}_T_s": n * dt,
            f"{name}_violation_s": max(c - n * dt, 0.0),
            f"{name}_min_distance_m": min_distance(x),
        }

    start = time.perf_counter()
    ours = plan(pose0, targets, n, D, pso_params=params, obstacles=obstacles)
    pso_s = time.perf_counter() - start
    target = ours.pso.cost * (1.0 + 1e-9)
    out: dict[str, Any] = {
        "pso_compute_s": pso_s,
        "pso_iterations": ours.pso.iterations,
        "pso_T_s": ours.duration_s,
        "pso_dt_s": ours.dt_s,
        "pso_feasible": ours.feasible,
        "pso_cost": ours.pso.cost,
        "pso_min_distance_m": ours.min_distance_m,
        "pso_plan_equals_run": bool(ours.duration_s == event["pso_T_s"] and ours.v.tolist() == event["v_m_s"]),
    }
    budget = params.max_iterations

    def timed(fn: Any) -> tuple[Any, list[tuple[float, float]]]:
        """fn wrapped to record (seconds since the first call, best cost so far) at every call."""
        trace: list[tuple[float, float]] = []
        t0: list[float] = []

        def wrapped(x: np.ndarray) -> np.ndarray:
            if not t0:
                t0.append(time.perf_counter())
            c = fn(x)
            trace.append((time.perf_counter() - t0[0], min(float(c.min()), trace[-1][1] if trace else np.inf)))
            return c

        return wrapped, trace

    def reached(trace: list[tuple[float, float]], total: float) -> tuple[float, bool]:
        hit = next((t for t, best in trace if best <= target), None)
        return (total, False) if hit is None else (hit, True)

    try:
        import pyswarms
    except ImportError:
        print("pyswarms not installed (pip install -e '.[bench]'): its figures are skipped")
    else:
        import logging

        logging.getLogger("pyswarms").setLevel(logging.WARNING)
        first = np.random.default_rng(params.seed)  # our initial swarm, drawn as ``pso.minimise`` draws it
        ours_init = lower + first.random((params.n_particles, lower.size)) * (upper - lower)
        ours_init[0] = arc_particles(pose0, targets, n, lower, upper)[0]
        for name, init in (("pyswarms", None), ("pyswarms_seeded", ours_init)):
            np.random.seed(params.seed)  # pyswarms draws from numpy's global generator
            optimiser = pyswarms.single.GlobalBestPSO(
                n_particles=params.n_particles,
                dimensions=lower.size,
                options={"c1": params.c1, "c2": params.c2, "w": params.inertia_start},
                bounds=(lower, upper),
                oh_strategy={"w": "lin_variation"},
                bh_strategy="nearest",
                init_pos=None if init is None else init.copy(),
            )
            f, trace = timed(cost)
            start = time.perf_counter()
            ps_cost, ps_x = optimiser.optimize(f, iters=budget, verbose=False)  # lin_variation ends at w = 0.4
            ps_s = time.perf_counter() - start
            hit_s, hit = reached(trace, ps_s)
            suffix = name.removeprefix("pyswarms")
            out |= {
                f"{name}_compute_s": ps_s,
                f"{name}_iterations": len(trace) - 1,
                **figures(name, np.asarray(ps_x), float(ps_cost)),
                f"{name}_time_to_pso_cost_s": hit_s,
                f"{name}_reached_pso_cost": hit,
                f"pso_speedup_vs_pyswarms{suffix}": hit_s / pso_s if hit else math.inf,
            }

    f, trace = timed(lambda x: cost(x.T))  # DE's vectorised call passes (dim, S)
    popsize = round(params.n_particles / lower.size)
    start = time.perf_counter()
    de = differential_evolution(
        f,
        list(zip(lower, upper)),
        popsize=popsize,
        maxiter=budget,
        tol=0.0,
        polish=False,
        seed=params.seed,
        vectorized=True,
        updating="deferred",
    )
    de_s = time.perf_counter() - start
    hit_s, hit = reached(trace, de_s)
    out |= {
        "de_compute_s": de_s,
        **figures("de", de.x, float(de.fun)),
        "de_time_to_pso_cost_s": hit_s,
        "de_reached_pso_cost": hit,
        "pso_speedup_vs_de": hit_s / pso_s if hit else math.inf,
    }
    return out


def run_bench(repeats: int = 3) -> dict[str, Any]:
    """Run every benchmark; print a table and return the figures as a flat dict."""
    scenario = "ch3_sim1_infinity"
    loops, bares, kin, solve = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            scn, path = load_scenario(scenario)
            outcome = run_scenario(scn, path, Path(tmp))
            loops.append(outcome.metrics["wall_s"])
            solve = [outcome.metrics["mpc_solve_us_median"], outcome.metrics["mpc_solve_us_p99"]]
            bares.append(_bare_mj_step_s(scenario, outcome.run_dir))
            scn_k, _ = load_scenario(scenario, {"plant": "kinematic"})
            kin.append(run_scenario(scn_k, path, Path(tmp)).metrics["wall_s"])
        duration = scn.duration_s
        video = measure_fps(outcome.run_dir)
        controllers = _controller_figures(Path(tmp), repeats)
        pso = _pso_figures(Path(tmp))
    loop_s, bare_s, kin_s = float(np.median(loops)), float(np.median(bares)), float(np.median(kin))
    results: dict[str, Any] = {
        "ch3_sim1_infinity_rtf": duration / loop_s,
        "ch3_sim1_infinity_rtf_kinematic": duration / kin_s,
        "bare_mj_step_rtf": duration / bare_s,
        "loop_over_bare_mj_step": loop_s / bare_s,
        "osqp_update_solve_us_median": solve[0],
        "osqp_update_solve_us_p99": solve[1],
        **controllers,
        **pso,
        **video,
        "repeats": repeats,
    }
    _print_table(results)
    return results


_TARGETS = {
    "ch3_sim1_infinity_rtf": "≥ 100",
    "loop_over_bare_mj_step": "≤ 1.3",
    "osqp_update_solve_us_median": "≤ 50",
    "render_encode_fps_640x480": "≥ 100",
    "nmpc_over_lmpc_step": "≥ 50",
    "nmpc_over_lmpc_solve": "≥ 50",
    "pso_compute_s": "≤ 0.3",
}


def _print_table(results: dict[str, Any]) -> None:
    print(f"{'figure':36s} {'value':>12s}  target")
    for k, v in results.items():
        print(f"{k:36s} {v:12.3f}  {_TARGETS.get(k, '')}" if isinstance(v, float) else f"{k:36s} {v!s:>12}")
