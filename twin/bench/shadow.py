"""``twin bench``'s shadow figures (``twin shadow``, ``docs/shadow.md``): what its proxy adds and what a
prediction costs.

- ``shadow_direct_rtt_us_median``, ``shadow_proxy_rtt_us_median``: round trips [µs] of a 16-byte command
  to a UDP echo on 127.0.0.1 (another process), sent directly and through the shadow's proxy process,
  interleaved; ``shadow_proxy_added_rtt_us_median`` their difference (two forwards);
- ``shadow_proxy_delay_us_median`` / ``_p99``: the proxy's own measure of those datagrams, kernel receipt
  to forwarded;
- ``shadow_prediction_ms``: one 1 s prediction of the lab's robot (median of ``repeats``), and
  ``shadow_prediction_rtf``, the horizon over it: how many robots one core predicts in real time is
  that over 5 (a prediction every 0.2 s).
"""

from __future__ import annotations

import socket
import struct
import subprocess
import sys
import time

import numpy as np

from twin.real.shadow.links import ProxyProcess
from twin.real.shadow.predictor import RobotTwin, Start
from twin.real.shadow.proxy import ProxySpec
from twin.scenario import HardwareCfg

HOST = "127.0.0.1"
ECHO = (
    "import socket,sys\ns=socket.socket(socket.AF_INET,socket.SOCK_DGRAM);s.bind(('127.0.0.1',0))\n"
    "print(s.getsockname()[1],flush=True)\nwhile True:\n d,a=s.recvfrom(64)\n if not d: break\n s.sendto(d,a)\n"
)


def _rtt_us(sock: socket.socket, addr: tuple[str, int], payload: bytes) -> float:
    start = time.perf_counter()
    sock.sendto(payload, addr)
    sock.recvfrom(64)
    return (time.perf_counter() - start) * 1e6


def proxy_figures(n: int = 1000) -> dict[str, float]:
    echo = subprocess.Popen([sys.executable, "-c", ECHO], stdout=subprocess.PIPE, text=True)
    assert echo.stdout is not None
    robot = (HOST, int(echo.stdout.readline()))
    proxy = ProxyProcess([ProxySpec("leader", HOST, 0, *robot)])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(5)
    via = (HOST, int(str(proxy.bound[0]["listen_port"])))
    payload = struct.pack("<2d", 0.1, 0.2)
    try:
        direct, proxied = [], []
        for _ in range(n):
            direct.append(_rtt_us(sock, robot, payload))
            proxied.append(_rtt_us(sock, via, payload))
    finally:
        copies = proxy.read() + proxy.close()
        sock.sendto(b"", robot)
        echo.wait(10)
    delays = np.array([c.delay_us for c in copies])
    return {
        "shadow_direct_rtt_us_median": float(np.median(direct)),
        "shadow_proxy_rtt_us_median": float(np.median(proxied)),
        "shadow_proxy_added_rtt_us_median": float(np.median(proxied) - np.median(direct)),
        "shadow_proxy_delay_us_median": float(np.median(delays)),
        "shadow_proxy_delay_us_p99": float(np.percentile(delays, 99)),
    }


def prediction_figures(repeats: int = 20) -> dict[str, float]:
    twin = RobotTwin(HardwareCfg(battery_internal_resistance_ohm=0.08), "lab", 0.01, 0.02)
    start = Start(0.0, (0.0, 0.0, 0.3), np.array([4.0, 4.5]), 11.5, np.array([0.30, 0.33]))
    commands = [(0.05 * k, np.array([0.30, 0.33 + 0.002 * k])) for k in range(20)]
    twin.predict(start, commands, 1.0)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        twin.predict(start, commands, 1.0)
        times.append(time.perf_counter() - t)
    ms = 1e3 * float(np.median(times))
    return {"shadow_prediction_ms": ms, "shadow_prediction_rtf": 1e3 / ms}


def shadow_figures() -> dict[str, float]:
    return {**proxy_figures(), **prediction_figures()}
