"""The multi-rate loop: it owns time and runs every block of the lab chain at its own period.

Time is an integer tick counter of the physics step ``dt`` (1 ms by default); every period and delay is a whole
number of ticks (checked when the scenario loads). The loop never calls Python at every physics step: it computes
the next tick at which *something* happens (an exposure, a control period, a radio packet arriving, a fault
switching) and advances the plant to it in one ``mj_step(..., nstep=k)`` call. Within a tick, in a fixed order:

1. **faults** that start or end at this tick switch in the motor drivers (``fault_injected`` event), and the drivers'
   outputs are re-applied to the plant;
2. **exposure**, every motion-capture period: the plant's raw state (for rendering also the scene's ``qpos`` and
   mocap poses) is copied into a frame buffer with which robots stand on their wheels; collision episodes that begin
   or end become ``collision`` / ``collision_end`` events with their severity (``twin.physics.contacts``); a battery
   with internal resistance re-applies its motors' volts with the sag at this exposure's currents;
3. **control**, every control period: the frames exposed since the last control tick are decoded, logged (``truth``,
   ``motors``), validated (``twin.physics.validator``) and measured by the OptiTrack (noise, dropouts, latency);
   every sample whose arrival time (exposure + latency) has come reaches its robot's controller; then each station,
   leader first, receives its leader's newest broadcast (team link) and its range scan, reads its encoders and
   computes a PWM duty, sent over its radio link, and a leader broadcasts its state; then the team executive, if any,
   returns its rewiring for the next period (``controllers.station.team``), which the loop applies (why per control
   period: docs/decisions.md, "the exposure chain per control period");
4. **radio packets** that arrive at this tick reach the robot's motor driver, whose terminal volts go to the plant's
   ``ctrl`` (zero radio delay: in step 3's tick); then carried UAVs (:class:`twin.run.chain.AerialTeam`) step.

On request, the robots' **firmware watchdog** (``watchdog_s``) zeroes a robot's duty after that long without a
command, and a **world outside the process** (:class:`LoopIO`, ``twin serve``; docs/serve.md) gets each sample as it
reaches the ground station and every robot's encoder readings before each control period (in lock-step it answers
with commands), has the commands received since the last tick sent at each tick, and may hold the simulation before
each advance. A step longer than the control period is an overrun (``metrics.json``; with ``deadline`` its command is
dropped, docs/plugins.md). At the end, on divergence, or when a station breaks the ground-station contract
(``twin.run.guard``: ``run_failed``), the buffered frames are processed too (after a failure they reach no station).
"""

from __future__ import annotations

import bisect
import gc
import heapq
import math
import time as wallclock
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.qgv import WHEELS
from controllers.station.contact_watch import ContactWatch
from controllers.station.contract import (
    CONTROL_COLUMNS,
    ControlStep,
    LeaderBroadcast,
    RangeScan,
)
from controllers.station.team import TeamExecutive
from controllers.station.team_settings import Rewiring
from twin.lab.mocap import MotionCapture
from twin.outputs.runlog import RunLog
from twin.physics.contacts import Episode
from twin.physics.plant import FRAME_LAYOUT, PhysicsDiverged, Plant
from twin.physics.rangefinder import RangeFinder
from twin.physics.validator import RunValidator
from twin.run.chain import AerialTeam, LoopIO, RobotChain
from twin.run.exposures import Exposures
from twin.run.guard import StationFailed


