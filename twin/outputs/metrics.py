"""Metrics of a run, computed from its logs (so they can be recomputed for any run directory).

Keys are flat, with SI units in the name where ambiguous; every key is listed in ``docs/metrics.md``.
Per-robot keys are ``<key>.<robot>``; the leader's (row 0) tracking metrics also appear unsuffixed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from controllers.formation.leader_follower import relative_position
from controllers.numerics import TIME_TOL_S, wrap_angles
from controllers.qgv import WHEELS, DriverModel
from controllers.reconfiguration.footprint import clearance_m
from controllers.tracking.trajectory import Trajectory
from twin.outputs.runlog import read_events, table_columns
from twin.scenario import ObstacleCfg

TIMING_KEYS = ("wall_s", "real_time_factor", "pso_compute_s", "control_overruns", "worker.")
"""Keys (and prefixes of per-robot keys) that measure the machine, not the run (``worker.*``: the sweep
worker that ran a sample, ``twin.sweep.campaign``)."""


def is_timing_key(key: str) -> bool:
    """Whether a metric measures the machine (wall clock, real-time factor, step timings ``*_us``, ``*_us_*``):
    left out wherever two runs' metrics are compared, since the same seed gives the same run, not the same
    timing."""
    return key.startswith(TIMING_KEYS) or "_us_" in key or key.endswith("_us")


def reference_positions(t: np.ndarray, traj: Trajectory) -> np.ndarray:
    """(K, 2) reference positions (m) at the times t (s)."""
    return np.array([traj.eval(float(ti))[0] for ti in t]).reshape(-1, 2)


def tracking_errors(t: np.ndarray, x: np.ndarray, y: np.ndarray, traj: Trajectory) -> np.ndarray:
    """Euclidean distance (m) between the true reference point and the reference at each time."""
    ref = reference_positions(t, traj)
    return np.hypot(x - ref[:, 0], y - ref[:, 1])


def formation_errors(
    leader: dict[str, np.ndarray], follower: dict[str, np.ndarray], distance_m: float, angle_rad: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance error (m) and angle error (rad, wrapped) of a follower's achieved slot in its leader's
    frame (eqs. 3.32–3.35) against (l_d, φ_d), at the common truth times."""
    rel = np.array(
        [
            relative_position((xl, yl), yaw, (xf, yf))
            for xl, yl, yaw, xf, yf in zip(leader["x"], leader["y"], leader["yaw"], follower["x"], follower["y"])
        ]
    ).reshape(-1, 2)
    dist_err = np.hypot(rel[:, 0], rel[:, 1]) - distance_m
    angle_err = wrap_angles(np.arctan2(rel[:, 1], rel[:, 0]) - angle_rad)
    return dist_err, angle_err


def _formation_metrics(
    truth: dict[str, dict[str, np.ndarray]],
    formations: dict[str, tuple[str, float, float]],
    t_from: float,
    t_until: float,
    suffix: str = "",
) -> dict[str, float]:
    """RMS formation distance [m] and angle [deg] errors of each follower over t_from ≤ t < t_until [s]."""
    out = {}
    for follower, (leader, distance, angle) in formations.items():
        lead, fol = truth[leader], truth[follower]
        if not lead or not fol:
            continue
        n = min(len(lead["t"]), len(fol["t"]))
        keep = (fol["t"][:n] >= t_from - TIME_TOL_S) & (fol["t"][:n] < t_until - TIME_TOL_S)
        if not keep.any():
            continue
        d_err, a_err = formation_errors(
            {k: v[:n][keep] for k, v in lead.items()}, {k: v[:n][keep] for k, v in fol.items()}, distance, angle
        )
        out[f"formation_distance_error{suffix}_m.{follower}"] = float(np.sqrt(np.mean(d_err**2)))
        out[f"formation_angle_error{suffix}_deg.{follower}"] = float(np.degrees(np.sqrt(np.mean(a_err**2))))
    return out


