"""Simulated OptiTrack motion capture (24 V100:R2 cameras at 100 FPS, thesis §2.7; docs/decisions.md, "motion capture").

What the real stream looks like (NatNet): each frame carries, per rigid body, ``ID, x, y, z,
qx, qy, qz, qw, MeanError, params`` with bit 0 of ``params`` = tracking valid. A rigid body that is
lost stays in the frame with the valid bit cleared. Motive's smoothing and forward prediction are
off by default, so the stream is raw: no filtering is modelled here.

What is simulated, per frame and rigid body (one rigid body per robot, its pivot placed at the
robot's reference point q, the midpoint of the driven axle):

- capture at time ``t`` of the true pose ``[x, y, z, yaw]``; the loop calls :meth:`capture` every
  :attr:`MotionCapture.period_s`;
- additive Gaussian noise on x, y, z (same std) and yaw, yaw wrapped to (-pi, pi]. Only yaw is
  modelled of the orientation: the robots move on the floor, and the controllers use yaw;
- tracking loss from a two-state Markov chain per rigid body, stepped once per frame before the
  sample is taken: tracked -> lost with ``dropout_enter_prob``, lost -> tracked with
  ``dropout_exit_prob``. Dropouts come in bursts of mean length ``1 / dropout_exit_prob`` frames;
  the stationary lost fraction is ``enter / (enter + exit)``. Every body starts tracked;
- a constant total latency (camera exposure + processing + transport to the ground station):
  the sample reaches the controller at ``t_arrival = t_capture + latency_s``.

A lost body's sample keeps its slot (``valid=False``) and carries NaN pose and NaN ``mean_error_m``;
the consumer must check ``valid``. A batch of K frames costs one normal draw of shape (K, N, 4) and one
uniform draw of shape (K, N) from the component's generator, whatever the parameters.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from controllers.numerics import TIME_TOL_S, wrap_angles
from controllers.station.contract import PoseSample

__all__ = ["PROFILES", "MocapParams", "MotionCapture"]


@dataclass(frozen=True)
class MocapParams:
    """Parameters of the simulated OptiTrack. The defaults are the ``ideal`` profile.

    Attributes:
        rate_hz: frame rate (Hz). 100: the V100:R2's 100 FPS (thesis §2.7.3).
        latency_s: total capture-to-controller latency (s). Not measurable from a USB V100 stream
            (docs/decisions.md, "motion capture"); ``lab`` uses 0.010 s (assumption: ~10 ms camera
            exposure/readout + Motive solving + USB/NatNet transport).
        pos_noise_std_m: std of the additive Gaussian noise on x, y and z (m). ``lab``: 0.001 m
            (comparable systems: sub-mm static, ~1-2 mm dynamic accuracy; 1 mm per axis).
        yaw_noise_std_rad: std of the additive Gaussian noise on yaw (rad). ``lab``: 0.2 deg
            (assumption: ~1 mm marker noise over a marker baseline of ~0.3 m on a 0.4 m-wide robot
            gives atan(1.4e-3 / 0.3) ~ 0.25 deg; rounded to 0.2 deg).
        dropout_enter_prob: per-frame probability that a tracked body becomes lost (0..1).
        dropout_exit_prob: per-frame probability that a lost body is tracked again (0 < p <= 1).
            ``lab``: exit 0.2 (mean burst of 5 frames = 50 ms, e.g. a marker occluded by another
            robot or the arm) and enter chosen for a 1 % stationary lost fraction (assumption: a
            well-covered 24-camera volume; both identifiable from the valid bit of real logs).
    """

    rate_hz: float = 100.0
    latency_s: float = 0.0
    pos_noise_std_m: float = 0.0
    yaw_noise_std_rad: float = 0.0
    dropout_enter_prob: float = 0.0
    dropout_exit_prob: float = 1.0

    def __post_init__(self) -> None:
        checks = (
            ("rate_hz", self.rate_hz > 0.0, "> 0"),
            ("latency_s", self.latency_s >= 0.0, ">= 0"),
            ("pos_noise_std_m", self.pos_noise_std_m >= 0.0, ">= 0"),
            ("yaw_noise_std_rad", self.yaw_noise_std_rad >= 0.0, ">= 0"),
            ("dropout_enter_prob", 0.0 <= self.dropout_enter_prob <= 1.0, "in [0, 1]"),
            ("dropout_exit_prob", 0.0 < self.dropout_exit_prob <= 1.0, "in (0, 1]"),
        )
        for name, ok, bound in checks:
            value = getattr(self, name)
            if not (math.isfinite(value) and ok):
                raise ValueError(f"MocapParams.{name} must be {bound}, got {value!r}")

    @property
    def lost_fraction(self) -> float:
        """Stationary fraction of frames in which a body is lost: enter / (enter + exit)."""
        return self.dropout_enter_prob / (self.dropout_enter_prob + self.dropout_exit_prob)

    @classmethod
    def ideal(cls) -> MocapParams:
        """Perfect, undelayed measurement of the truth at 100 Hz (what the thesis simulated)."""
        return cls()

    @classmethod
    def lab(cls) -> MocapParams:
        """The NAV Lab OptiTrack as assumed here: 10 ms latency, 1 mm / 0.2 deg noise, 1 % dropouts
        in bursts of 5 frames on average (see the attributes for the sources)."""
        exit_prob = 1.0 / 5.0
        lost = 0.01
        return cls(
            rate_hz=100.0,
            latency_s=0.010,
            pos_noise_std_m=0.001,
            yaw_noise_std_rad=math.radians(0.2),
            dropout_enter_prob=lost * exit_prob / (1.0 - lost),
            dropout_exit_prob=exit_prob,
        )


PROFILES: dict[str, MocapParams] = {"ideal": MocapParams.ideal(), "lab": MocapParams.lab()}


class MotionCapture:
    """The motion-capture system for a team of ``n_robots`` rigid bodies.

    Args:
        params: sensor parameters (e.g. ``PROFILES["lab"]``).
        n_robots: number of rigid bodies (one per robot, row order of the pose arrays).
        rng: the component's generator (``component_rng(seed, "mocap")``).
        pivot_offsets_m: (N, 2) where each rigid body's pivot really is relative to the robot's q, in the
            robot frame (x forward, y left) [m]: a calibration error; the stream reports that point as q.
            None: every pivot at q.
    """

    def __init__(
        self, params: MocapParams, n_robots: int, rng: np.random.Generator, pivot_offsets_m: np.ndarray | None = None
    ) -> None:
        if n_robots < 1:
            raise ValueError(f"MotionCapture: n_robots must be >= 1, got {n_robots!r}")
        self.params = params
        self.n_robots = int(n_robots)
        self._offsets = (
            None if pivot_offsets_m is None else np.asarray(pivot_offsets_m, dtype=float).reshape(n_robots, 2)
        )
        if self._offsets is not None and not self._offsets.any():
            self._offsets = None
        self._rng = rng
        self._lost = np.zeros(self.n_robots, dtype=bool)
        self._queue: deque[PoseSample] = deque()
        self._t_last = -math.inf

    @property
    def period_s(self) -> float:
        """Frame period (s), ``1 / rate_hz``."""
        return 1.0 / self.params.rate_hz

    def capture(self, t: float, poses: np.ndarray) -> list[PoseSample]:
        """Expose one frame at time ``t`` (s) of the true poses (N, 4) ``[x, y, z, yaw]``; see
        :meth:`capture_frames`."""
        return self.capture_frames(np.array([t], dtype=float), np.asarray(poses, dtype=float)[None])

    def capture_frames(self, times: np.ndarray, poses: np.ndarray) -> list[PoseSample]:
        """Expose K frames at once and queue them for delivery.

        Args:
            times: capture times (K,) in s, strictly increasing, after the previous capture.
            poses: true poses, shape (K, N, 4): ``[x m, y m, z m, yaw rad]`` per frame and robot.

        Returns:
            The samples, frame by frame, one per robot in row order (also queued for :meth:`deliver`).
            The noise of all K frames is drawn at once (normal (K, N, 4), then uniform (K, N)); the
            dropout chain steps frame by frame.

        Raises:
            ValueError: if ``poses`` has the wrong shape or non-finite entries, or the times do not
                increase.
        """
        times = np.asarray(times, dtype=float)
        truth = np.asarray(poses, dtype=float)
        k = len(times)
        if truth.shape != (k, self.n_robots, 4) or not math.isfinite(float(truth.sum())):
            if truth.shape != (k, self.n_robots, 4) or not np.isfinite(truth).all():
                raise ValueError(
                    f"MotionCapture.capture: poses must be finite with shape ({k}, {self.n_robots}, 4), "
                    f"got shape {truth.shape}"
                )
        t_list = times.tolist()
        if not (t_list[0] > self._t_last and all(a < b for a, b in zip(t_list, t_list[1:]))):
            raise ValueError(
                f"MotionCapture.capture: times {t_list} must increase and exceed the last capture {self._t_last!r}"
            )
        self._t_last = t_list[-1]
        p = self.params
        noise = self._rng.standard_normal((k, self.n_robots, 4))
        u = self._rng.random((k, self.n_robots))
        state = self._lost
        if p.dropout_enter_prob == 0.0 and not state.any():  # nothing lost and nothing can be: no chain to step
            lost = np.zeros((k, self.n_robots), dtype=bool)
        else:
            lost = np.empty((k, self.n_robots), dtype=bool)
            for i in range(k):
                state = np.where(state, u[i] >= p.dropout_exit_prob, u[i] < p.dropout_enter_prob)
                lost[i] = state
            self._lost = state

        meas = truth.copy()
        if self._offsets is not None:  # the rigid body's pivot, rotated with the robot
            c, s = np.cos(truth[..., 3]), np.sin(truth[..., 3])
            meas[..., 0] += c * self._offsets[:, 0] - s * self._offsets[:, 1]
            meas[..., 1] += s * self._offsets[:, 0] + c * self._offsets[:, 1]
        meas[..., :3] += p.pos_noise_std_m * noise[..., :3]
        meas[..., 3] = wrap_angles(truth[..., 3] + p.yaw_noise_std_rad * noise[..., 3])
        lost_any = bool(lost.any())
        if lost_any:
            meas[lost] = np.nan
        error = p.pos_noise_std_m
        errors = np.where(lost, np.nan, error).tolist() if lost_any else [[error] * self.n_robots] * k
        frame = [
            PoseSample(r, tc, tc + p.latency_s, x, y, z, yaw, not bad, err)
            for tc, rows, lost_k, err_k in zip(t_list, meas.tolist(), lost.tolist(), errors)
            for r, ((x, y, z, yaw), bad, err) in enumerate(zip(rows, lost_k, err_k))
        ]
        self._queue.extend(frame)
        return frame

    def deliver(self, t: float) -> list[PoseSample]:
        """Take off the queue, in capture order, every sample with ``t_arrival <= t`` (s)."""
        out: list[PoseSample] = []
        while self._queue and self._queue[0].t_arrival <= t + TIME_TOL_S:
            out.append(self._queue.popleft())
        return out
