"""``twin serve``: the lab's interfaces around the twin, for the robots whose controller is ``external``.

The loop (``twin.run.loop``) runs the scenario as ``twin run`` does; this module is its :class:`LoopIO`:

- every OptiTrack sample goes out as a NatNet frame the moment it reaches the ground station
  (``twin.real.serve.natnet``), for every robot of the scenario, and to the live view if asked for
  (``twin.real.serve.live``);
- each external robot has its command port (``twin.real.serve.command_link``); its station in the loop
  (:class:`ExternalCommands`) is what arrives there.

Clocks (``docs/serve.md``):

- **lockstep**: before t = 0 the server waits for one datagram from every external robot (its duty is not
  used: it names the peer). Then, each control period t_k: the frames that reached the ground station by
  t_k are sent, then every external robot's telemetry at t_k (the answer to its previous datagram), and the
  server waits until every external robot has sent its command for the period (at most ``wait_s`` of
  wall time; a period without one keeps the robot's last command, counted in ``commands_missed``). The
  commands go through the simulated radio at t_k exactly as an in-process station's duty would: same
  seed, same run. As fast as the client allows.
- **realtime**: the same start; then simulated time is paced to the wall clock. A command goes over the
  simulated radio at the first tick the twin handles after it arrived (ticks are at most a motion-capture
  period apart) and is answered at once with the robot's newest telemetry (encoders are read at the
  control ticks). How late the simulation ran behind the wall clock is reported (``serve_lag_s_*``).
"""

from __future__ import annotations

import selectors
import time
from dataclasses import dataclass
from itertools import groupby
from typing import Literal

import numpy as np

from controllers.station.contract import ControlFields, ControlStep, PoseSample
from controllers.station.plugin import PluginStation
from twin.outputs.runlog import RunLog
from twin.real.serve.command_link import CommandLink, Received
from twin.real.serve.live import LiveView
from twin.real.serve.natnet import NatNetServer, Up
from twin.run.guard import StationFailed

Clock = Literal["realtime", "lockstep"]


@dataclass(frozen=True)
class ServeOptions:
    """How the server binds and paces (``twin serve --help``)."""

    host: str = "127.0.0.1"
    natnet_command_port: int = 1510
    natnet_data_port: int = 1511
    command_port_base: int = 18000
    clock: Clock = "realtime"
    up: Up = "y"
    multicast: str | None = None
    """The NatNet multicast group (``None``: unicast to each client)."""
    natnet_version: tuple[int, int] = (4, 0)
    """The multicast stream's NatNet bitstream (unicast: each client's, by what its connect asks)."""
    allowed_hosts: tuple[str, ...] = ("127.0.0.1",)
    connect_timeout_s: float = 60.0
    wait_s: float = 5.0
    foxglove_port: int | None = None  # the live view's WebSocket port (None: no live view)


class ExternalCommands:
    """The loop's controller of an external robot: what its command port received (module docstring).
    Behind :class:`PluginStation` it takes no sample (the outside gets them as NatNet frames), tells no
    follower anything and refuses the team executive's orders."""

    def __init__(self, io: ServeIO, row: int) -> None:
        self.io, self.row = io, row

    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep:
        duty, fresh = self.io.take_command(self.row)
        return ControlStep(duty, ControlFields(mpc_status="external"), transmit=fresh)


