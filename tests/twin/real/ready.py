"""A ``twin`` command in a subprocess that prints one JSON line ``{"ready": …}`` once it listens (``twin serve``,
``twin shadow``): started, waited for, and finished."""

from __future__ import annotations

import json
import selectors
import signal
import subprocess
import sys
from typing import Any


class Ready:
    """``python -m twin.cli ARGS…``, started and waited for until its ready line (``wait_s`` at most)."""

    def __init__(self, args: list[str], wait_s: float = 90.0) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "twin.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        assert self.proc.stdout is not None and self.proc.stderr is not None
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout=wait_s):
            self.proc.kill()
            raise TimeoutError(f"twin {args[0]} printed nothing in {wait_s:g} s: {self.proc.stderr.read()}")
        line = self.proc.stdout.readline()
        if not line.startswith("{"):
            self.proc.wait(30)
            raise RuntimeError(f"twin {args[0]}: {line}{self.proc.stderr.read()}")
        self.ready: dict[str, Any] = json.loads(line)["ready"]
        """The endpoints it printed."""

    def finish(self, interrupt: bool = False, timeout_s: float = 120.0) -> tuple[int, str, str]:
        """Its exit status, stdout and stderr, once it has ended (after a SIGINT with ``interrupt``)."""
        if interrupt:
            self.proc.send_signal(signal.SIGINT)
        out, err = self.proc.communicate(timeout=timeout_s)
        return self.proc.returncode, out, err
