"""``twin serve`` read by OptiTrack's own NatNet SDK 4.1 Python sample client (unmodified, in a subprocess:
``sdk_client.py``) and by the independent ``natnet`` package at the same time, in unicast and in
multicast on 127.0.0.1: both get the model definitions, every frame at the capture's 100 Hz (within 5 %
of wall time), every pose equal to ``mocap.parquet`` to float32, lost bodies with the valid bit cleared.
The SDK client asks for protocol 4.1 in its connect; the ``natnet`` package asks for none."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from natnet import NatNetClient
from natnet.version import Version

from twin.outputs.runlog import table_columns

from ..external import natnet_sdk_dir
from .conftest import HOST

ROOT = Path(__file__).resolve().parents[4]
GROUP = "239.255.42.99"
DURATION_S = 3.0
CAPTURE_HZ = 100.0


def _lab_scenario(folder: Path) -> Path:
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_exp1_infinity.yaml").read_text())
    raw.update(duration_s=DURATION_S, mocap={"dropout_enter_prob": 0.05})
    path = folder / "lab.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _sdk(sdk: Path, out: Path, natnet: dict, multicast: bool) -> subprocess.Popen:
    cmd = [sys.executable, str(Path(__file__).with_name("sdk_client.py")), str(sdk), str(out)]
    cmd += ["--command-port", str(natnet["command_port"]), "--data-port", str(natnet["data_port"])]
    cmd += ["--seconds", str(DURATION_S + 3)]
    if multicast:  # on Linux a socket bound to 127.0.0.1 receives no group datagrams: the SDK binds its local
        cmd += ["--multicast", GROUP, "--local", "0.0.0.0"]  # address, so it is given the wildcard one
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline() if proc.stdout else ""
    if "CONNECTED" not in line:
        _, err = proc.communicate(timeout=30)
        if multicast and "No such device" in err:
            pytest.skip("this machine has no route for multicast on its default interface (the SDK joins there)")
        raise AssertionError(f"the SDK client did not connect: {line}{err}")
    return proc


def _natnet(natnet: dict, multicast: bool) -> tuple[NatNetClient, list]:
    frames: list = []
    client = NatNetClient(
        server_ip_address=HOST,
        local_ip_address=HOST,
        multicast_address=GROUP,
        command_port=natnet["command_port"],
        data_port=natnet["data_port"],
        use_multicast=multicast,
    )
    client.on_data_frame_received_event.handlers.append(lambda f: frames.append((time.monotonic(), f)))
    client.connect(timeout=20)
    client.run_async()
    return client, frames


def _drive(port: int) -> None:
    """The leader's ground station: hello, then a slow forward duty at 20 Hz for the run."""
    link = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    link.sendto(np.array([0.0, 0.0]).tobytes(), (HOST, port))
    end = time.monotonic() + DURATION_S + 0.5
    while time.monotonic() < end:
        link.sendto(np.array([0.35, 0.3]).tobytes(), (HOST, port))
        time.sleep(0.05)
    link.close()


def _twin_pose(pos: list, rot: list) -> tuple[float, float, float, float]:
    """NatNet Y-up → the twin's Z-up: x = X, y = −Z, z = Y; ψ = 2 atan2(qy, qw)."""
    return pos[0], -pos[2], pos[1], 2.0 * math.atan2(rot[1], rot[3])


def _check_poses(mocap: dict, poses: list[tuple[list, list]], valid: list[bool]) -> None:
    assert len(poses) == len(mocap["t"]) and valid == list(mocap["valid"])
    assert (~mocap["valid"]).sum() >= 3  # some frames were lost: their bodies came with the bit cleared
    for k, (pos, rot) in enumerate(poses):
        if mocap["valid"][k]:
            x, y, z, yaw = _twin_pose(pos, rot)
            assert [np.float32(v) for v in (x, y, z)] == [np.float32(mocap[a][k]) for a in ("x", "y", "z")]
            assert abs(math.remainder(yaw - mocap["yaw"][k], 2 * math.pi)) < 1e-6


def _rate(walls: list[float]) -> float:
    return (len(walls) - 1) / (walls[-1] - walls[0])


@pytest.mark.parametrize("multicast", [False, True], ids=["unicast", "multicast"])
def test_the_sdk_client_and_natnet_read_every_frame_at_100_hz(tmp_path: Path, serve, multicast: bool) -> None:
    sdk = natnet_sdk_dir()
    args = [str(_lab_scenario(tmp_path)), "--external", "leader"]
    served = serve(*args, *(["--multicast", "--natnet-version", "4.1"] if multicast else []))
    natnet = served.ready["natnet"]
    assert natnet.get("multicast") == (GROUP if multicast else None)
    proc = _sdk(sdk, tmp_path / "sdk.json", natnet, multicast)
    client, frames = _natnet(natnet, multicast)
    info = client.server_info
    # unicast: each client is served what it asked for (the SDK: 4.1, natnet: none, so 4.0); multicast:
    # one stream, 4.1 here, said to every client
    assert info.nat_net_protocol_version == (Version(4, 1) if multicast else Version(4, 0))
    driver = threading.Thread(target=_drive, args=(served.robot_port("leader"),))
    driver.start()
    code, _, err = served.finish()
    driver.join()
    client.stop_async()
    client.shutdown()
    assert code == 0, err
    _, sdk_err = proc.communicate(timeout=30)
    got = json.loads((tmp_path / "sdk.json").read_text())
    assert got["connected"] and not got["errors"] and "Traceback" not in sdk_err, sdk_err
    assert got["application"] == "QGV digital twin" and got["natnet_version"] == [4, 1, 0, 0]
    assert got["model_ids"] == [1] and "leader" in got["model_names"][0]
    mocap = table_columns(_run_dir(tmp_path), "mocap", "leader")
    sdk_frames = got["frames"]
    assert [f["frame"] for f in sdk_frames] == list(range(len(mocap["t"])))
    assert [f["timestamp"] for f in sdk_frames] == list(mocap["t_capture"])
    _check_poses(mocap, [tuple(f["bodies"][0][1:]) for f in sdk_frames], got["valid"])
    assert _rate([f["wall"] for f in sdk_frames]) == pytest.approx(CAPTURE_HZ, rel=0.05)
    bodies = [f.rigid_bodies[0] for _, f in frames]
    _check_poses(mocap, [(list(b.pos), list(b.rot)) for b in bodies], [b.tracking_valid for b in bodies])
    assert _rate([w for w, _ in frames]) == pytest.approx(CAPTURE_HZ, rel=0.05)


def _run_dir(tmp_path: Path) -> Path:
    (run,) = (tmp_path / "served").iterdir()
    return run
