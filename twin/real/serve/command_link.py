"""The robots' command link, served: one UDP port per robot, as Quanser's stream blocks carry it.

A command is one datagram of exactly two little-endian float64, ``[duty_left, duty_right]``, no header.
Each accepted command is answered to its sender with the robot's telemetry, six little-endian float64
``[t_s, encoder_left_counts, encoder_right_counts, wheel_speed_left_rad_s, wheel_speed_right_rad_s,
battery_v]`` (when it is sent depends on the clock: ``twin.real.serve.server``). When the run is over (done
or failed) the peer gets one empty datagram: nothing more will come.

Nothing a peer sends can crash the server or reach a motor unchecked. A datagram is dropped and counted
when it comes from a host not allowed (``unknown_peer``), is shorter or longer than 16 bytes (``short``,
``oversized``) or holds a NaN or an infinity (``non_finite``); an accepted duty outside [−1, 1] is clipped
(``clipped``). On Linux the kernel's own count of datagrams dropped on a full receive buffer is read with
every datagram (``SO_RXQ_OVFL``), so the counts add up to what was sent (``kernel_dropped``).
"""

from __future__ import annotations

import math
import random
import socket
import struct
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

COMMAND = struct.Struct("<2d")
TELEMETRY = struct.Struct("<6d")
TELEMETRY_FIELDS = (
    "t_s",
    "encoder_left_counts",
    "encoder_right_counts",
    "wheel_speed_left_rad_s",
    "wheel_speed_right_rad_s",
    "battery_v",
)
_SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)  # Linux <asm-generic/socket.h>
_RECEIVE_BUFFER_BYTES = 1 << 22
_COUNTED = ("accepted", "short", "oversized", "non_finite", "unknown_peer", "clipped", "kernel_dropped")


@dataclass
class Received:
    """One accepted command: the duty as clipped, and as it arrived."""

    duty: np.ndarray
    raw: tuple[float, float]
    clipped: bool


@dataclass
class LinkCounts:
    """What one robot's port received (``docs/serve.md``)."""

    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(_COUNTED, 0))

    def __getitem__(self, key: str) -> int:
        return self.counts[key]

    @property
    def received(self) -> int:
        """Datagrams that reached the port: accepted or dropped by the server or by the kernel."""
        c = self.counts
        return c["accepted"] + c["short"] + c["oversized"] + c["non_finite"] + c["unknown_peer"] + c["kernel_dropped"]


class CommandLink:
    """One robot's UDP port, bound to ``host`` (port 0: a free one, read :attr:`port`); commands are
    accepted from ``allowed_hosts`` only, and the newest accepted sender is the robot's peer."""

    def __init__(self, robot: str, host: str, port: int, allowed_hosts: Iterable[str]) -> None:
        self.robot = robot
        self.allowed = set(allowed_hosts)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((host, port))
        except OSError:
            self.sock.close()
            raise
        self.sock.setblocking(False)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _RECEIVE_BUFFER_BYTES)
        self._overflow = sys.platform == "linux"
        if self._overflow:
            self.sock.setsockopt(socket.SOL_SOCKET, _SO_RXQ_OVFL, 1)
        self.host, self.port = self.sock.getsockname()[:2]
        self.peer: tuple[str, int] | None = None
        self.stats = LinkCounts()

    def read(self) -> list[Received]:
        """Every datagram waiting on the port, checked (module docstring); the accepted ones in order."""
        out: list[Received] = []
        c = self.stats.counts
        while True:
            try:
                data, ancillary, flags, addr = self.sock.recvmsg(COMMAND.size + 1, socket.CMSG_SPACE(4))
            except (BlockingIOError, InterruptedError):
                return out
            for level, kind, value in ancillary:
                if level == socket.SOL_SOCKET and kind == _SO_RXQ_OVFL and len(value) >= 4:
                    c["kernel_dropped"] = struct.unpack("=I", value[:4])[0]  # cumulative, per socket
            if addr[0] not in self.allowed:
                c["unknown_peer"] += 1
            elif len(data) < COMMAND.size:
                c["short"] += 1
            elif len(data) > COMMAND.size or flags & socket.MSG_TRUNC:
                c["oversized"] += 1
            else:
                left, right = COMMAND.unpack(data)
                if not (math.isfinite(left) and math.isfinite(right)):
                    c["non_finite"] += 1
                    continue
                duty = np.clip([left, right], -1.0, 1.0)
                clipped = bool(duty[0] != left or duty[1] != right)
                c["accepted"] += 1
                c["clipped"] += clipped
                self.peer = addr
                out.append(Received(duty, (left, right), clipped))

    def reply(self, telemetry: Iterable[float]) -> None:
        """Send the telemetry to the peer (nothing before the first accepted command)."""
        if self.peer is not None:
            try:
                self.sock.sendto(TELEMETRY.pack(*telemetry), self.peer)
            except OSError:  # the peer's port is closed (ICMP unreachable): it must send again
                self.peer = None

    def close(self) -> None:
        """Tell the peer the run is over (one empty datagram, ``docs/serve.md``), then close the port."""
        if self.peer is not None:
            try:
                self.sock.sendto(b"", self.peer)
            except OSError:
                pass
        self.sock.close()


def hostile_burst(n: int, seed: int = 7) -> Iterator[tuple[bool, bytes]]:
    """A load test's datagrams for a command port: (from a host not allowed, payload) for each of ``n``.
    In turn: a valid command from a stranger, a NaN or infinite duty, duties in ±5 (clipped), and two
    random payloads of 0–40 bytes (most short or oversized). Used by ``tests/twin/real/serve`` and
    ``tools/serve_figures.py``."""
    rng = random.Random(seed)
    for i in range(n):
        kind = i % 5
        if kind == 0:
            yield True, COMMAND.pack(0.1, 0.1)
        elif kind == 1:
            yield False, COMMAND.pack(rng.choice([math.nan, math.inf, -math.inf]), 0.2)
        elif kind == 2:
            yield False, COMMAND.pack(rng.uniform(-5, 5), rng.uniform(-5, 5))
        else:
            yield False, rng.randbytes(rng.randrange(0, 41))
