"""The multi-rate loop: it owns time and runs every block of the lab chain at its own period.

Time is an integer tick counter of the physics step ``dt`` (1 ms by default). Every period and delay is a
whole number of ticks (checked when the scenario loads). The loop never calls Python at every physics
step: it computes the next tick at which *something* happens (a motion-capture frame, a control period,
a radio packet or a mocap sample arriving, a fault switching) and advances the plant to it in one
``mj_step(..., nstep=k)`` call.

Order within a tick (fixed, so every period sees consistent data):

1. **faults** that start or end at this tick switch in the motor drivers (``fault_injected`` event), and
   the drivers' outputs are re-applied to the plant;
2. **motion capture** exposes a frame of every robot's true pose (and the truth/motor tables are logged
   at this rate); new contact episodes become ``collision`` events;
3. **mocap samples** whose arrival time has come (exposure + latency) reach each robot's controller;
4. **control**: each robot's controller reads its encoders and computes a PWM duty, which is sent over
   its radio link;
5. **radio packets** that arrive at this tick reach the robot's motor driver, whose terminal volts go to
   the plant's ``ctrl``. With zero radio delay, a command computed in step 4 is applied in step 5 of the
   same tick.
"""

from __future__ import annotations

import heapq
import math
import time as wallclock
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from twin.encoders import Encoders
from twin.mocap import MocapSample, MotionCapture
from twin.motor_driver import MotorDriver
from twin.plant import Plant, PhysicsDiverged
from twin.radio import RadioLink
from twin.runlog import RunLog

#: Columns every controller adapter fills in ``control.parquet`` (NaN / "" where not applicable).
CONTROL_FIELDS: dict[str, Any] = {
    "v_cmd": math.nan,
    "w_cmd": math.nan,
    "x_ref": math.nan,
    "y_ref": math.nan,
    "yaw_ref": math.nan,
    "x_est": math.nan,
    "y_est": math.nan,
    "vx_est": math.nan,
    "vy_est": math.nan,
    "xi": math.nan,
    "mpc_cost": math.nan,
    "mpc_status": "",
}


@dataclass
class ControlStep:
    """What a controller adapter returns for one control period."""

    duty: np.ndarray
    fields: dict[str, Any]
    events: list[tuple[str, dict[str, Any]]] = field(default_factory=list)
    solve_us: float | None = None  # wall time of the optimisation, kept out of the (deterministic) logs


class RobotController(Protocol):
    """The ground-station side of one robot: measurements in, PWM duty out. Never reads the simulator."""

    def on_measurement(self, sample: MocapSample) -> None: ...
    def step(self, t: float, encoder_counts: np.ndarray, encoder_speed: np.ndarray) -> ControlStep: ...


@dataclass
class RobotChain:
    """One robot's lab chain: controller → radio → motor driver, and its wheel encoders."""

    name: str
    controller: RobotController
    radio: RadioLink
    driver: MotorDriver
    encoders: Encoders


@dataclass
class LoopResult:
    ticks: int
    sim_time_s: float
    wall_s: float
    failed: str | None
    solve_us: list[float]


