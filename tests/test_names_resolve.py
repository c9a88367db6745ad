"""Every dotted name of the project that the docs and the docstrings name (``twin.…``, ``controllers.…``)
resolves to a module or an attribute of one, and every path they name (``twin/…``, ``controllers/…``,
``tests/…``, ``docs/…``) exists: a moved or deleted module leaves no stale reference behind."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOTTED = re.compile(r"(?<![\w./-])((?:twin|controllers)(?:\.[A-Za-z_][A-Za-z0-9_]*)+)")
PATH = re.compile(
    r"(?<![\w./-])((?:twin|controllers|tests|docs|tools|models|examples|scenarios|campaigns)/[\w./-]*\w)(?![\w*{])"
)
# names that look dotted but are files or placeholders, not modules
NOT_NAMES = re.compile(r"\.(ya?ml|json|py|md|xml|csv|mat|mcap|parquet|html|png|mp4)$")


def _texts() -> list[tuple[str, str]]:
    """(where, text): each docs page, and each module's docstrings and comments."""
    out = [(str(p.relative_to(ROOT)), p.read_text()) for p in (ROOT / "docs").rglob("*.md")]
    out += [(str(p.relative_to(ROOT)), p.read_text()) for p in (ROOT / "README.md", *ROOT.glob("models/*/README.md"))]
    for package in ("twin", "controllers"):
        for p in (ROOT / package).rglob("*.py"):
            source = p.read_text()
            # docstrings, and the strings below attributes that document them
            docs = [
                n.value.value
                for n in ast.walk(ast.parse(source))
                if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)
            ]
            comments = [line.split("#", 1)[1] for line in source.splitlines() if "#" in line]
            out.append((str(p.relative_to(ROOT)), "\n".join(str(d) for d in docs) + "\n" + "\n".join(comments)))
    return out


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


TEXTS = _texts()


def test_every_dotted_name_resolves() -> None:
    stale = sorted(
        {
            f"{where}: {name}"
            for where, text in TEXTS
            for name in DOTTED.findall(text)
            if not NOT_NAMES.search(name) and not _resolves(name.rstrip("."))
        }
    )
    assert not stale, stale


@pytest.mark.parametrize("where", sorted({w for w, _ in TEXTS if w.endswith(".md")}))
def test_every_path_a_page_names_exists(where: str) -> None:
    text = dict(TEXTS)[where]
    missing = sorted(
        {
            p
            for p in PATH.findall(text)
            if "*" not in p and "<" not in p and not (ROOT / p).exists() and not (ROOT / p.split("::")[0]).exists()
        }
    )
    assert not missing, missing
