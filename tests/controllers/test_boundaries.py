"""Package boundaries: every module of ``controllers`` imports with ``twin`` and ``mujoco`` unimportable,
``twin.lab`` (the lab-chain blocks) with ``mujoco`` unimportable, and none of them nor ``twin`` with a GPL
package; no module over 450 lines and at most ten entries at the top of ``twin/`` (the layout of issue 12);
no module docstring over 30 lines; the rooms of ``controllers`` import only from rooms below them, and no
modules import each other in a circle (issue 33)."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _import_all(package: str, blocked: tuple[str, ...]) -> subprocess.CompletedProcess[str]:
    script = textwrap.dedent(f"""
        import importlib, pkgutil, sys
        for name in {blocked!r}:
            sys.modules[name] = None
        package = importlib.import_module({package!r})
        names = [m.name for m in pkgutil.walk_packages(package.__path__, {package!r} + ".")]
        for name in names:
            importlib.import_module(name)
        print(len(names))
    """)
    return subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)


GPL = ("evo",)
"""GPL packages: test-only references (twin compare is tested against evo), never imported by the project."""


@pytest.mark.parametrize(
    ("package", "blocked"),
    [("controllers", ("twin", "mujoco", *GPL)), ("twin.lab", ("mujoco", *GPL)), ("twin", GPL)],
)
def test_package_imports_without_what_it_must_not_use(package: str, blocked: tuple[str, ...]) -> None:
    proc = _import_all(package, blocked)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) >= 5  # the walk found the package's modules


MAX_MODULE_LINES = 450
"""Issue 12's bound: a module longer than this is several modules in one."""


def test_modules_stay_small_and_the_twin_shows_its_rooms() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for package in ("twin", "controllers")
        for p in (ROOT / package).rglob("*.py")
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert long == {}
    top = sorted(p.name for p in (ROOT / "twin").iterdir() if p.name != "__pycache__")
    assert len(top) <= 10, top


MAX_MODULE_DOCSTRING_LINES = 30
"""Issue 33's bound: a module docstring longer than this says more than what the module does, its equations, units
and contract; the measurements and the alternatives that were rejected belong in ``docs/decisions.md``."""


def test_module_docstrings_say_what_not_the_history() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for package in ("twin", "controllers")
        for p in (ROOT / package).rglob("*.py")
        if (n := len((ast.get_docstring(ast.parse(p.read_text()), clean=False) or "").splitlines()))
        > MAX_MODULE_DOCSTRING_LINES
    }
    assert long == {}


MAX_FOLDER_MODULES = 12
"""Issue 33's bound: a folder of more modules than this (besides ``__init__``) is hard to find one's way in."""


def test_a_folder_of_many_modules_says_why_in_its_init() -> None:
    """A folder with more than :data:`MAX_FOLDER_MODULES` modules says in its ``__init__``'s docstring why it
    holds them all ("holds N modules because …"), or it is split."""
    unexplained = {}
    for package in ("twin", "controllers"):
        for init in (ROOT / package).rglob("__init__.py"):
            n = sum(1 for f in init.parent.glob("*.py") if f.name != "__init__.py")
            doc = ast.get_docstring(ast.parse(init.read_text())) or ""
            if n > MAX_FOLDER_MODULES and f"holds {n} modules because" not in " ".join(doc.split()):
                unexplained[str(init.parent.relative_to(ROOT))] = n
    assert unexplained == {}


ROOMS = {"qgv": 0, "numerics": 0, "drive": 1, "tracking": 2, "formation": 3, "aerial": 4, "fault": 4}
ROOMS |= {"reconfiguration": 4, "station": 5}
"""The floors of ``controllers`` (thesis chapters): a module imports from its own room or a lower floor,
never from a room above it or beside it."""


def _imports() -> dict[str, set[str]]:
    """Module → the project's modules it imports, at the top or inside a function (``twin``, ``controllers``)."""
    modules = {
        ".".join(f.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"): f
        for package in ("twin", "controllers")
        for f in (ROOT / package).rglob("*.py")
    }
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, file in modules.items():
        for node in ast.walk(ast.parse(file.read_text())):
            names: list[str] = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            graph[module] |= {n for n in names if n in modules and n != module}
    return graph


def test_no_modules_import_each_other_in_a_circle() -> None:
    try:
        TopologicalSorter(_imports()).prepare()
    except CycleError as e:
        pytest.fail(f"an import circle: {' -> '.join(e.args[1])}")


def test_each_room_of_controllers_imports_only_from_below() -> None:
    graph = _imports()
    rooms = {m: m.split(".")[1] for m in graph if m.startswith("controllers.")}
    assert set(rooms.values()) == set(ROOMS), sorted(set(rooms.values()) ^ set(ROOMS))
    upward = [
        f"{m} -> {n}"
        for m, room in rooms.items()
        for n in graph[m]
        if n in rooms and rooms[n] != room and ROOMS[rooms[n]] >= ROOMS[room]
    ]
    assert not upward, upward
