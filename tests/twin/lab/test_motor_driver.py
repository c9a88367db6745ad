"""PWM duty -> terminal volts: saturation, quantisation, deadband, and actuator faults (eq. 4.9)."""

import math

import numpy as np
import pytest

from twin.lab.motor_driver import Fault, MotorDriver, MotorDriverParams

V = 12.0


def healthy() -> MotorDriver:
    return MotorDriver(MotorDriverParams(battery_v=V))


def test_saturation_to_max_duty():
    np.testing.assert_allclose(healthy().volts(np.array([1.7, -3.0]), 0.0), [V, -V])
    capped = MotorDriver(MotorDriverParams(battery_v=V, max_duty=0.8))
    np.testing.assert_allclose(capped.volts(np.array([0.95, -0.81]), 0.0), [0.8 * V, -0.8 * V])


def test_quantisation_to_duty_resolution():
    drv = healthy()
    res = drv.params.duty_resolution
    duty = np.random.default_rng(0).uniform(0.05, 1.0, size=(2000, 2))
    out = np.array([drv.volts(d, 0.0) for d in duty]) / V
    steps = out / res
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)  # on the duty grid
    assert np.max(np.abs(out - duty)) <= res / 2 + 1e-12  # rounding error at most half a step
    np.testing.assert_allclose(drv.volts(np.array([0.12345, -0.1236]), 0.0), [0.123 * V, -0.124 * V])
    continuous = MotorDriver(MotorDriverParams(battery_v=V, duty_resolution=0.0))
    np.testing.assert_allclose(continuous.volts(np.array([0.12345, -0.1236]), 0.0), [0.12345 * V, -0.1236 * V])


def test_deadband_zeroes_small_duty_and_passes_larger_duty_unchanged():
    drv = healthy()
    np.testing.assert_array_equal(drv.volts(np.array([0.029, -0.0294]), 0.0), [0.0, 0.0])
    np.testing.assert_allclose(drv.volts(np.array([0.03, -0.031]), 0.0), [0.03 * V, -0.031 * V])


def test_loss_of_effectiveness_scales_volts_from_onset():
    gamma = 0.38
    drv = MotorDriver(
        MotorDriverParams(battery_v=V), [Fault(wheel=0, t_start_s=13.0, kind="loss_of_effectiveness", gamma=gamma)]
    )
    duty = np.array([0.5, 0.5])
    np.testing.assert_allclose(drv.volts(duty, 12.999), [6.0, 6.0])
    np.testing.assert_allclose(drv.gamma_true(12.999), [0.0, 0.0])
    t_on = 13000 * 0.001  # the loop's tick time of the onset
    np.testing.assert_allclose(drv.volts(duty, t_on), [(1 - gamma) * 6.0, 6.0])
    np.testing.assert_allclose(drv.volts(duty, 40.0), [(1 - gamma) * 6.0, 6.0])
    np.testing.assert_allclose(drv.gamma_true(t_on), [gamma, 0.0])


def test_overlapping_loss_of_effectiveness_composes():
    faults = [Fault(1, 1.0, "loss_of_effectiveness", gamma=0.5), Fault(1, 2.0, "loss_of_effectiveness", gamma=0.2)]
    drv = MotorDriver(MotorDriverParams(battery_v=V), faults)
    v = drv.volts(np.array([0.5, 0.5]), 3.0)
    g = drv.gamma_true(3.0)
    np.testing.assert_allclose(g, [0.0, 1 - 0.5 * 0.8])
    np.testing.assert_allclose(v, (1 - g) * 6.0)


def test_stuck_actuator_outputs_fixed_duty_whatever_the_command():
    drv = MotorDriver(MotorDriverParams(battery_v=V), [Fault(1, 2.0, "stuck", stuck_duty=0.25)])
    for cmd in ([0.9, -0.9], [0.0, 0.0], [-0.5, 0.7]):
        np.testing.assert_allclose(drv.volts(np.array(cmd), 2.5), [cmd[0] * V, 0.25 * V])
    g = drv.gamma_true(2.5)
    assert g[0] == 0.0 and math.isnan(g[1])


