"""A served scenario in a subprocess (``twin serve`` on 127.0.0.1, free ports), and a NatNet client."""

from __future__ import annotations

import json
import selectors
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

HOST = "127.0.0.1"


class Served:
    """A running ``twin serve``: its process and the endpoints it printed once listening."""

    def __init__(self, args: list[str], out: Path) -> None:
        cmd = [sys.executable, "-m", "twin.cli", "serve", *args, "--out", str(out), "--connect-timeout", "30"]
        cmd += ["--natnet-command-port", "0", "--natnet-data-port", "0", "--command-port", "0"]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout=60):
            self.proc.kill()
            raise TimeoutError(f"twin serve printed nothing in 60 s: {self.proc.stderr.read()}")
        line = self.proc.stdout.readline()
        if not line.startswith("{"):
            self.proc.wait(30)
            raise RuntimeError(f"twin serve: {line}{self.proc.stderr.read()}")
        self.endpoints: dict[str, Any] = json.loads(line)["ready"]

    @property
    def natnet_port(self) -> int:
        return int(self.endpoints["natnet"]["command_port"])

    def robot_port(self, robot: str) -> int:
        return int(self.endpoints["robots"][robot]["port"])

    def finish(self, timeout_s: float = 120.0) -> tuple[int, str, str]:
        out, err = self.proc.communicate(timeout=timeout_s)
        return self.proc.returncode, out, err


@pytest.fixture
def serve(tmp_path: Path) -> Iterator[Any]:
    started: list[Served] = []

    def _serve(*args: str) -> Served:
        s = Served(list(args), tmp_path / "served")
        started.append(s)
        return s

    yield _serve
    for s in started:
        if s.proc.poll() is None:
            s.proc.kill()
            s.proc.wait(10)
