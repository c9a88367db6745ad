"""The motion-capture exposures of a run, processed once per control period over all of them, as arrays.

At every exposure the loop (``twin.run.loop``) calls :meth:`Exposures.capture`: the plant's raw frame
(``twin.physics.plant.FRAME_LAYOUT``), the duty each receiver holds, the true loss of effectiveness, which
robots stand on their wheels and (for rendering) the scene's state are kept, with the exposure's time; nothing
else is computed there. :meth:`Exposures.process` then takes every exposure kept since its last call at once
(K exposures of N robots, (K, N) arrays): decodes them (``decode_frames``), logs ``truth``, ``motors`` and
``state``, checks them (``twin.physics.validator``) and measures them with the OptiTrack model
(``twin.lab.mocap``: one noise draw for the K frames), each sample keeping its own exposure time; sensor faults
corrupt the samples and a robot whose tracking is lost gets a ``mocap_dropout`` event at that sample's capture
time. The loop calls it at each control tick; ``twin serve`` calls it at every exposure (K = 1), so each sample
goes out as it arrives, through the same arithmetic. :meth:`Exposures.log_samples` appends delivered samples
to ``mocap``. Logs and events are the same whatever K (tested), except that the OptiTrack model draws its noise
per call (``twin.lab.mocap``): a served run with noise has a stream of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.station.contract import PoseSample
from twin.lab.mocap import MotionCapture
from twin.lab.sensor_faults import RobotFaults
from twin.outputs.runlog import FRAME_COLUMNS, RunLog
from twin.physics.plant import FRAME_WIDTH, decode_frames, pose_quantities
from twin.physics.validator import RunValidator

MOCAP_COLUMNS = ("t", "t_capture", "robot", "x", "y", "z", "yaw", "valid", "mean_error_m")
"""The ``mocap`` table's columns (docs/logs.md)."""


@dataclass
class _Exposed:
    """What :meth:`Exposures.capture` keeps of one exposure."""

    t: float
    frame: np.ndarray  # (N, FRAME_WIDTH)
    held: np.ndarray  # (N, 2) duty each robot's receiver holds
    gamma: np.ndarray  # (N, 2) true loss of effectiveness
    on_floor: np.ndarray  # (N,)


class Exposures:
    """The exposures of one run (module docstring); ``faults[i]``: robot i's sensor faults (None: none)."""

    def __init__(
        self,
        names: list[str],
        mocap: MotionCapture,
        log: RunLog,
        validator: RunValidator | None,
        faults: list[RobotFaults | None],
    ) -> None:
        self.names, self.mocap, self.log, self.validator, self.faults = names, mocap, log, validator, faults
        self._kept: list[_Exposed] = []
        self._states: list[np.ndarray] = []  # the scene's qpos + mocap_pos at the same exposures (rendering)
        self._was_valid = [True] * len(names)
        self._corrupting = [i for i, f in enumerate(faults) if f is not None]

    def capture(
        self,
        t: float,
        frame: np.ndarray,
        held: np.ndarray,
        gamma: np.ndarray,
        on_floor: np.ndarray,
        state: np.ndarray | None,
    ) -> None:
        """Keep an exposure at t [s] (arrays the caller does not change afterwards)."""
        self._kept.append(_Exposed(t, frame, held, gamma, on_floor))
        if state is not None:
            self._states.append(state)

    def process(self) -> None:
        """Decode, log, check and measure every exposure kept since the last call (module docstring)."""
        kept = self._kept
        if not kept:
            return
        times = np.array([e.t for e in kept])
        raw = np.array([e.frame for e in kept])
        record = np.concatenate((raw, np.array([e.held for e in kept]), np.array([e.gamma for e in kept])), -1)
        for table in FRAME_COLUMNS:  # decoded when the table is written (``record_columns``)
            self.log.append_frames(table, times, record)
        q = pose_quantities(raw)
        if self.validator is not None:
            for t_event, kind, fields in self.validator.check(times, q, np.array([e.on_floor for e in kept])):
                self.log.event(t_event, kind, **fields)
        samples = self.mocap.capture_frames(times, _last_axis(q, ["x", "y", "z", "yaw"]))
        for i in self._corrupting:  # occlusion, pose bias: what reaches the ground station
            corrupt = self.faults[i].corrupt  # type: ignore[union-attr]
            for s in samples[i :: len(self.names)]:
                corrupt(s)
        for s in samples:
            if s.valid != self._was_valid[s.robot]:
                if not s.valid:
                    self.log.event(s.t_capture, "mocap_dropout", robot=self.names[s.robot])
                self._was_valid[s.robot] = s.valid
        kept.clear()
        if self._states:
            self.log.append_rows("state", times, np.array(self._states))
            self._states.clear()

    def log_samples(self, samples: list[PoseSample]) -> None:
        """Append the samples that reached the ground station to ``mocap`` (one row each, arrival order)."""
        n = self.names
        rows = [(s.t_arrival, s.t_capture, n[s.robot], s.x, s.y, s.z, s.yaw, s.valid, s.mean_error_m) for s in samples]
        self.log.append_row_tuples("mocap", MOCAP_COLUMNS, rows)


def record_columns(records: np.ndarray) -> dict[str, np.ndarray]:
    """The ``truth`` and ``motors`` columns of exposure records (M, N, FRAME_WIDTH + 4): the raw frame, then
    the duty held and the true loss of effectiveness, left and right (``twin.outputs.runlog.FrameTable``)."""
    d = decode_frames(records[..., :FRAME_WIDTH])
    d.update(duty_left=records[..., FRAME_WIDTH], duty_right=records[..., FRAME_WIDTH + 1])
    d.update(gamma_true_left=records[..., FRAME_WIDTH + 2], gamma_true_right=records[..., FRAME_WIDTH + 3])
    return d


def _last_axis(columns: dict[str, np.ndarray], keys: list[str]) -> np.ndarray:
    """Stack same-shaped arrays along a new last axis (cheaper than ``np.stack`` for small arrays)."""
    first = columns[keys[0]]
    out = np.empty(first.shape + (len(keys),))
    for j, k in enumerate(keys):
        out[..., j] = columns[k]
    return out
