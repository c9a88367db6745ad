"""``twin compare``: how far one run is from another, where, and when (``docs/sim_to_real.md``).

Typically the reference is a real run (``twin import``) and the candidates are the twin's replay and
re-run of it; any two run directories compare. Everything is planar, on the runs' ``truth.parquet``
(for an imported run the motion capture): x, y [m] and yaw [rad].

1. **Time offset**: the candidate's clock + c = the reference's, from the forward speeds' cross-correlation
   (``twin.real.timing``), one per robot, the team's the best-correlated one; or given.
2. **Association**: the candidate interpolated at the reference's times where both exist (yaw unwrapped).
3. **Alignment** (``se2``): the rotation and translation minimising the squared position errors of all
   robots together, Umeyama's closed form (1991) restricted to the plane without scale; ``none`` keeps the
   frames as they are (both runs in the lab's frame).
4. **Absolute trajectory error** (APE): position error RMSE / mean / max [m] and heading error RMSE [deg].
5. **Relative error** (RPE) of the relative motions between pose pairs, E = (Q_i⁻¹Q_j)⁻¹(P_i⁻¹P_j) in SE(2):
   per metre (consecutive pairs at least 1 m of reference path apart) and per second (pairs one second
   apart, on the reference's path), translation RMSE [m] and rotation RMSE [deg]. The pairing is evo's
   (Grupp 2017) ``filter_pairs_by_path`` / ``filter_pairs_by_index`` with ``pairs_from_reference``, so the
   figures are comparable with it.
6. **Path shape** regardless of timing: the discrete Fréchet distance [m] (``similaritymeasures``) between
   the two paths resampled at equal arc length (``SHAPE_POINTS`` each).
7. **Drive residuals** where both runs log them: duty (zero-order hold, as the robot holds it), encoder
   wheel speed, terminal volts and current; RMSE and mean (candidate − reference).
8. **Phases**: APE between the reference's events (faults, decisions, reconfigurations, link faults).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from controllers.numerics import wrap_angles
from twin.outputs.runlog import read_events, table_columns, table_robots
from twin.outputs.video.replay import latest_at
from twin.real.timing import clock_offset

Align = Literal["se2", "none"]
SHAPE_POINTS = 500
PHASE_EVENTS = (
    "fault_injected",
    "sensor_fault",
    "link_fault",
    "fault_detected",
    "decision",
    "reconfiguration",
    "reconfiguration_done",
    "reconfiguration_failed",
    "watchdog_stop",
)
RESIDUALS = {
    "control": ("duty_left", "duty_right", "encoder_speed_left", "encoder_speed_right"),
    "motors": ("volts_left", "volts_right", "current_left", "current_right"),
}


class CompareError(ValueError):
    """Two runs that cannot be compared (no common robot, no overlap in time)."""


@dataclass
class Track:
    """One robot's planar path: times [s] and (n × 3) x, y [m], yaw [rad]; forward speed v [m/s]."""

    t: np.ndarray
    pose: np.ndarray
    v: np.ndarray


def load_track(run_dir: Path, robot: str) -> Track | None:
    c = table_columns(run_dir, "truth", robot)
    if not c or len(c["t"]) < 3:
        return None
    return Track(c["t"], np.column_stack([c["x"], c["y"], c["yaw"]]), c["v"])


def umeyama_se2(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray]:
    """θ [rad], t [m] minimising Σ‖R(θ)·src + t − dst‖² over 2-D points (Umeyama 1991, no scale)."""
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    cov = (dst - mu_d).T @ (src - mu_s)
    u, _, vt = np.linalg.svd(cov)
    s = np.diag([1.0, np.sign(np.linalg.det(u) * np.linalg.det(vt)) or 1.0])
    rot = u @ s @ vt
    theta = math.atan2(rot[1, 0], rot[0, 0])
    return theta, mu_d - rot @ mu_s


def transform(pose: np.ndarray, theta: float, shift: np.ndarray) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    xy = pose[:, :2] @ np.array([[c, s], [-s, c]]) + shift
    return np.column_stack([xy, pose[:, 2] + theta])