class ServeIO:
    """The served run's outside world (module docstring): NatNet out, command ports in, the clock."""

    def __init__(self, names: list[str], external: list[int], options: ServeOptions, battery_v: list[float]) -> None:
        """``battery_v``: each robot's open-circuit battery voltage [V], its telemetry before t = 0."""
        self.names, self.external, self.options = names, external, options
        self.log: RunLog | None = None
        self.live: LiveView | None = None
        self.natnet = NatNetServer(
            names,
            options.host,
            options.natnet_command_port,
            options.natnet_data_port,
            options.up,
            options.multicast,
            options.natnet_version,
        )
        self.links: dict[int, CommandLink] = {}
        try:
            for row in external:
                port = 0 if options.command_port_base == 0 else options.command_port_base + row
                self.links[row] = CommandLink(names[row], options.host, port, options.allowed_hosts)
        except OSError:
            self.close()
            raise
        if options.foxglove_port is not None:
            try:
                self.live = LiveView(names, options.host, options.foxglove_port)
            except Exception:
                self.close()
                raise
        self.selector = selectors.DefaultSelector()
        self.selector.register(self.natnet.command, selectors.EVENT_READ)
        for link in self.links.values():
            self.selector.register(link.sock, selectors.EVENT_READ)
        self._held = {row: np.zeros(2) for row in external}
        self._pending: dict[int, np.ndarray] = {}  # lockstep: the command of the coming period
        self._inbox: list[tuple[int, np.ndarray]] = []  # realtime: arrived, not yet sent over the radio
        self._telemetry = {row: np.array([0.0, 0.0, 0.0, 0.0, 0.0, battery_v[row]]) for row in external}
        self._wall0 = 0.0
        self._lags: list[float] = []
        self._receipts: dict[int, list[float]] = {row: [] for row in external}
        self.missed = 0

    # ------------------------------------------------------------------------------------------- set-up
    def stations(self) -> dict[str, PluginStation]:
        return {self.names[row]: PluginStation(ExternalCommands(self, row)) for row in self.external}

    def endpoints(self) -> dict[str, object]:
        """Where everything listens (printed by ``twin serve`` once bound)."""
        p = self.natnet.ports
        return {
            "natnet": {"host": p.host, "command_port": p.command_port, "data_port": p.data_port}
            | (
                {"multicast": self.options.multicast, "version": ".".join(map(str, self.options.natnet_version))}
                if self.options.multicast
                else {}
            ),
            "robots": {self.names[row]: {"host": link.host, "port": link.port} for row, link in self.links.items()},
            "clock": self.options.clock,
            **({} if self.live is None else {"foxglove": {"host": self.options.host, "port": self.live.port}}),
        }

    def start(self, log: RunLog) -> None:
        """Wait for a datagram from every external robot (its ground station names itself), answering
        NatNet requests meanwhile; then t = 0 is now. Received commands are logged to ``log``."""
        self.log = log
        deadline = time.monotonic() + self.options.connect_timeout_s
        while any(link.peer is None for link in self.links.values()):
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                silent = next(self.names[r] for r, link in self.links.items() if link.peer is None)
                raise StationFailed(silent, f"no ground station within {self.options.connect_timeout_s:g} s", "")
            self._wait(remaining, 0.0, hello=True)
        self.natnet.poll()  # a client connects to NatNet before its robots send: its connect is here now
        self._wall0 = time.monotonic()

    # -------------------------------------------------------------------------------------- the loop's IO
    def on_mocap(self, samples: list[PoseSample]) -> None:
        self.natnet.poll()
        if self.live is not None:
            self.live.samples(samples)
        for _, frame in groupby(samples, key=lambda s: s.t_capture):
            self.natnet.send(self.natnet.frames_sent, list(frame))  # frames numbered from 0 in exposure order

    def before_control(self, t: float, counts: np.ndarray, speeds: np.ndarray, supply_v: np.ndarray) -> None:
        for row in self.external:
            self._telemetry[row] = np.array([t, *counts[row], *speeds[row], supply_v[row]], dtype=float)
            if self.live is not None:
                self.live.telemetry(t, row, self._telemetry[row])
        if self.options.clock != "lockstep":
            return
        for row, link in self.links.items():
            link.reply(self._telemetry[row])  # the answer to its previous datagram: period k begins
        deadline = time.monotonic() + self.options.wait_s
        while len(self._pending) < len(self.links) and (remaining := deadline - time.monotonic()) > 0:
            self._wait(remaining, t)
        self.missed += len(self.links) - len(self._pending)

    def take_command(self, row: int) -> tuple[np.ndarray, bool]:
        """(duty, whether it goes over the radio now) for the external robot's station step."""
        if self.options.clock == "lockstep" and row in self._pending:
            self._held[row] = self._pending.pop(row)
            return self._held[row].copy(), True
        return self._held[row].copy(), False

    def commands(self, t: float) -> list[tuple[int, np.ndarray]]:
        self._drain(t)
        out, self._inbox = self._inbox, []
        return out

    def pace(self, t_next: float) -> None:
        if self.options.clock != "realtime":
            self.natnet.poll()
            return
        target = self._wall0 + t_next
        while (remaining := target - time.monotonic()) > 0:
            self._wait(remaining, t_next)  # what arrives now goes over the radio at t_next
        self._lags.append(-remaining)

    # ------------------------------------------------------------------------------------------ sockets
    def _wait(self, timeout_s: float, t: float, hello: bool = False) -> None:
        """Block until a socket is readable (at most ``timeout_s``), then read every socket; what arrived
        is the twin's at t [s]."""
        self.selector.select(timeout_s)
        self._drain(t, hello)

    def _drain(self, t: float, hello: bool = False) -> None:
        self.natnet.poll()
        for row, link in self.links.items():
            for cmd in link.read():
                self._accept(t, row, cmd, hello)

    def _accept(self, t: float, row: int, cmd: Received, hello: bool) -> None:
        if hello:  # names the peer; its duty is not used (lock-step answers it at t = 0, real time now)
            if self.options.clock == "realtime":
                self.links[row].reply(self._telemetry[row])
            return
        self._receipts[row].append(time.monotonic())
        if self.log is not None:
            self.log.append(
                "commands",
                {
                    "t": [t],
                    "robot": [self.names[row]],
                    "duty_left": [cmd.raw[0]],
                    "duty_right": [cmd.raw[1]],
                    "clipped": [cmd.clipped],
                },
            )
        if self.live is not None:
            self.live.duty(t, row, cmd.duty)
        if self.options.clock == "lockstep":
            self._pending[row] = cmd.duty
        else:
            self._held[row] = cmd.duty
            self._inbox.append((row, cmd.duty))
            self.links[row].reply(self._telemetry[row])

    # -------------------------------------------------------------------------------------------- end
    def metrics(self) -> dict[str, object]:
        """The served run's figures for ``metrics.json`` (wall-clock ones included)."""
        out: dict[str, object] = {"serve_clock": self.options.clock, "commands_missed": self.missed}
        out["natnet_frames_sent"] = self.natnet.frames_sent
        out["natnet_clients"] = len(self.natnet.clients)
        if self._lags:
            lags = np.maximum(np.array(self._lags), 0.0)
            out["serve_lag_s_max"] = float(lags.max())
            out["serve_lag_s_mean"] = float(lags.mean())
        for row, link in self.links.items():
            name = self.names[row]
            for key, n in link.stats.counts.items():
                out[f"command_datagrams_{key}.{name}"] = n
            gaps = np.diff(self._receipts[row])
            if len(gaps):
                median = float(np.median(gaps))
                out[f"command_rate_hz.{name}"] = 1.0 / median if median > 0 else 0.0
                out[f"command_interval_s_max.{name}"] = float(gaps.max())
        return out

    def close(self) -> None:
        self.natnet.close()
        for link in self.links.values():
            link.close()
        if self.live is not None:
            self.live.close()
