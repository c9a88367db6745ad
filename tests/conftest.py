"""Shared fixtures: scenario files written to a temp dir, short runs of the twin, and pages served on the
loopback address and loaded in Debian's headless Chromium."""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import subprocess
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def write_scenario(tmp_path: Path) -> Callable[..., Path]:
    """Write a scenario dict (based on a shipped scenario, with overrides) to a YAML file."""

    def _write(base: str | None = None, name: str = "scn.yaml", **fields: Any) -> Path:
        raw: dict[str, Any] = {}
        if base is not None:
            from twin.scenario import scenario_path

            raw = yaml.safe_load(scenario_path(base).read_text())
        raw.update(fields)
        path = tmp_path / name
        path.write_text(yaml.safe_dump(raw, sort_keys=False))
        return path

    return _write


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 - the base class's name
        pass


CHROMIUM = (
    "chromium",
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
"""Debian's Chromium as the machine runs it headless and offline (``.ci/run`` installs it)."""


@pytest.fixture
def browser_dom(tmp_path: Path) -> Iterator[Callable[[Path, str], str]]:
    """``dom(root, page)``: the DOM of ``page`` (a path under ``root``) after Chromium loaded it from a server
    on 127.0.0.1 serving ``root``, with 15 s of virtual time for its scripts and media. Skips without
    Chromium."""
    if shutil.which("chromium") is None:
        pytest.skip("needs Debian's chromium (.ci/run installs it)")
    servers: list[http.server.ThreadingHTTPServer] = []

    def dom(root: Path, page: str) -> str:
        server = http.server.ThreadingHTTPServer(
            ("127.0.0.1", 0), functools.partial(_QuietHandler, directory=str(root))
        )
        servers.append(server)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        url = f"http://127.0.0.1:{server.server_address[1]}/{page}"
        profile = f"--user-data-dir={tmp_path / f'chromium{len(servers)}'}"
        args = [*CHROMIUM, profile, "--virtual-time-budget=15000", "--dump-dom", url]
        return subprocess.run(args, capture_output=True, text=True, timeout=120).stdout

    yield dom
    for server in servers:
        server.shutdown()
