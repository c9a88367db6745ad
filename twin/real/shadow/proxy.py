"""The shadow's UDP proxy between the ground station and each robot: every datagram forwarded unchanged,
and a copy of each with its arrival time.

For each ``--proxy ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT`` the proxy listens on ``LISTEN_PORT`` (the
ground station's side) and sends from a port of its own to ``ROBOT_HOST:ROBOT_PORT`` (the robot's side):

- a datagram reaching ``LISTEN_PORT`` goes to the robot, its sender becoming the robot's ground station
  (the newest sender, as the robot's own firmware would take it);
- a datagram from the robot's address goes to that ground station (before any, it is counted
  ``unroutable``); from any other address it is counted ``stranger`` and not forwarded (it is not part of
  the link);
- nothing is altered, reordered or dropped on purpose: any length (0–65 507 bytes) goes through; what the
  link's format calls malformed is still forwarded (the parent counts it); a send that fails (the peer's
  port closed: ICMP unreachable) is counted ``send_failed`` and the proxy goes on. A peer going quiet
  changes nothing. The kernel's own count of datagrams dropped on a full receive buffer is read with every
  datagram (Linux ``SO_RXQ_OVFL``; the receive buffers are 4 MiB) and reported (``kernel_dropped``).

It runs in a process of its own (``python -m twin.real.shadow.proxy SPECS_JSON``), so that forwarding
never waits for the predictions. Each datagram's arrival is the kernel's receive time stamp
(``SO_TIMESTAMPNS``, CLOCK_REALTIME [ns]); its delay is from there to the return of the ``sendto`` that
forwards it. The process prints one JSON line once every socket is bound (``{"bound": [...]}``, or
``{"error": ...}`` and exit 1; it raises its own priority first where the system allows,
``PROXY_NICE``), then writes a binary record of each datagram to stdout (:data:`RECORD`
then the payload) and, when its stdin closes, a final record of its counts (JSON) and exits. SIGINT is
the parent's: the proxy forwards until the parent closes its stdin.
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import socket
import struct
import sys
import time
from dataclasses import asdict, dataclass

RECORD = struct.Struct("<BBHqqI")
"""A record's header: kind (:data:`DATAGRAM` or :data:`SUMMARY`), direction (:data:`TO_ROBOT`,
:data:`TO_STATION`), the proxy's index, arrival [ns], forwarded [ns] (0: not forwarded), payload bytes."""
DATAGRAM, SUMMARY = 0, 1
TO_ROBOT, TO_STATION = 0, 1
DIRECTIONS = ("to_robot", "to_station")
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  # Linux <asm-generic/socket.h>
_SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)
TIMESPEC = struct.Struct("=qq")
"""The kernel's receive time stamp (``SO_TIMESTAMPNS``'s ancillary data): struct timespec."""
_RECEIVE_BUFFER_BYTES = 1 << 22
_MAX_DATAGRAM = 65535
_ANCILLARY = socket.CMSG_SPACE(TIMESPEC.size) + socket.CMSG_SPACE(4)
COUNTS = ("forwarded", "unroutable", "stranger", "send_failed", "kernel_dropped")
PROXY_NICE = -10
"""The proxy's scheduling priority where it may raise it: on a loaded machine the 99th percentile of its
delay falls from 1–8 ms to 0.1 ms (measured, ``docs/shadow.md``); elsewhere it runs at the default."""


def timespec_ns(value: bytes) -> int:
    """The time [ns, CLOCK_REALTIME] in a ``SO_TIMESTAMPNS`` ancillary item."""
    sec, ns = TIMESPEC.unpack_from(value)
    return sec * 1_000_000_000 + ns


@dataclass(frozen=True)
class ProxySpec:
    """One robot's link through the proxy (``ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT``)."""

    robot: str
    listen_host: str
    listen_port: int
    robot_host: str
    robot_port: int


def parse_proxy(text: str, listen_host: str) -> ProxySpec:
    """``ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT`` (``ValueError`` naming what is wrong)."""
    where = f"--proxy: value {text!r}"
    robot, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or not robot or len(parts) != 3 or not parts[1]:
        raise ValueError(f"{where}: expected ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT")
    ports = []
    for name, p in (("LISTEN_PORT", parts[0]), ("ROBOT_PORT", parts[2])):
        if not p.isdigit() or not 0 <= int(p) <= 65535 or (name == "ROBOT_PORT" and int(p) == 0):
            raise ValueError(f"{where}: {name} {p!r} is not a port (0–65535; 0 for LISTEN_PORT: a free one)")
        ports.append(int(p))
    return ProxySpec(robot, listen_host, ports[0], parts[1], ports[1])


