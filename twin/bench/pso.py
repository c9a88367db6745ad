"""``twin bench``'s chapter-5 figures: the reconfiguration problem a scenario's own run solves, solved by
this PSO, by pyswarms and by scipy's differential evolution (the package docstring lists the keys)."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from twin.outputs.runlog import read_events
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def reconfiguration_problem(
    scenario: str, out_root: Path
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float, dict[str, Any]]:
    """The chapter-5 problem ``twin run SCENARIO`` solves: ``(pose0, targets, obstacles, n, D, event)``; the
    event also gives the clearance (``bodies``: D between body centres) and each obstacle's distance.

    The scenario is run whole (when the plan is made depends on how long the faulty robot takes to park)
    and the problem is read from its ``reconfiguration`` event: the followers' estimated start poses, their
    slots around the stopped leader, the fixed robots, and the scenario's n and D. Raises RuntimeError if
    the run made no plan."""
    scn, path = load_scenario(scenario)
    ftcc = scn.ftcc
    if ftcc is None or ftcc.reconfiguration != "pso":
        raise RuntimeError(f"{scenario}: no CPTD + PSO reconfiguration (ftcc.reconfiguration: pso)")
    run_dir = run_scenario(scn, path, out_root, plots=False).run_dir
    event = next((e for e in read_events(run_dir) if e["type"] == "reconfiguration"), None)
    if event is None:
        raise RuntimeError(f"{scenario}: its run made no reconfiguration plan")
    return (
        np.array(event["start_poses"]),
        np.array(event["targets_m"]),
        np.array(event["obstacles_m"]),
        ftcc.pso_intervals,
        float(event["D_m"]),
        event,
    )


def pso_figures(tmp: Path) -> dict[str, Any]:
    """The ch5_sim_pso reconfiguration (``reconfiguration_problem``: the problem the scenario's own run
    solves) solved in this process by this PSO (``reconfiguration.plan``, default parameters, seed 0, as in
    the run: ``pso_plan_equals_run`` says it found the run's plan), by pyswarms' GlobalBestPSO and by scipy's
    differential_evolution on the same objective and budget.

    Fair comparison: the same objective object (slots solved for and time-scaled, ``reconfiguration``
    docstring), the same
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
    cost (cost − n·Δt of the design it was evaluated at, ``design``, 0 when feasible); ``*_min_distance_m``:
    smallest pair or robot–fixed-robot distance at 0.01 s steps (``ReconfigurationPlan.min_distance_m``). "Reached"
    compares costs only: a penalised (infeasible) point whose cost is ≤ ours counts.
    """
    from scipy.optimize import differential_evolution

    from controllers.reconfiguration.cptd import arc_particles, design_bounds
    from controllers.reconfiguration.footprint import BODY_CENTRE_BEHIND_Q_M
    from controllers.reconfiguration.plan import design_min_distance, make_objective, plan
    from controllers.reconfiguration.pso import PSOParams

    pose0, targets, obstacles, n, D, event = reconfiguration_problem("ch5_sim_pso", tmp)
    m = len(pose0)
    params = PSOParams()
    lower, upper = design_bounds(m, n)
    # the run's constraint: D between body centres, each fixed robot's and obstacle's own distance
    body = BODY_CENTRE_BEHIND_Q_M if event["clearance"] == "bodies" else 0.0
    apart = np.array(event["obstacle_distance_m"])
    cost = make_objective(pose0, targets, n, D, obstacles=obstacles, body_offset_m=body, obstacle_distance_m=apart)

    def figures(name: str, x: np.ndarray, c: float) -> dict[str, Any]:
        dt = float(cost.design(x)[0, -1])
        return {
            f"{name}_cost": c,
            f"{name}_T_s": n * dt,
            f"{name}_violation_s": max(c - n * dt, 0.0),
            f"{name}_min_distance_m": design_min_distance(x, cost),
        }

    start = time.perf_counter()
    ours = plan(
        pose0, targets, n, D, pso_params=params, obstacles=obstacles, body_offset_m=body, obstacle_distance_m=apart
    )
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
    return out | best_peer_figures(out)


PEERS = ("pyswarms", "pyswarms_seeded", "de")


def best_peer_figures(out: dict[str, Any]) -> dict[str, float]:
    """Issue 17's two PSO targets against the peers that ran and ended feasible: this PSO's final T over the
    best peer's (``pso_T_over_best_peer``, target ≤ 1) and the slowest-to-compute ratio, the fastest peer's
    compute time over this PSO's (``pso_speedup_vs_best_peer``, target ≥ 5)."""
    peers = [p for p in PEERS if f"{p}_T_s" in out and out[f"{p}_violation_s"] == 0.0]
    if not peers or not out.get("pso_feasible"):
        return {}
    best = min(out[f"{p}_T_s"] for p in peers)
    return {
        "pso_T_over_best_peer": out["pso_T_s"] / best,
        "pso_speedup_vs_best_peer": min(out[f"{p}_compute_s"] for p in peers) / out["pso_compute_s"],
    }
