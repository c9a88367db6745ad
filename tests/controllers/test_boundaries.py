"""Package boundaries: every module of ``controllers`` imports with ``twin`` and ``mujoco`` unimportable,
``twin.lab`` (the lab-chain blocks) with ``mujoco`` unimportable, and none of them nor ``twin`` with a GPL
package; no module over 450 lines and at most ten entries at the top of ``twin/`` (the layout of issue 12)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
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
