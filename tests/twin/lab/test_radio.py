"""Radio link: exact delay, loss statistics (i.i.d. and Gilbert-Elliott bursts), held command."""

import numpy as np
import pytest

from twin.lab.radio import PROFILES, RadioLink, RadioParams
from twin.lab.rng import component_rng

DT = 0.001  # physics tick (s)


def test_delivery_exactly_delay_later_on_the_tick_grid():
    link = RadioLink(PROFILES["lab"], component_rng(0, "radio"))
    delay_ticks = round(PROFILES["lab"].delay_s / DT)
    sent = {}
    for k in range(0, 5000, 50):  # 20 Hz control
        cmd = np.array([0.001 * k, -0.001 * k])
        if link.send(k * DT, cmd) is not None:
            sent[k] = cmd
    assert len(sent) > 80
    arrived = {}
    for k in range(0, 5100):
        got = link.deliver(k * DT)
        if got is not None:
            arrived[k] = got
    assert sorted(arrived) == [k + delay_ticks for k in sorted(sent)]
    for k, cmd in sent.items():
        np.testing.assert_array_equal(arrived[k + delay_ticks], cmd)


@pytest.mark.parametrize("loss_prob", [0.01, 0.2])
def test_iid_loss_rate_within_binomial_bound(loss_prob):
    n = 20_000
    link = RadioLink(RadioParams(delay_s=0.02, loss_prob=loss_prob), component_rng(1, "radio"))
    lost = sum(link.send(k * 0.05, np.zeros(2)) is None for k in range(n))
    assert abs(lost - n * loss_prob) <= 4.0 * np.sqrt(n * loss_prob * (1 - loss_prob))


def test_lost_packet_leaves_last_received_command_held():
    link = RadioLink(RadioParams(delay_s=0.0, loss_prob=0.3), component_rng(2, "radio"))
    np.testing.assert_array_equal(link.held, [0.0, 0.0])  # motors off before the first packet
    last_received = np.zeros(2)
    n_lost = 0
    for k in range(500):
        t = k * 0.05
        cmd = np.array([np.sin(k), np.cos(k)])
        if link.send(t, cmd) is None:
            n_lost += 1
            assert link.deliver(t) is None
        else:
            last_received = cmd
            np.testing.assert_array_equal(link.deliver(t), cmd)
        np.testing.assert_array_equal(link.held, last_received)
    assert n_lost > 100


def test_newest_packet_supersedes_older_ones_in_the_same_window():
    link = RadioLink(RadioParams(delay_s=0.02), component_rng(3, "radio"), initial_payload=np.zeros(5))
    for k in range(3):
        link.send(k * 0.005, np.full(5, float(k)))
    assert link.deliver(0.0299) is not None  # packets 0 and 1 arrived, 1 is newest
    np.testing.assert_array_equal(link.held, np.full(5, 1.0))
    np.testing.assert_array_equal(link.deliver(0.03), np.full(5, 2.0))
    assert link.deliver(1.0) is None


def test_gilbert_elliott_mean_burst_length_and_loss_fraction():
    p_gb, p_bg = 0.02, 0.25
    link = RadioLink(RadioParams(p_good_to_bad=p_gb, p_bad_to_good=p_bg), component_rng(4, "radio"))
    n = 100_000
    lost = np.array([link.send(k * 0.05, np.zeros(2)) is None for k in range(n)])
    edges = np.diff(np.concatenate([[0], lost.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    bursts = (ends - starts)[ends < n]  # drop a burst cut off by the end of the run
    # Bad sojourns are geometric: mean 1/p_bg, std sqrt(1 - p_bg)/p_bg.
    se = np.sqrt(1 - p_bg) / p_bg / np.sqrt(len(bursts))
    assert abs(bursts.mean() - 1 / p_bg) <= 4.0 * se
    pi_bad = p_gb / (p_gb + p_bg)
    lam = 1 - p_gb - p_bg  # second eigenvalue of the chain: inflates the variance of the mean
    se_frac = np.sqrt(pi_bad * (1 - pi_bad) / n * (1 + lam) / (1 - lam))
    assert abs(lost.mean() - pi_bad) <= 4.0 * se_frac


def test_ideal_profile_is_instant_and_lossless():
    link = RadioLink(PROFILES["ideal"], component_rng(5, "radio"))
    for k in range(1000):
        assert link.send(k * 0.05, np.ones(2)) == k * 0.05
        assert link.deliver(k * 0.05) is not None


def test_invalid_params_and_use_rejected():
    for kwargs in (dict(delay_s=-0.01), dict(loss_prob=1.5), dict(p_good_to_bad=-0.1), dict(p_bad_to_good=0.0)):
        with pytest.raises(ValueError, match="RadioParams"):
            RadioParams(**kwargs)
    link = RadioLink(RadioParams(), component_rng(6, "radio"))
    with pytest.raises(ValueError, match="shape"):
        link.send(0.0, np.zeros(3))
    link.send(1.0, np.zeros(2))
    with pytest.raises(ValueError, match="earlier"):
        link.send(0.5, np.zeros(2))
