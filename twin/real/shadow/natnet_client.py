"""The shadow's OptiTrack input: a NatNet client of Motive, or of ``twin serve``, unicast or multicast.

Packets are decoded by the ``natnet`` package from PyPI (``natnet.DataFrame``, ``natnet.DataDescriptions``,
``natnet.ServerInfo``: NatNet 2.x–4.x, marker sets, skeletons, assets, labelled markers, force plates and
devices as Motive sends them); the sockets are the shadow's own, so that they sit in its event loop and
every datagram carries the kernel's receive time stamp (``SO_TIMESTAMPNS``, CLOCK_REALTIME), the clock
of the proxy's copies.

- **connect**: ``NAT_CONNECT`` to the server's command port; the ``NAT_SERVERINFO`` answer gives the
  protocol version and, from NatNet 3.0 on, the high-resolution clock's frequency, the data port and the
  server's multicast group (the tail of the packet, read here: ``docs/serve.md`` lists it). Then
  ``NAT_REQUEST_MODELDEF``: each robot of the scenario is the rigid body of its name (a robot the server
  does not stream is an error, :class:`NatNetError`).
- **unicast** (default): frames come to the command socket, from which a ``NAT_KEEPALIVE`` goes every
  ``KEEPALIVE_S``. **multicast** (``group``, or the server's own group when its server info says it
  multicasts: it sends a unicast client nothing): a data socket bound to the group and the server's data
  port joins the group on ``local_host``'s interface (``IP_ADD_MEMBERSHIP``); the server sends there to
  every client at once, and the command socket stays for requests.
- **frames**: each rigid body's position and quaternion turned into the twin's Z-up pose of q (Motive's
  Y-up: x = X, y = −Z, z = Y; ``up="z"``: as sent), its tracking-valid bit and mean marker error, with the
  frame's exposure time (``timestamp`` [s], the capture's clock) and latency (transmit − mid-exposure
  stamps over the clock's frequency [s]; 0 where the server gives none).
"""

from __future__ import annotations

import math
import socket
import struct
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from controllers.station.contract import PoseSample
from twin.real.serve.natnet import (
    HEADER,
    NAT_CONNECT,
    NAT_FRAMEOFDATA,
    NAT_KEEPALIVE,
    NAT_MODELDEF,
    NAT_REQUEST_MODELDEF,
    NAT_SERVERINFO,
    Up,
    packet,
)
from twin.real.shadow.proxy import SO_TIMESTAMPNS, TIMESPEC, timespec_ns

KEEPALIVE_S = 1.0
_CONNECTION = struct.Struct("<QHB4s")  # NatNet ≥ 3.0 server info tail: clock Hz, data port, multicast, group
_INFO_HEAD = 256 + 4 + 4


class NatNetError(RuntimeError):
    """No server answering, or one that does not stream the scenario's robots."""


@dataclass(frozen=True)
class Frame:
    arrival_ns: int
    """Kernel receive time, CLOCK_REALTIME [ns]."""
    number: int
    timestamp: float
    """Exposure time on the capture's clock [s]."""
    latency_s: float
    bodies: list[PoseSample]
    """Each robot's rigid body: q's pose in the twin's frame, its arrival not yet known (NaN)."""


def twin_pose(pos: Sequence[float], rot: Sequence[float], up: Up) -> tuple[float, float, float, float]:
    """(x, y, z, yaw) in the twin's Z-up world from a NatNet position and quaternion (qx, qy, qz, qw)."""
    qx, qy, qz, qw = rot
    if up == "y":  # Motive's Y-up: X = x, Y = z, Z = −y
        x, y, z = pos[0], -pos[2], pos[1]
        qx, qy, qz = qx, -qz, qy
    else:
        x, y, z = pos
    return x, y, z, math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


class _Decoders:
    """The ``natnet`` package's packet decoders (imported on first use: the ``serve`` extra)."""

    def __init__(self) -> None:
        try:
            from natnet import DataDescriptions, DataFrame, ServerInfo
            from natnet.packet_buffer import PacketBuffer
        except ImportError as e:
            raise NatNetError(f"twin shadow needs the natnet package: pip install -e '.[serve]' ({e})") from None
        self.descriptions, self.frame, self.server_info = DataDescriptions, DataFrame, ServerInfo
        self._buffer = PacketBuffer

    def buffer(self, packet: bytes) -> Any:
        """A reader of ``packet``'s payload (after its 4-byte header)."""
        buf = self._buffer(packet)
        buf.pointer = 4
        return buf


