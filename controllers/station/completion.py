"""Whether a re-assignment has completed: the team executive's check after the slots change (§4.2).

Once the healthy followers' slot ramps have ended, every period compares each follower's distance to its
new reference with ``tolerance_m``: all within it → ``reconfiguration_done``; still not ``timeout_s``
after the ramps' end → ``reconfiguration_failed`` with each follower's residual (the team goes on under
formation control as it is: nothing is stopped, the failure is reported). A follower without a
reference this period counts as not within it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from controllers.numerics import TIME_TOL_S
from controllers.station.planned_reconfiguration import TeamEvent


@dataclass
class CompletionWatch:
    tolerance_m: float
    """Every healthy follower this close to its new reference [m]: done."""
    timeout_s: float
    """Not done this long [s] after the last slot ramp ends: failed."""
    _decided: float | None = None
    _ramps_end: float = -math.inf

    @property
    def pending(self) -> bool:
        return self._decided is not None

    def start(self, t_decision: float, ramps_end_s: float) -> None:
        """A re-assignment decided at ``t_decision`` whose slot ramps end at ``ramps_end_s`` [s]."""
        self._decided, self._ramps_end = t_decision, ramps_end_s

    def check(self, t: float, leader: str, errors: Mapping[str, float | None]) -> TeamEvent | None:
        """This period's verdict from each follower's distance to its reference [m] (None: none)."""
        if self._decided is None or t <= self._decided or t < self._ramps_end - TIME_TOL_S:
            return None
        known = [e for e in errors.values() if e is not None]
        worst = max(known, default=math.inf)
        duration = t - self._decided
        if len(known) == len(errors) and worst <= self.tolerance_m:
            self._decided = None
            return ("reconfiguration_done", leader, {"duration_s": duration, "max_error_m": worst})
        if t >= self._ramps_end + self.timeout_s - TIME_TOL_S:
            self._decided = None
            reason = f"a follower still beyond {self.tolerance_m:g} m of its slot {self.timeout_s:g} s after the ramps"
            fields = {"reason": reason, "team": "in formation", "duration_s": duration}
            return ("reconfiguration_failed", leader, fields | {"residual_m": dict(errors), "max_error_m": worst})
        return None
