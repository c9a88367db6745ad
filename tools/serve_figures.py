"""The figures of ``docs/serve.md`` and README's "ground station" section: the example ground station in
lock-step and in real time against ``twin serve``, beside the in-process runs, and the 10 000-datagram load
test. Run from the repository root: ``.venv/bin/python tools/serve_figures.py [OUT_DIR]`` (needs the
``serve`` extra; about a minute, half of it the 30 s real-time run). Prints JSON."""

from __future__ import annotations

import json
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from twin.real.serve.command_link import hostile_burst

PY = sys.executable
COMMAND = struct.Struct("<2d")


def serve(out: Path, *args: str) -> tuple[subprocess.Popen[str], dict[str, Any]]:
    ports = ["--natnet-command-port", "0", "--natnet-data-port", "0", "--command-port", "0"]
    cmd = [PY, "-m", "twin.cli", "serve", *args, "--out", str(out), *ports]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None
    return p, json.loads(p.stdout.readline())["ready"]


def example(ready: dict[str, Any], *args: str) -> float:
    start = time.monotonic()
    ports = [
        "--natnet-port",
        str(ready["natnet"]["command_port"]),
        "--robot-port",
        str(ready["robots"]["leader"]["port"]),
    ]
    subprocess.run([PY, "examples/ground_station.py", *args, *ports], check=True, capture_output=True)
    return time.monotonic() - start


def metrics(run_dir: Path) -> dict[str, Any]:
    return json.loads((run_dir / "metrics.json").read_text())


def clocks(out: Path) -> dict[str, Any]:
    res = {}
    for clock, sid in (("lockstep", "ch3_sim1_infinity"), ("realtime", "ch3_exp1_infinity")):
        p, ready = serve(out, sid, "--external", "leader", "--clock", clock)
        wall = example(ready, sid, "--robot", "leader", "--clock", clock)
        p.wait(60)
        served = metrics(out / sid)
        subprocess.run([PY, "-m", "twin.cli", "run", sid, "--out", str(out / "inproc"), "--no-plots"], check=True)
        keys = ("serve_lag", "command_rate", "command_interval", "commands_missed")
        res[clock] = {
            "scenario": sid,
            "client_wall_s": wall,
            "tracking_rmse_m_served": served["tracking_rmse_m"],
            "tracking_rmse_m_in_process": metrics(out / "inproc" / sid)["tracking_rmse_m"],
            **{k: v for k, v in served.items() if k.startswith(keys)},
        }
    return res


def load(out: Path, n: int = 10_000) -> dict[str, Any]:
    p, ready = serve(out, "ch3_exp1_infinity", "--external", "leader", "--duration", "3")
    robot = ("127.0.0.1", ready["robots"]["leader"]["port"])
    link = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    link.settimeout(10)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger.bind(("127.0.0.2", 0))
    link.sendto(COMMAND.pack(0.0, 0.0), robot)
    link.recvfrom(64)
    start = time.monotonic()
    for from_stranger, payload in hostile_burst(n):
        (stranger if from_stranger else link).sendto(payload, robot)
    send_s = time.monotonic() - start
    time.sleep(0.3)
    link.sendto(COMMAND.pack(0.0, 0.0), robot)
    p.wait(60)
    m = metrics(out / "ch3_exp1_infinity")
    kept = {k: v for k, v in m.items() if "datagrams" in k or k.startswith("serve_lag") or k == "status"}
    return {"datagrams": n, "send_s": send_s, "per_s": n / send_s, **kept}


if __name__ == "__main__":
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/serve_figures")
    print(json.dumps({**clocks(root / "clocks"), "load": load(root / "load")}, indent=1))
