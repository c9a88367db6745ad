"""What the multi-rate loop (``twin.run.loop``) drives: each robot's lab chain, the world outside the
process that a served run answers to (:class:`LoopIO`, ``twin serve``), and the UAVs the robots carry
(:class:`AerialTeam`, ``twin.run.aerial``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from controllers.station.contract import PoseSample, RobotStation
from twin.lab.encoders import Encoders
from twin.lab.motor_driver import MotorDriver
from twin.lab.radio import RadioLink
from twin.lab.sensor_faults import RobotFaults
from twin.outputs.runlog import RunLog


@dataclass
class RobotChain:
    """One robot's lab chain: ground station → radio → motor driver, and its wheel encoders."""

    name: str
    station: RobotStation
    radio: RadioLink
    driver: MotorDriver
    encoders: Encoders
    leader: int | None = None  # row of the robot whose broadcast this one follows
    team_link: RadioLink | None = None  # the leader → this robot broadcast link
    deadline: bool = False  # a step longer than the control period is not sent
    faults: RobotFaults | None = None  # sensor and link faults (encoders, OptiTrack, radio)


class LoopIO(Protocol):
    """The world outside the twin's process that the loop serves (module docstring; ``twin.real.serve``)."""

    def start(self, log: RunLog) -> None:
        """Before the first tick (may block until the outside is there); ``log`` is the run's."""

    def metrics(self) -> dict[str, object]:
        """Figures for ``metrics.json`` at the end of the run."""

    def on_mocap(self, samples: list[PoseSample]) -> None:
        """Samples that have just reached the ground station, in arrival order (at every exposure tick)."""

    def before_control(self, t: float, counts: np.ndarray, speeds: np.ndarray, supply_v: np.ndarray) -> None:
        """Every robot's encoder counts and speeds [rad/s] (N, 2) read for the period starting at t [s], and
        its battery's terminal voltage [V] (N,), before any station steps."""

    def commands(self, t: float) -> list[tuple[int, np.ndarray]]:
        """(robot row, duty) that arrived since the last tick, to send over the radio at t [s]."""

    def pace(self, t_next: float) -> None:
        """Return when the simulation may advance to t_next [s]."""


class AerialTeam(Protocol):
    """UAVs flown in the same physics (the fire mission): stepped every ``n_ticks`` physics steps, after the
    tick's radio packets (step 4 of ``twin.run.loop``), with the plant's state as it is then."""

    n_ticks: int

    def step(self, t: float) -> None:
        """Sense, decide and set the rotors' thrusts for the period starting at t [s]."""
