"""Property-based fuzzing of scenario input (Hypothesis): the shipped scenarios, mutated, either run or are
refused with exit 2 and a one-line message naming the file and the field, with nothing written — never a
traceback, never exit 1 for bad input.

Mutations, one to three per example, on the scenario's keys (``base:`` resolved): drop a key or a list item,
duplicate a list item, retype a value, replace a number by an extreme one (0, 1e6, 1e-6, NaN, ±inf, 1e308,
10³⁰) or scale it (−1, ½, 0.9, 1.1, 2), add an unknown key; then, for a quarter of them, on the file's
bytes: truncate it or splice in random bytes (non-UTF-8 among them).

A valid mutant runs for 0.1 simulated s without plots (``twin run --duration 0.1 --no-plots``): the point is
whether it starts and finishes, not what it shows. Such a run may end ``invalid`` or ``failed`` (a perturbed
start thrown by the physics): exit 1 with a complete run directory is a run's verdict, not an input error.

``derandomize=True``: the examples are a function of the test's code, the same in every CI run. The count
is ``TWIN_FUZZ_EXAMPLES`` (default 40; e.g. ``TWIN_FUZZ_EXAMPLES=2000 make test`` for a long campaign) and
``TWIN_FUZZ_SEED=N`` draws another campaign than CI's.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

from twin.cli import EXIT_FAILED, EXIT_INVALID, EXIT_OK, main
from twin.scenario import SCENARIO_DIR, ScenarioError, list_scenarios, load_scenario, scenario_dict

EXAMPLES = int(os.environ.get("TWIN_FUZZ_EXAMPLES", "40"))
SEED = os.environ.get("TWIN_FUZZ_SEED")  # another campaign than CI's fixed one
SHIPPED = [sid for sid, _ in list_scenarios()]
EXTREMES = (0.0, 1e6, 1e-6, math.nan, math.inf, -math.inf, 1e308, 10**30)
FACTORS = (-1.0, 0.5, 0.9, 1.1, 2.0)
RETYPED: tuple[Any, ...] = ("text", 7, 2.5, [1, 2], {"k": 1}, None, True, [])


def _raw(sid: str) -> dict[str, Any]:
    """The shipped scenario's keys, a replay's relative source made absolute (the mutant lives elsewhere)."""
    raw = scenario_dict(sid)
    for robot in raw.get("robots", []):
        c = robot.get("controller", {})
        if c.get("type") == "replay" and not Path(c["source"]).is_absolute():
            c["source"] = str(SCENARIO_DIR / c["source"])
    return raw


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path of a YAML tree (mapping keys and list indices), depth first."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        out.append((*prefix, key))
        out += _paths(child, (*prefix, key))
    return out


def _parent(tree: Any, path: tuple[Any, ...]) -> Any:
    for key in path[:-1]:
        tree = tree[key]
    return tree


@st.composite
def mutants(draw: st.DrawFn) -> tuple[str, bytes]:
    """(what was done, the mutated file's bytes)."""
    sid = draw(st.sampled_from(SHIPPED))
    raw = copy.deepcopy(_raw(sid))
    done = [sid]
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(raw)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(raw, path), path[-1]
        op = draw(st.sampled_from(["drop", "duplicate", "retype", "number", "number", "scale", "scale", "unknown"]))
        value = parent[key]
        if op == "drop":
            del parent[key]
        elif op == "duplicate" and isinstance(parent, list):
            parent.insert(key, copy.deepcopy(value))
        elif op == "retype":
            parent[key] = copy.deepcopy(draw(st.sampled_from(RETYPED)))  # never share the module's objects
        elif op == "number":
            parent[key] = draw(st.sampled_from(EXTREMES))
        elif op == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[key] = value * draw(st.sampled_from(FACTORS))
        elif op == "unknown" and isinstance(parent, dict):
            parent[f"unknown_{len(done)}"] = 1
        else:
            continue  # the operation does not apply here
        done.append(f"{op} {'.'.join(map(str, path))}")
    text = yaml.safe_dump(raw, sort_keys=False, allow_unicode=True).encode()
    byte_op = draw(st.sampled_from(["none"] * 6 + ["truncate", "splice"]))
    if byte_op == "truncate":
        text = text[: draw(st.integers(0, len(text)))]
    elif byte_op == "splice":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.binary(min_size=1, max_size=8)) + text[at:]
    return " / ".join([*done, byte_op]), text


def _cli(*args: str) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(list(args))
    return code, err.getvalue()


@settings(max_examples=EXAMPLES, derandomize=SEED is None, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@seed(int(SEED or 0))
@given(mutants())
def test_every_mutant_runs_or_is_refused_with_exit_2(mutant: tuple[str, bytes]) -> None:
    what, content = mutant
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "mutant.yaml", Path(tmp) / "out"
        path.write_bytes(content)
        try:
            load_scenario(str(path))
            valid = True
        except ScenarioError as e:
            valid = False
            message = str(e)
            assert message.startswith(f"{path}: ") and len(message) > len(str(path)) + 4, (what, message)
        event("refused" if not valid else "valid")
        if not valid:  # as it is, without the CLI's duration: exit 2, one message per error, nothing written
            code, err = _cli("run", str(path), "--out", str(out))
            assert code == EXIT_INVALID and err.startswith(f"error: {path}: "), (what, code, err)
            assert not out.exists(), what
            return
        code, err = _cli("run", str(path), "--out", str(out), "--duration", "0.1", "--no-plots")
        if code == EXIT_INVALID:  # valid keys, but an impossible scene (bodies overlapping at t = 0)
            assert err.startswith(f"error: {path}: ") and "overlap" in err and not out.exists(), (what, err)
            return
        assert code in (EXIT_OK, EXIT_FAILED), (what, code, err)
        event(f"ran: exit {code}")
        (run_dir,) = out.iterdir()
        metrics = json.loads((run_dir / "metrics.json").read_text())
        assert metrics["status"] == ("ok" if code == EXIT_OK else metrics["status"]), (what, metrics["status"])
        assert code == EXIT_OK or metrics["status"] in ("failed", "invalid"), (what, err)
