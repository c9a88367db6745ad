"""A scenario with nothing left to its defaults: what ``twin show`` prints and a run writes to ``scenario.yaml``.

Every key of the schema is written out, the sensor and radio profiles expanded into their parameters
(``mocap``, ``radio``, ``team_link``) and each robot's hardware resolved (nominal, the scenario's
``tyre_floor_friction``, the team's ``hardware``, the robot's own). Files the scenario names relative to
itself (a replay's ``source``) are made absolute, so the text runs wherever it is saved. Validating the
result gives the same scenario back: ``twin run`` of it is the same run as of the original.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import yaml

from twin.scenario.files import resolve_relative
from twin.scenario.robots import ReplayCfg
from twin.scenario.schema import Scenario


def resolved_scenario(scn: Scenario, path: Path | None = None) -> dict[str, Any]:
    """The scenario as a plain mapping, every default filled in; ``path``: the file it was loaded from, against
    which relative file references are made absolute."""
    raw = scn.model_dump(mode="json")
    raw["mocap"] = dataclasses.asdict(scn.mocap_params())
    raw["radio"] = dataclasses.asdict(scn.radio_params())
    raw["team_link"] = dataclasses.asdict(scn.team_link_params())
    for robot, cfg in zip(raw["robots"], scn.robots):
        robot["hardware"] = scn.hardware_of(robot["name"]).model_dump(mode="json")
        if path is not None and isinstance(cfg.controller, ReplayCfg):
            robot["controller"]["source"] = str(resolve_relative(cfg.controller.source, path).resolve())
    return raw


def scenario_yaml(scn: Scenario, path: Path | None = None, header: str = "") -> str:
    """:func:`resolved_scenario` as YAML text after ``header`` (comment lines): keys in the schema's order, a
    union's ``type`` first, short lists of numbers on one line."""
    body = yaml.dump(_type_first(resolved_scenario(scn, path)), Dumper=_Dumper, sort_keys=False, allow_unicode=True)
    return header + body


def _type_first(node: Any) -> Any:
    if isinstance(node, dict):
        keys = sorted(node, key=lambda k: k != "type")  # stable: the rest keep their order
        return {k: _type_first(node[k]) for k in keys}
    if isinstance(node, list):
        return [_type_first(x) for x in node]
    return node


class _Dumper(yaml.SafeDumper):
    """Lists of scalars (vectors, slots' coordinates, diagonals) in flow style, mappings in block style."""

    def ignore_aliases(self, data: object) -> bool:
        return True


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    flow = all(not isinstance(x, dict | list) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _represent_list)