@dataclass
class LoopResult:
    ticks: int
    sim_time_s: float
    wall_s: float
    failed: str | None
    solve_us: list[float]
    step_us: list[float]
    overruns: int
    failure_source: str | None = None  # physics (diverged), station (the contract broken) or twin (its own bug)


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
        rangefinder: RangeFinder | None = None,
        executive: TeamExecutive | None = None,
        validator: RunValidator | None = None,
        contact_watch: ContactWatch | None = None,
        watchdog_s: float | None = None,
        io: LoopIO | None = None,
        aerial: AerialTeam | None = None,
    ) -> None:
        self.plant, self.robots, self.mocap, self.log = plant, robots, mocap, log
        self.aerial = aerial
        self.rangefinder = rangefinder
        self.executive = executive
        self.contact_watch = contact_watch
        self.validator = validator
        self.io = io
        self.control_period_s = control_period_s
        self._t_end = 0.0
        self._rewire()
        self.dt = plant.dt
        self.n_ctrl = round(control_period_s / self.dt)
        self.n_mocap = round(mocap.period_s / self.dt)
        self.n_end = round(duration_s / self.dt)
        self.names = [r.name for r in robots]
        self._index = {name: i for i, name in enumerate(self.names)}
        self.progress = progress
        self._arrivals: list[int] = []  # heap of ticks at which a radio packet arrives
        times = [t for r in robots for t in r.driver.fault_times() + (r.faults.times() if r.faults else [])]
        self._fault_ticks = sorted({fault_tick(t, self.dt) for t in times})
        self.exposures = Exposures(self.names, mocap, log, validator, [r.faults for r in robots])
        self._solve_us: list[float] = []
        self._step_us: list[float] = []  # wall time of each robot's controller step (µs)
        # duty each robot's receiver holds and the true loss of effectiveness: replaced, never changed in place
        # (each exposure keeps the arrays of its instant without a copy)
        self._held = np.array([r.radio.held for r in robots])
        self._gamma = np.array([r.driver.gamma_true(0.0) for r in robots])  # switched at fault ticks
        self._overruns = 0
        self._sagging = [i for i, r in enumerate(robots) if r.driver.params.internal_resistance_ohm > 0.0]
        self._currents = np.zeros((len(robots), 2))  # the motors' currents at the newest exposure [A]
        self.n_watchdog = None if watchdog_s is None else max(1, round(watchdog_s / self.dt))
        self._last_rx = np.zeros(len(robots), dtype=np.int64)  # tick of each robot's newest command
        self._stopped = np.ones(len(robots), dtype=bool)  # at rest by the watchdog (or never commanded)

    def _rewire(self) -> None:
        """Who broadcasts to whom, from each chain's ``leader`` (re-read after the executive's rewiring)."""
        self._followers = [[j for j, f in enumerate(self.robots) if f.leader == i] for i in range(len(self.robots))]

    # ------------------------------------------------------------------------------------ scheduling
    def _t(self, tick: int) -> float:
        return round(tick * self.dt, 9)

    def _next_tick(self, tick: int) -> int:
        nxt = min((tick // self.n_mocap + 1) * self.n_mocap, (tick // self.n_ctrl + 1) * self.n_ctrl, self.n_end)
        arrivals = self._arrivals
        while arrivals and arrivals[0] <= tick:
            heapq.heappop(arrivals)
        if arrivals and arrivals[0] < nxt:
            nxt = arrivals[0]
        k = bisect.bisect_right(self._fault_ticks, tick)
        if k < len(self._fault_ticks) and self._fault_ticks[k] < nxt:
            nxt = self._fault_ticks[k]
        if self.n_watchdog is not None and not self._stopped.all():
            if (due := int(self._last_rx[~self._stopped].min()) + self.n_watchdog) > tick:
                nxt = min(nxt, due)
        if self.aerial is not None:
            nxt = min(nxt, (tick // self.aerial.n_ticks + 1) * self.aerial.n_ticks)
        return nxt

    def _schedule(self, t_arrival: float | None) -> None:
        if t_arrival is not None:
            heapq.heappush(self._arrivals, round(t_arrival / self.dt))

    # ----------------------------------------------------------------------------------------- run
    def run(self) -> LoopResult:
        gc.freeze()  # the set-up's objects (models, specs, stations) are not scanned again by every collection
        # (no collection first: a full one costs 30-70 ms; the set-up's garbage goes back to the collector with
        # the rest at ``unfreeze``)
        start = wallclock.perf_counter()
        tick, t_prev, failed, source = 0, -1.0, None, None
        try:
            if self.io is not None:
                self.io.start(self.log)
            self._handle(tick, t_prev)
            while tick < self.n_end:
                nxt = self._next_tick(tick)
                if self.io is not None:
                    self.io.pace(self._t(nxt))
                self.plant.advance(nxt - tick)
                t_prev, tick = self._t(tick), nxt
                self._handle(tick, t_prev)
        except PhysicsDiverged as e:
            failed, source = str(e), "physics"
            self.log.event(self.plant.time, "run_failed", reason=failed)
        except StationFailed as e:
            failed, source = str(e), "station"
            fields = {"robot": e.robot, "method": e.method, "traceback": e.details}
            self.log.event(self.plant.time, "run_failed", reason=failed, **fields)
        except Exception as e:  # the twin's own bug: the run fails with its logs, not the process
            failed, source = f"the twin raised {type(e).__name__}: {e}", "twin"
            self.log.event(self.plant.time, "run_failed", reason=failed, traceback=traceback.format_exc())
        finally:
            gc.unfreeze()
        self._t_end = self._t(tick)
        self._process_frames(self._t_end, stations=failed is None)  # what was exposed after the last control tick
        for ep in self.plant.open_episodes():
            self._log_episode(ep)
        wall = wallclock.perf_counter() - start
        steps = self._step_us
        return LoopResult(tick, self._t(tick), wall, failed, self._solve_us, steps, self._overruns, source)

    def _handle(self, tick: int, t_prev: float) -> None:
        t = self._t(tick)
        if tick in self._fault_ticks:
            self._switch_faults(t_prev, t)
        if tick % self.n_mocap == 0:
            self._capture(t)
            if self.io is not None:
                self._process_frames(t)  # every sample goes out as it reaches the ground station
        if tick % self.n_ctrl == 0 and tick < self.n_end:
            self._process_frames(t)
            self._control(t)
        if self.io is not None:
            for i, duty in self.io.commands(t):
                self._schedule(self._send(self.robots[i], t, duty))
        self._deliver_radio(t)
        if self.aerial is not None and tick % self.aerial.n_ticks == 0:
            self.aerial.step(t)

    def _switch_faults(self, t_prev: float, t: float) -> None:
        self._gamma = self._gamma.copy()  # the exposures keep the previous one
        for i, r in enumerate(self.robots):
            for f in r.driver.activations(t_prev, t):
                self.log.event(
                    t,
                    "fault_injected",
                    robot=r.name,
                    wheel=WHEELS[f.wheel],
                    kind=f.kind,
                    gamma=f.gamma,
                    stuck_duty=f.stuck_duty,
                )
            self.plant.set_volts(i, r.driver.volts(self._held[i], t, self._currents[i]))
            self._gamma[i] = r.driver.gamma_true(t)
            for sf in r.faults.onsets(t_prev, t) if r.faults else []:
                event = "link_fault" if sf.kind in ("radio_outage", "station_delay") else "sensor_fault"
                wheel = None if sf.wheel is None else WHEELS[sf.wheel]
                self.log.event(t, event, robot=r.name, kind=sf.kind, wheel=wheel, t_end_s=sf.t_end_s)

    def _capture(self, t: float) -> None:
        """Expose a frame: keep the plant's raw state (``twin.run.exposures``, processed at the control tick);
        collision episodes that begin or end here become events."""
        contacts = self.plant.contacts(t)
        frame = self.plant.frame()
        self.exposures.capture(t, frame, self._held, self._gamma, contacts.on_floor, self.plant.scene_state())
        self._currents = frame[:, FRAME_LAYOUT["current"]]
        for i in self._sagging:  # the battery's terminal voltage follows the current it delivers
            self.plant.set_volts(i, self.robots[i].driver.volts(self._held[i], t, self._currents[i]))
        for ep in contacts.started:
            self.log.event(ep.t_start, "collision", a=ep.a, b=ep.b)  # its first physics step in contact
        for ep in contacts.ended:
            self._log_episode(ep)

    def _log_episode(self, ep: Episode) -> None:
        """A finished (or, at the end of the run, unfinished) collision episode with its severity."""
        end = self._t_end if ep.t_end is None else ep.t_end
        self.log.event(
            end,
            "collision_end",
            a=ep.a,
            b=ep.b,
            t_start=ep.t_start,
            duration_s=end - ep.t_start,
            max_force_n=ep.max_force_n,
            max_depth_m=ep.max_depth_m,
            ongoing=ep.t_end is None,
        )

    def _process_frames(self, t: float, stations: bool = True) -> None:
        """Process the exposures since the last call (``twin.run.exposures``), and hand the controllers every
        sample that has arrived by ``t`` (unless not ``stations``; controllers only act at control ticks)."""
        self.exposures.process()
        samples = self.mocap.deliver(t)
        if not samples:
            return
        if self.io is not None:
            self.io.on_mocap(samples)
        for s in samples if stations else []:
            self.robots[s.robot].station.on_measurement(s)
        self.exposures.log_samples(samples)

    def _control(self, t: float) -> None:
        angles = self.plant.wheel_angles()
        scans = None if self.rangefinder is None else self.rangefinder.scan(self.plant.geometry_data())
        rows: list[tuple[Any, ...]] = []  # one per robot, in _CONTROL_TABLE's column order
        steps: dict[str, ControlStep] = {}
        readings = [self._encoders(r, t, angles[i]) for i, r in enumerate(self.robots)]
        speeds = [r.encoders.speed(c, t) for r, c in zip(self.robots, readings)]
        if self.io is not None:
            supply = [r.driver.supply_v(self._held[i], self._currents[i]) for i, r in enumerate(self.robots)]
            self.io.before_control(t, np.array(readings), np.array(speeds), np.array(supply))
        for i, r in enumerate(self.robots):
            if r.team_link is not None and (msg := r.team_link.deliver(t)) is not None:
                r.station.on_team_message(LeaderBroadcast.from_array(msg))
            if scans is not None:
                r.station.on_range(RangeScan(*scans[i].tolist()))
            counts, speed = readings[i], speeds[i]
            start = wallclock.perf_counter()
            out = r.station.step(t, counts, speed)  # guarded: two finite duties (twin.run.guard)
            step_s = wallclock.perf_counter() - start
            self._step_us.append(step_s * 1e6)
            duty = np.asarray(out.duty, dtype=float).reshape(-1)
            steps[r.name] = out
            sent = out.transmit
            if step_s > self.control_period_s:
                self._overruns += 1
                if r.deadline:
                    sent = False
                    self.log.event(t, "deadline_missed", robot=r.name, step_s=step_s)
            arrival = self._send(r, t, duty) if sent else None
            self._schedule(arrival)
            if out.solve_us is not None:
                self._solve_us.append(out.solve_us)
            for type_, fields in out.events:
                self.log.event(t, type_, robot=r.name, **fields)
            if self._followers[i] and (message := r.station.broadcast(t)) is not None:
                payload = message.as_array()
                for j in self._followers[i]:
                    link = self.robots[j].team_link
                    assert link is not None, "a follower has a team link"
                    link.send(t, payload)
            lost = sent and arrival is None
            rows.append((t, r.name, duty[0], duty[1], sent, lost, *counts[:2], *speed[:2], *out.fields))
        self.log.append_row_tuples("control", _CONTROL_TABLE, rows)
        if self.contact_watch is not None:
            for robot, order in self.contact_watch.after_control(t, steps):
                self.robots[self._index[robot]].station.command(order)
        if self.executive is not None:
            self._apply(t, self.executive.after_control(t, steps))
        if self.progress is not None:
            self.progress.update(self.n_ctrl * self.dt)

    @staticmethod
    def _encoders(r: RobotChain, t: float, angles: np.ndarray) -> np.ndarray:
        counts = r.encoders.read(t, angles)
        return counts if r.faults is None else r.faults.encoders(t, counts)

    @staticmethod
    def _send(r: RobotChain, t: float, duty: np.ndarray) -> float | None:
        """A command over the robot's radio at t, through its link faults: its arrival time, or None."""
        if r.faults is None:
            return r.radio.send(t, duty)
        lost, extra_delay_s = r.faults.radio(t)
        return r.radio.send(t, duty, extra_delay_s, lost)

    def _apply(self, t: float, rewiring: Rewiring) -> None:
        """Log the executive's events, send its orders to the stations and re-wire the team links."""
        for type_, robot, fields in rewiring.events:
            self.log.event(t, type_, robot=robot, **fields)
        for robot, order in rewiring.commands:
            self.robots[self._index[robot]].station.command(order)
        for robot, leader in rewiring.follows.items():
            self.robots[self._index[robot]].leader = None if leader is None else self._index[leader]
        if rewiring.follows:
            self._rewire()

    def _deliver_radio(self, t: float) -> None:
        tick = round(t / self.dt)
        held = self._held  # replaced by a copy before it changes: the exposures keep the previous one
        for i, r in enumerate(self.robots):
            duty = r.radio.deliver(t)
            if duty is not None:
                held = held.copy() if held is self._held else held
                held[i] = duty
                self.plant.set_volts(i, r.driver.volts(duty, t, self._currents[i]))
                self._last_rx[i], self._stopped[i] = tick, False
            elif self.n_watchdog is not None and not self._stopped[i] and tick - self._last_rx[i] >= self.n_watchdog:
                self._stopped[i] = True
                held = held.copy() if held is self._held else held
                held[i] = 0.0
                self.plant.set_volts(i, r.driver.volts(held[i], t))
                self.log.event(t, "watchdog_stop", robot=r.name, last_command_s=self._t(int(self._last_rx[i])))
        self._held = held


def fault_tick(t_s: float, dt_s: float) -> int:
    """The tick a fault at ``t_s`` acts from: the first at or after it (times off the grid round up)."""
    return math.ceil(t_s / dt_s - 1e-9)


_CONTROL_TABLE = (
    "t", "robot", "duty_left", "duty_right", "sent", "radio_lost", "encoder_left", "encoder_right",
    "encoder_speed_left", "encoder_speed_right", *CONTROL_COLUMNS,
)  # fmt: skip
"""The control table's columns (docs/logs.md): the loop's, then the station's ``ControlStep.fields``."""
