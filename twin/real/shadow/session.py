"""A live shadow: the proxy, the NatNet client, the predictions and the logs in one event loop.

:class:`Shadow` opens everything (``ProxyError``, ``NatNetError`` or ``OSError`` before anything is
written), then :meth:`Shadow.run` loops until told to stop: every datagram the proxy copied and every
frame the NatNet client received is put on the capture's clock (``twin.real.shadow.history.ClockMap``),
logged (``twin.real.shadow.rundir``) and given to the predictions (``twin.real.shadow.engine``), whose
results and events are logged and shown live (``twin.real.shadow.live``). The loop never waits for a
prediction to forward a datagram: the proxy is another process. The shadow's own process runs at a lower
scheduling priority (``PREDICTOR_NICE``) so that, on a loaded machine, the proxy comes first.

A robot that is not the model (``twin.real.shadow.alarm``: its first predictions miss by far more than the
bound's σ) gets a ``model_mismatch`` event and a line on stderr that says how: ``twin identify`` is the way
to a calibration.
"""

from __future__ import annotations

import math
import os
import selectors
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from twin.real.shadow.alarm import AlarmParams, GapAlarm
from twin.real.shadow.bound import BoundModel, calibration_term, intervals
from twin.real.shadow.engine import EVERY_S, RobotShadow, ShadowEngine
from twin.real.shadow.history import CaptureClock, ClockMap, RobotHistory
from twin.real.shadow.links import Copy, ProxyProcess
from twin.real.shadow.live import ShadowView
from twin.real.shadow.natnet_client import Frame, NatNetSource, Up
from twin.real.shadow.predictor import RobotTwin
from twin.real.shadow.proxy import TO_ROBOT, ProxySpec
from twin.real.shadow.rundir import ShadowLog
from twin.scenario import Scenario

PREDICTOR_NICE = 3


@dataclass(frozen=True)
class ShadowOptions:
    """What ``twin shadow`` was told (``docs/shadow.md``)."""

    natnet: tuple[str, int]
    proxies: tuple[ProxySpec, ...]
    host: str = "127.0.0.1"
    multicast: str | None = None
    up: Up = "y"
    horizon_s: float = 1.0
    duration_s: float | None = None
    foxglove_port: int | None = None
    connect_timeout_s: float = 10.0
    calibration: Path | None = None
    fitted: dict[str, dict[str, Any]] = field(default_factory=dict)
    """The calibration's ``fitted`` values per robot (their intervals set the bound): a robot here is calibrated,
    one not here runs the scenario's hardware."""
    alarm: AlarmParams = AlarmParams()


