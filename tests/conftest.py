"""Shared fixtures: scenario files written to a temp dir, and short runs of the twin."""

from __future__ import annotations

import os
from collections.abc import Callable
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
