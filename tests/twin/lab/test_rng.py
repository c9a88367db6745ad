"""Per-component random streams: reproducible, independent, and unaffected by other components."""

import numpy as np
import pytest

from twin.lab.rng import component_rng


def test_same_seed_and_name_give_identical_streams():
    a = component_rng(1234, "mocap").standard_normal(1000)
    b = component_rng(1234, "mocap").standard_normal(1000)
    np.testing.assert_array_equal(a, b)


def test_different_names_and_seeds_give_uncorrelated_streams():
    n = 200_000
    streams = [
        component_rng(1234, "mocap").standard_normal(n),
        component_rng(1234, "radio.cmd.leader").standard_normal(n),
        component_rng(1234, "radio.cmd.f1").standard_normal(n),
        component_rng(1235, "mocap").standard_normal(n),
    ]
    corr = np.corrcoef(streams)
    off_diag = corr[~np.eye(len(streams), dtype=bool)]
    # Independent N(0,1) streams: sample correlation ~ N(0, 1/n); 5 sigma bound.
    assert np.max(np.abs(off_diag)) < 5.0 / np.sqrt(n)


def test_adding_a_component_does_not_change_another_components_draws():
    alone = component_rng(7, "mocap").random(500)

    radio = component_rng(7, "radio.cmd.f1")  # a component added to the scenario
    radio.random(123)
    mocap = component_rng(7, "mocap")
    interleaved = np.concatenate([mocap.random(250), radio.random(10), mocap.random(250)])
    np.testing.assert_array_equal(np.delete(interleaved, np.s_[250:260]), alone)


@pytest.mark.parametrize(("seed", "name"), [(-1, "mocap"), (1.5, "mocap"), (True, "x"), (3, "")])
def test_invalid_seed_or_name_rejected(seed, name):
    with pytest.raises(ValueError, match="component_rng"):
        component_rng(seed, name)
