"""What goes through ``twin shadow``'s proxy between a station and ``twin serve``: malformed datagrams are
forwarded and counted, a burst of 10 000 loses none, quiet peers stop nothing, and the shadow stops at its
``--duration`` (~15–20 s of wall time)."""

from __future__ import annotations

import json
import math
import socket
import struct
import time
from pathlib import Path

from twin.real.serve.command_link import hostile_burst

from .conftest import HOST, serve, shadow, worn_lab

COMMAND = struct.Struct("<2d")
MALFORMED = [b"", b"\x00" * 15, b"\x00" * 17, COMMAND.pack(math.nan, 0.0), COMMAND.pack(0.0, -math.inf), b"x" * 1000]


def _well_formed(payload: bytes) -> bool:
    return len(payload) == COMMAND.size and all(math.isfinite(v) for v in COMMAND.unpack(payload))


def _drain(sock: socket.socket, quiet_s: float) -> int:
    """Replies received until none came for ``quiet_s``."""
    n = 0
    sock.settimeout(quiet_s)
    try:
        while True:
            sock.recvfrom(64)
            n += 1
    except TimeoutError:
        return n


def test_malformed_and_a_burst_of_10000_are_forwarded_counted_and_lose_nothing(tmp_path: Path, started) -> None:
    served = serve(worn_lab(tmp_path), tmp_path / "served", 4)
    started.append(served)
    natnet, robot = served.ready["natnet"]["command_port"], served.ready["robots"]["leader"]["port"]
    shadowed = shadow(tmp_path / "shadow", natnet, robot, "--duration", "10")  # it stops by itself
    started.append(shadowed)
    proxy = (HOST, shadowed.ready["proxies"]["leader"]["port"])
    station = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    station.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    sent = [COMMAND.pack(0.0, 0.0), *MALFORMED, COMMAND.pack(3.0, -3.0)]  # a hello, then bad input and a clipped duty
    for payload in sent:
        station.sendto(payload, proxy)
    replies = _drain(station, 1.0)  # and a quiet station: a second without a datagram
    burst = [payload for _, payload in hostile_burst(10_000)]
    for payload in burst:
        station.sendto(payload, proxy)
    sent += burst + [COMMAND.pack(0.0, 0.0)]
    time.sleep(0.5)
    station.sendto(sent[-1], proxy)
    replies += _drain(station, 1.0)
    assert served.finish()[0] == 0
    late = [COMMAND.pack(0.1, 0.1)] * 50  # the robot is gone (its port closed): the proxy goes on
    for payload in late:
        station.sendto(payload, proxy)
    time.sleep(0.3)
    code, _, err = shadowed.finish()
    assert code == 0, err
    m = json.loads((tmp_path / "shadow" / "ch3_exp1_infinity" / "metrics.json").read_text())
    sm = json.loads((tmp_path / "served" / "worn_lab" / "metrics.json").read_text())
    good = sum(map(_well_formed, sent))
    assert (
        m["proxy_forwarded_to_robot.leader"] == len(sent) + len(late) and m["proxy_kernel_dropped_to_robot.leader"] == 0
    )
    assert m["proxy_malformed_to_robot.leader"] == len(sent) - good
    # what the robot counted is what the proxy forwarded while it listened: nothing lost, nothing added
    counts = {k.split(".")[0].removeprefix("command_datagrams_"): v for k, v in sm.items() if "datagrams" in k}
    assert counts["kernel_dropped"] == 0 and counts["accepted"] == good
    assert counts["accepted"] + counts["short"] + counts["oversized"] + counts["non_finite"] == len(sent)
    # every command the robot accepted was answered, and every answer reached the station, and so did the end
    # of the run (the server's one empty datagram when it finished, docs/serve.md)
    assert counts["accepted"] == replies and m["proxy_forwarded_to_station.leader"] == replies + 1
    assert m["proxy_malformed_to_station.leader"] == 0  # the end of the run is not a malformed reply
