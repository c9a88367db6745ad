"""The thesis's diagnosis, literally: the two-stage filter on the bare motor model of eq. 4.6, no gates.

For the campaigns' comparison (``fdd_model: thesis`` on a tracker): per motor the state is (ω, i) of
eqs. 4.3–4.6 with Table 4.1's constants (no reflected robot mass, no wheel or caster load), discretised
exactly (eq. 4.7); the two-stage filter (eqs. 4.16–4.33) with the thesis's covariances (§4.3) estimates
γ from the commanded volts and the motor-shaft speeds; the detector (threshold, persistence) sees every
period's γ̂ — no observability, start-up, slip, caster, range or contact gate — and the diagnosis is the
filter's own γ̂. It answers the same calls as ``controllers.fault.fdd.monitor.DriveFaultMonitor``, so a station
runs either; what the project's drive model and gates add is measured by running both
(``docs/sweep.md``, "FDD campaigns").
"""

from __future__ import annotations

import numpy as np

from controllers.fault.fdd.kalman import (
    DETECTION_PERSISTENCE_STEPS,
    DETECTION_THRESHOLD,
    FaultDetector,
    TwoStageKalmanFilter,
    discretise,
    motor_model,
)
from controllers.fault.fdd.monitor import MonitorParams
from controllers.qgv import MotorModel


class ThesisFaultMonitor:
    """Eq. 4.6 + TSKF + detector, ungated (module docstring); ``params`` supplies the covariances."""

    def __init__(self, motor: MotorModel, Ts: float, params: MonitorParams = MonitorParams()) -> None:
        A_c, B_c, C = motor_model(motor)
        A, B = discretise(A_c, B_c, Ts)
        self.gear = motor.gear_ratio
        self.filter = TwoStageKalmanFilter(
            A, B, C, params.Qx * np.eye(4), params.R * np.eye(2), params.Qgamma * np.eye(2)
        )
        self.detector = FaultDetector(DETECTION_THRESHOLD, DETECTION_PERSISTENCE_STEPS)
        self.gamma_filter = np.zeros(2)
        self.gate = ""
        """Always "": the thesis has no gates."""

    def hold(self, until_s: float) -> None:
        """The thesis has no contact gate: a hold changes nothing."""

    def step(
        self, u: np.ndarray, wheel_speed: np.ndarray, t: float, pose: tuple[float, float, float] | None = None
    ) -> tuple[np.ndarray, list[int]]:
        """One period: volts u [V], wheel speeds [rad/s] (motor shaft = × gear), t [s]; ``pose`` unused."""
        _, gamma = self.filter.step(np.asarray(u, dtype=float), self.gear * np.asarray(wheel_speed, dtype=float))
        self.gamma_filter = gamma.copy()
        return gamma.copy(), self.detector.update(gamma, t)
