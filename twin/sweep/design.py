"""A campaign's design: which scenario values vary, how, and the samples drawn for them.

``--vary KEY=DIST``: ``KEY`` is a dotted path to any value of the scenario file (``mocap.latency_s``,
``faults.0.gamma``, ``robots.f1.hardware.battery_v``). A list element is named by its index, or, for a
list of named entries (robots, obstacles), by its name; ``*`` stands for every element of a list, each
getting its own draw (``robots.*.hardware.mass_kg`` on a team of three is three dimensions). Missing
mappings on the way are created (``robots.f1.hardware`` need not exist in the file).

``DIST``: ``uniform(a, b)``, ``normal(mean, std)``, ``loguniform(a, b)`` or ``choice(v1, v2, …)`` (numbers or
words, each equally likely). ``step=s`` puts a numeric distribution on a grid: ``uniform(a, b, step=s)`` draws
each of a, a + s, … (≤ b) with equal probability; ``normal`` and ``loguniform`` round their draw to the
nearest multiple of s (values that must be whole numbers of physics steps: latencies, periods). The
unit-cube points come from ``scipy.stats.qmc`` (scrambled Sobol by default, or a Latin hypercube), seeded
by the campaign seed, and are mapped through each distribution's inverse CDF; sample i's run seed is the
first word of ``numpy.random.SeedSequence(seed).spawn(samples)[i]``. The same arguments give the same
samples, whatever the backend or the number of workers.
"""

from __future__ import annotations

import copy
import math
import re
import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy import stats
from scipy.stats import qmc

from twin.scenario import ScenarioError

Sampler = Literal["sobol", "lhs"]
_DIST = re.compile(r"^\s*(uniform|normal|loguniform|choice)\s*\((.*)\)\s*$")
_STEP = re.compile(r"^\s*step\s*=\s*(.*)$")
FORMS = "uniform(a,b), normal(mean,std), loguniform(a,b) (each with an optional step=s) or choice(v1,v2,…)"


@dataclass(frozen=True)
class Distribution:
    """One varied value's distribution (module docstring)."""

    kind: str
    args: tuple[Any, ...]
    step: float | None = None

    def value(self, u: float) -> Any:
        """The value at the unit-interval point u (the inverse CDF, on the grid where ``step`` is given)."""
        if self.kind == "uniform":
            a, b = self.args
            if self.step is not None:
                points = int(math.floor((b - a) / self.step + 1e-9)) + 1
                return _on_grid(a + min(int(u * points), points - 1) * self.step)
            return a + (b - a) * u
        if self.kind == "loguniform":
            a, b = self.args
            v = float(math.exp(math.log(a) + (math.log(b) - math.log(a)) * u))
        elif self.kind == "normal":
            mean, std = self.args
            v = float(stats.norm.ppf(min(max(u, 1e-12), 1 - 1e-12), loc=mean, scale=std))
        else:
            return self.args[min(int(u * len(self.args)), len(self.args) - 1)]
        return v if self.step is None else _on_grid(round(v / self.step) * self.step)

    def text(self) -> str:
        """The distribution as ``--vary`` writes it."""
        step = "" if self.step is None else f",step={self.step:g}"
        return f"{self.kind}({','.join(f'{a:g}' if isinstance(a, float) else str(a) for a in self.args)}{step})"


def _on_grid(v: float) -> float:
    """A grid point without the float residue of its sum (0.005 + 3 × 0.001 is 0.008, not 0.008000000000000002)."""
    return float(f"{v:.12g}")


def _number(text: str) -> Any:
    text = text.strip()
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text.strip("'\"")


def parse_distribution(spec: str, where: str) -> Distribution:
    """One of :data:`FORMS` (module docstring); ``ScenarioError`` naming ``where`` and the text."""
    m = _DIST.match(spec)
    if m is None:
        raise ScenarioError(f"{where}: {spec!r} is not {FORMS}")
    kind, body = m.group(1), m.group(2)
    parts = body.split(",") if body.strip() else []
    step: float | None = None
    if parts and (s := _STEP.match(parts[-1])) is not None:
        if kind == "choice":
            raise ScenarioError(f"{where}: {spec!r}: choice takes no step (its values are the grid)")
        value = _number(s.group(1))
        if not isinstance(value, int | float) or not (math.isfinite(value) and value > 0):
            raise ScenarioError(f"{where}: {spec!r}: step must be a positive number, got {s.group(1).strip()!r}")
        step, parts = float(value), parts[:-1]
    args = tuple(_number(a) for a in parts)
    if kind == "choice":
        if not args or any(a == "" for a in args):
            raise ScenarioError(f"{where}: {spec!r}: choice needs values separated by commas, none of them empty")
        if any(isinstance(a, float) and not math.isfinite(a) for a in args):
            raise ScenarioError(f"{where}: {spec!r}: a choice must be finite")
        return Distribution(kind, args)
    if len(args) != 2 or not all(isinstance(a, int | float) and math.isfinite(a) for a in args):
        raise ScenarioError(f"{where}: {kind} takes two finite numbers, got {body!r}")
    a, b = float(args[0]), float(args[1])
    if kind in ("uniform", "loguniform") and not a < b:
        raise ScenarioError(f"{where}: {kind}({a:g}, {b:g}) needs a < b")
    if kind == "loguniform" and a <= 0:
        raise ScenarioError(f"{where}: loguniform needs a > 0")
    if kind == "normal" and b <= 0:
        raise ScenarioError(f"{where}: normal needs std > 0")
    if step is not None and kind == "uniform" and step > b - a:
        raise ScenarioError(f"{where}: {spec!r}: step {step:g} is wider than the range {b - a:g}")
    return Distribution(kind, (a, b), step)


