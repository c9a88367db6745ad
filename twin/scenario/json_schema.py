"""``twin schema``: the JSON Schema (draft 2020-12) of scenario files, generated from the pydantic models.

Each key's description (with its unit in brackets) is the field's docstring in ``twin.scenario``; types,
ranges, enumerations and ``additionalProperties: false`` come from the models' own constraints, so a key
the twin refuses for its name, type or range an editor refuses as it is typed (``docs/scenario_files.md``:
the YAML language server). What the schema cannot say is checked when the file loads: the cross-field
rules (robots named once, periods on the physics step's grid, everything on the arena's floor), and NaN.

Two keys are read before validation and are in the schema for that: ``base`` (the scenario whose keys this
file updates; with it, no key is required) and ``calibration`` (a ``twin identify`` file).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from twin.scenario.schema import Scenario

READ_BEFORE_VALIDATION: dict[str, dict[str, str]] = {
    "base": {
        "type": "string",
        "description": "A scenario id (twin list) or a YAML path, relative to this file, whose keys this file "
        "updates: a top-level key given here replaces the base's whole value (a list included).",
    },
    "calibration": {
        "type": "string",
        "description": "A calibration file written by twin identify, relative to this file: each robot it names "
        "gets its fitted hardware values over the scenario's own.",
    },
}


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario file, as a mapping."""
    schema = Scenario.model_json_schema(mode="validation")
    schema["properties"] = {**READ_BEFORE_VALIDATION, **schema["properties"]}
    required = schema.pop("required", [])
    # a file with a base gets its required keys from the base
    schema["if"] = {"required": ["base"]}
    schema["else"] = {"required": required}
    schema["title"] = "QGV twin scenario"
    schema["description"] = (
        "A scenario of the QGV digital twin (twin run FILE). Units are SI unless a key's name or description "
        "says otherwise; angles in radians unless the key ends in _deg."
    )
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}


def write_schema(path: Path | None) -> str:
    """The schema as JSON text, also written to ``path`` when given."""
    text = json.dumps(scenario_schema(), indent=2, ensure_ascii=False) + "\n"
    if path is not None:
        path.write_text(text, encoding="utf-8")
    return text