def test_outage_gives_zero_volts_until_it_ends():
    drv = MotorDriver(MotorDriverParams(battery_v=V), [Fault(0, 1.0, "outage", t_end_s=3.0)])
    duty = np.array([0.5, -0.5])
    np.testing.assert_allclose(drv.volts(duty, 0.5), [6.0, -6.0])
    np.testing.assert_allclose(drv.volts(duty, 1.0), [0.0, -6.0])
    np.testing.assert_allclose(drv.gamma_true(2.0), [1.0, 0.0])
    np.testing.assert_allclose(drv.volts(duty, 3.0), [6.0, -6.0])  # t_end is exclusive
    assert drv.fault_times() == [1.0, 3.0]


def test_activations_report_each_fault_exactly_once_on_its_onset_tick():
    faults = [
        Fault(0, 0.0, "loss_of_effectiveness", gamma=0.1),
        Fault(1, 12.0, "loss_of_effectiveness", gamma=0.92),
        Fault(0, 4.0, "outage", t_end_s=5.0),
    ]
    drv = MotorDriver(MotorDriverParams(battery_v=V), faults)
    dt = 0.001
    reported: dict[Fault, list[float]] = {f: [] for f in faults}
    t_prev = -math.inf
    for k in range(15_001):
        t = k * dt
        for f in drv.activations(t_prev, t):
            reported[f].append(t)
        t_prev = t
    for f, times in reported.items():
        assert len(times) == 1
        # reported at the first tick at which the fault acts, and not one tick before
        assert f.active(times[0]) and not f.active(times[0] - dt)
        assert times[0] == pytest.approx(f.t_start_s, abs=1e-12)
    assert drv.fault_times() == [0.0, 4.0, 5.0, 12.0]


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(wheel=2, t_start_s=1.0, kind="outage"),
        dict(wheel=0, t_start_s=1.0, kind="loss_of_effectiveness", gamma=1.5),
        dict(wheel=0, t_start_s=1.0, kind="loss_of_effectiveness", gamma=-0.1),
        dict(wheel=0, t_start_s=1.0, kind="broken"),
        dict(wheel=0, t_start_s=1.0, kind="outage", t_end_s=0.5),
        dict(wheel=0, t_start_s=math.nan, kind="outage"),
        dict(wheel=1, t_start_s=1.0, kind="stuck", stuck_duty=1.2),
    ],
)
def test_invalid_fault_rejected(kwargs):
    with pytest.raises(ValueError, match="Fault"):
        Fault(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(battery_v=0.0),
        dict(deadband_duty=-0.01),
        dict(max_duty=1.2),
        dict(deadband_duty=0.5, max_duty=0.4),
        dict(duty_resolution=-1e-3),
    ],
)
def test_invalid_driver_params_rejected(kwargs):
    with pytest.raises(ValueError, match="MotorDriverParams"):
        MotorDriverParams(**kwargs)


def test_invalid_use_rejected():
    with pytest.raises(ValueError, match="stuck_duty"):
        MotorDriver(MotorDriverParams(max_duty=0.5), [Fault(0, 0.0, "stuck", stuck_duty=0.6)])
    with pytest.raises(ValueError, match="shape"):
        healthy().volts(np.array([0.1, 0.2, 0.3]), 0.0)
    with pytest.raises(ValueError, match="finite"):
        healthy().volts(np.array([np.nan, 0.2]), 0.0)


def test_the_per_motor_path_is_applied_duty_bit_for_bit_and_the_sag_follows_the_current():
    """``volts`` works on two Python floats, ``supply_v`` and the shadow's predictor on arrays: the same
    saturation, quantisation and deadband to the last bit, across the resolution's and the deadband's edges;
    and the terminal volts are (E − R_int·Σ d·I)·d."""
    p = MotorDriverParams(battery_v=12.0, duty_resolution=0.001, deadband_duty=0.02, internal_resistance_ohm=0.1)
    drv = MotorDriver(p)
    grid = np.concatenate([np.linspace(-1.2, 1.2, 2401), [0.0195, 0.0205, 0.0015, 0.0025, -0.0005, 0.9995]])
    assert [drv._applied(float(v)) for v in grid] == drv.applied_duty(grid).tolist()
    current = np.array([1.5, -0.5])
    d = drv.applied_duty(np.array([0.4, 0.3]))
    supply = 12.0 - 0.1 * float(d @ current)
    assert drv.supply_v(np.array([0.4, 0.3]), current) == supply
    assert drv.volts(np.array([0.4, 0.3]), 0.0, current).tolist() == (d * supply).tolist()