def ape(ref: np.ndarray, est: np.ndarray) -> dict[str, float]:
    """Absolute errors of associated (n × 3) poses."""
    e = np.hypot(*(est[:, :2] - ref[:, :2]).T)
    yaw = np.degrees(wrap_angles(est[:, 2] - ref[:, 2]))
    return {
        "trans_rmse_m": float(np.sqrt(np.mean(e**2))),
        "trans_mean_m": float(e.mean()),
        "trans_max_m": float(e.max()),
        "yaw_rmse_deg": float(np.sqrt(np.mean(yaw**2))),
    }


def pairs_by_path(xy: np.ndarray, delta_m: float) -> list[tuple[int, int]]:
    """Consecutive pairs, each the first pose at least ``delta_m`` of path after the previous one."""
    ids, path = [0], 0.0
    steps = np.hypot(*np.diff(xy, axis=0).T)
    for i, step in enumerate(steps, start=1):
        path += float(step)
        if path >= delta_m:
            ids.append(i)
            path = 0.0
    return list(zip(ids, ids[1:]))


def pairs_by_index(n: int, delta: int) -> list[tuple[int, int]]:
    ids = list(range(0, n, delta))
    return list(zip(ids, ids[1:]))


def _relative(p: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """SE(2) P_i⁻¹ P_j for index arrays: (m × 3) translation in frame i and angle."""
    d = p[j, :2] - p[i, :2]
    c, s = np.cos(p[i, 2]), np.sin(p[i, 2])
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], wrap_angles(p[j, 2] - p[i, 2])])


def rpe(ref: np.ndarray, est: np.ndarray, pairs: list[tuple[int, int]]) -> dict[str, float]:
    """Relative pose errors E = (Q_i⁻¹Q_j)⁻¹(P_i⁻¹P_j) over ``pairs``: translation and rotation RMSE."""
    if not pairs:
        return {"trans_rmse_m": math.nan, "rot_rmse_deg": math.nan, "pairs": 0}
    i, j = (np.array(k) for k in zip(*pairs))
    q, p = _relative(ref, i, j), _relative(est, i, j)
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    d = p[:, :2] - q[:, :2]
    et = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    er = np.degrees(wrap_angles(p[:, 2] - q[:, 2]))
    return {
        "trans_rmse_m": float(np.sqrt(np.mean(np.sum(et**2, axis=1)))),
        "rot_rmse_deg": float(np.sqrt(np.mean(er**2))),
        "pairs": len(pairs),
    }


def resample_by_arc_length(xy: np.ndarray, n: int = SHAPE_POINTS) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    if s[-1] <= 0:
        return np.repeat(xy[:1], n, axis=0)
    grid = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(grid, s, xy[:, 0]), np.interp(grid, s, xy[:, 1])])


def frechet_m(a: np.ndarray, b: np.ndarray) -> float:
    import similaritymeasures

    return float(similaritymeasures.frechet_dist(resample_by_arc_length(a), resample_by_arc_length(b)))


def interpolate_pose(track: Track, t: np.ndarray) -> np.ndarray:
    yaw = np.unwrap(track.pose[:, 2])
    cols = [np.interp(t, track.t, track.pose[:, k]) for k in (0, 1)]
    return np.column_stack([*cols, wrap_angles(np.interp(t, track.t, yaw))])


def residuals(ref_dir: Path, cand_dir: Path, robot: str, offset_s: float) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for table, names in RESIDUALS.items():
        a, b = table_columns(ref_dir, table, robot), table_columns(cand_dir, table, robot)
        for name in names:
            if name not in a or name not in b or not np.isfinite(a[name]).any() or not np.isfinite(b[name]).any():
                continue
            tb = b["t"] + offset_s
            ok = np.isfinite(b[name])
            if name.startswith("duty"):
                got = b[name][ok][latest_at(tb[ok], a["t"])]  # zero-order hold, as the robot holds it
                got[a["t"] < tb[ok][0]] = np.nan
            else:
                got = np.interp(a["t"], tb[ok], b[name][ok], left=np.nan, right=np.nan)
            d = got - a[name]
            d = d[np.isfinite(d)]
            if d.size:
                out[name] = {"rmse": float(np.sqrt(np.mean(d**2))), "mean": float(d.mean()), "samples": int(d.size)}
    return out


