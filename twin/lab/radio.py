"""Wireless link between the ground station and a robot (or the team broadcast link).

The ground station sends each robot's PWM command over a wireless network (thesis §2.7.2); the
robot's HiQ applies the newest command it has received and keeps applying it until a newer one
arrives (a lost packet leaves the previous command in force). The same class carries any float
array, so it also models the team link that broadcasts the leader's state.

Model (kept deliberately simple):

- constant one-way delay ``delay_s`` (no jitter), so packets arrive in the order they were sent;
- packet loss from a two-state Gilbert-Elliott channel. At each packet the channel state first
  steps (Good -> Bad with ``p_good_to_bad``, Bad -> Good with ``p_bad_to_good``), then the packet is
  lost with probability ``loss_prob`` in Good and with probability 1 in Bad (Gilbert's original
  model). With ``p_good_to_bad = 0`` (the default) losses are i.i.d. with ``loss_prob``. A Bad
  sojourn, i.e. a burst of consecutive losses caused by the burst state, lasts on average
  ``1 / p_bad_to_good`` packets; the stationary loss fraction is
  ``pi_bad + (1 - pi_bad) * loss_prob`` with ``pi_bad = p_gb / (p_gb + p_bg)``. The channel starts
  in Good.

Each packet costs exactly two uniform draws from the link's generator, whatever the parameters, so
changing a probability does not shift the stream of later packets.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from controllers.numerics import TIME_TOL_S

__all__ = ["PROFILES", "RadioLink", "RadioParams"]


@dataclass(frozen=True)
class RadioParams:
    """Parameters of one radio link. The defaults are the ideal link (no delay, no loss).

    Attributes:
        delay_s: one-way latency from send to arrival (s). Ideal 0; lab 0.02 (assumption:
            802.11 plus the QuaRC communication stack between the ground-station PC and the
            Gumstix, a few ms of air time plus OS/stack buffering; not in the thesis, identifiable
            from timestamped logs).
        loss_prob: probability that a packet is lost while the channel is Good (i.i.d. per packet,
            0..1). Ideal 0; lab 0.01 (assumption: a lightly loaded indoor WLAN with UDP-style
            unacknowledged streaming).
        p_good_to_bad: per-packet probability that the channel enters the Bad (burst-loss) state
            (0..1). Default 0: no bursts. Assumption where used: a scenario-level choice.
        p_bad_to_good: per-packet probability that the channel leaves the Bad state (0 < p <= 1);
            the mean burst length is ``1 / p_bad_to_good`` packets.
    """

    delay_s: float = 0.0
    loss_prob: float = 0.0
    p_good_to_bad: float = 0.0
    p_bad_to_good: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0.0):
            raise ValueError(f"RadioParams.delay_s must be >= 0 s, got {self.delay_s!r}")
        for name in ("loss_prob", "p_good_to_bad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ValueError(f"RadioParams.{name} must be in [0, 1], got {value!r}")
        if not (math.isfinite(self.p_bad_to_good) and 0.0 < self.p_bad_to_good <= 1.0):
            raise ValueError(f"RadioParams.p_bad_to_good must be in (0, 1], got {self.p_bad_to_good!r}")

    @classmethod
    def ideal(cls) -> RadioParams:
        """Instantaneous, lossless link (what the thesis's simulations assumed)."""
        return cls()

    @classmethod
    def lab(cls) -> RadioParams:
        """The lab link: 20 ms delay, 1 % i.i.d. loss (assumptions, see the attributes)."""
        return cls(delay_s=0.02, loss_prob=0.01)


PROFILES: dict[str, RadioParams] = {"ideal": RadioParams.ideal(), "lab": RadioParams.lab()}


class RadioLink:
    """One unidirectional link: sender side :meth:`send`, receiver side :meth:`deliver` / :attr:`held`.

    Args:
        params: link parameters.
        rng: the link's own generator (``component_rng(seed, "radio....")``).
        initial_payload: what the receiver holds before the first packet arrives; fixes the payload
            shape. Default ``zeros(2)``: a PWM pair of zero duty (motors off).
    """

    def __init__(
        self,
        params: RadioParams,
        rng: np.random.Generator,
        initial_payload: ArrayLike = (0.0, 0.0),
    ) -> None:
        self.params = params
        self._rng = rng
        self._held = np.array(initial_payload, dtype=float)
        self._queue: deque[tuple[float, np.ndarray]] = deque()
        self._bad = False
        self._t_last_send = -math.inf

    @property
    def held(self) -> np.ndarray:
        """Newest payload received so far (a copy); ``initial_payload`` until the first arrival."""
        return self._held.copy()

    def send(self, t: float, payload: ArrayLike, extra_delay_s: float = 0.0, drop: bool = False) -> float | None:
        """Transmit ``payload`` at time ``t`` (s); ``extra_delay_s`` [s] more than the link's delay (a
        stalled sender), or ``drop`` it (an outage). The link's random draws are the same either way.

        Returns:
            The arrival time ``t + delay_s`` (s) for the loop to schedule a :meth:`deliver`, or
            ``None`` if the packet is lost.

        Raises:
            ValueError: if ``t`` is earlier than the previous send, or the payload's shape differs
                from ``initial_payload``'s.
        """
        if t < self._t_last_send:
            raise ValueError(f"RadioLink.send: t={t!r} is earlier than the last send {self._t_last_send!r}")
        data = np.array(payload, dtype=float)
        if data.shape != self._held.shape:
            raise ValueError(f"RadioLink.send: payload shape {data.shape} differs from the link's {self._held.shape}")
        self._t_last_send = t
        p = self.params
        u_state, u_loss = self._rng.random(2)
        self._bad = (u_state >= p.p_bad_to_good) if self._bad else (u_state < p.p_good_to_bad)
        if drop or self._bad or u_loss < p.loss_prob:
            return None
        t_arrival = t + p.delay_s + extra_delay_s
        if self._queue and self._queue[-1][0] > t_arrival:  # overtakes a delayed packet: keep arrival order
            bisect.insort(self._queue, (t_arrival, data), key=lambda packet: packet[0])
        else:
            self._queue.append((t_arrival, data))
        return t_arrival

    def deliver(self, t: float) -> np.ndarray | None:
        """Receive at time ``t`` (s): the newest payload that has arrived by ``t``, if any is new.

        All packets with arrival time <= ``t`` are taken off the link; the newest becomes
        :attr:`held` and a copy is returned. Older packets of the same window are superseded (the
        driver applies only the latest command). Returns ``None`` if nothing arrived since the
        previous call, in which case :attr:`held` is unchanged.
        """
        newest: np.ndarray | None = None
        while self._queue and self._queue[0][0] <= t + TIME_TOL_S:
            newest = self._queue.popleft()[1]
        if newest is None:
            return None
        self._held = newest
        return newest.copy()
