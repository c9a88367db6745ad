"""OptiTrack's NatNet stream, served: the twin's motion capture as a Motive server would send it.

Written from NatNet's published packet layout (NatNet SDK 4.1.1: its C++ ``PacketClient`` reference decoder);
docs/serve.md lists every field of every packet. Every packet is ``uint16 message id, uint16 payload bytes,
payload``, little-endian. The server speaks protocols **4.0 and 4.1**:

- ``NAT_CONNECT`` (0) → ``NAT_SERVERINFO`` (1): application name and version, the NatNet version this client
  is served, the clock frequency (10⁹: frame stamps are nanoseconds of simulated time), the data port and the
  multicast flag and group. In unicast a connect asking 4.1 or later (the SDK's connection options, bitstream
  version at payload offset 265) is served 4.1, any other (none, 4.0, 3.x) 4.0, said in its server info; a
  multicast stream is one bitstream for all, ``stream_version`` (why: docs/decisions.md, "real lab files
  (issue 29)");
- ``NAT_REQUEST_MODELDEF`` (4) → ``NAT_MODELDEF`` (5): one rigid-body description per robot (id = its row + 1),
  no markers: the twin simulates the solved rigid body, not its markers;
- ``NAT_REQUEST_FRAMEOFDATA`` (6) → the newest ``NAT_FRAMEOFDATA`` (7); ``NAT_KEEPALIVE`` (10) keeps a
  client registered; ``NAT_DISCONNECT`` (9) drops it; any other request → ``NAT_UNRECOGNIZED_REQUEST``;
- a ``NAT_FRAMEOFDATA`` for every exposure, from the data port to every registered client (unicast: the
  address its connect or keep-alive came from) or to the group at the data port (multicast): frame number,
  no marker sets, no unlabelled markers, one rigid body per robot (id, position, quaternion qx qy qz qw, mean
  error, params with bit 0 = tracking valid), no skeletons, (4.1: no assets,) labelled markers, force plates
  or devices (in 4.1 each count followed by its data's size in bytes), then the suffix: timecode 0, 0;
  timestamp float64 = exposure time [s]; mid-exposure, data-received and transmit stamps uint64 [ns]
  (exposure, exposure + latency, exposure + latency); 4.1: precision timestamp 0, 0 (no PTP clock); end tag.

Frames are Y-up like Motive's default (the twin's x, y, z → NatNet X = x, Y = z, Z = −y; a heading ψ about
the twin's z is a rotation ψ about NatNet's Y: q = (0, sin ψ/2, 0, cos ψ/2)), or Z-up on request (the
twin's own axes). A lost rigid body keeps its slot with the valid bit cleared, position 0, the identity
quaternion and mean error 0.
"""

from __future__ import annotations

import math
import select
import socket
import struct
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from controllers.station.contract import PoseSample

NAT_CONNECT, NAT_SERVERINFO, NAT_REQUEST, NAT_RESPONSE = 0, 1, 2, 3
NAT_REQUEST_MODELDEF, NAT_MODELDEF, NAT_REQUEST_FRAMEOFDATA, NAT_FRAMEOFDATA = 4, 5, 6, 7
NAT_DISCONNECT, NAT_KEEPALIVE, NAT_UNRECOGNIZED_REQUEST = 9, 10, 100
PROTOCOLS = ((4, 0), (4, 1))
"""The NatNet bitstreams served, (major, minor)."""
CLOCK_HZ = 1_000_000_000
"""High-resolution clock of the frame stamps [ticks/s]: nanoseconds of simulated time."""
APP_NAME = "QGV digital twin"
DATASET_RIGID_BODY = 1
DEFAULT_GROUP = "239.255.42.99"
"""Motive's default multicast group."""
CONNECT_VERSION_OFFSET = 265
"""Where a connect's payload holds the bitstream version asked for (after ``sSender``, 264 bytes, and
``subscribedDataOnly``, 1 byte)."""
Up = Literal["y", "z"]
Protocol = tuple[int, int]

HEADER = struct.Struct("<HH")
_BODY = struct.Struct("<I3f4ffH")


def packet(message_id: int, payload: bytes) -> bytes:
    return HEADER.pack(message_id, len(payload)) + payload


def served_protocol(connect_payload: bytes) -> Protocol:
    """The bitstream a unicast client is served: 4.1 if its connect asks 4.1 or later, else 4.0."""
    asked = tuple(connect_payload[CONNECT_VERSION_OFFSET : CONNECT_VERSION_OFFSET + 2])
    return (4, 1) if len(asked) == 2 and asked >= (4, 1) else (4, 0)


