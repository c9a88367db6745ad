"""The team executive's settings (the scenario's ``ftcc`` block, built in ``twin.run.stations``), the virtual
faulty robot of thesis §5.4, and what the executive returns each period (:class:`Rewiring`).

Imports only ``controllers``: a real lab builds the same objects from its own configuration.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, NamedTuple

from controllers.fault.ftcc import FTCCParams
from controllers.station.contract import StationCommand
from controllers.station.moving_reconfiguration import TransitionParams
from controllers.station.planned_reconfiguration import PlanningParams, TeamEvent


@dataclass(frozen=True)
class VirtualFault:
    """A team member that exists only on paper (thesis §5.4: three real robots "plus a virtual faulty
    one"): it holds ``slot_m`` [m] (leader frame) until ``t_s`` [s], when a severe fault of γ = ``gamma``
    on its ``wheel`` is reported as if its own FDD had diagnosed it; it is then out of the formation,
    stopped at ``parked_at_m`` [m] (world frame), a fixed obstacle for the chapter-5 planner."""

    robot: str
    slot_m: tuple[float, float]
    t_s: float
    wheel: str
    gamma: float
    parked_at_m: tuple[float, float]


@dataclass(frozen=True)
class ExecutiveParams:
    """Settings of the team executive (the scenario's ``ftcc`` block)."""

    ftcc: FTCCParams = field(default_factory=FTCCParams)
    park_distance_m: float = 1.0
    """The leaving robot drives this far, 45° off its heading away from the team (0: stops in place)."""
    park_speed_m_s: float = 0.1
    park_hold_s: float = 2.0
    """Zero duty from this long [s] after the parking reference has arrived (assumption: settling)."""
    done_tolerance_m: float = 0.1
    """Every healthy follower this close to its reference [m]: the re-assignment is done."""
    done_timeout_s: float = 60.0
    """Not done this long [s] after the slot ramps end: ``reconfiguration_failed`` with the residuals."""
    reconfiguration: Literal["formation", "pso"] = "formation"
    transition: TransitionParams = field(default_factory=TransitionParams)
    """``formation``: the checked transition on the move (``controllers.station.moving_reconfiguration``)."""
    planning: PlanningParams = field(default_factory=PlanningParams)
    settle_s: float = 4.0
    """With PSO: the team rests this long [s] after the pause ramp before the plan is made."""
    virtual_fault: VirtualFault | None = None
    avoidance_range_m: float = 0.0
    """The followers' impedance avoidance acts out to this range [m] (0: none run it)."""


class Rewiring(NamedTuple):
    """What the executive asks for after one period: log ``events``, send ``commands`` to the stations,
    and let each robot in ``follows`` listen to the named leader's broadcasts (None: to nobody)."""

    events: list[TeamEvent]
    commands: list[tuple[str, StationCommand]]
    follows: dict[str, str | None]
