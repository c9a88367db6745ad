"""A campaign's design checked before any run: every sample's scenario validated as it is drawn.

A sample whose values do not make a valid scenario (a key the schema does not have, a value out of its
range, a cross-field rule broken, a time off the physics-step grid) refuses the whole campaign with one
:class:`twin.scenario.ScenarioError` line naming the varied key, its distribution, the sample, the value
and the rule, before anything is written (``twin sweep`` exits 2). The key blamed is the one whose value
alone, on the unvaried scenario, breaks the rule; where only the combination does, every value is named.
For the tick grid the message gives the way out: the same distribution with ``step=`` the physics step.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from twin.scenario import Scenario, ScenarioError, format_validation_error
from twin.sweep.design import Design, Distribution, set_value

_OFF_GRID = re.compile(r"not an integer multiple of the physics step ([0-9.eE+-]+) s")


def check_samples(design: Design, raw: dict[str, Any], scenario_file: Path) -> None:
    """Validate the unvaried scenario, then each sample's; raise the first failure (module docstring)."""
    _validate(raw, scenario_file)
    for i, (values, seed) in enumerate(zip(design.values(), design.seeds())):
        try:
            Scenario.model_validate(design.scenario(raw, values, seed))
        except ValidationError as e:
            raise ScenarioError(_explain(design, raw, scenario_file, i, values, e)) from None


def _validate(raw: dict[str, Any], scenario_file: Path) -> None:
    try:
        Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(format_validation_error(scenario_file, e).splitlines()[0]) from None


def _rule(scenario_file: Path, e: ValidationError) -> str:
    """The first broken rule, without the file's name (the campaign's, not a file the user wrote)."""
    return format_validation_error(scenario_file, e).splitlines()[0].removeprefix(f"{scenario_file}: ")


def _alone(raw: dict[str, Any], key: str, value: Any) -> ValidationError | None:
    """The validation error of the unvaried scenario with only ``key`` set to ``value`` (None: valid)."""
    one = copy.deepcopy(raw)
    set_value(one, key, value)
    try:
        Scenario.model_validate(one)
    except ValidationError as e:
        return e
    return None


def _explain(
    design: Design, raw: dict[str, Any], scenario_file: Path, sample: int, values: dict[str, Any], e: ValidationError
) -> str:
    for key, dist in zip(design.keys, design.distributions):
        alone = _alone(raw, key, values[key])
        if alone is not None:
            rule = _rule(scenario_file, alone)
            return f"--vary {key}={dist.text()}: sample {sample} draws {values[key]!r}: {rule}{_hint(dist, alone)}"
    drawn = ", ".join(f"{k} = {v!r}" for k, v in values.items())
    return f"--vary: sample {sample} ({drawn}): together they break a rule: {_rule(scenario_file, e)}"


def _hint(dist: Distribution, e: ValidationError) -> str:
    """The way out of a broken rule, where there is a general one."""
    first = e.errors()[0]
    if first["type"] == "extra_forbidden":
        return " (the scenario schema has no such key: `twin schema` lists them)"
    grid = _OFF_GRID.search(str(first["msg"]))
    if grid is None:
        return ""
    if dist.kind == "choice":
        return f": choose multiples of {grid.group(1)} s"
    step = float(grid.group(1))
    args = dist.args
    if dist.kind == "uniform":  # the range's ends on the grid too (the grid is a, a + step, …)
        args = (math.ceil(args[0] / step - 1e-9) * step, math.floor(args[1] / step + 1e-9) * step)
        args = tuple(float(f"{a:.12g}") for a in args)
        if not args[0] < args[1]:
            return f": no multiple of {step:g} s lies in ({dist.args[0]:g}, {dist.args[1]:g})"
    return f": draw on the grid, {Distribution(dist.kind, args, step).text()}"
