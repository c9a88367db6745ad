"""``twin serve`` end to end on 127.0.0.1: the NatNet stream read by the independent ``natnet`` client, PWM
over UDP, lock-step and real time, the watchdog, and datagrams no robot should ever act on."""

from __future__ import annotations

import json
import math
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from natnet import NatNetClient

from twin.cli import EXIT_INVALID, main
from twin.outputs.runlog import read_events, table_columns
from twin.real.serve.command_link import hostile_burst
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

from .conftest import HOST

ROOT = Path(__file__).resolve().parents[4]
COMMAND, TELEMETRY = struct.Struct("<2d"), struct.Struct("<6d")


def _lab_scenario(folder: Path, duration_s: float) -> Path:
    """The lab's ∞ run with many short dropouts (5 % of frames enter one), so that some frames are lost."""
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_exp1_infinity.yaml").read_text())
    raw.update(duration_s=duration_s, mocap={"dropout_enter_prob": 0.05})
    path = folder / "lab.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _client(port: int) -> tuple[NatNetClient, list]:
    frames: list = []
    client = NatNetClient(server_ip_address=HOST, local_ip_address=HOST, command_port=port, use_multicast=False)
    client.on_data_frame_received_event.handlers.append(frames.append)
    client.connect(timeout=20)
    return client, frames


def _link() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.settimeout(20)
    return s


def _lockstep_client(served, periods: int, duty: float) -> None:
    """A lock-step ground station for the leader: hello, then ``periods`` commands of ``duty`` on both
    wheels, each answering the telemetry that opens its period; then silence."""
    link, robot = _link(), (HOST, served.robot_port("leader"))
    link.sendto(COMMAND.pack(0.0, 0.0), robot)
    for _ in range(periods):
        link.recvfrom(64)
        link.sendto(COMMAND.pack(duty, duty), robot)


def test_lockstep_commands_over_udp_move_the_robot_as_in_process_and_the_poses_are_the_logged_ones(
    tmp_path: Path, serve
) -> None:
    """The duties of an in-process run, replayed period by period over UDP, give the same path (1e-9 m);
    every NatNet pose equals the run's own OptiTrack sample to float32, and lost frames arrive lost."""
    path = _lab_scenario(tmp_path, 6.0)
    scn, p = load_scenario(str(path))
    reference = run_scenario(scn, p, tmp_path / "inproc", plots=False).run_dir
    duties = table_columns(reference, "control", "leader")
    served = serve(str(path), "--external", "leader", "--clock", "lockstep")
    client, frames = _client(served.natnet_port)
    link, robot = _link(), (HOST, served.robot_port("leader"))
    link.sendto(COMMAND.pack(0.0, 0.0), robot)  # hello: names the peer
    telemetry_t = []
    for k in range(len(duties["t"])):
        telemetry = TELEMETRY.unpack(link.recvfrom(64)[0])
        telemetry_t.append(telemetry[0])
        client.update_sync()  # the period's frames are in before its telemetry
        link.sendto(COMMAND.pack(duties["duty_left"][k], duties["duty_right"][k]), robot)
    code, _, err = served.finish()
    assert code == 0, err
    client.update_sync()  # the frames of the run's last period, sent after the last command
    client.shutdown()
    run_dir = tmp_path / "served" / scn.id
    assert telemetry_t == pytest.approx(list(duties["t"]), abs=1e-12)
    a, b = table_columns(reference, "truth", "leader"), table_columns(run_dir, "truth", "leader")
    assert np.max(np.hypot(a["x"] - b["x"], a["y"] - b["y"])) < 1e-9
    mocap = table_columns(run_dir, "mocap", "leader")
    assert len(frames) == len(mocap["t"]) and (~mocap["valid"]).sum() >= 5
    for frame, k in zip(frames, range(len(frames))):
        body = frame.rigid_bodies[0]
        assert frame.suffix.timestamp == mocap["t_capture"][k] and body.tracking_valid == bool(mocap["valid"][k])
        if body.tracking_valid:
            x, y, z = body.pos[0], -body.pos[2], body.pos[1]
            assert np.float32(x) == np.float32(mocap["x"][k]) and np.float32(y) == np.float32(mocap["y"][k])
            assert np.float32(z) == np.float32(mocap["z"][k])
            yaw = 2.0 * math.atan2(body.rot[1], body.rot[3])
            assert abs(math.remainder(yaw - mocap["yaw"][k], 2 * math.pi)) < 1e-6
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["commands_missed"] == 0 and m["command_datagrams_accepted.leader"] == len(duties["t"]) + 1


def _example(served, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "examples" / "ground_station.py"), *args]
    cmd += ["--natnet-port", str(served.natnet_port), "--robot-port", str(served.robot_port("leader"))]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)


