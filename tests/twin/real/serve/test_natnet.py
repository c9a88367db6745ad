"""The NatNet packets the twin serves, read back by the independent ``natnet`` client package."""

from __future__ import annotations

import math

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
    NAT_FRAMEOFDATA,
    NAT_MODELDEF,
    NAT_SERVERINFO,
    frame_of_data,
    model_definitions,
    natnet_pose,
    server_info,
)

V4 = Version(4, 0)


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
