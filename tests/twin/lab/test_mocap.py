"""Simulated OptiTrack: latency, noise level, bursty dropouts, ideal profile, reproducibility."""

import dataclasses

import numpy as np
import pytest
from scipy import stats

from controllers.numerics import wrap_angles
from twin.lab.mocap import PROFILES, MocapParams, MotionCapture
from twin.lab.rng import component_rng

DT = 0.001  # physics tick (s)
FRAME_TICKS = 10  # 100 Hz


def smooth_motion(t: np.ndarray, seed: int) -> np.ndarray:
    """A band-limited random planar trajectory: sums of sinusoids, 0.2-3 Hz, ~0.3 m amplitude."""
    g = np.random.default_rng(seed)
    out = np.zeros((len(t), 2))
    for axis in range(2):
        f = g.uniform(0.2, 3.0, 6)
        ph = g.uniform(0, 2 * np.pi, 6)
        a = g.uniform(0.02, 0.1, 6)
        out[:, axis] = (a * np.sin(2 * np.pi * f * t[:, None] + ph)).sum(axis=1)
    return out


def as_array(samples) -> np.ndarray:
    return np.array(
        [[s.robot, s.t_capture, s.t_arrival, s.x, s.y, s.z, s.yaw, s.valid, s.mean_error_m] for s in samples]
    )


def run_frames(mocap: MotionCapture, truth: np.ndarray) -> list:
    """Capture frames k = 0..F-1 at t = k/rate of truth (F, N, 4); return all samples in order."""
    rows = []
    for k, poses in enumerate(truth):
        rows.extend(mocap.capture(k * mocap.period_s, poses))
    return rows


@pytest.mark.parametrize("latency_s", [0.010, 0.037])
def test_latency_recovered_by_cross_correlation(latency_s):
    params = dataclasses.replace(PROFILES["lab"], latency_s=latency_s)
    mocap = MotionCapture(params, 1, component_rng(0, "mocap"))
    n_ticks = 40_000
    t_grid = np.arange(n_ticks) * DT
    truth_xy = smooth_motion(t_grid, seed=1)
    got_t, got_xy = [], []
    for k in range(n_ticks):  # the loop: capture every 10 ticks, deliver at every tick
        if k % FRAME_TICKS == 0:
            mocap.capture(t_grid[k], np.array([[*truth_xy[k], 0.0, 0.0]]))
        for s in mocap.deliver(t_grid[k]):
            if s.valid:
                got_t.append(t_grid[k])  # when the sample reached the controller
                got_xy.append((s.x, s.y))
    got_t, got_xy = np.array(got_t), np.array(got_xy)
    lags = np.arange(0, 80)  # ticks
    inside = (t_grid >= got_t[0]) & (t_grid <= got_t[-1])
    meas = np.stack([np.interp(t_grid[inside], got_t, got_xy[:, i]) for i in range(2)], axis=1)
    idx = np.flatnonzero(inside)
    # normalised cross-correlation of the zero-mean signals at each lag
    m = meas - meas.mean(axis=0)
    score = []
    for lag in lags:
        tr = truth_xy[idx - lag] - truth_xy[idx - lag].mean(axis=0)
        score.append(np.sum(m * tr) / np.sqrt(np.sum(m**2) * np.sum(tr**2)))
    score = np.array(score)
    # the peak lies at the configured latency, to the resolution of the 1 ms grid
    assert lags[np.argmax(score)] * DT == pytest.approx(latency_s, abs=1e-12)


def test_noise_std_matches_config_within_chi_square_bound():
    params = PROFILES["lab"]
    n_robots, n_frames = 50, 2000
    g = np.random.default_rng(2)
    truth = np.concatenate(
        [g.uniform(-3, 3, (n_frames, n_robots, 3)), g.uniform(-np.pi, np.pi, (n_frames, n_robots, 1))], axis=2
    )
    truth[..., 3] = wrap_angles(truth[..., 3])
    mocap = MotionCapture(params, n_robots, component_rng(3, "mocap"))
    s = as_array(run_frames(mocap, truth))
    valid = s[:, 7].astype(bool)
    flat = truth.reshape(-1, 4)[valid]
    pos_err = (s[valid, 3:6] - flat[:, :3]).ravel()
    yaw_meas = s[valid, 6]
    assert np.all((yaw_meas > -np.pi) & (yaw_meas <= np.pi))
    yaw_err = wrap_angles(yaw_meas - flat[:, 3])
    for err, sigma in ((pos_err, params.pos_noise_std_m), (yaw_err, params.yaw_noise_std_rad)):
        n = err.size
        chi2 = np.sum(err**2) / sigma**2  # zero-mean noise: chi-square with n dof
        assert stats.chi2.ppf(1e-6, n) < chi2 < stats.chi2.ppf(1 - 1e-6, n)
        assert abs(err.mean()) < 5 * sigma / np.sqrt(n)
    np.testing.assert_array_equal(s[valid, 8], params.pos_noise_std_m)


