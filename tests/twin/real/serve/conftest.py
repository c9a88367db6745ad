"""A served scenario in a subprocess (``twin serve`` on 127.0.0.1, free ports), and a NatNet client."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ..ready import Ready

HOST = "127.0.0.1"


class Served(Ready):
    """A running ``twin serve``: its process and the endpoints it printed once listening."""

    def __init__(self, args: list[str], out: Path) -> None:
        cmd = ["serve", *args, "--out", str(out), "--connect-timeout", "30"]
        cmd += ["--natnet-command-port", "0", "--natnet-data-port", "0", "--command-port", "0"]
        super().__init__(cmd, wait_s=60.0)

    @property
    def natnet_port(self) -> int:
        return int(self.ready["natnet"]["command_port"])

    def robot_port(self, robot: str) -> int:
        return int(self.ready["robots"][robot]["port"])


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
