"""Plug-in controllers from a scenario's ``controller: {type: python, factory: "module:callable", params}``.

The module is looked up next to the scenario file first (``<folder>/module.py`` or the package
``<folder>/module/``), then on the Python path. A module of the same name already imported from another
file is imported afresh from the scenario's folder: two scenarios in two folders each get their own.
Everything that can go wrong before the run (no such module, no such callable, the factory raising or
returning an object without ``step``) is a :class:`twin.scenario.ScenarioError` that names the file, the
field and the value, raised before anything is written; what goes wrong during the run (``step`` raising)
fails the run like any station's bug (a ``run_failed`` event with the traceback, exit 1).
"""

from __future__ import annotations

import importlib
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from controllers.station.plugin import PluginStation
from twin.scenario import PythonCfg, ScenarioError


def _module_in(folder: Path, module: str) -> Path | None:
    """The file ``module`` would be loaded from inside ``folder``, or None."""
    base = folder.joinpath(*module.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate.resolve()
    return None


def _import(module: str, folder: Path) -> ModuleType:
    local = _module_in(folder, module)
    if local is None:
        return importlib.import_module(module)
    top = module.split(".")[0]
    loaded_from = getattr(sys.modules.get(module), "__file__", None)
    if loaded_from is not None and Path(loaded_from).resolve() == local:
        return sys.modules[module]
    for name in [m for m in sys.modules if m == top or m.startswith(top + ".")]:
        del sys.modules[name]  # another folder's module of the same name
    sys.path.insert(0, str(folder))
    try:
        importlib.invalidate_caches()
        return importlib.import_module(module)
    finally:
        sys.path.remove(str(folder))


def load_factory(cfg: PythonCfg, scenario_file: Path, key: str) -> Callable[[dict[str, Any]], Any]:
    """The callable ``cfg.factory`` names; ``key`` is the controller's field path (``robots.0.controller``)."""
    module, _, name = cfg.factory.partition(":")
    where = f"{scenario_file}: {key}.factory: value {cfg.factory!r}"
    try:
        mod = _import(module, Path(scenario_file).parent)
    except Exception as e:  # an import error, or the module's own code raising
        raise ScenarioError(f"{where}: cannot import {module!r} ({type(e).__name__}: {e})") from None
    factory = getattr(mod, name, None)
    if not callable(factory):
        raise ScenarioError(f"{where}: {module!r} ({mod.__file__}) has no callable {name!r}")
    return factory


def plugin_station(cfg: PythonCfg, scenario_file: Path, key: str) -> PluginStation:
    """The station of a plug-in controller: ``factory(params)`` behind the contract."""
    factory = load_factory(cfg, scenario_file, key)
    where = f"{scenario_file}: {key}.factory: value {cfg.factory!r}"
    try:
        controller = factory(dict(cfg.params))
    except Exception as e:
        last = traceback.format_exc().strip().splitlines()[-1]
        raise ScenarioError(f"{where}: the factory raised with params {dict(cfg.params)!r}: {last}") from e
    try:
        return PluginStation(controller)
    except TypeError as e:
        raise ScenarioError(f"{where}: {e}") from None
