"""Scenario schema: the chapter-4 FTCC supervisor's block (``ftcc:``), with the chapter-5 planner's settings
and §5.4's virtual faulty robot."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from controllers.qgv import Wheel
from twin.scenario.robots import MAX_REFERENCE_SPEED_M_S
from twin.scenario.strict import MAX_TIME_S, Strict, Time, Vec2

_Strict = Strict


class VirtualFaultCfg(_Strict):
    """A team member that exists only on paper (thesis §5.4: three real robots "plus a virtual faulty
    one"): it holds ``slot_m`` [m] (leader frame) in the formation until ``t_s`` [s], when a severe fault
    of γ = ``gamma`` on its ``wheel`` is reported to the supervisor as if its own FDD had diagnosed it;
    it is then out of the formation, stopped at ``parked_at_m`` [m] (world frame), a fixed obstacle for
    the chapter-5 planner. No body, no logs: it appears in ``events.jsonl`` only."""

    robot: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    """The virtual robot's name (lower case, digits, _): not a real robot of the scenario."""
    slot_m: Vec2
    """Its slot (x, y) in the leader's frame before the fault [m]."""
    t_s: Time
    """When its severe fault is reported to the supervisor, in run time [s]."""
    wheel: Wheel = "right"
    """The wheel of the reported fault."""
    gamma: float = Field(default=0.9, gt=0, le=1)
    """γ of the reported loss of effectiveness (0–1], fed to the diagnosis window as a real robot's γ̂."""
    parked_at_m: Vec2
    """Where it stands after the fault, world frame [m]: a fixed obstacle for the chapter-5 planner; on the
    floor."""


class FTCCCfg(_Strict):
    """The chapter-4 FTCC supervisor (``controllers.fault.ftcc``, Algorithm 4.1): decision on the first detection
    of each robot's FDD (``fdd: true`` on the trackers), then re-assignment or re-coordination.

    ``hungarian`` needs the new formation: ``new_slots_m`` (leader frame [m], named S1, S2, … in order)
    or a ``new_shape`` of Fig. 4.6's library (``controllers.fault.assignment.FORMATION_LIBRARY``) with
    ``new_spacing_m``. The leaving robot drives ``park_distance_m`` at ``park_speed_m_s`` 45° off its
    heading away from the team, then stops (``park_distance_m: 0`` stops it where it is)."""

    method: Literal["graph", "hungarian"] = "hungarian"
    """How the task is re-assigned after a severe fault: "graph", the reconfiguration embedded for the faulty
    robot (§4.2.1); "hungarian", the new formation's slots assigned by eqs. 4.35–4.37 (§4.2.2)."""
    new_slots_m: list[Vec2] = Field(default_factory=list)
    """``hungarian``: the new formation's follower slots S (x, y) in the leader's frame [m], named S1, S2, …
    in order; one per follower left after the fault (or give ``new_shape``)."""
    new_shape: str | None = None
    """``hungarian``: a shape of Fig. 4.6's library for the team after the fault (e.g. "triangle", "column",
    "line"; ``controllers.fault.assignment.FORMATION_LIBRARY``), instead of ``new_slots_m``."""
    new_spacing_m: float = Field(default=1.0, gt=0)
    """The spacing ``new_shape``'s unit slots are scaled by [m]."""
    recoordination: Literal["time_scaling", "state_scaling"] = "time_scaling"
    """After a non-severe fault: "time_scaling", the leader's reference runs at 1 − γ̂ of its speed on the same
    path; "state_scaling", eq. 4.38 literally (the position jumps). docs/decisions.md, "re-coordination"."""
    diagnosis_window_s: float = Field(default=0.5, ge=0, le=MAX_TIME_S)
    """From a robot's first detection to the decision [s], taken on the median γ̂ over the window. Assumption:
    longer than the 5-sample detection persistence, far shorter than the thesis's 2 s to convergence."""
    park_distance_m: float = Field(default=1.0, ge=0)
    """How far the leaving robot drives, 45° off its heading away from the team, before it stops [m] (the first
    parking place tried; the contact check may take a farther one); 0: it stops where it is."""
    park_speed_m_s: float = Field(default=0.1, gt=0)
    """The leaving robot's speed to its parking place [m/s], lowered to what its diagnosed motor allows
    (controllers.station.moving_reconfiguration)."""
    done_tolerance_m: float = Field(default=0.1, gt=0)
    """The re-assignment is done (``reconfiguration_done``) once every healthy follower is this close to its
    new reference and the slot ramps have ended [m]. Assumption."""
    done_timeout_s: float = Field(default=60.0, gt=0, le=MAX_TIME_S)
    """Not within ``done_tolerance_m`` this long after the slot ramps end [s]: ``reconfiguration_failed``
    with each residual."""
    reconfiguration: Literal["formation", "pso"] = "formation"
    """How the healthy followers reach their new slots: "formation" (the formation controller drives them
    there) or "pso" (chapter 5: the team stops, CPTD + PSO plans minimum-time paths, the followers track them,
    then the formation controller takes over and the leader resumes)."""
    transition_speed_m_s: float = Field(default=0.4, gt=0, le=MAX_REFERENCE_SPEED_M_S)
    """``reconfiguration: formation``: the followers' slot changes ramp in the leader's frame at most this fast
    [m/s] (and within each follower's v_max), checked for contact before they are committed
    (controllers.station.moving_reconfiguration)."""
    mirror: bool = False
    """``hungarian``: the new formation's mirror image (y → −y in the leader's frame) is an option too (the
    cheaper clear one is taken)."""
    pso_intervals: int = Field(default=2, ge=1, le=10)
    """``reconfiguration: pso``: n, the constant-input intervals of each planned path (eqs. 5.40–5.43).
    Default 2 (docs/decisions.md, "intervals": the thesis does not give n)."""
    pso_safety_distance_m: float = Field(default=0.5, gt=0)
    """``pso_clearance: points``: D, the planner's distance kept between the robots' q [m] (Table 5.1)."""
    pso_clearance: Literal["bodies", "points"] = "bodies"
    """What the planner keeps apart: "bodies" (footprint circles, 2·R + ``pso_body_margin_m`` between body
    centres: contact-free whatever the headings) or "points" (the thesis: ``pso_safety_distance_m`` between q)."""
    pso_body_margin_m: float = Field(default=0.08, ge=0, le=2)
    """``pso_clearance: bodies``: the gap kept between the footprints' circles [m], room for the tracking
    error of the execution."""
    pso_settle_s: float = Field(default=4.0, ge=0, le=MAX_TIME_S)
    """``reconfiguration: pso``: how long the team rests after the leader's reference has come to rest,
    before the plan is made [s]."""
    virtual_fault: VirtualFaultCfg | None = None
    """A team member that exists only on paper and reports a severe fault (thesis §5.4); ``hungarian`` only.
    None: no virtual robot."""
