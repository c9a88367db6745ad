"""Scenario files: loading by id or path, ``base:`` resolution, and the error messages of invalid input.

Files live in ``scenarios/<id>.yaml``. Validation is strict: unknown keys, wrong types, out-of-range values
and timing that is not an integer multiple of the physics step are refused with a :class:`ScenarioError`
whose message names the file, the field and the offending value. The CLI turns that into exit code 2
before anything is written.
"""

from __future__ import annotations

import reprlib
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from twin.scenario.robots import ReplayCfg
from twin.scenario.schema import Scenario
from twin.scenario.shipped import shipped

SCENARIO_DIR = shipped("scenarios")
CAMPAIGN_DIR = shipped("campaigns")


class ScenarioError(ValueError):
    """Invalid scenario input. The message names the file, the field and the value."""


# --------------------------------------------------------------------------------------------- loading
def scenario_path(ref: str) -> Path:
    """Resolve a scenario id (``scenarios/<id>.yaml``, then a campaign's ``campaigns/<id>.yaml``) or a path to
    a YAML file."""
    p = Path(ref)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    for folder in (SCENARIO_DIR, CAMPAIGN_DIR):
        if (candidate := folder / f"{ref}.yaml").exists():
            return candidate
    known = ", ".join(sorted(q.stem for q in SCENARIO_DIR.glob("*.yaml")))
    campaigns = ", ".join(sorted(q.stem for q in CAMPAIGN_DIR.glob("*.yaml")))
    raise ScenarioError(f"{ref}: no such scenario id or file (known ids: {known}; campaigns: {campaigns})")


def format_validation_error(path: Path, err: ValidationError) -> str:
    """One line per error: the file, the field path and the value. A model's own cross-field check names its
    fields and values in its message, so the model's whole input is not repeated."""
    lines = []
    for e in err.errors():
        loc = ".".join(str(x) for x in e["loc"] if not (isinstance(x, str) and x in _UNION_TAGS))
        value = e.get("input")
        msg = str(e["msg"]).removeprefix("Value error, ")
        if e["type"] == "value_error" and isinstance(value, dict):
            lines.append(f"{path}: {loc + ': ' if loc else ''}{msg}")
        else:
            lines.append(f"{path}: {loc or '(top level)'}: value {_short(value)}: {msg}")
    return "\n".join(lines)


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxdict, _REPR.maxlist, _REPR.maxtuple, _REPR.maxstring = 3, 4, 4, 4, 60


def _short(value: Any, limit: int = 120) -> str:
    """A bounded ``repr(value)`` (never the whole of a large or self-referencing YAML tree), cut to ``limit``."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


_UNION_TAGS = {"lissajous", "circle", "polyline", "trajectory_tracking", "formation", "openloop", "replay"}


def load_scenario(ref: str, overrides: dict[str, Any] | None = None) -> tuple[Scenario, Path]:
    """Load and validate a scenario by id or path, applying top-level ``overrides`` (CLI flags).

    Raises :class:`ScenarioError` naming the file, the field and the value on any invalid input.
    """
    path = scenario_path(ref)
    raw = _read_raw(path, ())
    raw = {**raw, **{k: v for k, v in (overrides or {}).items() if v is not None}}
    raw = _apply_calibration(raw, path)
    try:
        scn = Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(format_validation_error(path, e)) from None
    _check_files(scn, path)
    return scn, path


def _apply_calibration(raw: dict[str, Any], path: Path) -> dict[str, Any]:
    """``calibration: FILE`` (written by ``twin identify``): each robot it names gets its ``hardware`` values
    over the scenario's own (team default, then the robot's); the key itself is replaced by a note."""
    if "calibration" not in raw:
        return raw
    raw = dict(raw)
    ref = raw.pop("calibration")
    if not isinstance(ref, str):
        raise ScenarioError(f"{path}: calibration: value {_short(ref)}: expected the path of a calibration file")
    file = resolve_relative(ref, path)
    cal = read_yaml(file, f"{path}: calibration: value {ref!r}")
    robots = cal.get("robots") if isinstance(cal, dict) else None
    if not isinstance(robots, dict):
        raise ScenarioError(f"{path}: calibration: value {ref!r}: no 'robots' mapping (a twin identify file)")
    entries = [dict(r) if isinstance(r, dict) else r for r in raw.get("robots", [])]
    names = [r.get("name") if isinstance(r, dict) else None for r in entries]
    for name, body in robots.items():
        if name not in names:
            raise ScenarioError(f"{path}: calibration: value {ref!r}: robot {name!r} is not in the scenario")
        hardware = body.get("hardware") if isinstance(body, dict) else None
        if not isinstance(hardware, dict):
            raise ScenarioError(f"{path}: calibration: value {ref!r}: robots.{name}.hardware: expected a mapping")
        robot = entries[names.index(name)]
        robot["hardware"] = {**(raw.get("hardware") or {}), **(robot.get("hardware") or {}), **hardware}
    raw["robots"] = entries
    note = f"hardware of {', '.join(robots)} calibrated from {file}"
    raw["notes"] = f"{raw['notes']} {note}" if raw.get("notes") else note
    return raw


def scenario_dict(ref: str) -> dict[str, Any]:
    """The scenario's keys as written, ``base:`` resolved, not validated (to derive variants from)."""
    return _read_raw(scenario_path(ref), ())


