"""Every key of a scenario file is documented: each field of each pydantic model reachable from
:class:`twin.scenario.Scenario` has a description (its attribute docstring) in the generated JSON Schema, which
the YAML language server shows as hover text and completion docs, and a key named with a unit says the unit."""

from __future__ import annotations

import typing
from typing import Any

import pytest
from pydantic import BaseModel

from twin.scenario import Scenario

UNIT_SUFFIXES = (
    "_m",
    "_s",
    "_hz",
    "_deg",
    "_kg",
    "_v",
    "_ohm",
    "_m_s",
    "_rad_s",
    "_rad",
    "_nm",
    "_px",
    "_per_s",
    "_m_s2",
    "_nm_per_a",
)
"""A field whose name ends in one of these carries a unit: its description names it in brackets, "[m]"."""


def _models_in(annotation: Any) -> set[type[BaseModel]]:
    """The pydantic models an annotation refers to, through unions, Optional, Annotated, list, tuple and dict."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return {annotation}
    origin = typing.get_origin(annotation)
    if origin is None:  # a plain type, Any, or a Literal's value
        return set()
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        args = args[:1]  # the rest is metadata (Field(...), constraints)
    return set().union(*(_models_in(a) for a in args)) if args else set()


def reachable_models(root: type[BaseModel] = Scenario) -> dict[str, type[BaseModel]]:
    """Every model reachable from ``root`` through its fields' annotations, by class name."""
    found: dict[str, type[BaseModel]] = {}
    todo = [root]
    while todo:
        model = todo.pop()
        if model.__name__ in found:
            assert found[model.__name__] is model, f"two models named {model.__name__}"
            continue
        found[model.__name__] = model
        for field in model.model_fields.values():
            todo.extend(_models_in(field.annotation))
    return found


MODELS = reachable_models()
SCHEMA = Scenario.model_json_schema()


def _schema_of(name: str) -> dict[str, Any]:
    """The JSON Schema object of the model named ``name``: the top level for Scenario, else its ``$defs``."""
    if name == Scenario.__name__:
        return SCHEMA
    defs = SCHEMA.get("$defs", {})
    assert name in defs, f"{name}: reachable from Scenario but not in the schema's $defs ({sorted(defs)})"
    return defs[name]


def _fields() -> list[tuple[str, str]]:
    return [(m, f) for m, model in sorted(MODELS.items()) for f in model.model_fields]


def test_the_walk_finds_every_model_of_the_schema() -> None:
    """The walk and the schema agree on the models, so the checks below cover every object a user writes."""
    in_schema = {Scenario.__name__} | set(SCHEMA.get("$defs", {}))
    assert set(MODELS) == in_schema
    assert len(MODELS) > 20  # the walk went through unions, lists, dicts and Optional


@pytest.mark.parametrize(("model", "field"), _fields(), ids=[f"{m}.{f}" for m, f in _fields()])
def test_every_field_has_a_description(model: str, field: str) -> None:
    info = MODELS[model].model_fields[field]
    key = info.alias or field
    properties = _schema_of(model).get("properties", {})
    assert key in properties, f"{model}.{field}: not among the schema's properties"
    description = properties[key].get("description")
    assert isinstance(description, str) and description.strip(), (
        f"{model}.{field}: no description in the JSON Schema (write a docstring directly below the field)"
    )


def test_every_schema_property_has_a_description() -> None:
    """Whatever the walk missed: every object of the schema documents every property."""
    objects = {Scenario.__name__: SCHEMA, **SCHEMA.get("$defs", {})}
    missing = [
        f"{name}.{key}"
        for name, obj in objects.items()
        for key, prop in obj.get("properties", {}).items()
        if not str(prop.get("description", "")).strip()
    ]
    assert not missing, f"properties without a description: {', '.join(missing)}"


@pytest.mark.parametrize(
    ("model", "field"),
    [(m, f) for m, f in _fields() if f.endswith(UNIT_SUFFIXES)],
    ids=[f"{m}.{f}" for m, f in _fields() if f.endswith(UNIT_SUFFIXES)],
)
def test_a_field_named_with_a_unit_gives_the_unit(model: str, field: str) -> None:
    description = _schema_of(model)["properties"][MODELS[model].model_fields[field].alias or field]["description"]
    assert "[" in description, f"{model}.{field}: the description gives no unit in brackets: {description!r}"