def ftcc_metrics(
    truth: dict[str, dict[str, np.ndarray]],
    events: list[dict[str, Any]],
    formations: dict[str, tuple[str, float, float]],
    formation_from_s: float,
    first_fault_s: float,
    after_decision_s: float,
) -> dict[str, Any]:
    """Chapter-4 FTCC metrics from the ``decision`` / ``assignment`` / ``reconfiguration_done`` events.

    ``decision.<robot>`` (reassign | recoordinate), ``assignment`` (follower → slot name), ``leader_after``,
    ``reconfiguration_time_s``; with a CPTD + PSO reconfiguration the plan's ``pso_*`` figures and
    ``reconfig_formation_error_m`` (RMS distance of the followers' true positions to their targets at the
    plan's end, before the formation controller corrects anything); the formation errors after the last
    decision against the slots then in force (``formation_*_after_*``, RMS over t ≥ decision +
    ``after_decision_s``); after a re-coordination,
    ``speed_ratio_after.<robot>``: mean speed after / mean speed before the fault (from formation_from_s),
    for the robots still in the formation. After a re-assignment, ``transition_min_distance_m`` and
    ``transition_min_clearance_m``: the closest approach of any two robots' reference points, and of their
    footprints (``controllers.reconfiguration.footprint.clearance_m``, 0 on overlap), true poses from the decision to
    ``reconfiguration_done`` (to the run's end without one); ``reconfiguration_executed_s``: a planned
    reconfiguration's paths ended this long after the decision.
    """
    out: dict[str, Any] = {}
    decisions = [e for e in events if e["type"] == "decision" and e["decision"] != "none"]
    for e in decisions:
        out.setdefault(f"decision.{e['robot']}", e["decision"])
    slots = dict(formations)
    for e in events:
        if e["type"] == "assignment":
            out.setdefault("assignment", e["labels"])
            slots = {f: (e["leader"], s["distance_m"], math.radians(s["angle_deg"])) for f, s in e["slots"].items()}
    out["leader_after"] = decisions[-1]["leader_after"]
    done = [e for e in events if e["type"] == "reconfiguration_done"]
    if done:
        out["reconfiguration_time_s"] = float(done[0]["duration_s"])
    executed = [e for e in events if e["type"] == "reconfiguration_executed"]
    if executed:
        out["reconfiguration_executed_s"] = float(executed[0]["duration_s"])
    reassign = [e for e in decisions if e["decision"] == "reassign"]
    if reassign and len(truth) > 1:
        t0 = float(reassign[0]["t"])
        t1 = float(done[0]["t"]) if done else math.inf
        out |= _transition_distances(truth, t0, t1)
    for e in events:
        if e["type"] == "reconfiguration":  # chapter 5: the planned paths, and where they really ended
            out |= {k: e[k] for k in ("pso_iterations", "pso_dt_s", "pso_T_s", "pso_feasible", "pso_min_distance_m")}
            t_end = float(e["t"]) + float(e["pso_T_s"])
            ends = [
                np.hypot(*(np.array(position_at(truth[f], t_end)) - target))
                for f, target in zip(e["followers"], e["targets_m"])
            ]
            out["reconfig_formation_error_m"] = float(np.sqrt(np.mean(np.square(ends))))
    t_after = float(decisions[-1]["t"]) + after_decision_s
    out.update(_formation_metrics(truth, slots, t_after, math.inf, suffix="_after"))
    if any(e["decision"] == "recoordinate" for e in decisions):
        left = {e["robot"] for e in events if e["type"] == "assignment"}  # parked: no speed to compare
        for name, rows in truth.items():
            if not rows or name in left:
                continue
            before = (rows["t"] >= formation_from_s - TIME_TOL_S) & (rows["t"] < first_fault_s)
            after = rows["t"] >= t_after - TIME_TOL_S
            if before.any() and after.any():
                out[f"speed_ratio_after.{name}"] = float(np.mean(rows["v"][after]) / np.mean(rows["v"][before]))
    return out


def _transition_distances(truth: dict[str, dict[str, np.ndarray]], t0: float, t1: float) -> dict[str, float]:
    """Closest approach of two robots' q and of their footprints [m], true poses over [t0, t1] [s]."""
    rows = {n: r for n, r in truth.items() if r}
    n = min(len(r["t"]) for r in rows.values())
    t = next(iter(rows.values()))["t"][:n]
    keep = (t >= t0 - TIME_TOL_S) & (t <= t1 + TIME_TOL_S)
    poses = {name: np.column_stack([r["x"][:n], r["y"][:n], r["yaw"][:n]])[keep] for name, r in rows.items()}
    names = sorted(poses)
    distance, clearance = math.inf, math.inf
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            distance = min(distance, float(np.hypot(*(poses[a][:, :2] - poses[b][:, :2]).T).min()))
            clearance = min(clearance, float(clearance_m(poses[a], poses[b]).min()))
    return {"transition_min_distance_m": distance, "transition_min_clearance_m": clearance}