class Shadow:
    """The live shadow of ``scn``'s proxied robots (module docstring)."""

    def __init__(self, scn: Scenario, options: ShadowOptions) -> None:
        self.scn, self.options = scn, options
        self.names = scn.robot_names
        mp = scn.mocap_params()
        robots = []
        for spec in options.proxies:
            hw = scn.hardware_of(spec.robot)
            c, parts = calibration_term(hw, scn.arena, options.horizon_s, intervals(options.fitted.get(spec.robot, {})))
            bound = BoundModel(mp.pos_noise_std_m, mp.yaw_noise_std_rad, 1.0 / mp.rate_hz, options.alarm.k, c, parts)
            twin = RobotTwin(hw, scn.arena, 1.0 / mp.rate_hz, scn.radio_params().delay_s)
            history = RobotHistory(scn.timing.control_period_s)
            alarm = GapAlarm(spec.robot, options.alarm, calibrated=spec.robot in options.fitted)
            robots.append(RobotShadow(spec.robot, twin, history, bound, alarm))
        self.engine = ShadowEngine(robots, options.horizon_s, EVERY_S)
        self.proxy: ProxyProcess | None = None
        self.natnet: NatNetSource | None = None
        self.live: ShadowView | None = None
        self.clock = CaptureClock()
        self._telemetry_clock = {s.robot: ClockMap() for s in options.proxies}
        self._pending: deque[Copy] = deque()  # copies waiting for the frame after them (history.CaptureClock)
        self._rows: list[dict[str, Any]] = []
        self._delays: list[float] = []
        self._predict_ms: list[float] = []
        self._malformed = {(s.robot, d): 0 for s in options.proxies for d in (0, 1)}
        self._forwarded = dict.fromkeys(self._malformed, 0)
        self._alarms: dict[str, int] = {s.robot: 0 for s in options.proxies}
        self.log: ShadowLog | None = None

    # ------------------------------------------------------------------------------------------- set-up
    def open(self) -> None:
        """Bind the proxy's ports, connect to the NatNet server, start the live view (each may raise)."""
        o = self.options
        try:
            self.proxy = ProxyProcess(list(o.proxies))
            self.natnet = NatNetSource(o.natnet[0], o.natnet[1], self.names, o.host, o.up, o.multicast)
            self.natnet.connect(o.connect_timeout_s)
            if o.foxglove_port is not None:
                self.live = ShadowView(self.names, o.host, o.foxglove_port)
        except BaseException:
            self.close()
            raise
        try:
            os.nice(PREDICTOR_NICE)
        except OSError:
            pass

    def endpoints(self) -> dict[str, Any]:
        """Every port the shadow listens on (its ready line)."""
        assert self.proxy is not None and self.natnet is not None
        proxies = {
            b["robot"]: {
                "host": b["listen_host"],
                "port": b["listen_port"],
                "robot": {"host": b["robot_host"], "port": b["robot_port"]},
                "robot_side_port": b["up_port"],
            }
            for b in self.proxy.bound
        }
        socks = self.natnet.sockets()
        natnet = {
            "server": {"host": self.options.natnet[0], "command_port": self.options.natnet[1]},
            "client": {"host": socks[0].getsockname()[0], "port": socks[0].getsockname()[1]},
            "multicast": self.natnet.info.get("multicast_joined"),
            "multicast_port": self.natnet.info.get("multicast_port"),
            "server_info": self.natnet.info,
        }
        out: dict[str, Any] = {"proxies": proxies, "natnet": natnet}
        if self.live is not None:
            out["foxglove"] = {"host": self.options.host, "port": self.live.port}
        return out

    # --------------------------------------------------------------------------------------------- run
    def run(self, log: ShadowLog, stop: Callable[[], bool]) -> dict[str, Any]:
        """Shadow until ``stop()`` or ``duration_s`` of wall time; returns the metrics (written by the caller)."""
        assert self.proxy is not None and self.natnet is not None
        self.log = log
        sel = selectors.DefaultSelector()
        for s in self.natnet.sockets():
            sel.register(s, selectors.EVENT_READ)
        sel.register(self.proxy.fileno(), selectors.EVENT_READ)
        start = time.monotonic()
        duration = self.options.duration_s
        while not stop() and (duration is None or time.monotonic() - start < duration):
            sel.select(0.02)
            self._frames(self.natnet.read())
            self._copies(self.proxy.read())
            self.natnet.tick()
            self._predict(newest_only=True)
        sel.close()
        self._copies(self.proxy.close(), final=True)
        self._predict(newest_only=False)
        return self.metrics(time.monotonic() - start)

    def _started(self, t: float) -> None:
        """The first frame: the capture's clock exists; how the shadow was set goes into the log at t."""
        assert self.log is not None and self.proxy is not None and self.natnet is not None
        o = self.options
        self.log.event(
            t,
            "shadow_start",
            natnet=self.natnet.info,
            proxies=self.proxy.bound,
            horizon_s=o.horizon_s,
            every_s=EVERY_S,
            calibration=None if o.calibration is None else str(o.calibration),
        )
        for r in self.engine.robots.values():
            self.log.event(
                t,
                "shadow_bound",
                robot=r.name,
                **r.bound.describe(),
                window_s=o.alarm.window_s,
                calibrated=r.name in o.fitted,
            )

    def _frames(self, frames: list[Frame]) -> None:
        assert self.log is not None
        for f in frames:
            if not self.clock.started:
                self._started(f.timestamp)
            t_arrival = self.clock.frame(f.arrival_ns * 1e-9, f.timestamp, f.latency_s)
            self.log.frame(t_arrival, f)
            for b in f.bodies:
                name = self.names[b.robot]
                if b.valid and name in self.engine.robots:
                    self.engine.robots[name].history.add_pose(f.timestamp, b.x, b.y, b.yaw)
            if self.live is not None and t_arrival >= 0.0:  # a log time is unsigned
                self.live.samples([replace(b, t_arrival=t_arrival) for b in f.bodies])

    def _copies(self, copies: list[Copy], final: bool = False) -> None:
        """Log the copies and give them to the predictions, in order, each once its time is known."""
        assert self.log is not None
        self._pending += copies
        while self._pending:
            c = self._pending[0]
            t = self.clock.at(c.arrival_ns * 1e-9, final)
            if t is None:
                return
            self._pending.popleft()
            spec = self.options.proxies[c.link]
            robot, row = spec.robot, self.names.index(spec.robot)
            values = c.decoded()
            self.log.copy(t, robot, c, values)
            if c.sent_ns:
                self._forwarded[(robot, c.direction)] += 1
                self._delays.append(c.delay_us)
            if values is None:
                if not c.is_end:  # the robot's end of run is forwarded and logged, and is no malformed reply
                    self._malformed[(robot, c.direction)] += 1
            elif math.isfinite(t):
                self._use(t, robot, row, c.direction, values)

    def _use(self, t: float, robot: str, row: int, direction: int, values: tuple[float, ...]) -> None:
        """A command or telemetry sample for the predictions (and the live view)."""
        history = self.engine.robots[robot].history
        live = self.live if t >= 0.0 else None  # a log time is unsigned: a hello before the capture's 0 is not shown
        if direction == TO_ROBOT:
            history.add_command(t, np.array(values))
            if live is not None:
                live.duty(t, row, np.array(values))
            return
        tel_clock = self._telemetry_clock[robot]
        tel_clock.add(t, t - values[0])
        history.add_telemetry(values[0] + float(tel_clock.offset or 0.0), np.array([values[3], values[4], values[5]]))
        if live is not None:
            live.telemetry(t, row, np.array(values))

    def _predict(self, newest_only: bool) -> None:
        assert self.log is not None
        while True:
            start = time.perf_counter()
            rows, events = self.engine.step(newest_only)
            if rows:
                self._predict_ms.append(1e3 * (time.perf_counter() - start) / len(rows))
            for row in rows:
                self._rows.append(row)
                self.log.prediction(row)
                if self.live is not None:
                    self.live.prediction(row, self.engine.robots[row["robot"]].alarm.raised)
            for kind, fields in events:
                self._event(kind, fields)
            if newest_only or not any(self.engine.due(r) for r in self.engine.robots.values()):
                return  # (at the end: every prediction still due, run or counted unmeasured)

    def _event(self, kind: str, fields: dict[str, Any]) -> None:
        assert self.log is not None
        robot, t = fields.pop("robot"), fields.pop("t")
        if kind == "model_mismatch":
            fields["advice"] = self._advice(robot, fields["median_error_over_sigma"])
            print(f"{robot}: model_mismatch at t = {t:.2f} s: {fields['advice']}", file=sys.stderr, flush=True)
        else:
            wheel = f", {fields['wheel']} wheel" if fields.get("wheel") else ""
            print(
                f"{robot}: {kind} at t = {t:.2f} s: horizon error {1000 * fields['error_m']:.1f} mm, bound "
                f"{1000 * fields['bound_m']:.1f} mm{wheel}",
                file=sys.stderr,
                flush=True,
            )
        self._alarms[robot] += kind == "gap_alarm"
        self.log.event(t, kind, robot=robot, **fields)

    def _advice(self, robot: str, ratio: float) -> str:
        what = (
            "the nominal robot of the scenario"
            if robot not in self.options.fitted
            else f"the robot calibrated in {self.options.calibration}"
        )
        return (
            f"{robot} is not {what}: its first predictions miss by {ratio:.1f} times what the motion capture's "
            "noise and the calibration explain. Identify it (twin identify on a run of this robot, e.g. twin "
            "import of its Motive take and drive log) and shadow it with --calibration FILE."
        )

    # --------------------------------------------------------------------------------------------- end
    def metrics(self, wall_s: float) -> dict[str, Any]:
        """``metrics.json`` (``docs/shadow.md`` lists every key)."""
        assert self.proxy is not None and self.natnet is not None
        counts = self.engine.counts()
        out: dict[str, Any] = {
            "status": "ok",
            "scenario": self.scn.id,
            "shadow_horizon_s": self.options.horizon_s,
            "shadow_every_s": EVERY_S,
            "wall_s": wall_s,
            "gap_alarms": sum(self._alarms.values()),
            "predictions_run": counts["run"],
            "predictions_skipped": counts["skipped"],
            "predictions_unmeasured": counts["unmeasured"],
            "proxy_forwarded": sum(self._forwarded.values()),
            "proxy_malformed": sum(self._malformed.values()),
            "natnet_frames": self.natnet.frames,
            "natnet_malformed": self.natnet.malformed,
            "proxy_nice": self.proxy.nice,
            "calibrated": self.options.calibration is not None,
        }
        for (robot, direction), n in self._forwarded.items():
            side = "robot" if direction == TO_ROBOT else "station"
            out[f"proxy_forwarded_to_{side}.{robot}"] = n
            out[f"proxy_malformed_to_{side}.{robot}"] = self._malformed[(robot, direction)]
        for robot, directions in self.proxy.counts.items():
            for side_name, c in directions.items():
                for key in ("unroutable", "stranger", "send_failed", "kernel_dropped"):
                    out[f"proxy_{key}_{side_name}.{robot}"] = c[key]
        if self._delays:
            d = np.array(self._delays)
            out |= {f"proxy_delay_us_{k}": float(np.percentile(d, q)) for k, q in (("median", 50), ("p99", 99))}
            out["proxy_delay_us_max"] = float(d.max())
        if self._predict_ms:
            out["shadow_predict_ms_median"] = float(np.median(self._predict_ms))
            out["shadow_predict_ms_max"] = float(np.max(self._predict_ms))
        for robot in self.engine.robots:
            out[f"gap_alarms.{robot}"] = self._alarms[robot]
            errors = np.array([r["error_m"] for r in self._rows if r["robot"] == robot])
            if len(errors):
                out[f"shadow_horizon_error_m_median.{robot}"] = float(np.median(errors))
                out[f"shadow_horizon_error_m_p95.{robot}"] = float(np.percentile(errors, 95))
                out[f"shadow_horizon_error_m_max.{robot}"] = float(errors.max())
                out[f"shadow_predictions.{robot}"] = len(errors)
        t = [r["t"] for r in self._rows]
        out["duration_s"] = float(max(t) - min(t) + self.options.horizon_s) if t else 0.0
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}

    def close(self) -> None:
        if self.proxy is not None and self.proxy.proc.poll() is None:
            self.proxy.close()
        if self.natnet is not None:
            self.natnet.close()
        if self.live is not None:
            self.live.close()
