"""Per-robot fault detection and diagnosis on the ground station (thesis §4.1, Algorithm 4.1 lines 2–3).

:class:`DriveFaultMonitor` runs a fault filter (the thesis's two-stage filter, or the augmented-state one,
``controllers.fault.fdd.kalman``) on the robot's drive model (``controllers.fault.fdd.drive_model``), gates what the
:class:`~controllers.fault.fdd.kalman.FaultDetector` sees where the model does not hold, and turns the filter's
per-period γ̂ into a diagnosis. Every threshold and window is a field of :class:`MonitorParams`; why each
has its value is in ``docs/decisions.md`` ("fault diagnosis").
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np

from controllers.drive.caster import CasterModel
from controllers.drive.low_level import body_velocity
from controllers.fault.fdd.drive_model import caster_load_torque, robot_drive_model, wheel_load_torque
from controllers.fault.fdd.kalman import (
    DETECTION_PERSISTENCE_STEPS,
    DETECTION_THRESHOLD,
    AugmentedStateFilter,
    FaultDetector,
    FaultEstimator,
    TwoStageKalmanFilter,
)
from controllers.numerics import wrap_angle
from controllers.qgv import HALF_AXLE_M, MotorModel

FaultFilter = Literal["tskf", "askf"]


@dataclass(frozen=True)
class MonitorParams:
    """Settings of :class:`DriveFaultMonitor` (docs/decisions.md, "fault diagnosis", for each value)."""

    Qx: float = 0.01
    """Process noise of the drive states, Q^x = Qx·I (thesis §4.3)."""
    R: float = 0.01
    """Measurement noise, R = R·I (thesis §4.3)."""
    Qgamma: float = 0.001
    """Random walk of γ, Q^γ = Qγ·I (thesis §4.3)."""
    filter: FaultFilter = "tskf"
    """``tskf``: the optimal two-stage filter (eqs. 4.16–4.33); ``askf``: the augmented-state filter."""
    threshold: float = DETECTION_THRESHOLD
    """γ̂ above which a motor counts as faulty."""
    persistence_steps: int = DETECTION_PERSISTENCE_STEPS
    """Consecutive observable samples above the threshold before a detection."""
    min_volts: float = 1.5
    """Observability gate [V]: |E| at least this, this period and the previous one."""
    input_delay_s: float = 0.02
    """Command → motor latency [s] the drive model assumes (the lab radio's delay)."""
    startup_s: float = 1.0
    """Detection off for this long [s] after the robot's first non-zero command."""
    slip_m_s: float = 0.2
    """Odometry–pose disagreement [m/s] taken as slip or contact."""
    slip_hold_s: float = 1.0
    """Detection off for this long [s] after slip or a misaligned caster."""
    caster_rad: float = math.pi / 2
    """Caster gate [rad]: misalignment of ``controllers.drive.caster.CasterModel`` above which it swings round."""
    gamma_margin: float = 0.3
    """Physical-range gate: γ̂ outside (−margin, 1 + margin) on any motor means the model does not hold."""
    range_hold_s: float = 0.5
    """Detection off for this long [s] after γ̂ left the physical range."""
    diagnosis_samples: int = 60
    """Observable samples whose median γ̂ is the diagnosis (0: the filter's own γ̂)."""
    baseline_samples: int = 0
    """Self-calibration (0: off, the thesis's absolute γ̂): the median γ̂ of each motor over its first this
    many observable samples is the robot's own healthy drive γ̂₀ (a battery, winding or gearbox that is not
    the nominal one looks like a small γ); from then on the detector and the diagnosis see the loss
    relative to it, 1 − (1 − γ̂)/(1 − γ̂₀), and nothing is detected before (gate ``baseline``)."""

    def __post_init__(self) -> None:
        if self.diagnosis_samples < 0 or self.baseline_samples < 0:
            raise ValueError("diagnosis_samples and baseline_samples must be >= 0")
        if self.filter not in ("tskf", "askf"):
            raise ValueError(f"filter must be 'tskf' or 'askf', got {self.filter!r}")


class DriveFaultMonitor:
    """The robot-level FDD: a fault filter on ``robot_drive_model``, detection gates and a diagnosis.

    Each control period ``step(u, wheel_speed, t, pose)`` takes the terminal volts the ground station
    believes it commanded over the period that just ended (``DriverModel.voltage`` of its duty), the
    encoder speeds (wheel side [rad/s], mean over that period) and, optionally, the robot's own pose
    estimate of the previous control instant, and returns (the diagnosis γ̂, newly detected wheels).

    Model: ``robot_drive_model`` with the input delay, and a known wheel load over the period:
    ``wheel_load_torque`` at the period's measured mean wheel speeds plus ``caster_load_torque`` of the
    caster's swing over the period (``controllers.drive.caster.CasterModel`` driven by the same odometry).

    Detection gates: motor i's γ̂ reaches the detector only while all hold:

    * observability: |E_i| ≥ ``min_volts`` this and the previous period (γ enters only through
      B·diag(u)·γ). A period below it carries no information on γ: the persistence run *holds*, unless
      the motor's command changed sign since the run's last observable sample or is zero; then it breaks;
    * start-up: at least ``startup_s`` since the first non-zero command;
    * no slip: odometry and the pose estimate agree within ``slip_m_s`` (forward and lateral speed of q,
      h × yaw rate); after a disagreement detection stays off for ``slip_hold_s``;
    * caster aligned: within ``caster_rad`` of its direction of travel; after a misalignment detection
      stays off for ``slip_hold_s``;
    * physical range: every γ̂ of the robot within (−``gamma_margin``, 1 + ``gamma_margin``) (γ ∈ [0, 1] by
      eq. 4.9); detection stays off for ``range_hold_s`` after an excursion;
    * no contact: not before the time given to ``hold`` (the ground station's contact watch,
      ``controllers.station.contact_watch``: another robot's footprint within reach; contact loads are
      not in the drive model).

    The gates other than observability break the run: the model does not hold there. ``gate`` names the
    one that closed detection in the last step (``contact``, ``slip``, ``caster``, ``range``, ``startup``;
    "" when only observability, or nothing, did).

    Diagnosis output: per motor, the median of the filter's γ̂ over its last ``diagnosis_samples``
    observable samples, held while there are none, and restarted at a detection from the samples of the
    run that completed it (a loss of effectiveness is a step, eq. 4.9). ``gamma_filter`` is the filter's
    own γ̂ of the last step (eq. 4.18 for the two-stage filter), what the detector sees.
    """

    def __init__(
        self,
        motor: MotorModel,
        Ts: float,
        params: MonitorParams = MonitorParams(),
        detector: FaultDetector | None = None,
    ) -> None:
        p = self.params = params
        self.gear, self.Ts = motor.gear_ratio, Ts
        self.model = m = robot_drive_model(motor, Ts, input_delay_s=p.input_delay_s)
        cls = TwoStageKalmanFilter if p.filter == "tskf" else AugmentedStateFilter
        self.filter: FaultEstimator = cls(m.A, m.B, m.C, p.Qx * np.eye(6), p.R * np.eye(2), p.Qgamma * np.eye(2))
        self.detector = detector or FaultDetector(p.threshold, p.persistence_steps)
        self.caster = CasterModel(Ts)
        self.slip = 0.0
        """Odometry–estimate disagreement of the last step [m/s] (0 without a pose)."""
        self.gamma_filter = np.zeros(2)
        """The filter's γ̂ of the last step, what the detector sees."""
        self.observable = np.zeros(2, dtype=bool)
        """Per motor: every detection gate was open in the last step."""
        self._t_out_of_range = -np.inf
        self._diagnosis = np.zeros(2)
        self._window: list[deque[float]] = [deque(maxlen=max(p.diagnosis_samples, 1)) for _ in range(2)]
        self._run: list[list[float]] = [[], []]  # filter γ̂ of each motor's current persistence run
        self._run_sign = np.zeros(2)  # sign of the command at each motor's last observable sample
        self._u_prev = np.zeros(2)
        self._speed_prev = np.zeros(2)
        self._yaw_prev: float | None = None
        self._t_moving: float | None = None
        self._t_unmodelled = -np.inf  # last slip or caster misalignment [s]
        self._unmodelled = ""  # which of the two
        self._contact_until = -np.inf  # detection off until then [s] (``hold``)
        self._baseline: list[list[float]] = [[], []]  # observable γ̂ while learning the healthy drive
        self.gamma_baseline: np.ndarray | None = None
        """γ̂₀ per motor once learnt (``MonitorParams.baseline_samples``), None before (or when off)."""
        self.gate = ""
        """The gate that closed detection in the last step (class docstring)."""

    def hold(self, until_s: float) -> None:
        """No detection before ``until_s`` [s] (a contact, or one about to happen): the persistence runs
        break, as at the other gates."""
        self._contact_until = max(self._contact_until, until_s)

    def step(
        self, u: np.ndarray, wheel_speed: np.ndarray, t: float, pose: tuple[float, float, float] | None = None
    ) -> tuple[np.ndarray, list[int]]:
        """One period: u [V] (left, right), wheel_speed [rad/s], t [s]; ``pose`` = (ẋ, ẏ [m/s], yaw [rad])
        of q from the robot's own estimate at t − Ts. Returns (diagnosis γ̂, indices of newly detected
        motors)."""
        p = self.params
        u = np.asarray(u, dtype=float)
        wheel_speed = np.asarray(wheel_speed, dtype=float)
        m = self.model
        swivel = self.caster.swivel_rad
        misaligned = self.caster.step(*(float(c) for c in body_velocity(*wheel_speed))) > p.caster_rad
        swing = wrap_angle(self.caster.swivel_rad - swivel) / self.Ts  # δ̇ [rad/s]
        load = wheel_load_torque(wheel_speed) + caster_load_torque(swivel + swing * self.Ts / 2.0, swing)
        known = m.B_prev @ self._u_prev + m.G @ load
        E = -(m.B @ np.diag(u) + m.B_prev @ np.diag(self._u_prev))  # eq. 4.13 with the delayed input
        _, gamma = self.filter.step(u, self.gear * wheel_speed, known, E)
        self.gamma_filter = gamma.copy()
        self.slip = self._slip(wheel_speed, pose)
        if self.slip > p.slip_m_s or misaligned:
            self._t_unmodelled, self._unmodelled = t, "slip" if self.slip > p.slip_m_s else "caster"
        if self._t_moving is None and np.any(u != 0.0):
            self._t_moving = t
        driven = (np.abs(u) >= p.min_volts) & (np.abs(self._u_prev) >= p.min_volts)
        if not np.all((gamma > -p.gamma_margin) & (gamma < 1.0 + p.gamma_margin)):
            self._t_out_of_range = t
        gates = (  # the first closed one names the period
            ("contact", t < self._contact_until - 1e-9),
            (self._unmodelled, t - self._t_unmodelled < p.slip_hold_s),
            ("range", t - self._t_out_of_range < p.range_hold_s),
            ("startup", self._t_moving is None or t - self._t_moving < p.startup_s),
        )
        self.gate = next((name for name, closed in gates if closed), "")
        valid = np.full(2, not self.gate)
        gamma = self._relative(gamma, driven & valid)
        if p.baseline_samples and self.gamma_baseline is None:  # still learning the robot's own drive
            self.gate, valid = self.gate or "baseline", np.zeros(2, dtype=bool)
        self.observable = gate = driven & valid
        sign = np.sign(u)
        hold = valid & (sign != 0) & ((self._run_sign == 0) | (sign == self._run_sign))
        self._run_sign = np.where(gate, sign, self._run_sign)
        self._u_prev = u
        new = self.detector.update(np.where(gate, gamma, np.where(hold, np.nan, -np.inf)), t)
        if p.diagnosis_samples == 0:
            return gamma, new
        for i in range(2):
            if gate[i]:
                self._run[i].append(float(gamma[i]))
            n = self.detector.run_length(i)
            self._run[i] = self._run[i][-n:] if n else []
            if i in new:  # restart after the change, from the samples of the run that detected it
                self._window[i] = deque(self._run[i], maxlen=p.diagnosis_samples)
            elif gate[i]:
                self._window[i].append(float(gamma[i]))
            if self._window[i]:
                self._diagnosis[i] = float(np.median(self._window[i]))
        return self._diagnosis.copy(), new

    def _relative(self, gamma: np.ndarray, usable: np.ndarray) -> np.ndarray:
        """The loss relative to the robot's own healthy drive (``MonitorParams.baseline_samples``), learnt
        from the first observable samples; γ̂ itself while self-calibration is off or still learning."""
        n = self.params.baseline_samples
        if n == 0:
            return gamma
        if self.gamma_baseline is None:
            for i in range(2):
                if usable[i] and len(self._baseline[i]) < n:
                    self._baseline[i].append(float(gamma[i]))
            if min(len(b) for b in self._baseline) >= n:
                self.gamma_baseline = np.array([np.median(b) for b in self._baseline])
            return gamma
        return 1.0 - (1.0 - gamma) / (1.0 - self.gamma_baseline)

    def _slip(self, wheel_speed: np.ndarray, pose: tuple[float, float, float] | None) -> float:
        """Largest disagreement [m/s] between wheel odometry (eqs. 2.5–2.6) and the pose estimate at t − Ts.

        The estimate's velocity at t − Ts is compared with the mean of the two encoder periods around
        that instant, its yaw rate (yaw difference of two estimates) with the odometry of the period
        between them, scaled by h; the lateral velocity of q is zero for rolling wheels.
        """
        odo_prev, self._speed_prev = self._speed_prev, wheel_speed
        if pose is None:
            return 0.0
        vx, vy, yaw = pose
        yaw_prev, self._yaw_prev = self._yaw_prev, yaw
        v_odo, _ = body_velocity(*((odo_prev + wheel_speed) / 2.0))
        c, s = np.cos(yaw), np.sin(yaw)
        slip = max(abs(vx * c + vy * s - v_odo), abs(-vx * s + vy * c))
        if yaw_prev is not None:
            w_est = wrap_angle(yaw - yaw_prev) / self.Ts
            slip = max(slip, HALF_AXLE_M * abs(w_est - float(body_velocity(*odo_prev)[1])))
        return float(slip)
