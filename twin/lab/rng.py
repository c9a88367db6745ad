"""Per-component random streams derived from one run seed.

Every stochastic block of the lab chain (motion capture, each radio link, ...) draws from its own
:class:`numpy.random.Generator`. The stream of a component depends only on the run seed and on the
component's *name*, never on how many other components exist or in which order they were created.
Adding a sensor to a scenario therefore leaves the noise of every other sensor bit-for-bit unchanged,
and the same scenario with the same seed reproduces identical logs.

Derivation: ``SeedSequence(seed, spawn_key=(crc32(name),))``. This is the same mechanism that
``SeedSequence.spawn`` uses (a child is identified by its spawn key), with the key taken from a hash of
the name instead of a creation counter. ``zlib.crc32`` is used because it is stable across Python
processes and versions (``hash(str)`` is salted per process).

Names are free-form; the loop should use stable, descriptive ones, e.g. ``"mocap"``,
``"radio.cmd.f1"``, ``"radio.team"``.
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["component_rng"]


def component_rng(seed: int, name: str) -> np.random.Generator:
    """Return the independent random generator of component ``name`` for run ``seed``.

    Args:
        seed: the run seed, a non-negative integer (the scenario's ``seed``).
        name: the component's stable name, a non-empty string.

    Returns:
        A PCG64-backed generator. Two calls with the same ``(seed, name)`` return generators that
        produce identical streams; different names give statistically independent streams.

    Raises:
        ValueError: if ``seed`` is negative or not an integer, or ``name`` is empty.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"component_rng: seed must be a non-negative integer, got {seed!r}")
    if not isinstance(name, str) or not name:
        raise ValueError(f"component_rng: name must be a non-empty string, got {name!r}")
    key = zlib.crc32(name.encode("utf-8"))
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(key,)))
