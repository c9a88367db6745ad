"""Where the models, scenarios and campaigns that twin runs are found.

An installed wheel carries them inside the package, at ``twin/data/<kind>/`` (``pyproject.toml``,
``force-include``), found through :mod:`importlib.resources`. Run from a checkout (or an editable install of
one), the package has no ``data/``: they are the repository's own top-level ``models/``, ``scenarios/`` and
``campaigns/``. Neither depends on the working directory.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Literal

Kind = Literal["models", "scenarios", "campaigns"]

CHECKOUT = Path(__file__).resolve().parents[2]
"""The repository root when twin runs from a checkout."""


def shipped(kind: Kind) -> Path:
    """The folder of ``kind`` this twin runs with: the installed package's copy, else the checkout's."""
    packaged = resources.files("twin") / "data" / kind
    if packaged.is_dir():
        # a wheel installs as files on disk; MuJoCo opens the models by path, so a zipped package is refused
        if not isinstance(packaged, Path):
            raise RuntimeError(f"twin's {kind} are inside an archive ({packaged}); install the wheel unzipped")
        return packaged
    return CHECKOUT / kind