def phases(ref_dir: Path, t0: float, t1: float) -> list[tuple[str, float, float]]:
    marks = sorted({(round(float(e["t"]), 6), e["type"]) for e in read_events(ref_dir) if e["type"] in PHASE_EVENTS})
    bounds = [(t0, "start")] + [(t, name) for t, name in marks if t0 < t < t1]
    ends = [t for t, _ in bounds[1:]] + [t1]
    return [(name, a, b) for (a, name), b in zip(bounds, ends) if b > a]


@dataclass
class Associated:
    """A robot's reference and candidate poses at the same (reference) times, candidate aligned."""

    t: np.ndarray
    ref: np.ndarray
    est: np.ndarray


def compare_runs(
    ref_dir: Path, cand_dir: Path, align: Align = "se2", offset_s: float | None = None
) -> tuple[dict, dict[str, Associated]]:
    """The comparison (what ``compare.json`` holds for one candidate) and the associated paths."""
    robots = [r for r in _robots(ref_dir) if r in _robots(cand_dir)]
    tracks = {r: (load_track(ref_dir, r), load_track(cand_dir, r)) for r in robots}
    pairs_ = {r: (a, b) for r, (a, b) in tracks.items() if a is not None and b is not None}
    if not pairs_:
        raise CompareError(f"{ref_dir} and {cand_dir} have no robot with a path in common")
    offsets: dict[str, dict[str, float]] = {}
    for r, (a, b) in pairs_.items():
        try:
            o = clock_offset(a.t, a.v, b.t, b.v)
            offsets[r] = {"offset_s": o.offset_s, "correlation": o.correlation}
        except ValueError:  # a robot that never moved has no speed to correlate
            offsets[r] = {"offset_s": 0.0, "correlation": -1.0}
    if offset_s is None:
        best = max(offsets.values(), key=lambda o: o["correlation"])
        team_offset, how = float(best["offset_s"]), "cross-correlation"
    else:
        team_offset, how = float(offset_s), "given"
    assoc: dict[str, Associated] = {}
    for r, (a, b) in pairs_.items():
        tb = b.t + team_offset
        keep = (a.t >= tb[0]) & (a.t <= tb[-1])
        if keep.sum() >= 3:
            assoc[r] = Associated(a.t[keep], a.pose[keep], interpolate_pose(Track(tb, b.pose, b.v), a.t[keep]))
    if not assoc:
        raise CompareError(f"{ref_dir} and {cand_dir} do not overlap in time (offset {team_offset:+.3f} s)")
    theta, shift = 0.0, np.zeros(2)
    if align == "se2":
        src = np.vstack([x.est[:, :2] for x in assoc.values()])
        dst = np.vstack([x.ref[:, :2] for x in assoc.values()])
        theta, shift = umeyama_se2(src, dst)
        for x in assoc.values():
            x.est = transform(x.est, theta, shift)
    result: dict = {
        "reference": str(ref_dir),
        "candidate": str(cand_dir),
        "time_offset": {"offset_s": team_offset, "method": how, "per_robot": offsets},
        "alignment": {"method": align, "theta_deg": math.degrees(theta), "shift_m": shift.tolist()},
        "robots": {},
    }
    for r, x in assoc.items():
        rate = 1.0 / float(np.median(np.diff(x.t)))
        result["robots"][r] = {
            "samples": len(x.t),
            "t_span_s": [float(x.t[0]), float(x.t[-1])],
            "ape": ape(x.ref, x.est),
            "rpe_per_m": rpe(x.ref, x.est, pairs_by_path(x.ref[:, :2], 1.0)),
            "rpe_per_s": rpe(x.ref, x.est, pairs_by_index(len(x.t), max(1, round(rate)))),
            "frechet_m": frechet_m(x.ref[:, :2], x.est[:, :2]),
            "residuals": residuals(ref_dir, cand_dir, r, team_offset),
            "phases": [
                {"phase": name, "t_start_s": a, "t_end_s": b, **ape(x.ref[sel], x.est[sel])}
                for name, a, b in phases(ref_dir, float(x.t[0]), float(x.t[-1]) + 1e-9)
                if (sel := (x.t >= a) & (x.t < b)).sum() >= 2
            ],
        }
    every = np.concatenate([np.hypot(*(x.est[:, :2] - x.ref[:, :2]).T) for x in assoc.values()])
    result["ape_rmse_m"] = float(np.sqrt(np.mean(every**2)))
    return result, assoc


def _robots(run_dir: Path) -> list[str]:
    return table_robots(run_dir, "truth")
