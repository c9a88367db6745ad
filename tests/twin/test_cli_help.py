"""Every option of every command names its default in ``--help`` (an on/off flag is off by default), so a user
never has to read the code to know what a command does when an option is left out."""

from __future__ import annotations

import argparse
import importlib.util
from collections.abc import Iterator
from pathlib import Path

from twin.cli import _parser

ROOT = Path(__file__).resolve().parents[2]


def _silent_defaults(p: argparse.ArgumentParser, name: str) -> Iterator[str]:
    """Each option of ``p`` and its subcommands whose help names neither its default nor that it is required."""
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sub, sp in a.choices.items():
                yield from _silent_defaults(sp, f"{name} {sub}")
        elif a.option_strings and not isinstance(
            a, (argparse._HelpAction, argparse._VersionAction, argparse._StoreTrueAction)
        ):
            text = a.help or ""
            if "default" not in text and not (a.required and "required" in text):
                yield f"{name} {a.option_strings[-1]}: {text!r}"


def test_every_twin_option_names_its_default() -> None:
    assert list(_silent_defaults(_parser(), "twin")) == []


def test_the_example_ground_station_names_its_defaults_and_says_what_it_is() -> None:
    spec = importlib.util.spec_from_file_location("ground_station", ROOT / "examples" / "ground_station.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    p = module.parser()
    assert list(_silent_defaults(p, "ground_station.py")) == []
    assert p.description.rstrip().endswith("as it would drive the real QGV.")  # a whole sentence