def position_at(rows: dict[str, np.ndarray], t: float) -> tuple[float, float]:
    """(x, y) [m] of the first logged row at or after t [s] (the last row if none)."""
    k = min(int(np.searchsorted(rows["t"], t - TIME_TOL_S)), len(rows["t"]) - 1)
    return float(rows["x"][k]), float(rows["y"][k])


def obstacle_distance(t: np.ndarray, x: np.ndarray, y: np.ndarray, obstacle: ObstacleCfg) -> np.ndarray:
    """Distance (m) from the reference point q to the obstacle's footprint (a rectangle moving as
    center + velocity·t), 0 inside it."""
    cx = obstacle.center_m[0] + obstacle.velocity_m_s[0] * t
    cy = obstacle.center_m[1] + obstacle.velocity_m_s[1] * t
    dx = np.maximum(np.abs(x - cx) - obstacle.size_m[0] / 2, 0.0)
    dy = np.maximum(np.abs(y - cy) - obstacle.size_m[1] / 2, 0.0)
    return np.hypot(dx, dy)


def compute_metrics(
    run_dir: Path,
    robot_names: list[str],
    trajectories: dict[str, Trajectory],
    tracking_from_s: float,
    formations: dict[str, tuple[str, float, float]] | None = None,
    formation_from_s: float = 0.0,
    obstacles: Sequence[ObstacleCfg] = (),
    after_decision_s: float = 15.0,
) -> dict[str, Any]:
    """Tracking, formation, safety, sensing, FDD/FTCC and solver metrics from the tables and events of
    ``run_dir``.

    ``formations`` maps each follower to (leader, l_d [m], φ_d [rad]). With an injected fault the formation
    errors end at the first fault; after an FTCC decision the tracking errors end at the decision (the
    leader's reference changes there) and ``ftcc_metrics`` adds the errors after it.
    """
    out: dict[str, Any] = {}
    truth = {name: table_columns(run_dir, "truth", name) for name in robot_names}
    events = read_events(run_dir)
    first_fault = min((float(e["t"]) for e in events if e["type"] == "fault_injected"), default=math.inf)
    decisions = [e for e in events if e["type"] == "decision" and e["decision"] != "none"]
    out.update(_formation_metrics(truth, formations or {}, formation_from_s, first_fault))
    if decisions:
        out.update(ftcc_metrics(truth, events, formations or {}, formation_from_s, first_fault, after_decision_s))
    if len(robot_names) > 1 and all(truth.values()):
        n = min(len(c["t"]) for c in truth.values())
        xy = np.stack([np.column_stack([c["x"][:n], c["y"][:n]]) for c in truth.values()], axis=1)  # (K, N, 2)
        gaps = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)
        gaps[:, np.arange(len(robot_names)), np.arange(len(robot_names))] = np.inf
        out["min_robot_distance_m"] = float(gaps.min())
    if obstacles and any(truth.values()):
        out["min_obstacle_distance_m"] = float(
            min(obstacle_distance(c["t"], c["x"], c["y"], o).min() for c in truth.values() if c for o in obstacles)
        )
    tracking_until = float(decisions[0]["t"]) if decisions else math.inf  # the reference changes there
    for i, name in enumerate(robot_names):
        traj, rows = trajectories.get(name), truth[name]
        if traj is None or not rows:
            continue
        keep = (rows["t"] >= tracking_from_s - TIME_TOL_S) & (rows["t"] < tracking_until - TIME_TOL_S)
        if not keep.any():
            continue
        err = tracking_errors(rows["t"][keep], rows["x"][keep], rows["y"][keep], traj)
        rmse, emax = float(np.sqrt(np.mean(err**2))), float(err.max())
        out[f"tracking_rmse_m.{name}"] = rmse
        out[f"max_tracking_error_m.{name}"] = emax
        if i == 0:
            out["tracking_rmse_m"], out["max_tracking_error_m"] = rmse, emax
    out.update(fdd_metrics(run_dir, robot_names, events))
    counts: dict[str, int] = {}
    for e in events:
        counts[e["type"]] = counts.get(e["type"], 0) + 1
    out["collisions"] = counts.get("collision", 0)
    from twin.physics.validator import VALIDATOR_EVENTS  # here: it imports MuJoCo, which the plots never need

    for kind in VALIDATOR_EVENTS:  # a physically absurd state (twin.physics.validator): the run is invalid
        out[kind] = counts.get(kind, 0)
    severity = [e for e in events if e["type"] == "collision_end"]
    if severity:
        out["max_contact_force_n"] = max(float(e["max_force_n"]) for e in severity)
        out["max_penetration_m"] = max(float(e["max_depth_m"]) for e in severity)
    out["mocap_dropouts"] = counts.get("mocap_dropout", 0)
    out["solver_fallbacks"] = counts.get("solver_fallback", 0)
    mocap = table_columns(run_dir, "mocap")
    if mocap:
        out["mocap_invalid_fraction"] = float(1.0 - mocap["valid"].mean())
    control = table_columns(run_dir, "control")
    if control:
        out["radio_lost_packets"] = int(control["radio_lost"].sum())
    return out