def test_the_example_ground_station_tracks_in_lockstep_as_the_in_process_station(tmp_path: Path, serve) -> None:
    scn, p = load_scenario("ch3_sim1_infinity", {"duration_s": 12.0})
    inproc = run_scenario(scn, p, tmp_path / "inproc", plots=False).metrics["tracking_rmse_m"]
    served = serve("ch3_sim1_infinity", "--external", "leader", "--clock", "lockstep", "--duration", "12")
    ran = _example(served, "ch3_sim1_infinity", "--robot", "leader", "--clock", "lockstep", "--duration", "12")
    assert ran.returncode == 0, ran.stderr
    code, _, err = served.finish()
    assert code == 0, err
    m = json.loads((tmp_path / "served" / "ch3_sim1_infinity" / "metrics.json").read_text())
    assert m["tracking_rmse_m"] == pytest.approx(inproc, rel=0.10) and m["commands_missed"] == 0


def test_the_example_ground_station_holds_20_hz_in_real_time(tmp_path: Path, serve) -> None:
    served = serve("ch3_exp1_infinity", "--external", "leader", "--duration", "4")
    ran = _example(served, "ch3_exp1_infinity", "--robot", "leader", "--duration", "4", "--timeout", "2")
    assert ran.returncode == 0, ran.stderr
    code, _, err = served.finish()
    assert code == 0, err
    m = json.loads((tmp_path / "served" / "ch3_exp1_infinity" / "metrics.json").read_text())
    assert m["command_rate_hz.leader"] == pytest.approx(20.0, rel=0.1)
    assert m["serve_lag_s_mean"] >= 0.0 and m["status"] == "ok" and "watchdog_stop" not in _types(tmp_path)


def _types(tmp_path: Path) -> set[str]:
    return {e["type"] for e in read_events(tmp_path / "served" / "ch3_exp1_infinity")}


def test_the_watchdog_stops_the_robot_when_its_ground_station_goes_silent(tmp_path: Path, serve) -> None:
    served = serve("ch3_exp1_infinity", "--external", "leader", "--duration", "3", "--watchdog", "0.3")
    link, robot = _link(), (HOST, served.robot_port("leader"))
    link.sendto(COMMAND.pack(0.0, 0.0), robot)
    link.recvfrom(64)
    for _ in range(20):  # 1 s of commands at 20 Hz, then silence
        link.sendto(COMMAND.pack(0.5, 0.5), robot)
        time.sleep(0.05)
    code, _, err = served.finish()
    assert code == 0, err
    run_dir = tmp_path / "served" / "ch3_exp1_infinity"
    stops = [e for e in read_events(run_dir) if e["type"] == "watchdog_stop"]
    commands = table_columns(run_dir, "commands", "leader")
    delay = yaml.safe_load((run_dir / "scenario.yaml").read_text())["radio"]["delay_s"]
    # the last command reached the robot over the lab's radio (its delay; a lost packet makes it an earlier one)
    assert len(stops) == 1 and commands["t"][-1] - 0.1 < stops[0]["last_command_s"] - delay <= commands["t"][-1]
    assert stops[0]["t"] - stops[0]["last_command_s"] == pytest.approx(0.3, abs=1e-9)
    motors = table_columns(run_dir, "motors", "leader")
    assert np.all(motors["volts_left"][motors["t"] > stops[0]["t"]] == 0.0)
    truth = table_columns(run_dir, "truth", "leader")
    assert abs(truth["v"][-1]) < 0.02


def test_ten_thousand_bad_and_random_datagrams_are_counted_and_none_stops_the_server(tmp_path: Path, serve) -> None:
    """Random lengths (0–40 bytes) and contents, NaN and ±inf duties, duties beyond ±1 and a peer from
    127.0.0.2: every datagram is accounted for (accepted, dropped by reason, or dropped by the kernel),
    the run completes and its logs have every frame."""
    served = serve("ch3_exp1_infinity", "--external", "leader", "--duration", "3")
    link, robot = _link(), (HOST, served.robot_port("leader"))
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger.bind(("127.0.0.2", 0))
    link.sendto(COMMAND.pack(0.0, 0.0), robot)
    link.recvfrom(64)
    sent = {"stranger": 0, "other": 0}
    for from_stranger, payload in hostile_burst(10_000):
        (stranger if from_stranger else link).sendto(payload, robot)
        sent["stranger" if from_stranger else "other"] += 1
    time.sleep(0.3)
    link.sendto(COMMAND.pack(0.0, 0.0), robot)  # the last word: the robot stops; carries the kernel's count
    code, _, err = served.finish()
    assert code == 0, err
    run_dir = tmp_path / "served" / "ch3_exp1_infinity"
    m = json.loads((run_dir / "metrics.json").read_text())
    counts = {k.split(".")[0].removeprefix("command_datagrams_"): v for k, v in m.items() if "datagrams" in k}
    dropped = counts["short"] + counts["oversized"] + counts["non_finite"] + counts["unknown_peer"]
    assert counts["accepted"] + dropped + counts["kernel_dropped"] == 10_000 + 2
    assert counts["unknown_peer"] <= sent["stranger"] and counts["non_finite"] >= 1 and counts["clipped"] >= 1
    assert m["status"] == "ok" and len(table_columns(run_dir, "truth", "leader")["t"]) == 301
    received = table_columns(run_dir, "commands", "leader")
    assert len(received["t"]) == counts["accepted"] - 1  # every accepted command but the hello is logged
    assert np.all(np.abs(table_columns(run_dir, "motors", "leader")["duty_left"]) <= 1.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["ch3_sim1_infinity"], "no robot has controller type 'external'"),
        (["ch3_sim1_infinity", "--external", "nobody"], "--external: value 'nobody'"),
        (["ch4_sim2_hungarian", "--external", "leader"], "robots.1.controller.leader: 'leader' is driven by an ext"),
    ],
)
def test_serving_without_a_servable_robot_is_bad_input(tmp_path: Path, capsys, args, message) -> None:
    assert main(["serve", *args, "--out", str(tmp_path / "runs"), "--command-port", "0"]) == EXIT_INVALID
    assert message in capsys.readouterr().err and not (tmp_path / "runs").exists()