def _child(node: Any, part: str, path: str) -> list[tuple[str, Any]]:
    """(key, element) pairs a path part names in a list (index, name or ``*``)."""
    if not isinstance(node, list):
        raise ScenarioError(f"--vary {path}: {part!r} indexes something that is not a list")
    if part == "*":  # each element by its name where it has one (robots, obstacles), else by index
        return [(str(e["name"]) if isinstance(e, dict) and "name" in e else str(i), i) for i, e in enumerate(node)]
    if part.isdigit():
        if int(part) >= len(node):
            raise ScenarioError(f"--vary {path}: index {part} is beyond the {len(node)} elements")
        return [(part, int(part))]
    for i, item in enumerate(node):
        if isinstance(item, dict) and item.get("name") == part:
            return [(part, i)]
    raise ScenarioError(f"--vary {path}: no element named {part!r}")


def expand(raw: dict[str, Any], path: str) -> list[str]:
    """The concrete dotted keys a varied path names in ``raw`` (``*`` expanded, list elements by name)."""
    parts = path.split(".")
    if "" in parts:
        raise ScenarioError(f"--vary {path}: a key is dotted names (robots.*.hardware.mass_kg), with none empty")
    if parts[0] == "seed":
        raise ScenarioError(f"--vary {path}: each sample's run seed derives from the campaign's --seed")
    keys: list[tuple[list[str], Any]] = [([], raw)]
    for part in parts:
        nxt: list[tuple[list[str], Any]] = []
        for prefix, node in keys:
            if isinstance(node, list):
                for name, index in _child(node, part, path):
                    nxt.append(([*prefix, name], node[index]))
            elif node is None or isinstance(node, dict):
                nxt.append(([*prefix, part], None if node is None else node.get(part)))
            else:
                where = ".".join(prefix)
                raise ScenarioError(f"--vary {path}: {where} is a value ({node!r}), not a mapping with a key {part!r}")
        keys = nxt
    return [".".join(k) for k, _ in keys]


def set_value(raw: dict[str, Any], key: str, value: Any) -> None:
    """Set the concrete dotted ``key`` (from :func:`expand`) in ``raw``, creating mappings on the way."""
    node: Any = raw
    parts = key.split(".")
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            index = int(part) if part.isdigit() else next(j for j, e in enumerate(node) if e.get("name") == part)
            if last:
                node[index] = value
            else:
                node = node[index]
        elif last:
            node[part] = value
        else:
            if node.get(part) is None:  # absent, or null in the file: a mapping to fill
                node[part] = {}
            node = node[part]


@dataclass(frozen=True)
class Design:
    """The varied keys (expanded), their distributions and the campaign's samples."""

    keys: tuple[str, ...]
    distributions: tuple[Distribution, ...]
    samples: int
    seed: int
    sampler: Sampler = "sobol"

    def unit_points(self) -> np.ndarray:
        """(samples, dimensions) points in [0, 1)."""
        d = len(self.keys)
        if d == 0:
            return np.zeros((self.samples, 0))
        engine = (
            qmc.Sobol(d, scramble=True, seed=self.seed)
            if self.sampler == "sobol"
            else qmc.LatinHypercube(d, seed=self.seed)
        )
        with warnings.catch_warnings():  # any N (a power of two keeps Sobol's balance: docs/sweep.md)
            warnings.simplefilter("ignore", UserWarning)
            return engine.random(self.samples)

    def values(self) -> list[dict[str, Any]]:
        """Each sample's varied values, by expanded key."""
        points = self.unit_points()
        return [
            {k: _plain(dist.value(float(u))) for k, dist, u in zip(self.keys, self.distributions, row)}
            for row in points
        ]

    def seeds(self) -> list[int]:
        """Each sample's run seed (module docstring)."""
        return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(self.seed).spawn(self.samples)]

    def scenario(self, raw: dict[str, Any], values: dict[str, Any], seed: int) -> dict[str, Any]:
        """The scenario file's mapping with one sample's values and seed."""
        out = copy.deepcopy(raw)
        for key, value in values.items():
            set_value(out, key, value)
        out["seed"] = seed
        return out


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def make_design(raw: dict[str, Any], vary: list[str], samples: int, seed: int, sampler: Sampler) -> Design:
    """The design of ``--vary KEY=DIST …`` over the scenario mapping ``raw``."""
    keys: list[str] = []
    dists: list[Distribution] = []
    for spec in vary:
        path, sep, dist = spec.partition("=")
        if not sep or not path.strip():
            raise ScenarioError(
                f"--vary {spec!r}: expected KEY=DIST, e.g. robots.f1.hardware.battery_v=uniform(11,12.6)"
            )
        d = parse_distribution(dist, f"--vary {path.strip()}")
        for key in expand(raw, path.strip()):
            if key in keys:
                raise ScenarioError(f"--vary {path}: {key} is varied twice: give each key once")
            keys.append(key)
            dists.append(d)
    if samples < 1:
        raise ScenarioError(f"--samples: {samples} must be at least 1")
    return Design(tuple(keys), tuple(dists), samples, seed, sampler)