def fdd_metrics(
    run_dir: Path,
    robot_names: list[str],
    events: list[dict[str, Any]],
    final_window_s: float = 2.0,
    settle_tol: float = 0.02,
) -> dict[str, Any]:
    """Chapter-4 FDD metrics, for robots whose controller logged γ̂ (``fdd: true``); {} otherwise.

    γ̂ is the logged ``gamma_hat_<side>``: the diagnosis output of ``controllers.fault.fdd.monitor.DriveFaultMonitor``
    (median of the filter's observable γ̂, eq. 4.18, over a window restarted at a detection).
    ``fault_detect_delay_s.<robot>``: first ``fault_detected`` on a wheel with an injected
    loss-of-effectiveness fault, minus that fault's injection time (None: injected, never detected).
    ``gamma_hat_final.<robot>_<side>``: mean γ̂ over the last ``final_window_s`` in which the motor was
    commanded at least the FDD's gate voltage (``_final_observable``); ``gamma_ss_error``: its distance
    to the true γ at the end (motors.parquet). ``gamma_settle_s.<robot>_<side>`` (motors with an
    injected loss of effectiveness): time [s] from the injection after which γ̂ stays within
    ``settle_tol`` of the true γ at every control period up to the motor's last driven one (the end of
    the ``gamma_hat_final`` window; later the motor is parked or idle and γ unobservable, eq. 4.11);
    None if it never does. §4.4.2's "estimates the real value within 2 sec", read with a 0.02 tolerance.
    ``gamma_tskf_final``, ``gamma_tskf_ss_error``, ``gamma_tskf_settle_s``: the same for the two-stage
    filter's own per-period γ̂ (logged ``gamma_tskf_<side>``, eq. 4.18), before the diagnosis window.
    ``false_alarms``: motors detected with no injected fault of any kind, or before their fault (the delay is
    measured from the fault to the first detection after it). ``contact_gated_periods``:
    control periods the contact watch kept from the detectors (``fdd_gate`` = contact, every robot);
    ``contact_alarms``: alarms raised near contact and so decided on by nobody (``alarm_in_contact``).
    """
    out: dict[str, Any] = {}
    injected = {(e["robot"], e["wheel"]): e for e in events if e["type"] == "fault_injected"}
    detected: dict[tuple[str, str], list[float]] = {}
    for e in events:
        if e["type"] == "fault_detected":
            detected.setdefault((e["robot"], e["wheel"]), []).append(float(e["t"]))
    any_fdd, false_alarms = False, 0
    for name in robot_names:
        control = table_columns(run_dir, "control", name)
        if not control or "gamma_hat_left" not in control or not np.isfinite(control["gamma_hat_left"]).any():
            continue
        any_fdd = True
        motors = table_columns(run_dir, "motors", name)
        t = control["t"]
        delays = []
        for side in WHEELS:
            final = _final_observable(t, control, side, final_window_s)
            fault = injected.get((name, side))
            settle_from = None
            times = detected.get((name, side), [])
            t_fault = math.inf if fault is None else float(fault["t"])
            false_alarms += any(d < t_fault - 1e-9 for d in times)  # no fault, or before it
            if fault is not None and fault["kind"] == "loss_of_effectiveness" and t_fault <= t[-1]:
                d = next((d for d in times if d >= t_fault - 1e-9), None)
                delays.append(None if d is None else d - t_fault)
                settle_from = float(fault["t"])
            for column, key in (("gamma_hat", "gamma"), ("gamma_tskf", "gamma_tskf")):
                series = control.get(f"{column}_{side}")
                if series is None:
                    continue
                g_final = float(np.mean(series[final]))
                out[f"{column}_final.{name}_{side}"] = g_final
                if not motors:
                    continue
                g_true = float(motors[f"gamma_true_{side}"][-1])
                out[f"{key}_ss_error.{name}_{side}"] = abs(g_final - g_true)
                if settle_from is not None:
                    out[f"{key}_settle_s.{name}_{side}"] = _settle_time(
                        t, series, settle_from, float(t[final][-1]), g_true, settle_tol
                    )
        if delays:
            found = [d for d in delays if d is not None]
            out[f"fault_detect_delay_s.{name}"] = min(found) if found else None
    if any_fdd:
        out["false_alarms"] = false_alarms
        gates = table_columns(run_dir, "control").get("fdd_gate")
        out["contact_gated_periods"] = 0 if gates is None else int(np.sum(gates == "contact"))
        out["contact_alarms"] = sum(e["type"] == "alarm_in_contact" for e in events)
    return out