def server_info(
    data_port: int,
    protocol: Protocol = (4, 0),
    group: str | None = None,
    app_version: tuple[int, int, int, int] = (0, 1, 0, 0),
) -> bytes:
    """The ``NAT_SERVERINFO`` answer to a connect: the protocol this client is served, the multicast group
    (``None``: unicast)."""
    name = APP_NAME.encode()[:255].ljust(256, b"\0")
    address = bytes(4) if group is None else socket.inet_aton(group)
    tail = struct.pack("<QHB4s", CLOCK_HZ, data_port, group is not None, address)
    return packet(NAT_SERVERINFO, name + bytes(app_version) + bytes((*protocol, 0, 0)) + tail)


def model_definitions(names: Sequence[str], protocol: Protocol = (4, 0)) -> bytes:
    """``NAT_MODELDEF``: one rigid body per robot, id = row + 1."""
    parts = [struct.pack("<I", len(names))]
    for i, name in enumerate(names):
        description = name.encode() + b"\0" + struct.pack("<Ii3fI", i + 1, -1, 0.0, 0.0, 0.0, 0)
        size = struct.pack("<I", len(description)) if protocol >= (4, 1) else b""
        parts.append(struct.pack("<I", DATASET_RIGID_BODY) + size + description)
    return packet(NAT_MODELDEF, b"".join(parts))


def natnet_pose(x: float, y: float, z: float, yaw: float, up: Up) -> tuple[float, ...]:
    """(X, Y, Z, qx, qy, qz, qw) in NatNet's frame of a pose of the twin's reference point q."""
    s, c = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    if up == "y":
        return (x, z, -y, 0.0, s, 0.0, c)
    return (x, y, z, 0.0, 0.0, s, c)


def frame_of_data(frame_number: int, samples: Sequence[PoseSample], up: Up, protocol: Protocol = (4, 0)) -> bytes:
    """``NAT_FRAMEOFDATA`` of one exposure: ``samples`` holds every robot's sample of it, rows in order."""
    sized = protocol >= (4, 1)

    def block(count: int, data: bytes = b"") -> bytes:
        return struct.pack("<I", count) + (struct.pack("<I", len(data)) if sized else b"") + data

    bodies = b"".join(
        _BODY.pack(s.robot + 1, *natnet_pose(s.x, s.y, s.z, s.yaw, up), s.mean_error_m, 1)
        if s.valid
        else _BODY.pack(s.robot + 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0)
        for s in samples
    )
    empty_after_bodies = 5 if sized else 4  # skeletons, (assets,) labelled markers, force plates, devices
    parts = [struct.pack("<I", frame_number), block(0), block(0), block(len(samples), bodies)]
    parts += [block(0)] * empty_after_bodies
    stamp_capture = round(samples[0].t_capture * CLOCK_HZ)
    stamp_arrival = round(samples[0].t_arrival * CLOCK_HZ)
    suffix = struct.pack("<IIdQQQ", 0, 0, samples[0].t_capture, stamp_capture, stamp_arrival, stamp_arrival)
    suffix += (struct.pack("<II", 0, 0) if sized else b"") + struct.pack("<Hi", 0, 0)
    return packet(NAT_FRAMEOFDATA, b"".join(parts) + suffix)


class MulticastUnavailable(RuntimeError):
    """Datagrams sent to the multicast group on the serving interface do not come back to it."""


def join_group(sender: socket.socket, group: str, host: str, timeout_s: float = 0.5) -> socket.socket:
    """Make ``host``'s interface a member of ``group`` and check that a probe sent from ``sender`` comes
    back to it within ``timeout_s`` (``MulticastUnavailable``, saying how to add a route, if not). The
    member socket returned keeps the interface in the group while the server runs: a client joined on
    another interface (one bound to 0.0.0.0, as OptiTrack's Python sample must be on Linux) then still
    receives the frames looped back on this one."""
    advice = (
        f"multicast to {group} on {host} does not arrive: {{why}}. Give the interface a multicast route "
        f"(Linux: sudo ip link set lo multicast on && sudo ip route add 239.0.0.0/8 dev lo; macOS: sudo route "
        f"add -net 239.0.0.0/8 -interface lo0, for --host 127.0.0.1), or serve unicast (leave out --multicast)"
    )
    member = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        member.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        member.bind((group, 0))
        member.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton(group) + socket.inet_aton(host))
        token = b"qgv-twin multicast probe"
        sender.sendto(token, (group, member.getsockname()[1]))
        ready, _, _ = select.select([member], [], [], timeout_s)
        if not ready or member.recv(64) != token:
            raise MulticastUnavailable(advice.format(why=f"a probe did not come back within {timeout_s:g} s"))
    except OSError as e:
        member.close()
        raise MulticastUnavailable(advice.format(why=str(e))) from None
    except MulticastUnavailable:
        member.close()
        raise
    return member


