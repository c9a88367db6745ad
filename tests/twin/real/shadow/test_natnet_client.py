"""The shadow's NatNet client against a real Motive's packets (``tests/data/real/natnet``, NatNet 3.0,
multicast) and against ``twin serve``'s frame layout, Y-up and Z-up."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from twin.real.serve.natnet import natnet_pose
from twin.real.shadow.natnet_client import NatNetSource, twin_pose

from .conftest import HOST, MOTIVE_GROUP

# SampleClient's view of the recorded frame (test_data/raw/SampleClient_output.txt of mje-nz/python_natnet)
POSITION = (0.1744466, 1.4471314, -0.7343040)
QUATERNION = (-0.05459423, 0.5099482, 0.04370357, -0.8573577)


def test_a_real_motive_stream_is_joined_and_its_rigid_body_named_and_decoded(motive) -> None:
    source = NatNetSource(HOST, motive.port, ["RaceQuad"], HOST, "y")
    try:
        source.connect(3.0)
        # the server says it multicasts: a unicast client would get nothing, so its group is joined
        assert source.info["multicast_joined"] == MOTIVE_GROUP and source.info["rigid_bodies"] == {"RaceQuad": 2}
        assert source.info["application"] == "Motive" and source.info["clock_hz"] == 3312787
        motive.send_frame("mocapframe_packet_v3.bin")
        motive.send_frame("mocapframe_packet_occluded_v3.bin")  # another session's: rigid body 7, not named
        frames = []
        deadline = time.monotonic() + 3
        while len(frames) < 2 and time.monotonic() < deadline:
            frames += source.read()
            time.sleep(0.01)
    finally:
        source.close()
    frame, other = frames
    assert frame.number == 162734 and frame.timestamp == pytest.approx(1356.117, abs=1e-3)
    assert frame.latency_s == pytest.approx(5.50e-3, abs=0.01e-3)  # SampleClient's "system latency"
    (body,) = frame.bodies
    assert (body.x, body.y, body.z) == pytest.approx((POSITION[0], -POSITION[2], POSITION[1]), abs=1e-6)
    # the heading of the body's x axis on the floor, Motive's X–Z plane (twin y = −Z), by scipy
    axis = Rotation.from_quat(QUATERNION).apply([1.0, 0.0, 0.0])
    assert body.yaw == pytest.approx(math.atan2(-axis[2], axis[0]), abs=1e-6)
    assert body.valid and body.mean_error_m == pytest.approx(0.0005152203)
    assert other.number == 269007 and other.bodies == []


@pytest.mark.parametrize("up", ["y", "z"])
def test_poses_read_back_as_twin_serve_sends_them(up: str) -> None:
    for x, y, z, yaw in np.random.default_rng(5).uniform(-3, 3, (50, 4)):
        out = twin_pose(*np.split(np.array(natnet_pose(x, y, z, yaw, up)), [3]), up)  # type: ignore[arg-type]
        assert out[:3] == pytest.approx((x, y, z)) and math.remainder(out[3] - yaw, 2 * math.pi) == pytest.approx(
            0, abs=1e-9
        )
