"""The shadow's proxy process on 127.0.0.1: every datagram forwarded unchanged both ways and copied, strangers
kept out of the link, quiet peers survived."""

from __future__ import annotations

import math
import random
import socket
import struct
import threading
import time

import pytest

from twin.real.shadow.links import Copy, ProxyProcess
from twin.real.shadow.proxy import TO_ROBOT, TO_STATION, ProxySpec, parse_proxy

HOST = "127.0.0.1"
SIZES = (0, 1, 15, 16, 17, 48, 1472, 9000, 65507)


def _socket(port: int = 0) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    s.bind((HOST, port))
    s.settimeout(5)
    return s


class Robot:
    """Answers each datagram with its bytes reversed (so an answer is not its question)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock, self.received = sock, []
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        self.sock.settimeout(1.0)
        while True:
            try:
                data, addr = self.sock.recvfrom(1 << 16)
            except TimeoutError:
                return
            except OSError:
                return
            self.received.append(data)
            self.sock.sendto(data[::-1], addr)


def _copies(proxy: ProxyProcess, until_n: int) -> list[Copy]:
    out: list[Copy] = []
    deadline = time.monotonic() + 5
    while len(out) < until_n and time.monotonic() < deadline:
        out += proxy.read()
        time.sleep(0.01)
    return out


def test_every_datagram_goes_through_unchanged_both_ways_and_is_copied() -> None:
    robot = Robot(_socket())
    proxy = ProxyProcess([ProxySpec("leader", HOST, 0, HOST, robot.sock.getsockname()[1])])
    try:
        station = _socket()
        rng = random.Random(3)
        sent = [rng.randbytes(n) for n in SIZES] + [struct.pack("<2d", 0.2, -0.3)]
        answers = []
        for payload in sent:
            station.sendto(payload, (HOST, proxy.bound[0]["listen_port"]))
            answers.append(station.recvfrom(1 << 16)[0])
        assert robot.received == sent and answers == [p[::-1] for p in sent]
        copies = _copies(proxy, 2 * len(sent))
    finally:
        copies_at_end = proxy.close()
    copies += copies_at_end
    down = [c for c in copies if c.direction == TO_ROBOT]
    up = [c for c in copies if c.direction == TO_STATION]
    assert [c.payload for c in down] == sent and [c.payload for c in up] == answers
    assert all(c.sent_ns and math.isfinite(c.delay_us) and 0 < c.delay_us < 1e6 for c in copies)
    command = [len(p) == 16 and all(map(math.isfinite, struct.unpack("<2d", p))) for p in sent]
    assert [c.decoded() is not None for c in down] == command and command[-1]
    assert (
        proxy.counts["leader"]["to_robot"]["forwarded"]
        == len(sent)
        == proxy.counts["leader"]["to_station"]["forwarded"]
    )


def test_a_stranger_is_kept_out_and_a_quiet_robot_stops_nothing() -> None:
    """Datagrams to a robot that is not listening yet are forwarded into the void, a stranger writing to
    the robot-side port is counted and not forwarded, and once the robot listens the link works."""
    probe = _socket()
    robot_port = probe.getsockname()[1]
    probe.close()
    proxy = ProxyProcess([ProxySpec("leader", HOST, 0, HOST, robot_port)])
    station = _socket()
    listen = (HOST, proxy.bound[0]["listen_port"])
    try:
        for _ in range(5):
            station.sendto(b"\x00" * 16, listen)  # nobody at the robot's port
        time.sleep(0.2)
        stranger = _socket()
        stranger.sendto(b"not the robot", (HOST, proxy.bound[0]["up_port"]))
        robot = Robot(_socket(robot_port))
        station.sendto(b"\x01" * 16, listen)
        assert station.recvfrom(64)[0] == b"\x01" * 16 and robot.received == [b"\x01" * 16]
        station.settimeout(0.3)
        with pytest.raises(TimeoutError):  # nothing of the stranger's reached the station
            station.recvfrom(64)
    finally:
        proxy.close()
    counts = proxy.counts["leader"]
    assert counts["to_robot"]["forwarded"] == 6 and counts["to_station"] == {**counts["to_station"], "stranger": 1}
    assert counts["to_station"]["forwarded"] == 1


def test_proxy_specs_are_parsed() -> None:
    assert parse_proxy("f1=18001:10.0.0.7:18000", HOST) == ProxySpec("f1", HOST, 18001, "10.0.0.7", 18000)
    with pytest.raises(ValueError, match="LISTEN_PORT '70000' is not a port"):
        parse_proxy("f1=70000:10.0.0.7:18000", HOST)
