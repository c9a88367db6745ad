"""``twin schema``: the JSON Schema an editor checks scenario files with, checked by ``jsonschema`` (a validator
nobody here wrote) against the twin's own validation: every shipped file is accepted, and a mutant the twin
refuses for an unknown key, a wrong type or a value out of range is refused by the schema too."""

from __future__ import annotations

import copy
import json
import random
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from pydantic import ValidationError

from twin.cli import EXIT_OK, main
from twin.scenario import SCENARIO_DIR, Scenario, list_scenarios, scenario_dict
from twin.scenario.files import CAMPAIGN_DIR
from twin.scenario.json_schema import scenario_schema

SHIPPED = sorted([*SCENARIO_DIR.glob("*.yaml"), *CAMPAIGN_DIR.glob("*.yaml")])
# what a JSON Schema can say: a key's name, its type, its range, its enumeration or pattern, a list's length
EXPRESSIBLE = {
    "extra_forbidden",
    "missing",
    "literal_error",
    "union_tag_invalid",
    "union_tag_not_found",
    "greater_than",
    "greater_than_equal",
    "less_than",
    "less_than_equal",
    "too_short",
    "too_long",
    "string_pattern_mismatch",
    "int_from_float",
}
MUTANTS_PER_FILE = 40


@pytest.fixture(scope="module")
def validator() -> jsonschema.Draft202012Validator:
    schema = scenario_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_file_validates_as_written(path: Path, validator: jsonschema.Draft202012Validator) -> None:
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(yaml.safe_load(path.read_text()))]
    assert not errors, errors


def test_a_shown_scenario_validates(validator: jsonschema.Draft202012Validator, capsys: pytest.CaptureFixture) -> None:
    """The fully resolved text (every key of every block) is a valid file too."""
    for sid in ("ch3_sim5_fire", "ch5_exp_pso", "openloop_step"):
        assert main(["show", sid]) == EXIT_OK
        errors = [e.message for e in validator.iter_errors(yaml.safe_load(capsys.readouterr().out))]
        assert not errors, (sid, errors)


def test_twin_schema_writes_the_schema_with_a_description_for_every_key(tmp_path: Path) -> None:
    out = tmp_path / "scenario.schema.json"
    assert main(["schema", "--out", str(out)]) == EXIT_OK
    schema = json.loads(out.read_text())
    assert schema == scenario_schema()
    blocks = [schema, *schema["$defs"].values()]
    undocumented = [k for b in blocks for k, prop in b.get("properties", {}).items() if not prop.get("description")]
    assert not undocumented, undocumented
    assert "[m]" in schema["$defs"]["Pose"]["properties"]["x_m"]["description"]


def _leaves(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    out = []
    for key, child in items:
        out += _leaves(child, (*prefix, key)) if isinstance(child, dict | list) and child else [(*prefix, key)]
    return out


def _mappings(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if isinstance(node, dict) else []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        out += _mappings(child, (*prefix, key))
    return out


def _at(tree: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        tree = tree[key]
    return tree


def _mutants(raw: dict[str, Any], rng: random.Random) -> list[tuple[str, dict[str, Any]]]:
    """(class, mutant): an unknown key in a mapping, a leaf of another type, a number out of any range."""
    out = []
    leaves, mappings = _leaves(raw), _mappings(raw)
    numbers = [p for p in leaves if isinstance(_at(raw, p), int | float) and not isinstance(_at(raw, p), bool)]
    for _ in range(MUTANTS_PER_FILE):
        kind = rng.choice(["unknown key", "wrong type", "out of range"])
        m = copy.deepcopy(raw)
        if kind == "unknown key":
            _at(m, rng.choice(mappings))["unknwon_key"] = 1
        elif kind == "wrong type":
            p = rng.choice(leaves)
            value = _at(m, p)
            _at(m, p[:-1])[p[-1]] = rng.choice(
                [v for v in ("text", 7, [1.0], {"k": 1}, True) if type(v) is not type(value) and v != value]
            )
        else:
            if not numbers:
                continue
            p = rng.choice(numbers)
            _at(m, p[:-1])[p[-1]] = rng.choice([-1e9, -1.0, 0.0, 1e9])
        out.append((kind, m))
    return out


def _pydantic_refusals(raw: dict[str, Any]) -> set[str] | None:
    """The error types of the twin's validation, or None where it accepts."""
    try:
        Scenario.model_validate(raw)
    except ValidationError as e:
        return {err["type"] for err in e.errors()}
    return None


def _expressible(types: set[str]) -> bool:
    return any(t in EXPRESSIBLE or t.endswith(("_type", "_parsing")) for t in types)


def test_what_the_twin_refuses_by_name_type_or_range_the_schema_refuses(
    validator: jsonschema.Draft202012Validator,
) -> None:
    """Mutants of every shipped scenario and campaign (``base:`` resolved): each that pydantic refuses with an
    error a schema can express is invalid under the schema. Cross-field refusals (a period off the step's
    grid, a start off the floor) are the loader's alone and are counted apart."""
    rng = random.Random(2026)
    checked: dict[str, int] = {"unknown key": 0, "wrong type": 0, "out of range": 0}
    cross_field = 0
    misses = []
    for sid in [s for s, _ in list_scenarios()] + [s for s, _ in list_scenarios(CAMPAIGN_DIR)]:
        for kind, mutant in _mutants(scenario_dict(sid), rng):
            refused = _pydantic_refusals(mutant)
            if refused is None:
                continue
            if not _expressible(refused):
                cross_field += 1
                continue
            checked[kind] += 1
            if validator.is_valid(mutant):
                misses.append((sid, kind, sorted(refused)))
    assert not misses, misses[:10]
    assert min(checked.values()) >= 100, checked  # each class exercised, not vacuously
    assert cross_field < sum(checked.values())
