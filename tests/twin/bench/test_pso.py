"""``twin bench``'s PSO targets (``twin.bench.pso.best_peer_figures``): against the best feasible peer's T
and the fastest peer's compute time; an infeasible peer or plan does not count."""

from __future__ import annotations

import pytest

from twin.bench.pso import best_peer_figures


def test_the_best_feasible_peer_sets_both_ratios() -> None:
    out = {
        "pso_T_s": 9.3, "pso_compute_s": 0.2, "pso_feasible": True,
        "de_T_s": 8.68, "de_compute_s": 9.9, "de_violation_s": 0.0,
        "pyswarms_T_s": 8.0, "pyswarms_compute_s": 2.0, "pyswarms_violation_s": 0.4,  # infeasible: left out
        "pyswarms_seeded_T_s": 9.0, "pyswarms_seeded_compute_s": 4.0, "pyswarms_seeded_violation_s": 0.0,
    }  # fmt: skip
    got = best_peer_figures(out)
    assert got["pso_T_over_best_peer"] == pytest.approx(9.3 / 8.68)
    assert got["pso_speedup_vs_best_peer"] == pytest.approx(4.0 / 0.2)
    assert best_peer_figures(out | {"pso_feasible": False}) == {}
    assert best_peer_figures({"pso_T_s": 9.3, "pso_compute_s": 0.2, "pso_feasible": True}) == {}