def _settle_time(
    t: np.ndarray, gamma_hat: np.ndarray, t_fault: float, t_end: float, gamma_true: float, tol: float
) -> float | None:
    """Time [s] after ``t_fault`` from which |γ̂ − γ_true| ≤ ``tol`` at every sample up to ``t_end`` [s]
    (None: not even at ``t_end``)."""
    keep = (t >= t_fault - TIME_TOL_S) & (t <= t_end + TIME_TOL_S)
    tt, off = t[keep], np.abs(gamma_hat[keep] - gamma_true) > tol
    if not len(tt) or off[-1]:
        return None
    last_off = np.flatnonzero(off)
    return float((tt[last_off[-1] + 1] if len(last_off) else tt[0]) - t_fault)


def _final_observable(t: np.ndarray, control: dict[str, np.ndarray], side: str, window_s: float) -> np.ndarray:
    """Mask of the control times t [s] in the last ``window_s`` of those where the volts the ground
    station commanded that motor (its duty through ``DriverModel``, what the FDD's filter takes as u)
    reached the FDD's observability gate (``MonitorParams.min_volts``, ``controllers.fault.fdd.monitor``).

    γ enters the model only through B·diag(u)·γ (eq. 4.11): at zero volts (a parked robot, a robot
    holding still) it is unobservable and γ̂ drifts on Qγ alone, which says nothing about the
    diagnosis. If the motor was never driven, the last ``window_s`` of the run."""
    from controllers.fault.fdd.monitor import MonitorParams  # here: it imports scipy.linalg (the FDD's filters)

    plain = t >= t[-1] - window_s + TIME_TOL_S
    driven = np.abs(DriverModel().voltage(control[f"duty_{side}"])) >= MonitorParams().min_volts
    if not driven.any():
        return plain
    return driven & (t >= t[driven][-1] - window_s + TIME_TOL_S)


def acceptance(metrics: dict[str, Any], criteria: dict[str, Any]) -> dict[str, bool]:
    """``acceptance.<metric>`` for each criterion (an object with ``min`` / ``max``, either None) and
    ``acceptance_passed``: the run's status is ``ok`` and every criterion holds. A metric the run does not
    have, or that is not a finite number, fails its criterion."""
    out: dict[str, bool] = {}
    for key, c in criteria.items():
        value = metrics.get(key)
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        if ok and c.min is not None:
            ok = value >= c.min
        if ok and c.max is not None:
            ok = value <= c.max
        out[f"acceptance.{key}"] = bool(ok)
    out["acceptance_passed"] = metrics.get("status") == "ok" and all(out.values())
    return out
