"""A scenario run behind the lab's interfaces (``twin serve``): the robots a ground station drives made
``external``, the run served through ``twin.real.serve.server``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from twin.real.serve.server import ServeIO, ServeOptions
from twin.run.runner import RunOutcome, run_scenario
from twin.run.stations import check_controllers
from twin.scenario import ExternalCfg, Scenario, ScenarioError, TrackingCfg, format_validation_error

DEFAULT_WATCHDOG_S = 0.5
"""The robots' firmware watchdog in a served run when the scenario sets none [s] (assumption: ten
control periods of silence, long enough for a WiFi burst, short enough to stop a robot within a few cm)."""


def with_external(scn: Scenario, scenario_file: Path, robots: Sequence[str], watchdog_s: float) -> Scenario:
    """``scn`` with the named robots' controllers made ``external`` (a tracker keeps its trajectory as the
    reference of the metrics) and the firmware watchdog armed; validated again (``ScenarioError``)."""
    raw = scn.model_dump(mode="json")
    for name in robots:
        if name not in scn.robot_names:
            raise ScenarioError(f"{scenario_file}: --external: value {name!r} is not a robot ({scn.robot_names})")
        i = scn.robot_names.index(name)
        c = scn.robots[i].controller
        reference = c.trajectory.model_dump(mode="json") if isinstance(c, TrackingCfg) else None
        raw["robots"][i]["controller"] = {"type": "external", "trajectory": reference}
    if raw.get("watchdog_s") is None:
        raw["watchdog_s"] = watchdog_s
    try:
        return Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(
            f"{format_validation_error(scenario_file, e)} (with --external {', '.join(robots)})"
        ) from None


def serve_scenario(
    scn: Scenario,
    scenario_file: Path,
    out_root: Path,
    options: ServeOptions,
    on_ready: Callable[[dict[str, Any]], None] = lambda _endpoints: None,
    progress: Any = None,
    plots: bool = True,
) -> RunOutcome:
    """Serve ``scn`` (its ``external`` robots) into ``out_root/<id>/``; ``on_ready`` gets the bound
    endpoints once every socket listens, before the server waits for its ground stations."""
    external = [i for i, r in enumerate(scn.robots) if isinstance(r.controller, ExternalCfg)]
    if not external:
        raise ScenarioError(
            f"{scenario_file}: robots: no robot has controller type 'external' (name some with --external ROBOT)"
        )
    check_controllers(scn, scenario_file, external_ok=True)
    io = ServeIO(scn.robot_names, external, options, [scn.hardware_of(n).battery_v for n in scn.robot_names])
    try:
        on_ready(io.endpoints())
        return run_scenario(scn, scenario_file, out_root, progress, plots=plots, io=io, stations=dict(io.stations()))
    finally:
        io.close()
