"""An editor checks a scenario as it is typed: Red Hat's YAML language server (the engine of VS Code's YAML
extension, and of Neovim's and Emacs's yamlls), unmodified, given ``twin schema``'s output through the modeline
of ``docs/scenario_files.md``, reports each kind of mistake the twin refuses and shows a key's description.

The server is a Node.js program: ``.ci/run`` installs it (``npm install --prefix .ci/node
yaml-language-server@2.0.0``); elsewhere the test runs where ``yaml-language-server`` is on the PATH."""

from __future__ import annotations

import json
import select
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from twin.cli import EXIT_OK, main

ROOT = Path(__file__).resolve().parents[3]
SERVER = shutil.which("yaml-language-server") or shutil.which(
    "yaml-language-server", path=str(ROOT / ".ci" / "node" / "node_modules" / ".bin")
)
pytestmark = pytest.mark.skipif(SERVER is None, reason="yaml-language-server not installed (.ci/run installs it)")

SCENARIO = """\
# yaml-language-server: $schema=./scenario.schema.json
base: ch3_exp1_infinity
id: my_infinity
duration_s: 30
sensorz: lab
tyre_floor_friction: 7
robots:
  - name: leader
    start: {x_m: 0.0, y_m: far, heading_deg: 0}
    controller: {type: trajectory_tracking, v_max_m_s: 0.4}
"""


class _Client:
    """A minimal LSP client over the server's stdio, every read bounded in time."""

    def __init__(self, cwd: Path) -> None:
        assert SERVER is not None
        self.proc = subprocess.Popen([SERVER, "--stdio"], cwd=cwd, stdin=subprocess.PIPE, stdout=subprocess.PIPE)

    def send(self, msg: dict[str, Any]) -> None:
        body = json.dumps({"jsonrpc": "2.0", **msg}).encode()
        assert self.proc.stdin is not None
        self.proc.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
        self.proc.stdin.flush()

    def receive(self, timeout_s: float) -> dict[str, Any] | None:
        out = self.proc.stdout
        assert out is not None
        if not select.select([out], [], [], timeout_s)[0]:
            return None
        length = 0
        while line := out.readline().strip():
            if line.lower().startswith(b"content-length:"):
                length = int(line.split(b":")[1])
        return json.loads(out.read(length))

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait(timeout=10)


def test_the_yaml_language_server_checks_and_documents_a_scenario(tmp_path: Path) -> None:
    assert main(["schema", "--out", str(tmp_path / "scenario.schema.json")]) == EXIT_OK
    doc = tmp_path / "mine.yaml"
    doc.write_text(SCENARIO)
    client = _Client(tmp_path)
    try:
        client.send(
            {
                "id": 1,
                "method": "initialize",
                "params": {"processId": None, "rootUri": tmp_path.as_uri(), "capabilities": {}},
            }
        )
        deadline = time.monotonic() + 30
        while (m := client.receive(5)) is None or m.get("id") != 1:
            assert time.monotonic() < deadline, "no answer to initialize"
        client.send({"method": "initialized", "params": {}})
        settings = {"yaml": {"validate": True, "hover": True, "schemaStore": {"enable": False}}}
        client.send({"method": "workspace/didChangeConfiguration", "params": {"settings": settings}})
        item = {"uri": doc.as_uri(), "languageId": "yaml", "version": 1, "text": SCENARIO}
        client.send({"method": "textDocument/didOpen", "params": {"textDocument": item}})
        position = {"line": 3, "character": 2}  # on duration_s
        client.send(
            {
                "id": 2,
                "method": "textDocument/hover",
                "params": {"textDocument": {"uri": doc.as_uri()}, "position": position},
            }
        )
        diagnostics: dict[int, str] = {}
        hover = None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (hover is None or len(diagnostics) < 4):
            if (m := client.receive(2)) is None:
                continue
            if m.get("method") == "textDocument/publishDiagnostics":
                diagnostics |= {d["range"]["start"]["line"]: d["message"] for d in m["params"]["diagnostics"]}
            elif m.get("id") == 2:
                hover = m["result"]["contents"]["value"]
    finally:
        client.close()
    assert "sensorz" in diagnostics.get(4, ""), diagnostics  # an unknown key
    assert "maximum of 3" in diagnostics.get(5, ""), diagnostics  # tyre_floor_friction out of range
    assert "number" in diagnostics.get(8, ""), diagnostics  # a wrong type
    assert "trajectory" in diagnostics.get(9, ""), diagnostics  # a required key missing
    assert set(diagnostics) == {4, 5, 8, 9}, diagnostics  # the base: makes the top-level keys optional
    assert hover is not None and "Simulated length of the run" in hover and "[s" in hover.replace("\\", "")