def read_yaml(file: Path, where: str) -> Any:
    """The YAML document in ``file``; a file that is missing, unreadable, not UTF-8 or not YAML is a
    ``ScenarioError`` of one line, ``where`` (the file, or the key that names it) first."""
    try:
        return yaml.safe_load(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"{where}: file not found") from None
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{where}: not UTF-8 text (byte {e.start}: {e.object[e.start : e.start + 1]!r})") from None
    except OSError as e:
        raise ScenarioError(f"{where}: cannot be read ({e.strerror})") from None
    except yaml.YAMLError as e:
        raise ScenarioError(f"{where}: not valid YAML: {' '.join(str(e).split())}") from None
    except RecursionError:
        raise ScenarioError(f"{where}: not valid YAML: nested too deeply") from None


def _read_raw(path: Path, chain: tuple[Path, ...]) -> dict[str, Any]:
    """The file's top-level keys; with ``base: <id or path>``, the base scenario's keys updated by this
    file's (top level only: a ``robots`` or ``faults`` given here replaces the base's whole list)."""
    raw = read_yaml(path, str(path))
    if not isinstance(raw, dict):
        raise ScenarioError(f"{path}: (top level): value {_short(raw)}: expected a mapping of keys")
    if "base" not in raw:
        return raw
    base = raw.pop("base")
    if not isinstance(base, str):
        raise ScenarioError(f"{path}: base: value {_short(base)}: expected a scenario id or a path")
    base_path = scenario_path(str(base)) if not Path(str(base)).suffix else resolve_relative(str(base), path)
    if base_path.resolve() in {p.resolve() for p in (*chain, path)}:
        raise ScenarioError(f"{path}: base: value {base!r}: the bases form a cycle")
    return {**_read_raw(base_path, (*chain, path)), **raw}


def _check_files(scn: Scenario, path: Path) -> None:
    for i, robot in enumerate(scn.robots):
        c = robot.controller
        if isinstance(c, ReplayCfg):
            src = resolve_relative(c.source, path)
            if not src.exists():
                raise ScenarioError(
                    f"{path}: robots.{i}.controller.source: value {c.source!r}: no such file or directory"
                )


def resolve_relative(ref: str, scenario_file: Path) -> Path:
    """A path a scenario names: absolute as is; relative against the scenario file's folder, or, where
    nothing is there, against the working directory."""
    p = Path(ref)
    if p.is_absolute():
        return p
    beside = scenario_file.parent / p
    return beside if beside.exists() or not p.exists() else p


def list_scenarios(folder: Path = SCENARIO_DIR) -> list[tuple[str, str]]:
    """(id, one-line description) of every scenario in ``folder`` (``scenarios/``, or ``CAMPAIGN_DIR``)."""
    out = []
    for p in sorted(folder.glob("*.yaml")):
        raw = _read_raw(p, ())
        out.append((p.stem, str(raw.get("description", "")).strip().splitlines()[0] if raw else ""))
    return out
