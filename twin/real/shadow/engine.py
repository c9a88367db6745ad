"""The shadow's predictions on a rolling window, and their comparison with what the motion capture then saw.

For each robot, predictions start at t0 = k·``every_s`` on the capture's clock. The one of t0 is run once the
shadow holds what it needs: the poses around t0 and around t0 + H (``FIT_HALF_WINDOW_S`` either side) and
the telemetry up to t0 + H. It starts from the measured state at t0 (``twin.real.shadow.predictor``: the
fitted pose, the telemetry's wheel speeds and battery volts, the command held at t0) and runs the twin H
under the commands sent in (t0 − delay, t0 + H − delay] (they act in (t0, t0 + H], the radio's ``delay``
later). It is compared at t0 + H: the position error ‖p_meas − p_pred‖ [m], the heading error [rad] and
the drive residual per wheel (measured − predicted encoder wheel speed, mean over the telemetry of the
horizon's second half [rad/s]); the bound (``twin.real.shadow.bound``) and the alarm
(``twin.real.shadow.alarm``) follow.

**Keeping up**: :meth:`ShadowEngine.step` runs, for each robot, the newest prediction that is due; older
ones still due then are skipped and counted (the shadow fell behind the wall clock), and so are those the
measurements cannot start or end (a motion-capture dropout at t0 or t0 + H, no telemetry yet:
``unmeasured``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.numerics import wrap_angles
from twin.real.shadow.alarm import GapAlarm, Step
from twin.real.shadow.bound import BoundModel, speed_steps
from twin.real.shadow.history import FIT_HALF_WINDOW_S, KEEP_S, RobotHistory
from twin.real.shadow.predictor import RobotTwin, Start

EVERY_S = 0.2
"""How often a prediction starts [s] (the issue's "at least every 0.2 s")."""

SHADOW_COLUMNS = (
    "t", "t0", "robot", "horizon_s", "x0", "y0", "yaw0", "x_pred", "y_pred", "yaw_pred", "x_meas", "y_meas",
    "yaw_meas", "error_m", "heading_error_rad", "sigma_m", "bound_m", "distance_m", "wheel_speed_pred_left",
    "wheel_speed_pred_right", "wheel_speed_meas_left", "wheel_speed_meas_right", "residual_left", "residual_right",
)  # fmt: skip
"""``shadow.parquet``'s columns (``docs/shadow.md``)."""


@dataclass
class RobotShadow:
    """One robot's twin, history, bound and alarm, and where its predictions stand."""

    name: str
    twin: RobotTwin
    history: RobotHistory
    bound: BoundModel
    alarm: GapAlarm
    next_t0: float | None = None
    counts: dict[str, int] = field(default_factory=lambda: {"run": 0, "skipped": 0, "unmeasured": 0})


class ShadowEngine:
    """Every robot's predictions (module docstring)."""

    def __init__(self, robots: list[RobotShadow], horizon_s: float, every_s: float = EVERY_S) -> None:
        self.robots = {r.name: r for r in robots}
        self.horizon_s, self.every_s = horizon_s, every_s

    def due(self, r: RobotShadow) -> list[float]:
        """The start times whose prediction can be run now, oldest first."""
        h = r.history
        if r.next_t0 is None:
            if not h.pose_t:
                return []
            r.next_t0 = math.ceil((h.pose_t[0] + FIT_HALF_WINDOW_S) / self.every_s - 1e-9) * self.every_s
        ready_until = min(h.newest_pose_t - FIT_HALF_WINDOW_S, h.newest_telemetry_t) - self.horizon_s
        out = []
        t0 = r.next_t0
        while t0 <= ready_until + 1e-9:
            out.append(round(t0, 9))
            t0 += self.every_s
        return out

    def step(self, newest_only: bool = True) -> tuple[list[dict[str, Any]], list[tuple[str, dict[str, Any]]]]:
        """Run the newest due prediction of each robot, the older ones due counted as skipped (with
        ``newest_only`` false: the oldest, none skipped, as at the end of a run): (``shadow.parquet`` rows,
        events)."""
        rows, events = [], []
        for r in self.robots.values():
            due = self.due(r)
            if not due:
                continue
            t0 = due[-1] if newest_only else due[0]
            r.counts["skipped"] += len(due) - 1 if newest_only else 0
            r.next_t0 = t0 + self.every_s
            row = self.predict(r, t0)
            r.history.prune(t0 - KEEP_S)
            if row is None:
                r.counts["unmeasured"] += 1
                continue
            r.counts["run"] += 1
            rows.append(row)
            step = Step(
                row["t"],
                row["error_m"],
                row["sigma_m"],
                np.array([row["residual_left"], row["residual_right"]]),
                np.array([row["wheel_speed_pred_left"], row["wheel_speed_pred_right"]]),
            )
            events += r.alarm.update(step)
        return rows, events

    def predict(self, r: RobotShadow, t0: float) -> dict[str, Any] | None:
        """The prediction of ``r`` from t0, compared at t0 + H; None if unmeasured."""
        h, twin, horizon = r.history, r.twin, self.horizon_s
        delay = twin.radio_delay_s
        start, end, wheels = h.fit(t0), h.fit(t0 + horizon), h.wheels_at(t0)
        if start is None or end is None or wheels is None:
            return None
        held = h.held(t0 - delay)
        duty = np.zeros(2) if held is None else held
        commands = h.commands(t0 - delay, t0 + horizon - delay)
        pred = twin.predict(Start(t0, start.pose, wheels[0], wheels[1], duty), commands, horizon)
        t_tel, tel = h.telemetry_between(t0 + 0.5 * horizon, t0 + horizon)
        period = h.control_period_s
        predicted = np.array([pred.wheel_speed(t, period) for t in t_tel]).reshape(-1, 2)
        measured = tel[:, :2]
        xy_pred, yaw_pred = pred.pose[-1, :2], float(pred.pose[-1, 2])
        error = float(np.hypot(end.pose[0] - xy_pred[0], end.pose[1] - xy_pred[1]))
        distance = float(np.sum(np.hypot(*np.diff(pred.pose[:, :2], axis=0).T)))
        duties = np.array([duty] + [c[1] for c in commands])
        taus = np.array([c[0] + delay - t0 for c in commands])
        timing = r.bound.timing_var(speed_steps(twin, duties, wheels[1]), horizon - taus, distance / horizon)
        sigma = r.bound.sigma(start.variance_factor, end.variance_factor, distance, timing)
        mean_pred = predicted.mean(axis=0) if len(predicted) else np.full(2, np.nan)
        mean_meas = measured.mean(axis=0) if len(measured) else np.full(2, np.nan)
        values = (
            t0 + horizon, t0, r.name, horizon, *start.pose, *xy_pred, yaw_pred, *end.pose, error,
            float(wrap_angles(end.pose[2] - yaw_pred)), sigma, r.alarm.params.k * sigma, distance,
            *mean_pred, *mean_meas, *(mean_meas - mean_pred),
        )  # fmt: skip
        return dict(zip(SHADOW_COLUMNS, values, strict=True))

    def counts(self) -> dict[str, int]:
        """Predictions run, skipped (late) and unmeasured, over every robot."""
        total = {"run": 0, "skipped": 0, "unmeasured": 0}
        for r in self.robots.values():
            for k, v in r.counts.items():
                total[k] += v
        return total
