"""The "real lab" of the shadow's tests, on 127.0.0.1 with free ports: ``twin serve`` of the lab's ∞ run on a
worn robot (``tests/data/shadow/worn_lab.yaml``: the hidden hardware of ``tests/twin/real/test_identify.py``,
battery 11.5 V with 0.08 Ω, 12.6 kg, gear efficiency 0.86, wheel Coulomb friction 0.03 N·m), the example
ground station, and ``twin shadow`` between them."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from ..ready import Ready

ROOT = Path(__file__).resolve().parents[4]
HOST = "127.0.0.1"
DATA = ROOT / "tests" / "data" / "shadow"
CALIBRATION = DATA / "calibration.yaml"
"""The worn robot's true hardware as a twin identify file, with intervals."""
FITTED = yaml.safe_load(CALIBRATION.read_text())["robots"]["leader"]["fitted"]


def worn_lab(folder: Path, fault_at_s: float | None = None, seed: int = 0) -> Path:
    """The lab's ∞ on the worn robot (``tests/data/shadow/worn_lab.yaml``); with ``fault_at_s``, its right
    motor loses 50 % of its effectiveness then."""
    raw: dict[str, Any] = {"base": str(DATA / "worn_lab.yaml"), "seed": seed}
    if fault_at_s is not None:
        raw["faults"] = [
            {"robot": "leader", "wheel": "right", "t_s": fault_at_s, "kind": "loss_of_effectiveness", "gamma": 0.5}
        ]
    path = folder / f"worn_lab_{seed}_{fault_at_s}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def serve(scenario: Path, out: Path, duration_s: float) -> Ready:
    ports = ["--natnet-command-port", "0", "--natnet-data-port", "0", "--command-port", "0"]
    return Ready(
        ["serve", str(scenario), "--external", "leader", "--duration", str(duration_s), "--out", str(out), *ports]
    )


def shadow(out: Path, natnet_port: int, robot_port: int, *extra: str) -> Ready:
    proxy = f"leader=0:{HOST}:{robot_port}"
    return Ready(
        [
            "shadow",
            "ch3_exp1_infinity",
            "--natnet",
            f"{HOST}:{natnet_port}",
            "--proxy",
            proxy,
            "--out",
            str(out),
            *extra,
        ]
    )


def ground_station(scenario: Path, natnet_port: int, robot_port: int, duration_s: float) -> subprocess.CompletedProcess:
    """The example ground station, unchanged but for the port it sends to."""
    cmd = [sys.executable, str(ROOT / "examples" / "ground_station.py"), str(scenario), "--robot", "leader"]
    cmd += ["--duration", str(duration_s), "--natnet-port", str(natnet_port), "--robot-port", str(robot_port)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=240)


@pytest.fixture
def started() -> Iterator[list[Ready]]:
    """Processes a test starts: killed at its end if still running."""
    procs: list[Ready] = []
    yield procs
    for p in procs:
        if p.proc.poll() is None:
            p.proc.kill()
            p.proc.wait(10)


MOTIVE = ROOT / "tests" / "data" / "real" / "natnet"  # packets of a real Motive 2.1 (SOURCE.md there)
MOTIVE_GROUP = "239.255.42.99"


class RecordedMotive:
    """A NatNet server that answers with a real Motive's recorded packets: its server info (with the data
    port changed to a free one, so that tests do not take Motive's 1511) and model definitions; frames go
    to its multicast group, as that Motive sent them."""

    def __init__(self) -> None:
        import struct
        import threading

        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind((MOTIVE_GROUP, 0))
        self.data_port = probe.getsockname()[1]
        probe.close()
        info = (MOTIVE / "serverinfo_packet_v3.bin").read_bytes()
        at = 4 + 256 + 4 + 4 + 8  # header, name, versions, clock frequency: then the data port (uint16)
        self.info = info[:at] + struct.pack("<H", self.data_port) + info[at + 2 :]
        self.modeldef = (MOTIVE / "modeldef_packet_v3.bin").read_bytes()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((HOST, 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self._stop = False
        self._thread = threading.Thread(target=self._answer, daemon=True)
        self._thread.start()

    def _answer(self) -> None:
        while not self._stop:
            try:
                data, addr = self.sock.recvfrom(4096)
            except (TimeoutError, OSError):
                continue
            message = int.from_bytes(data[:2], "little")
            if message == 0:
                self.sock.sendto(self.info, addr)
            elif message == 4:
                self.sock.sendto(self.modeldef, addr)

    def send_frame(self, name: str) -> None:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(HOST))
        tx.sendto((MOTIVE / name).read_bytes(), (MOTIVE_GROUP, self.data_port))
        tx.close()

    def close(self) -> None:
        self._stop = True
        self._thread.join(2)
        self.sock.close()


@pytest.fixture
def motive() -> Iterator[RecordedMotive]:
    server = RecordedMotive()
    yield server
    server.close()


class LiveClient:
    """On a Foxglove WebSocket connection (the ``websockets`` package's client), subscribe to ``topics`` and
    keep every message (topic, log time [ns], payload bytes) until the server closes."""

    def __init__(self, ws: Any, topics: tuple[str, ...]) -> None:
        import threading

        self.messages: list[tuple[str, int, bytes]] = []
        self.ws = ws
        channels: dict[str, Any] = {}
        while not set(topics) <= set(channels):
            message = json.loads(self.ws.recv(timeout=20))
            if message["op"] == "advertise":
                channels.update({c["topic"]: c for c in message["channels"]})
        self.schemas = {t: channels[t]["schemaName"] or channels[t]["encoding"] for t in topics}
        self._topic = dict(enumerate(topics, start=1))
        subscribe = [{"id": i, "channelId": channels[t]["id"]} for i, t in self._topic.items()]
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subscribe}))
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        import struct

        from websockets.exceptions import ConnectionClosed

        while True:
            try:
                data = self.ws.recv(timeout=60)
            except (TimeoutError, ConnectionClosed):
                return
            if isinstance(data, bytes) and data[0] == 0x01:  # message data: op, subscription, log time, payload
                sub, ns = struct.unpack_from("<IQ", data, 1)
                self.messages.append((self._topic[sub], ns, data[13:]))

    def join(self) -> list[tuple[str, int, bytes]]:
        self._thread.join(30)
        return self.messages