class MultiRateLoop:
    """Runs a plant and the robots' chains for ``duration_s`` on the tick grid (see module docstring)."""

    def __init__(
        self,
        plant: Plant,
        robots: list[RobotChain],
        mocap: MotionCapture,
        log: RunLog,
        control_period_s: float,
        duration_s: float,
        progress: Any = None,
    ) -> None:
        self.plant, self.robots, self.mocap, self.log = plant, robots, mocap, log
        self.dt = plant.dt
        self.n_ctrl = round(control_period_s / self.dt)
        self.n_mocap = round(mocap.period_s / self.dt)
        self.n_end = round(duration_s / self.dt)
        self.names = [r.name for r in robots]
        self.progress = progress
        self._arrivals: list[int] = []  # heap of ticks at which a radio packet or mocap sample arrives
        self._fault_ticks = sorted({round(t / self.dt) for r in robots for t in r.driver.fault_times()})
        self._was_valid = np.ones(len(robots), dtype=bool)
        self._solve_us: list[float] = []
        self._held = np.array([r.radio.held for r in robots])  # duty each robot's receiver holds
        self._gamma = np.array([r.driver.gamma_true(0.0) for r in robots])  # switched at fault ticks

    # ------------------------------------------------------------------------------------ scheduling
    def _t(self, tick: int) -> float:
        return round(tick * self.dt, 9)

    def _next_tick(self, tick: int) -> int:
        candidates = [
            (tick // self.n_mocap + 1) * self.n_mocap,
            (tick // self.n_ctrl + 1) * self.n_ctrl,
            self.n_end,
        ]
        while self._arrivals and self._arrivals[0] <= tick:
            heapq.heappop(self._arrivals)
        if self._arrivals:
            candidates.append(self._arrivals[0])
        nxt = next((f for f in self._fault_ticks if f > tick), None)
        if nxt is not None:
            candidates.append(nxt)
        return min(candidates)

    def _schedule(self, t_arrival: float | None) -> None:
        if t_arrival is not None:
            heapq.heappush(self._arrivals, round(t_arrival / self.dt))

    # ----------------------------------------------------------------------------------------- run
    def run(self) -> LoopResult:
        start = wallclock.perf_counter()
        tick, t_prev, failed = 0, -1.0, None
        try:
            self._handle(tick, t_prev)
            while tick < self.n_end:
                nxt = self._next_tick(tick)
                self.plant.advance(nxt - tick)
                t_prev, tick = self._t(tick), nxt
                self._handle(tick, t_prev)
        except PhysicsDiverged as e:
            failed = str(e)
            self.log.event(self.plant.time, "run_failed", reason=failed)
        return LoopResult(tick, self._t(tick), wallclock.perf_counter() - start, failed, self._solve_us)

    def _handle(self, tick: int, t_prev: float) -> None:
        t = self._t(tick)
        if tick in self._fault_ticks:
            self._switch_faults(t_prev, t)
        if tick % self.n_mocap == 0:
            self._capture(t)
        self._deliver_mocap(t)
        if tick % self.n_ctrl == 0 and tick < self.n_end:
            self._control(t)
        self._deliver_radio(t)

    def _switch_faults(self, t_prev: float, t: float) -> None:
        for i, r in enumerate(self.robots):
            for f in r.driver.activations(t_prev, t):
                self.log.event(
                    t, "fault_injected", robot=r.name, wheel=("left", "right")[f.wheel], kind=f.kind,
                    gamma=f.gamma, stuck_duty=f.stuck_duty,
                )
            self.plant.set_volts(i, r.driver.volts(self._held[i], t))
            self._gamma[i] = r.driver.gamma_true(t)

    def _capture(self, t: float) -> None:
        poses = self.plant.poses()
        vel = self.plant.velocities()
        ws = self.plant.wheel_speeds()
        yaw = poses[:, 3]
        self.log.append("truth", {
            "t": t, "robot": self.names,
            "x": poses[:, 0], "y": poses[:, 1], "z": poses[:, 2], "yaw": yaw,
            "vx": vel[:, 0], "vy": vel[:, 1],
            "v": vel[:, 0] * np.cos(yaw) + vel[:, 1] * np.sin(yaw), "wz": vel[:, 2],
            "wheel_speed_left": ws[:, 0], "wheel_speed_right": ws[:, 1],
        })
        volts = self.plant.applied_volts()
        cur = self.plant.motor_currents()
        held, gamma = self._held, self._gamma
        self.log.append("motors", {
            "t": t, "robot": self.names,
            "duty_left": held[:, 0].copy(), "duty_right": held[:, 1].copy(),
            "volts_left": volts[:, 0], "volts_right": volts[:, 1],
            "current_left": cur[:, 0], "current_right": cur[:, 1],
            "wheel_speed_left": ws[:, 0], "wheel_speed_right": ws[:, 1],
            "gamma_true_left": gamma[:, 0].copy(), "gamma_true_right": gamma[:, 1].copy(),
        })
        samples = self.mocap.capture(t, poses)
        valid = np.array([s.valid for s in samples])
        for s in samples:
            if self._was_valid[s.robot] and not s.valid:
                self.log.event(t, "mocap_dropout", robot=self.names[s.robot])
        self._was_valid = valid
        if samples:
            self._schedule(samples[0].t_arrival)
        for a, b in self.plant.new_contacts():
            self.log.event(t, "collision", a=a, b=b)

    def _deliver_mocap(self, t: float) -> None:
        samples = self.mocap.deliver(t)
        if not samples:
            return
        for s in samples:
            self.robots[s.robot].controller.on_measurement(s)
        self.log.append("mocap", {
            "t": [s.t_arrival for s in samples], "t_capture": [s.t_capture for s in samples],
            "robot": [self.names[s.robot] for s in samples],
            "x": [s.x for s in samples], "y": [s.y for s in samples], "z": [s.z for s in samples],
            "yaw": [s.yaw for s in samples], "valid": [s.valid for s in samples],
            "mean_error_m": [s.mean_error_m for s in samples],
        })

    def _control(self, t: float) -> None:
        angles = self.plant.wheel_angles()
        rows: dict[str, list[Any]] = {}
        for i, r in enumerate(self.robots):
            counts = r.encoders.read(t, angles[i])
            speed = r.encoders.speed(counts, t)
            out = r.controller.step(t, counts, speed)
            arrival = r.radio.send(t, out.duty)
            self._schedule(arrival)
            if out.solve_us is not None:
                self._solve_us.append(out.solve_us)
            for type_, fields in out.events:
                self.log.event(t, type_, robot=r.name, **fields)
            row = {
                "t": t, "robot": r.name, "duty_left": out.duty[0], "duty_right": out.duty[1],
                "radio_lost": arrival is None,
                "encoder_left": counts[0], "encoder_right": counts[1],
                "encoder_speed_left": speed[0], "encoder_speed_right": speed[1],
                **{k: out.fields.get(k, default) for k, default in CONTROL_FIELDS.items()},
            }
            for k, v in row.items():
                rows.setdefault(k, []).append(v)
        self.log.append("control", rows)
        if self.progress is not None:
            self.progress.update(self.n_ctrl * self.dt)

    def _deliver_radio(self, t: float) -> None:
        for i, r in enumerate(self.robots):
            duty = r.radio.deliver(t)
            if duty is not None:
                self._held[i] = duty
                self.plant.set_volts(i, r.driver.volts(duty, t))
