"""OptiTrack's NatNet stream, served: the twin's motion capture as a Motive server would send it.

Written from NatNet's published packet layout (NatNet SDK 4.0 "bitstream"; ``docs/serve.md`` lists every
field). Every packet is ``uint16 message id, uint16 payload bytes, payload``, little-endian. The server
speaks protocol **4.0** unicast:

- ``NAT_CONNECT`` (0) → ``NAT_SERVERINFO`` (1): application name (256 bytes, NUL-padded), application
  version and NatNet version (4 bytes each), the high-resolution clock frequency (uint64: 10⁹, so the
  frame stamps below are nanoseconds of simulated time), the data port (uint16), multicast flag (uint8, 0)
  and multicast address (4 bytes, zero);
- ``NAT_REQUEST_MODELDEF`` (4) → ``NAT_MODELDEF`` (5): one rigid-body description per robot (type 1; name
  = the robot's, id = its row + 1, parent −1, zero offset, no markers: the twin simulates the solved
  rigid body, not its markers);
- ``NAT_REQUEST_FRAMEOFDATA`` (6) → the newest ``NAT_FRAMEOFDATA`` (7); ``NAT_KEEPALIVE`` (10) keeps a
  client registered; ``NAT_DISCONNECT`` (9) drops it; any other request → ``NAT_UNRECOGNIZED_REQUEST``;
- a frame of data for every exposure, sent from the data port to every registered client (the address
  its connect or keep-alive came from): frame number, no marker sets, no unlabelled markers, one rigid
  body per robot (id, position, quaternion qx qy qz qw as float32, mean error float32, params uint16 with
  bit 0 = tracking valid), no skeletons, labelled markers, force plates or devices, then the suffix:
  timecode 0, 0; timestamp float64 = exposure time [s]; camera mid-exposure, data received and transmit
  stamps uint64 [ns] (exposure, exposure + latency, exposure + latency); params uint16 0; end tag int32 0.

Frames are Y-up like Motive's default (the twin's x, y, z → NatNet X = x, Y = z, Z = −y; a heading ψ about
the twin's z is a rotation ψ about NatNet's Y: q = (0, sin ψ/2, 0, cos ψ/2)), or Z-up on request (the
twin's own axes). A lost rigid body keeps its slot with the valid bit cleared, position 0, the identity
quaternion and mean error 0.
"""

from __future__ import annotations

import math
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
PROTOCOL_VERSION = (4, 0, 0, 0)
CLOCK_HZ = 1_000_000_000
"""High-resolution clock of the frame stamps [ticks/s]: nanoseconds of simulated time."""
APP_NAME = "QGV digital twin"
DATASET_RIGID_BODY = 1
Up = Literal["y", "z"]

_HEADER = struct.Struct("<HH")
_BODY = struct.Struct("<I3f4ffH")


def packet(message_id: int, payload: bytes) -> bytes:
    return _HEADER.pack(message_id, len(payload)) + payload


def server_info(data_port: int, app_version: tuple[int, int, int, int] = (0, 1, 0, 0)) -> bytes:
    """The ``NAT_SERVERINFO`` answer to a connect."""
    name = APP_NAME.encode()[:255].ljust(256, b"\0")
    tail = struct.pack("<QHB4s", CLOCK_HZ, data_port, 0, bytes(4))
    return packet(NAT_SERVERINFO, name + bytes(app_version) + bytes(PROTOCOL_VERSION) + tail)


def model_definitions(names: Sequence[str]) -> bytes:
    """``NAT_MODELDEF``: one rigid body per robot, id = row + 1."""
    parts = [struct.pack("<I", len(names))]
    for i, name in enumerate(names):
        parts.append(struct.pack("<I", DATASET_RIGID_BODY) + name.encode() + b"\0")
        parts.append(struct.pack("<Ii3fI", i + 1, -1, 0.0, 0.0, 0.0, 0))
    return packet(NAT_MODELDEF, b"".join(parts))