def test_dropout_fraction_and_burst_length_match_the_markov_chain():
    params = PROFILES["lab"]
    a, b = params.dropout_enter_prob, params.dropout_exit_prob
    n_robots, n_frames = 200, 2000  # 400k rigid-body frames
    mocap = MotionCapture(params, n_robots, component_rng(4, "mocap"))
    samples = run_frames(mocap, np.zeros((n_frames, n_robots, 4)))
    valid = np.fromiter((s.valid for s in samples), dtype=bool, count=len(samples))
    lost = ~valid.reshape(n_frames, n_robots).T  # (robot, frame)
    lost_rows = as_array([s for s in samples if not s.valid])
    assert np.all(np.isnan(lost_rows[:, 3:7])) and np.all(np.isnan(lost_rows[:, 8]))  # NaN pose

    pi_lost = a / (a + b)
    assert pi_lost == pytest.approx(params.lost_fraction) and pi_lost == pytest.approx(0.01)
    lam = 1 - a - b
    se_frac = np.sqrt(pi_lost * (1 - pi_lost) / lost.size * (1 + lam) / (1 - lam))
    assert abs(lost.mean() - pi_lost) <= 4 * se_frac

    padded = np.pad(lost.astype(int), ((0, 0), (1, 1)))
    edges = np.diff(padded, axis=1)
    r_start, f_start = np.nonzero(edges == 1)
    r_end, f_end = np.nonzero(edges == -1)
    lengths = (f_end - f_start)[f_end < n_frames]  # bursts cut off by the end are dropped
    assert len(lengths) > 500
    se = np.sqrt(1 - b) / b / np.sqrt(len(lengths))
    assert abs(lengths.mean() - 1 / b) <= 4 * se
    assert 1 / b == pytest.approx(5.0)


def test_ideal_profile_returns_truth_exactly_without_latency():
    mocap = MotionCapture(PROFILES["ideal"], 3, component_rng(5, "mocap"))
    g = np.random.default_rng(6)
    for k in range(200):
        t = k * mocap.period_s
        poses = np.concatenate([g.normal(size=(3, 3)), g.uniform(-np.pi, np.pi, (3, 1))], axis=1)
        poses[0, 3] = np.pi  # boundary of (-pi, pi] kept as is
        captured = mocap.capture(t, poses)
        delivered = mocap.deliver(t)
        assert delivered == captured
        arr = as_array(delivered)
        np.testing.assert_array_equal(arr[:, 3:7], poses)
        np.testing.assert_array_equal(arr[:, 1], arr[:, 2])
        assert np.all(arr[:, 7] == 1)


def test_same_seed_gives_same_samples():
    truth = np.zeros((500, 4, 4))
    runs = [as_array(run_frames(MotionCapture(PROFILES["lab"], 4, component_rng(9, "mocap")), truth)) for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])  # NaN-aware
    other = as_array(run_frames(MotionCapture(PROFILES["lab"], 4, component_rng(10, "mocap")), truth))
    assert not np.array_equal(runs[0], other, equal_nan=True)


def test_delivery_order_and_arrival_time():
    mocap = MotionCapture(PROFILES["lab"], 2, component_rng(11, "mocap"))
    for k in range(5):
        mocap.capture(k * 0.01, np.zeros((2, 4)))
    assert mocap.deliver(0.0499) != []  # frames 0..3 arrived (t_capture + 10 ms <= 0.0499)
    rest = mocap.deliver(0.05)
    assert [(s.robot, s.t_capture) for s in rest] == [(0, 0.04), (1, 0.04)]
    assert all(s.t_arrival == pytest.approx(s.t_capture + 0.010) for s in rest)


def test_invalid_params_and_use_rejected():
    for kwargs in (
        dict(rate_hz=0.0),
        dict(latency_s=-0.001),
        dict(pos_noise_std_m=-1.0),
        dict(dropout_enter_prob=1.5),
        dict(dropout_exit_prob=0.0),
    ):
        with pytest.raises(ValueError, match="MocapParams"):
            MocapParams(**kwargs)
    mocap = MotionCapture(PROFILES["lab"], 2, component_rng(12, "mocap"))
    with pytest.raises(ValueError, match="shape"):
        mocap.capture(0.0, np.zeros((3, 4)))
    mocap.capture(0.0, np.zeros((2, 4)))
    with pytest.raises(ValueError, match="exceed"):
        mocap.capture(0.0, np.zeros((2, 4)))