@dataclass
class NatNetPorts:
    host: str
    command_port: int
    data_port: int


class NatNetServer:
    """The command socket (requests in, answers out) and the data socket (frames out) of a Motive server,
    both bound to ``host`` (loopback by default); port 0 takes a free port (read :attr:`ports`). With a
    multicast ``group`` the frames go to the group at the data port, in ``stream_version``; without one,
    to each registered client in the bitstream it was served."""

    def __init__(
        self,
        names: Sequence[str],
        host: str,
        command_port: int,
        data_port: int,
        up: Up,
        group: str | None = None,
        stream_version: Protocol = (4, 0),
    ) -> None:
        if stream_version not in PROTOCOLS:
            raise ValueError(f"NatNet version {stream_version}: served are {PROTOCOLS}")
        self.names, self.up, self.group, self.stream_version = list(names), up, group, stream_version
        self.command = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.data = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.member: socket.socket | None = None
        try:
            self.command.bind((host, command_port))
            if group is not None:  # clients on this machine bind the data port too, to receive the group
                self.data.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.data.bind((host, data_port))
            if group is not None:
                self.data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(host))
                self.data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
                self.data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
                self.member = join_group(self.data, group, host)
        except (OSError, MulticastUnavailable):
            self.close()
            raise
        self.command.setblocking(False)
        self.ports = NatNetPorts(host, self.command.getsockname()[1], self.data.getsockname()[1])
        self.clients: dict[tuple[str, int], Protocol] = {}
        self.requests: Counter[str] = Counter()
        self.frames_sent = 0
        self._newest: tuple[int, Sequence[PoseSample]] | None = None  # the newest exposure's frame number, samples
        self._encoded: dict[Protocol, bytes] = {}  # that frame in each protocol asked for so far

    def poll(self) -> None:
        """Answer every request waiting on the command socket."""
        while True:
            try:
                data, addr = self.command.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            self._answer(data, addr)

    def _protocol(self, addr: tuple[str, int]) -> Protocol:
        return self.stream_version if self.group is not None else self.clients.get(addr, (4, 0))

    def _answer(self, data: bytes, addr: tuple[str, int]) -> None:
        if len(data) < HEADER.size:
            self.requests["malformed"] += 1
            return
        message_id = HEADER.unpack_from(data)[0]
        if message_id == NAT_CONNECT:
            asked = served_protocol(data[HEADER.size :])
            self.clients[addr] = self.stream_version if self.group is not None else asked
            self.command.sendto(server_info(self.ports.data_port, self._protocol(addr), self.group), addr)
            self.requests[f"connect {'.'.join(map(str, self._protocol(addr)))}"] += 1
        elif message_id == NAT_KEEPALIVE:
            self.clients.setdefault(addr, self._protocol(addr))
            self.requests["keepalive"] += 1
        elif message_id == NAT_REQUEST_MODELDEF:
            self.command.sendto(model_definitions(self.names, self._protocol(addr)), addr)
            self.requests["modeldef"] += 1
        elif message_id == NAT_REQUEST_FRAMEOFDATA and self._newest is not None:
            self.command.sendto(self._frame(self._protocol(addr)), addr)
            self.requests["frame"] += 1
        elif message_id == NAT_DISCONNECT:
            self.clients.pop(addr, None)
            self.requests["disconnect"] += 1
        else:
            self.command.sendto(packet(NAT_UNRECOGNIZED_REQUEST, b""), addr)
            self.requests["unrecognized"] += 1

    def send(self, frame_number: int, samples: Sequence[PoseSample]) -> None:
        """Send one exposure's frame to the group, or to every registered client."""
        self._newest, self._encoded = (frame_number, samples), {}
        if self.group is not None:
            self.data.sendto(self._frame(self.stream_version), (self.group, self.ports.data_port))
        for addr, version in list(self.clients.items()) if self.group is None else ():
            try:
                self.data.sendto(self._frame(version), addr)
            except OSError:  # a client gone away (ICMP port unreachable): it must connect again
                self.clients.pop(addr, None)
        self.frames_sent += 1

    def _frame(self, version: Protocol) -> bytes:
        """The newest exposure's NAT_FRAMEOFDATA in ``version``, encoded once, when first asked for."""
        if version not in self._encoded:
            assert self._newest is not None
            self._encoded[version] = frame_of_data(*self._newest, self.up, version)
        return self._encoded[version]

    def close(self) -> None:
        self.command.close()
        self.data.close()
        if self.member is not None:
            self.member.close()