class _Link:
    """One spec's two sockets and counts."""

    def __init__(self, spec: ProxySpec) -> None:
        self.spec = spec
        self.robot_addr = (socket.gethostbyname(spec.robot_host), spec.robot_port)
        self.station: tuple[str, int] | None = None
        self.counts = {d: dict.fromkeys(COUNTS, 0) for d in DIRECTIONS}
        self.down = _socket((spec.listen_host, spec.listen_port))
        try:
            self.up = _socket((spec.listen_host if spec.listen_host != "0.0.0.0" else "", 0))
        except OSError:
            self.down.close()
            raise

    def close(self) -> None:
        self.down.close()
        self.up.close()


def _socket(addr: tuple[str, int]) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(addr)
        s.setblocking(False)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _RECEIVE_BUFFER_BYTES)
        s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        s.setsockopt(socket.SOL_SOCKET, _SO_RXQ_OVFL, 1)
    except OSError:
        s.close()
        raise
    return s


class Proxy:
    """Every link's sockets, forwarding and records (module docstring)."""

    def __init__(self, specs: list[ProxySpec]) -> None:
        self.links: list[_Link] = []
        try:
            for spec in specs:
                self.links.append(_Link(spec))
        except OSError:
            self.close()
            raise
        self.outbox = bytearray()

    def bound(self) -> list[dict[str, object]]:
        return [
            {**asdict(link.spec), "listen_port": link.down.getsockname()[1], "up_port": link.up.getsockname()[1]}
            for link in self.links
        ]

    def drain(self, i: int, direction: int) -> None:
        """Forward every datagram waiting on link ``i``'s socket of ``direction``."""
        link = self.links[i]
        sock, counts = (
            (link.down, link.counts["to_robot"]) if direction == TO_ROBOT else (link.up, link.counts["to_station"])
        )
        while True:
            try:
                data, ancillary, _flags, addr = sock.recvmsg(_MAX_DATAGRAM, _ANCILLARY)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # an ICMP error queued on the socket: nothing to read, the link goes on
                counts["send_failed"] += 1
                continue
            arrival = 0
            for level, kind, value in ancillary:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(value) >= TIMESPEC.size:
                    arrival = timespec_ns(value)
                elif level == socket.SOL_SOCKET and kind == _SO_RXQ_OVFL and len(value) >= 4:
                    counts["kernel_dropped"] = struct.unpack("=I", value[:4])[0]  # cumulative, per socket
            arrival = arrival or time.time_ns()
            if direction == TO_ROBOT:
                link.station = addr
                target: tuple[str, int] | None = link.robot_addr
            elif addr[:2] != link.robot_addr:
                counts["stranger"] += 1
                continue
            else:
                target = link.station
            sent = 0
            if target is None:
                counts["unroutable"] += 1
            else:
                out = link.up if direction == TO_ROBOT else link.down
                try:
                    out.sendto(data, target)
                    sent = time.time_ns()
                    counts["forwarded"] += 1
                except OSError:
                    counts["send_failed"] += 1
            self.outbox += RECORD.pack(DATAGRAM, direction, i, arrival, sent, len(data)) + data

    def summary(self) -> bytes:
        body = json.dumps({link.spec.robot: link.counts for link in self.links}).encode()
        return RECORD.pack(SUMMARY, 0, 0, 0, 0, len(body)) + body

    def close(self) -> None:
        for link in self.links:
            link.close()


def serve(specs: list[ProxySpec]) -> int:
    """The proxy process's loop (module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # first in line for a core when a datagram wakes it, where the system allows (CAP_SYS_NICE)
        os.setpriority(os.PRIO_PROCESS, 0, PROXY_NICE)
    except OSError:
        pass
    out = sys.stdout.buffer
    try:
        proxy = Proxy(specs)
    except OSError as e:
        out.write((json.dumps({"error": f"{e.strerror or e}"}) + "\n").encode())
        out.flush()
        return 1
    out.write((json.dumps({"bound": proxy.bound(), "nice": os.getpriority(os.PRIO_PROCESS, 0)}) + "\n").encode())
    out.flush()
    fd = out.fileno()
    os.set_blocking(fd, False)
    sel = selectors.DefaultSelector()
    for i, link in enumerate(proxy.links):
        sel.register(link.down, selectors.EVENT_READ, (i, TO_ROBOT))
        sel.register(link.up, selectors.EVENT_READ, (i, TO_STATION))
    sel.register(sys.stdin, selectors.EVENT_READ, None)
    running = True
    while running:
        for key, _ in sel.select(0.05 if proxy.outbox else None):
            if key.data is None:
                running = bool(os.read(sys.stdin.fileno(), 4096))
            else:
                proxy.drain(*key.data)
        if proxy.outbox:
            try:
                del proxy.outbox[: os.write(fd, proxy.outbox)]
            except BlockingIOError:  # the parent is busy: the copies wait here, forwarding does not
                pass
    proxy.close()
    os.set_blocking(fd, True)
    out.write(bytes(proxy.outbox) + proxy.summary())
    out.flush()
    return 0


if __name__ == "__main__":
    sys.exit(serve([ProxySpec(**s) for s in json.loads(sys.argv[1])]))
