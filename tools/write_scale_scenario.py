"""Rewrite ``scenarios/scale_100.yaml``'s robots from ``twin.bench.scale.team(100)``, keeping the file's head.

.venv/bin/python tools/write_scale_scenario.py
"""

from __future__ import annotations

import yaml

from twin.bench.scale import team
from twin.scenario import SCENARIO_DIR

if __name__ == "__main__":
    file = SCENARIO_DIR / "scale_100.yaml"
    head = file.read_text().split("\nrobots:")[0]
    robots = yaml.safe_dump({"robots": team(100)}, sort_keys=False, width=120, default_flow_style=None)
    file.write_text(head + "\n" + robots)
