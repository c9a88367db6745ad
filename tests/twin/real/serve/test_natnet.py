"""The NatNet packets the twin serves, read back by the independent ``natnet`` client package."""

from __future__ import annotations

import math
import socket
import struct
import time

import numpy as np
import pytest
from natnet.data_descriptions import DataDescriptions
from natnet.data_frame import DataFrame
from natnet.packet_buffer import PacketBuffer
from natnet.server_info import ServerInfo
from natnet.version import Version

from controllers.station.contract import PoseSample
from twin.real.serve.natnet import (
    CLOCK_HZ,
    DEFAULT_GROUP,
    NAT_FRAMEOFDATA,
    NAT_MODELDEF,
    NAT_REQUEST_MODELDEF,
    NAT_SERVERINFO,
    MulticastUnavailable,
    NatNetServer,
    frame_of_data,
    join_group,
    model_definitions,
    natnet_pose,
    server_info,
)

V4 = Version(4, 0)
HOST = "127.0.0.1"


def _payload(packet: bytes, message_id: int) -> PacketBuffer:
    buf = PacketBuffer(packet)
    assert buf.read_uint16() == message_id and buf.read_uint16() == len(packet) - 4
    return buf


def test_server_info_says_natnet_4_0() -> None:
    info = ServerInfo.read_from_buffer(_payload(server_info(1511), NAT_SERVERINFO), V4)
    assert info.application_name == "QGV digital twin" and info.nat_net_protocol_version == Version(4, 0, 0, 0)


def test_model_definitions_name_one_rigid_body_per_robot() -> None:
    desc = DataDescriptions.read_from_buffer(_payload(model_definitions(["leader", "f1"]), NAT_MODELDEF), V4)
    assert [(rb.name, rb.id_num, rb.markers) for rb in desc.rigid_bodies] == [("leader", 1, ()), ("f1", 2, ())]


def _twin_pose(pos, rot) -> tuple[float, float, float, float]:
    """Read back a Y-up NatNet pose into the twin's Z-up world (X = x, Y = z, Z = −y; rotation about Y)."""
    qx, qy, qz, qw = rot
    return pos[0], -pos[2], pos[1], 2.0 * math.atan2(qy, qw)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.9, math.pi / 2])
