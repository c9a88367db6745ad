"""The shadow's side of its proxy process (``twin.real.shadow.proxy``): start it, read its copies, decode them.

Each copy is classified by the robots' command-link format (``docs/serve.md``): a datagram to the robot
is a command when it is exactly two finite little-endian float64 (duty left, right), one to the ground
station is telemetry when it is exactly six finite float64 (t, encoder counts, wheel speeds, battery volts),
and an empty one to the station is the robot's *end of run* (``twin serve`` sends it when its run is over);
anything else is *malformed* (forwarded all the same, and counted).
"""

from __future__ import annotations

import json
import math
import os
import selectors
import subprocess
import sys
from dataclasses import asdict, dataclass
from typing import Any

from twin.real.serve.command_link import COMMAND, TELEMETRY
from twin.real.shadow.proxy import DATAGRAM, RECORD, SUMMARY, TO_ROBOT, ProxySpec


class ProxyError(RuntimeError):
    """The proxy could not bind its ports (in use, or an address not on this machine)."""


@dataclass(frozen=True)
class Copy:
    """One datagram the proxy forwarded (or could not), as it was."""

    direction: int
    """``TO_ROBOT`` or ``TO_STATION``."""
    link: int
    """The proxy's index (``--proxy`` order)."""
    arrival_ns: int
    """Kernel receive time, CLOCK_REALTIME [ns]."""
    sent_ns: int
    """When its forwarding ``sendto`` returned [ns]; 0: not forwarded."""
    payload: bytes

    @property
    def delay_us(self) -> float:
        """What the proxy added [µs] (NaN if not forwarded)."""
        return (self.sent_ns - self.arrival_ns) / 1e3 if self.sent_ns else math.nan

    @property
    def is_end(self) -> bool:
        """The robot's end of run: an empty datagram to the station (``docs/serve.md``)."""
        return self.direction != TO_ROBOT and not self.payload

    def decoded(self) -> tuple[float, ...] | None:
        """The command's two duties or the telemetry's six values; None if malformed."""
        fmt = COMMAND if self.direction == TO_ROBOT else TELEMETRY
        if len(self.payload) != fmt.size:
            return None
        values = fmt.unpack(self.payload)
        return values if all(math.isfinite(v) for v in values) else None


class ProxyProcess:
    """The proxy in its own process; :meth:`read` returns the copies that have come since the last call."""

    def __init__(self, specs: list[ProxySpec], timeout_s: float = 20.0) -> None:
        cmd = [sys.executable, "-m", "twin.real.shadow.proxy", json.dumps([asdict(s) for s in specs])]
        self._buffer = bytearray()
        self.counts: dict[str, dict[str, dict[str, int]]] = {}
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        assert self.proc.stdout is not None
        self._out = self.proc.stdout
        sel = selectors.DefaultSelector()
        sel.register(self._out, selectors.EVENT_READ)
        line = self._out.readline() if sel.select(timeout_s) else b""
        sel.close()
        answer: dict[str, Any] = (
            json.loads(line) if line.startswith(b"{") else {"error": f"no answer in {timeout_s:g} s"}
        )
        if "error" in answer:
            self.close()
            raise ProxyError(str(answer["error"]))
        self.bound: list[dict[str, object]] = answer["bound"]
        self.nice = int(answer["nice"])
        """The proxy process's scheduling priority (``PROXY_NICE`` where the system allowed it)."""
        os.set_blocking(self._out.fileno(), False)

    def fileno(self) -> int:
        return self._out.fileno()

    def read(self) -> list[Copy]:
        """Every copy that has arrived whole."""
        while True:
            try:
                chunk = os.read(self._out.fileno(), 1 << 20)
            except BlockingIOError:
                break
            if not chunk:
                break
            self._buffer += chunk
        return self._parse()

    def _parse(self) -> list[Copy]:
        out, buf, pos = [], self._buffer, 0
        while len(buf) - pos >= RECORD.size:
            kind, direction, link, arrival, sent, n = RECORD.unpack_from(buf, pos)
            if len(buf) - pos - RECORD.size < n:
                break
            payload = bytes(buf[pos + RECORD.size : pos + RECORD.size + n])
            pos += RECORD.size + n
            if kind == DATAGRAM:
                out.append(Copy(direction, link, arrival, sent, payload))
            elif kind == SUMMARY:
                self.counts = json.loads(payload)
        del buf[:pos]
        return out

    def close(self) -> list[Copy]:
        """Stop the proxy: the copies still in transit, and its final counts in :attr:`counts`."""
        if self.proc.stdin is not None and not self.proc.stdin.closed:
            try:
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
        rest = b""
        if self.proc.poll() is None or not self._out.closed:
            os.set_blocking(self._out.fileno(), True)
            try:
                rest = self._out.read()
            except OSError:
                rest = b""
        self.proc.wait(30)
        self._buffer += rest
        return self._parse()
