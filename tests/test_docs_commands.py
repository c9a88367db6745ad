"""The command blocks of README.md and docs/ are executable documentation: each page's runnable blocks run,
in order, in a fresh copy of the repository (its tracked files, this environment's ``.venv``), and each
must exit 0 and make the files its marker names. A block that cannot run on CI says why.

Every fenced block names its language; a shell block (``bash``, ``sh``) is preceded by one marker line:

    <!-- docs-test: run -->                                   runs as written
    <!-- docs-test: run | replace --samples 64 => --samples 4 | makes sweeps/exp1/summary.parquet -->
    <!-- docs-test: skip a Ray cluster on other hosts -->     does not run, for that reason

``replace OLD => NEW`` shortens a block for CI (a duration, a sample count); the marker is the page's word
that it does. ``makes PATH`` (one or more, space-separated) are files the block must leave behind.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
SHELL = ("bash", "sh")
FENCE = re.compile(r"^(?P<indent> *)```(?P<lang>[\w+-]*)[^\n]*\n(?P<code>.*?)^(?P=indent)```", re.M | re.S)
MARKER = re.compile(r"<!-- docs-test: (?P<what>run|skip)(?P<rest>.*?)\s*-->\s*$")
BLOCK_TIMEOUT_S = 600


@dataclass
class Block:
    page: str
    line: int
    lang: str
    code: str
    marker: str | None
    rest: str = ""
    replace: list[tuple[str, str]] = field(default_factory=list)
    makes: list[str] = field(default_factory=list)


def _blocks(page: Path) -> list[Block]:
    text = page.read_text()
    out = []
    for m in FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        before = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = MARKER.search(before)
        block = Block(str(page.relative_to(ROOT)), line, m["lang"], m["code"], marker and marker["what"])
        if marker:
            block.rest = marker["rest"].strip()
            for part in (p.strip() for p in block.rest.split("|")[1:] if block.marker == "run"):
                if part.startswith("replace "):
                    old, new = part.removeprefix("replace ").split(" => ")
                    block.replace.append((old, new))
                elif part.startswith("makes "):
                    block.makes += part.removeprefix("makes ").split()
        out.append(block)
    return out


BLOCKS = [b for page in PAGES for b in _blocks(page)]


def test_every_block_names_its_language_and_every_shell_block_is_run_or_skipped_with_a_reason() -> None:
    unnamed = [f"{b.page}:{b.line}" for b in BLOCKS if not b.lang]
    assert not unnamed, f"fenced blocks without a language: {unnamed}"
    unmarked = [f"{b.page}:{b.line}" for b in BLOCKS if b.lang in SHELL and b.marker is None]
    assert not unmarked, f"shell blocks with no docs-test marker on the line before: {unmarked}"
    unexplained = [f"{b.page}:{b.line}" for b in BLOCKS if b.marker == "skip" and len(b.rest) < 10]
    assert not unexplained, f"skipped blocks that do not say why: {unexplained}"
    assert sum(b.marker == "run" for b in BLOCKS) >= 10
    for b in BLOCKS:
        for old, _ in b.replace:
            assert old in b.code, f"{b.page}:{b.line}: replace {old!r}: not in the block"


def _fresh_copy(dest: Path) -> None:
    """The repository's tracked files, and this environment's ``.venv`` (as a user's clone has after
    ``make``)."""
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for name in listed.splitlines():
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    (dest / ".venv").symlink_to(ROOT / ".venv")


RUN_PAGES = sorted({b.page for b in BLOCKS if b.marker == "run"})


@pytest.mark.parametrize("page", RUN_PAGES)
def test_the_runnable_blocks_of_a_page_run_in_order(page: str, tmp_path: Path) -> None:
    work = tmp_path / "clone"
    _fresh_copy(work)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"MPLBACKEND": "Agg", "NO_MKDOCS_2_WARNING": "1"}
    for b in (b for b in BLOCKS if b.page == page and b.marker == "run"):
        code = b.code
        for old, new in b.replace:
            code = code.replace(old, new)
        proc = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", code],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            timeout=BLOCK_TIMEOUT_S,
        )
        assert proc.returncode == 0, (
            f"{page}:{b.line}: exit {proc.returncode}\n{proc.stdout[-1500:]}\n{proc.stderr[-3000:]}"
        )
        missing = [f for f in b.makes if not (work / f).exists()]
        assert not missing, f"{page}:{b.line}: the block did not make {missing}"