def test_a_frame_carries_each_body_y_up_and_a_lost_one_with_its_valid_bit_cleared(yaw: float) -> None:
    samples = [
        PoseSample(0, 1.25, 1.26, 0.5, -1.5, 0.077, yaw, True, 0.001),
        PoseSample(1, 1.25, 1.26, math.nan, math.nan, math.nan, math.nan, False, math.nan),
    ]
    frame = DataFrame.read_from_buffer(_payload(frame_of_data(125, samples, "y"), NAT_FRAMEOFDATA), V4)
    assert frame.prefix.frame_number == 125 and len(frame.rigid_bodies) == 2
    seen, lost = frame.rigid_bodies
    assert seen.id_num == 1 and seen.tracking_valid and not lost.tracking_valid and lost.id_num == 2
    x, y, z, got_yaw = _twin_pose(seen.pos, seen.rot)
    assert (x, y, z) == pytest.approx((0.5, -1.5, 0.077), abs=1e-7)
    assert math.remainder(got_yaw - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
    assert np.float32(seen.marker_error) == np.float32(0.001)
    s = frame.suffix
    assert s.timestamp == 1.25 and s.stamp_camera_mid_exposure == round(1.25 * CLOCK_HZ)
    assert s.stamp_transmit == round(1.26 * CLOCK_HZ)


def test_z_up_is_the_twins_own_frame() -> None:
    assert natnet_pose(1.0, 2.0, 3.0, 0.4, "z") == pytest.approx((1, 2, 3, 0, 0, math.sin(0.2), math.cos(0.2)))


V41 = Version(4, 1)


def _connect_payload(major: int, minor: int) -> bytes:
    """A NAT_CONNECT as the SDK's clients send it: sSender (264 bytes, "Ping" first), subscribedDataOnly,
    the bitstream version asked for."""
    body = bytearray(270)
    body[0:4] = b"Ping"
    body[265:269] = bytes((major, minor, 0, 0))
    return struct.pack("<HH", 0, len(body) + 1) + bytes(body) + b"\0"


@pytest.mark.parametrize(
    ("multicast", "asked", "served"),
    [(False, None, V4), (False, (4, 1), V41), (False, (4, 2), V41), (False, (3, 1), V4), (True, (4, 1), V4)],
)
def test_a_client_is_answered_with_the_protocol_it_will_be_served(multicast: bool, asked, served: Version) -> None:
    """Unicast: what a connect asks for, 4.1 at most, 4.0 otherwise; multicast: the stream's (4.0 here),
    whatever was asked. The answer says so, and says multicast with the group."""
    server = NatNetServer(["leader"], HOST, 0, 0, "y", DEFAULT_GROUP if multicast else None)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.settimeout(5)
    try:
        connect = _connect_payload(*asked) if asked else struct.pack("<HH", 0, 5) + b"Ping\0"
        client.sendto(connect, (HOST, server.ports.command_port))
        time.sleep(0.05)
        server.poll()
        answer = client.recv(4096)
        info = ServerInfo.read_from_buffer(_payload(answer, NAT_SERVERINFO), served)
        assert info.nat_net_protocol_version == served
        _, port, flag, group = struct.unpack_from("<QHB4s", answer, 4 + 256 + 8)  # natnet stops before these
        assert (port, flag, socket.inet_ntoa(group)) == (
            (server.ports.data_port, 1, DEFAULT_GROUP) if multicast else (server.ports.data_port, 0, "0.0.0.0")
        )
        client.sendto(struct.pack("<HH", NAT_REQUEST_MODELDEF, 0), (HOST, server.ports.command_port))
        time.sleep(0.05)
        server.poll()
        desc = DataDescriptions.read_from_buffer(_payload(client.recv(4096), NAT_MODELDEF), served)
        assert [rb.name for rb in desc.rigid_bodies] == ["leader"]
    finally:
        client.close()
        server.close()


def test_a_4_1_frame_carries_each_data_size_and_decodes_as_the_4_0_one() -> None:
    samples = [PoseSample(0, 2.5, 2.51, 0.3, 0.2, 0.077, 1.1, True, 0.0005)]
    frames = [
        DataFrame.read_from_buffer(_payload(frame_of_data(7, samples, "y", v), NAT_FRAMEOFDATA), version)
        for v, version in (((4, 0), V4), ((4, 1), V41))
    ]
    for frame in frames:
        (body,) = frame.rigid_bodies
        assert frame.prefix.frame_number == 7 and body.tracking_valid and frame.suffix.timestamp == 2.5
    assert frames[0].rigid_bodies[0].pos == frames[1].rigid_bodies[0].pos
    assert len(frame_of_data(7, samples, "y", (4, 1))) - len(frame_of_data(7, samples, "y", (4, 0))) == 4 * 9 + 8


def test_a_group_that_does_not_come_back_is_refused_saying_how_to_add_a_route() -> None:
    """A sender whose datagrams leave by another interface than the one the group is joined on: its probe
    never comes back, as on a machine with no multicast route on loopback."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.connect(("192.0.2.1", 9))  # no datagram is sent: this only asks which address routes outwards
    outward = probe.getsockname()[0]
    probe.close()
    if outward.startswith("127."):
        pytest.skip("this machine has no interface besides loopback")
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(outward))
    try:
        with pytest.raises(MulticastUnavailable, match="ip route add 239.0.0.0/8 dev lo") as e:
            join_group(sender, DEFAULT_GROUP, HOST, timeout_s=0.2)
        assert "did not come back within 0.2 s" in str(e.value)
    finally:
        sender.close()