def test_twin_run_refuses_an_external_robot(tmp_path: Path, capsys) -> None:
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_sim1_infinity.yaml").read_text())
    raw["robots"][0]["controller"] = {"type": "external"}
    path = tmp_path / "ext.yaml"
    path.write_text(yaml.safe_dump(raw))
    assert main(["run", str(path), "--out", str(tmp_path / "runs")]) == EXIT_INVALID
    assert "robots.0.controller.type: value 'external'" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_the_live_view_streams_every_optitrack_sample_to_a_foxglove_client(tmp_path: Path, serve) -> None:
    """A Foxglove WebSocket client subscribed before the run starts gets one PoseInFrame per sample,
    stamped with its arrival time (ns of simulated time)."""
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    served = serve(
        "ch3_sim1_infinity", "--external", "leader", "--clock", "lockstep", "--duration", "1", "--foxglove", "0"
    )
    port = served.ready["foxglove"]["port"]
    with connect(f"ws://{HOST}:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=20) as ws:
        channels = {}
        while "/optitrack/leader" not in channels:
            message = json.loads(ws.recv(timeout=20))
            if message["op"] == "advertise":
                channels.update({c["topic"]: c for c in message["channels"]})
        assert {"/tf", "/duty/leader", "/telemetry/leader"} <= set(channels)
        assert channels["/optitrack/leader"]["schemaName"] == "foxglove.PoseInFrame"
        subscribe = [{"id": 1, "channelId": channels["/optitrack/leader"]["id"]}]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subscribe}))
        time.sleep(0.5)  # the subscription is in before the run starts
        _lockstep_client(served, 20, 0.2)
        code, _, err = served.finish()
        assert code == 0, err
        stamps = []
        while True:
            try:
                data = ws.recv(timeout=2)
            except (TimeoutError, ConnectionClosed):  # the server stops with the run
                break
            if isinstance(data, bytes) and data[0] == 0x01:  # message data: op, subscription, log time, payload
                assert struct.unpack_from("<I", data, 1)[0] == 1
                stamps.append(struct.unpack_from("<Q", data, 5)[0])
    mocap = table_columns(tmp_path / "served" / "ch3_sim1_infinity", "mocap", "leader")
    assert stamps == [round(t * 1e9) for t in mocap["t"][mocap["valid"]]]


def test_no_ground_station_within_the_connect_timeout_fails_the_run_with_its_logs(tmp_path: Path, capsys) -> None:
    args = ["serve", "ch3_sim1_infinity", "--external", "leader", "--connect-timeout", "0.5", "--command-port", "0"]
    args += ["--natnet-command-port", "0", "--natnet-data-port", "0", "--out", str(tmp_path)]
    assert main(args) == 1
    (failed,) = [e for e in read_events(tmp_path / "ch3_sim1_infinity") if e["type"] == "run_failed"]
    assert failed["robot"] == "leader" and "no ground station within 0.5 s" in failed["reason"]
    assert "no ground station" in capsys.readouterr().err


def test_lockstep_goes_on_without_a_late_command_and_the_watchdog_stops_the_robot(tmp_path: Path, serve) -> None:
    """A client that says hello, commands 10 periods and falls silent: each later period waits --wait, keeps
    the last command (counted) and the firmware watchdog stops the robot 0.3 s after the last one arrived."""
    args = ("--external", "leader", "--clock", "lockstep", "--duration", "2", "--wait", "0.1", "--watchdog", "0.3")
    served = serve("ch3_sim1_infinity", *args)
    _lockstep_client(served, 10, 0.4)
    code, _, err = served.finish()
    assert code == 0, err
    run_dir = tmp_path / "served" / "ch3_sim1_infinity"
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["commands_missed"] == 30  # 40 periods of 2 s, the first 10 commanded
    (stop,) = [e for e in read_events(run_dir) if e["type"] == "watchdog_stop"]
    assert stop["last_command_s"] == pytest.approx(0.45) and stop["t"] == pytest.approx(0.75)
