"""Scenario files: the YAML schema (``robots``: what each robot is; ``schema``: the experiment) and loading
(``files``). A scenario is one experiment of the thesis (ids in ``docs/scenarios.md``) or a validation
run. Imports pydantic, yaml, ``controllers`` and ``twin.lab`` (sensor profiles); never mujoco.

The public names are re-exported here: ``from twin.scenario import Scenario, load_scenario``.
"""

from twin.scenario.files import (
    SCENARIO_DIR,
    ScenarioError,
    format_validation_error,
    list_scenarios,
    load_scenario,
    resolve_relative,
    scenario_dict,
    scenario_path,
)
from twin.scenario.ftcc import FTCCCfg, VirtualFaultCfg
from twin.scenario.hardware import HardwareCfg
from twin.scenario.robots import (
    ChirpCfg,
    ControllerCfg,
    DutyStepCfg,
    ExternalCfg,
    FaultCfg,
    FormationCfg,
    ObstacleCfg,
    OpenLoopCfg,
    Pose,
    PythonCfg,
    ReplayCfg,
    RobotCfg,
    TrackingCfg,
)
from twin.scenario.schema import MetricsCfg, MocapOverrides, RadioOverrides, Scenario, TimingCfg, ensure_multiple
from twin.scenario.trajectories import CircleCfg, LissajousCfg, PolylineCfg, TrajectoryCfg

__all__ = [
    "SCENARIO_DIR",
    "ChirpCfg",
    "CircleCfg",
    "ControllerCfg",
    "DutyStepCfg",
    "ExternalCfg",
    "FTCCCfg",
    "FaultCfg",
    "FormationCfg",
    "HardwareCfg",
    "LissajousCfg",
    "MetricsCfg",
    "MocapOverrides",
    "ObstacleCfg",
    "OpenLoopCfg",
    "PolylineCfg",
    "Pose",
    "PythonCfg",
    "RadioOverrides",
    "ReplayCfg",
    "RobotCfg",
    "Scenario",
    "ScenarioError",
    "TimingCfg",
    "TrackingCfg",
    "TrajectoryCfg",
    "VirtualFaultCfg",
    "ensure_multiple",
    "format_validation_error",
    "list_scenarios",
    "load_scenario",
    "resolve_relative",
    "scenario_dict",
    "scenario_path",
]