def natnet_pose(x: float, y: float, z: float, yaw: float, up: Up) -> tuple[float, ...]:
    """(X, Y, Z, qx, qy, qz, qw) in NatNet's frame of a pose of the twin's reference point q."""
    s, c = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    if up == "y":
        return (x, z, -y, 0.0, s, 0.0, c)
    return (x, y, z, 0.0, 0.0, s, c)


def frame_of_data(frame_number: int, samples: Sequence[PoseSample], up: Up) -> bytes:
    """``NAT_FRAMEOFDATA`` of one exposure: ``samples`` holds every robot's sample of it, rows in order."""
    stamp_capture = round(samples[0].t_capture * CLOCK_HZ)
    stamp_arrival = round(samples[0].t_arrival * CLOCK_HZ)
    parts = [struct.pack("<III", frame_number, 0, 0), struct.pack("<I", len(samples))]
    for s in samples:
        if s.valid:
            parts.append(_BODY.pack(s.robot + 1, *natnet_pose(s.x, s.y, s.z, s.yaw, up), s.mean_error_m, 1))
        else:
            parts.append(_BODY.pack(s.robot + 1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0))
    parts.append(struct.pack("<IIII", 0, 0, 0, 0))  # skeletons, labelled markers, force plates, devices
    suffix = struct.pack("<IIdQQQHi", 0, 0, samples[0].t_capture, stamp_capture, stamp_arrival, stamp_arrival, 0, 0)
    return packet(NAT_FRAMEOFDATA, b"".join(parts) + suffix)


@dataclass
class NatNetPorts:
    host: str
    command_port: int
    data_port: int


class NatNetServer:
    """The command socket (requests in, answers out) and the data socket (frames out) of a Motive server,
    both bound to ``host`` (loopback by default); port 0 takes a free port (read :attr:`ports`)."""

    def __init__(self, names: Sequence[str], host: str, command_port: int, data_port: int, up: Up) -> None:
        self.names, self.up = list(names), up
        self.command = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.data = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.command.bind((host, command_port))
            self.data.bind((host, data_port))
        except OSError:
            self.close()
            raise
        self.command.setblocking(False)
        self.ports = NatNetPorts(host, self.command.getsockname()[1], self.data.getsockname()[1])
        self.clients: set[tuple[str, int]] = set()
        self.requests: Counter[str] = Counter()
        self.frames_sent = 0
        self._last: bytes | None = None

    def poll(self) -> None:
        """Answer every request waiting on the command socket."""
        while True:
            try:
                data, addr = self.command.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            self._answer(data, addr)

    def _answer(self, data: bytes, addr: tuple[str, int]) -> None:
        if len(data) < _HEADER.size:
            self.requests["malformed"] += 1
            return
        message_id = _HEADER.unpack_from(data)[0]
        if message_id == NAT_CONNECT:
            self.clients.add(addr)
            self.command.sendto(server_info(self.ports.data_port), addr)
            self.requests["connect"] += 1
        elif message_id == NAT_KEEPALIVE:
            self.clients.add(addr)
            self.requests["keepalive"] += 1
        elif message_id == NAT_REQUEST_MODELDEF:
            self.command.sendto(model_definitions(self.names), addr)
            self.requests["modeldef"] += 1
        elif message_id == NAT_REQUEST_FRAMEOFDATA and self._last is not None:
            self.command.sendto(self._last, addr)
            self.requests["frame"] += 1
        elif message_id == NAT_DISCONNECT:
            self.clients.discard(addr)
            self.requests["disconnect"] += 1
        else:
            self.command.sendto(packet(NAT_UNRECOGNIZED_REQUEST, b""), addr)
            self.requests["unrecognized"] += 1

    def send(self, frame_number: int, samples: Sequence[PoseSample]) -> None:
        """Send one exposure's frame to every registered client."""
        self._last = frame_of_data(frame_number, samples, self.up)
        for addr in list(self.clients):
            try:
                self.data.sendto(self._last, addr)
            except OSError:  # a client gone away (ICMP port unreachable): it must connect again
                self.clients.discard(addr)
        self.frames_sent += 1

    def close(self) -> None:
        self.command.close()
        self.data.close()