class NatNetSource:
    """The client (module docstring); :meth:`connect` before :meth:`read`."""

    def __init__(
        self, host: str, port: int, robots: Sequence[str], local_host: str, up: Up, group: str | None = None
    ) -> None:
        self.server, self.robots, self.local_host, self.up, self.group = (
            (host, port),
            list(robots),
            local_host,
            up,
            group,
        )
        self.lib = _Decoders()
        self.command = self._socket((local_host, 0))
        self.data: socket.socket | None = None
        self.version: Any = None
        self.info: dict[str, Any] = {}
        self.ids: dict[int, int] = {}  # rigid body id → robot row
        self.malformed = 0
        self.frames = 0
        self._keepalive = 0.0

    @staticmethod
    def _socket(addr: tuple[str, int], reuse: bool = False) -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if reuse:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(addr)
            s.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
            s.setblocking(False)
        except OSError:
            s.close()
            raise
        return s

    def sockets(self) -> list[socket.socket]:
        return [self.command] + ([self.data] if self.data is not None else [])

    def _request(self, message_id: int, text: str = "") -> None:
        body = (text.encode() + b"\0") if message_id == NAT_CONNECT else b""
        try:
            self.command.sendto(packet(message_id, body), self.server)
        except OSError as e:
            raise NatNetError(f"NatNet server {self.server[0]}:{self.server[1]}: {e.strerror or e}") from None

    def _await(self, message_id: int, timeout_s: float, what: str) -> bytes:
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            self.command.settimeout(min(left, 0.25))
            try:
                data = self.command.recv(1 << 16)
            except TimeoutError:
                continue
            except OSError:  # ICMP port unreachable: nothing listens there (yet)
                time.sleep(min(left, 0.25))
                continue
            finally:
                self.command.setblocking(False)
            if len(data) >= 4 and HEADER.unpack_from(data)[0] == message_id:
                return data
        host, port = self.server
        raise NatNetError(f"--natnet: no NatNet server answered {what} at {host}:{port} within {timeout_s:g} s")

    def connect(self, timeout_s: float) -> None:
        """Server info and model definitions (module docstring); :class:`NatNetError` if either is missing."""
        lib = self.lib
        self._request(NAT_CONNECT, "Ping")
        data = self._await(NAT_SERVERINFO, timeout_s, "a connect")
        server = lib.server_info.read_from_buffer(lib.buffer(data), None)
        self.version = server.nat_net_protocol_version
        self.info = {"application": server.application_name, "natnet": str(self.version)}
        if len(data) >= 4 + _INFO_HEAD + _CONNECTION.size:
            hz, data_port, multicast, group = _CONNECTION.unpack_from(data, 4 + _INFO_HEAD)
            self.info |= {"clock_hz": hz, "data_port": data_port, "multicast": bool(multicast)}
            self.info["multicast_group"] = socket.inet_ntoa(group) if multicast else None
        self._request(NAT_REQUEST_MODELDEF)
        data = self._await(NAT_MODELDEF, timeout_s, "a model-definition request")
        descriptions = lib.descriptions.read_from_buffer(lib.buffer(data), self.version)
        names = {rb.name: rb.id_num for rb in descriptions.rigid_bodies}
        missing = [r for r in self.robots if r not in names]
        if missing:
            host, port = self.server
            raise NatNetError(
                f"--natnet: the server at {host}:{port} streams no rigid body named {', '.join(map(repr, missing))} "
                f"(it streams {', '.join(map(repr, names)) or 'none'}): name them after the scenario's robots"
            )
        self.ids = {names[r]: i for i, r in enumerate(self.robots)}
        self.info["rigid_bodies"] = {r: names[r] for r in self.robots}
        if self.group is None and self.info.get("multicast"):
            self.group = self.info["multicast_group"]  # a multicast server sends nothing to a unicast client
        if self.group is not None:
            self._join(int(self.info.get("data_port", 1511)))
        self._keepalive = time.monotonic()
        self._request(NAT_KEEPALIVE)

    def _join(self, port: int) -> None:
        assert self.group is not None
        self.data = self._socket((self.group, port), reuse=True)  # the group's datagrams only
        membership = socket.inet_aton(self.group) + socket.inet_aton(self.local_host)
        self.data.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
        self.info |= {"multicast_joined": self.group, "multicast_port": port}

    def tick(self) -> None:
        """Keep a unicast subscription alive (call often; it sends every ``KEEPALIVE_S``)."""
        if self.group is None and time.monotonic() - self._keepalive >= KEEPALIVE_S:
            self._keepalive = time.monotonic()
            self._request(NAT_KEEPALIVE)

    def read(self) -> list[Frame]:
        """Every frame waiting on the sockets, decoded (a packet that does not decode is counted and
        skipped)."""
        out = []
        for sock in self.sockets():
            while True:
                try:
                    data, ancillary, _, _ = sock.recvmsg(1 << 16, socket.CMSG_SPACE(TIMESPEC.size))
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    continue
                if len(data) < 4 or HEADER.unpack_from(data)[0] != NAT_FRAMEOFDATA:
                    continue
                arrival = next(
                    (
                        timespec_ns(v)
                        for level, kind, v in ancillary
                        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS
                    ),
                    time.time_ns(),
                )
                try:
                    out.append(self._frame(data, arrival))
                except Exception:  # any decoding error of a damaged or unexpected packet
                    self.malformed += 1
        return out

    def _frame(self, data: bytes, arrival_ns: int) -> Frame:
        f = self.lib.frame.read_from_buffer(self.lib.buffer(data), self.version)
        bodies = []
        for rb in f.rigid_bodies:
            row = self.ids.get(rb.id_num)
            if row is None:
                continue
            valid = bool(rb.tracking_valid) if rb.tracking_valid is not None else True
            x, y, z, yaw = twin_pose(rb.pos, rb.rot, self.up) if valid else (math.nan,) * 4
            error = float(rb.marker_error or 0.0)
            bodies.append(PoseSample(row, float(f.suffix.timestamp), math.nan, x, y, z, yaw, valid, error))
        s = f.suffix
        hz = self.info.get("clock_hz", 0)
        latency = 0.0
        if hz and s.stamp_transmit and s.stamp_camera_mid_exposure:
            latency = max(0.0, (s.stamp_transmit - s.stamp_camera_mid_exposure) / hz)
        self.frames += 1
        return Frame(arrival_ns, int(f.prefix.frame_number), float(s.timestamp), latency, bodies)

    def close(self) -> None:
        for s in self.sockets():
            s.close()
