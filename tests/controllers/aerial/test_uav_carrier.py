"""Take-off from and landing on a moving carrier (``controllers.aerial.uav_carrier``), flown in MuJoCo: a QGV with
its landing pad (``twin.physics.scene.add_landing_pad``) drives a curve at about 0.33 m/s with a UAV on its
pad; the UAV climbs 3 m with its feet leaving the pad straight up (≤ 3 cm of drift over the pad while
within 0.2 m of it), flies off 3.6 m, comes back, lands within 4 cm of the pad's centre, stops its rotors
and rides on the pad without slipping; a descent that drifts off the pad goes back to the approach."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers.aerial.quadrotor import FlightState, QuadrotorController
from controllers.aerial.uav_carrier import FlightReference, Landing, LandingPhase, TakeOff
from twin.physics.scene import RobotPlacement, add_landing_pad, add_uav, build_spec, pad_top_offset_m
from twin.run.aerial import carrier_pad, flight_state

YAW0 = 0.3


class CarrierWorld:
    """A carrier QGV ``c1`` with a pad and a UAV ``u1`` standing on it, on the field."""

    def __init__(self) -> None:
        spec = build_spec("field", [RobotPlacement("c1", 0.0, 0.0, YAW0)])
        add_landing_pad(spec, "c1")
        c, s = np.cos(YAW0), np.sin(YAW0)
        top = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ pad_top_offset_m() + [0, 0, 0.078]
        add_uav(spec, "u1", [top[0], top[1], top[2] + 0.085], YAW0)
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        self.j, self.jv = self.m.joint("u1/root").qposadr[0], self.m.joint("u1/root").dofadr[0]
        self.rotors = [self.m.actuator(f"u1/rotor{i}").id for i in range(1, 5)]
        self.wheels = [self.m.actuator(f"c1/{side}_motor").id for side in ("left", "right")]
        self.base = self.m.body("c1/base").id
        self.ctl = QuadrotorController()

    def pad(self) -> tuple[np.ndarray, np.ndarray]:
        """The pad's top centre [m] and its velocity [m/s] in the world."""
        return carrier_pad(self.m, self.d, self.base)

    def state(self) -> FlightState:
        return flight_state(self.d, self.j, self.jv)

    def step(self, ref: FlightReference) -> None:
        """One 5 ms control period."""
        s = self.state()
        self.d.ctrl[self.rotors] = self.ctl(s, ref.position_m, YAW0, ref.velocity_m_s) if ref.rotors_on else 0.0
        mujoco.mj_step(self.m, self.d, nstep=5)


def test_takes_off_a_moving_carrier_and_lands_back_on_it() -> None:
    w = CarrierWorld()
    mujoco.mj_step(w.m, w.d, nstep=500)  # settle on the pad
    w.d.ctrl[w.wheels] = [4.0, 4.4]  # a gentle left curve at about 0.33 m/s, reached before the take-off
    mujoco.mj_step(w.m, w.d, nstep=2000)
    take_off = TakeOff(w.d.time, height_m=3.0)
    drift = []
    while not take_off.done(w.d.time):
        pad, v = w.pad()
        w.step(take_off.reference(w.d.time, pad, v))
        rel = w.state().position - pad
        if rel[2] < 0.085 + 0.2:
            drift.append(np.hypot(rel[0], rel[1]))
    assert max(drift) - min(drift) < 0.03
    assert w.state().position[2] - w.pad()[0][2] == pytest.approx(3.085, abs=0.1)
    t_away = w.d.time
    while w.d.time < t_away + 7.0:  # fly off, 3.6 m from the pad
        pad, v = w.pad()
        w.step(FlightReference(pad + [3.0, 2.0, 3.0], np.zeros(3)))
    assert np.hypot(*(w.state().position - w.pad()[0])[:2]) > 3.0
    landing, t_start = Landing(), w.d.time
    while w.d.time < t_start + 25.0:
        pad, v = w.pad()
        s = w.state()
        w.step(landing.reference(w.d.time, s.position, s.velocity, pad, v))
    assert landing.phase is LandingPhase.LANDED
    assert landing.t_landed_s - t_start < 15.0
    assert not w.d.ctrl[w.rotors].any()
    rot = w.d.xmat[w.base].reshape(3, 3)

    def on_pad() -> np.ndarray:  # the UAV's centre in the carrier's frame, from the pad's top centre
        return rot.T @ (w.state().position - w.pad()[0])

    first = on_pad()
    assert np.hypot(first[0], first[1]) < 0.04 and first[2] == pytest.approx(0.085, abs=0.002)
    for _ in range(400):  # 2 s more riding the curving carrier with the rotors off
        w.step(FlightReference(np.zeros(3), np.zeros(3), rotors_on=False))
        rot = w.d.xmat[w.base].reshape(3, 3)
    np.testing.assert_allclose(on_pad(), first, atol=0.005)
    assert not any(x.number for x in w.d.warning)


def test_a_descent_that_drifts_off_the_pad_goes_back_to_the_approach() -> None:
    landing = Landing()
    pad, still = np.array([1.0, 2.0, 0.5]), np.zeros(3)
    over = pad + [0.0, 0.0, 0.085 + 1.5]
    assert landing.reference(0.0, over, still, pad, still).rotors_on
    assert landing.phase is LandingPhase.DESCEND
    ref = landing.reference(1.0, over - [0, 0, 0.4], still, pad, still)
    assert ref.position_m[2] == pytest.approx(over[2] - 0.4) and ref.velocity_m_s[2] == pytest.approx(-0.4)
    landing.reference(1.1, over + [0.15, 0.0, -0.5], still, pad, still)
    assert landing.phase is LandingPhase.APPROACH
