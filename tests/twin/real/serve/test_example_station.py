"""The example ground station as a user runs it: docs/serve.md's block pasted into one shell (server in the
background, client at once), a client that outlives its server's ``--duration``, one with no server at
all; and a served run whose plug-in breaks the contract in each method (lock-step)."""

from __future__ import annotations

import json
import re
import socket
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from twin.outputs.runlog import read_events

from .conftest import HOST

ROOT = Path(__file__).resolve().parents[4]
PROBE = ROOT / "tests" / "twin" / "run" / "probe_station.yaml"
COMMAND = struct.Struct("<2d")


def _docs_block() -> str:
    """The first shell block of docs/serve.md (the page README sends a ground station's author to)."""
    block = re.search(r"```bash\n(.*?)```", (ROOT / "docs" / "serve.md").read_text(), re.S)
    assert block is not None
    lines = [line for line in block.group(1).splitlines() if not line.startswith("#")]
    assert any(line.rstrip().endswith("&") for line in lines), lines  # the server in the background
    return "\n".join(lines) + "\n"


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((HOST, port))
        except OSError:
            return False
    return True


def test_the_serve_pages_block_pasted_into_one_shell_runs_to_the_end(tmp_path: Path) -> None:
    """Exactly the page's lines in one bash, from a folder with the checkout's ``.venv`` and ``examples``:
    the client starts before the server listens, retries, drives the 30 s run and ends with it."""
    if not all(_port_free(p) for p in (1510, 1511, 18000)):
        pytest.skip("the block's default ports are in use on this machine")
    (tmp_path / ".venv").symlink_to(Path(sys.prefix))
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    script = _docs_block() + 'client=$?\nwait $!\necho "exit codes: client $client, server $?"\n'
    ran = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=240)
    assert "exit codes: client 0, server 0" in ran.stdout, ran.stdout + ran.stderr
    assert re.search(r"leader: the run is over at t = 29\.95 s: 600 commands sent", ran.stderr), ran.stderr
    metrics = json.loads((tmp_path / "runs" / "ch3_sim1_infinity" / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["commands_missed"] == 0 and metrics["tracking_rmse_m"] < 0.05
    assert "Traceback" not in ran.stderr


def _example(*args: str, timeout_s: float = 120) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "examples" / "ground_station.py"), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)


def test_the_example_ends_with_its_server_when_only_the_server_was_given_a_duration(serve) -> None:
    served = serve("ch3_sim1_infinity", "--external", "leader", "--clock", "lockstep", "--duration", "2")
    ports = ["--natnet-port", str(served.natnet_port), "--robot-port", str(served.robot_port("leader"))]
    ran = _example("ch3_sim1_infinity", "--robot", "leader", "--clock", "lockstep", *ports)
    assert ran.returncode == 0 and "leader: the run is over at t = 1.95 s: 40 commands sent" in ran.stderr
    assert served.finish()[0] == 0


def test_the_example_without_a_server_says_so_and_exits_1() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # a port nobody answers on
        s.bind((HOST, 0))
        port = s.getsockname()[1]
        ran = _example("ch3_sim1_infinity", "--robot", "leader", "--natnet-port", str(port), "--timeout", "1.5")
    lines = ran.stderr.strip().splitlines()
    assert ran.returncode == 1 and lines == [f"error: no twin serve answered NatNet at {HOST}:{port} within 1.5 s"]


@pytest.mark.parametrize("broken", ["on_measurement", "on_range", "broadcast", "step", "command"])
def test_a_served_run_whose_plugin_breaks_the_contract_fails_with_its_logs(
    tmp_path: Path, serve, monkeypatch, broken
) -> None:
    """The probe leads the team in the twin; ``ext`` is driven over UDP in lock-step (zero duty) until the
    server says the run is over."""
    monkeypatch.setenv("PROBE_RAISE_IN", broken)
    served = serve(str(PROBE), "--external", "ext", "--clock", "lockstep")
    link = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    link.settimeout(20)
    link.connect((HOST, served.robot_port("ext")))
    for _ in range(100):  # 0.6 s is 12 periods
        link.send(COMMAND.pack(0.0, 0.0))
        if not link.recv(64):
            break  # the server's end of the run
    code, out, err = served.finish()
    assert code == 1 and f"station of 'leader' at fault in {broken}" in err and "Traceback" not in err
    run_dir = tmp_path / "served" / "probe_station"
    (event,) = [e for e in read_events(run_dir) if e["type"] == "run_failed"]
    assert event["method"] == broken and event["robot"] == "leader" and 0.3 <= event["t"] <= 0.35 + 1e-9
    assert f"the probe raised in {broken}" in event["traceback"]
    assert json.loads((run_dir / "metrics.json").read_text())["status"] == "failed"
