"""MkDocs hooks (``mkdocs.yml``): the pages whose source is the code, filled in at every build.

A page holds a marker comment where generated text goes:

- ``<!-- generated: readme -->``: README.md, its links made relative to ``docs/`` (the home page);
- ``<!-- generated: cli -->``: every ``twin`` command's ``--help``, from ``twin.cli``'s parser;
- ``<!-- generated: scenario-schema -->``: every block of a scenario file, each key with its type, default,
  range and description, from ``twin schema``'s JSON Schema (``twin.scenario.json_schema``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    generators = {"readme": _readme, "cli": _cli, "scenario-schema": _scenario_schema}
    return re.sub(r"<!-- generated: ([a-z-]+) -->", lambda m: generators[m.group(1)](), markdown)


def _readme() -> str:
    """README.md with its repository-relative links pointing into the site."""
    text = (ROOT / "README.md").read_text()
    text = text.replace("](docs/", "](").replace("](models/qgv/README.md)", "](models/qgv.md)")
    return text


def _cli() -> str:
    from twin.cli import _parser

    os.environ["COLUMNS"] = "110"  # argparse wraps the help to the terminal's width
    parser = _parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    out = ["```text", parser.format_help().rstrip(), "```"]
    for name, command in sub.choices.items():
        out += [f"## twin {name}", "", "```text", command.format_help().rstrip(), "```", ""]
    return "\n".join(out)


def _type(prop: dict[str, Any]) -> str:
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[1]
        return f"[{name}](#{name.lower()})"
    if "const" in prop:
        return f"`{json.dumps(prop['const'])}`"
    if "enum" in prop:
        return " \\| ".join(f"`{json.dumps(v)}`" for v in prop["enum"])
    for key in ("anyOf", "oneOf"):
        if key in prop:
            return " or ".join(_type(p) for p in prop[key])
    kind = prop.get("type", "any")
    if kind == "array":
        if "prefixItems" in prop:
            return "[" + ", ".join(_type(p) for p in prop["prefixItems"]) + "]"
        return f"list of {_type(prop.get('items', {}))}"
    if kind == "object" and isinstance(prop.get("additionalProperties"), dict):
        return f"mapping of {_type(prop['additionalProperties'])}"
    return str(kind)


def _range(prop: dict[str, Any]) -> str:
    bounds = {"minimum": "≥", "exclusiveMinimum": ">", "maximum": "≤", "exclusiveMaximum": "<"}
    parts = [f"{sign} {prop[k]:g}" for k, sign in bounds.items() if k in prop]
    for key in ("anyOf", "oneOf"):
        parts += [r for p in prop.get(key, []) if (r := _range(p))]
    if "pattern" in prop:
        parts.append(f"pattern `{prop['pattern']}`")
    if "minItems" in prop and "prefixItems" not in prop:
        parts.append(f"≥ {prop['minItems']} items")
    return ", ".join(parts)


def _block(name: str, schema: dict[str, Any]) -> list[str]:
    required = set(schema.get("required", [])) | set(schema.get("else", {}).get("required", []))
    doc = (schema.get("description") or "").strip()
    lines = [f"### {name}", "", doc, "", "| key | type | default | range | description |", "|---|---|---|---|---|"]
    for key, prop in schema.get("properties", {}).items():
        default = "required" if key in required else f"`{json.dumps(prop.get('default'))}`" if "default" in prop else ""
        description = " ".join((prop.get("description") or "").split()).replace("|", "\\|")
        lines.append(f"| `{key}` | {_type(prop)} | {default} | {_range(prop)} | {description} |")
    return [*lines, ""]


def _scenario_schema() -> str:
    from twin.scenario.json_schema import scenario_schema

    schema = scenario_schema()
    out = _block("Scenario", schema)
    for name, block in sorted(schema["$defs"].items()):
        out += _block(name, block)
    return "\n".join(out)
