"""Files nobody here wrote, for the tests: real Motive exports and OptiTrack's NatNet SDK sample client.

They are not committed with the project (third-party content stays out of its commits): they are looked
for in the steering repository's ``shared/`` (``QGV_SHARED``, else ``shared/`` in the checkout, else the
``shared/`` beside it, as CI lays it), under the names of ``tests/data/real/sources.json``, which gives
each one's repository, path, commit, licence and SHA-256. A test that needs a missing or altered one is
skipped, naming it.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SOURCES = json.loads((ROOT / "tests" / "data" / "real" / "sources.json").read_text())


def shared_dir() -> Path | None:
    candidates = [os.environ.get("QGV_SHARED"), ROOT / "shared", ROOT.parent / "shared"]
    for c in candidates:
        if c and (Path(c) / "real").is_dir():
            return Path(c)
    return None


def external_file(relative: str, sha256: str) -> Path:
    """The file at ``shared/<relative>``, its content checked; skips the test if it is not there."""
    base = shared_dir()
    path = None if base is None else base / relative
    if path is None or not path.is_file():
        pytest.skip(f"shared/{relative} is not here (tests/data/real/README.md says where it comes from)")
    if hashlib.sha256(path.read_bytes()).hexdigest() != sha256:
        pytest.fail(f"{path}: its SHA-256 is not the one in tests/data/real/sources.json: not the file named there")
    return path


def motive_take(entry: dict) -> Path:
    return external_file(f"real/{entry['file']}", entry["sha256"])


def natnet_sdk_dir() -> Path:
    sdk = SOURCES["natnet_sdk"]
    for name, digest in sdk["sha256"].items():
        path = external_file(f"{sdk['folder']}/{name}", digest)
    return path.parent
