"""``twin bench``'s video figures (``twin.bench.video``): every key measured, positive (no timing asserted)."""

from __future__ import annotations

from pathlib import Path

from twin.bench.video import measure_fps
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def test_render_speed_is_measured_against_the_bare_renderer_in_rounds(tmp_path: Path) -> None:
    scn, path = load_scenario("ch3_sim1_infinity", {"duration_s": 1.0})
    run_dir = run_scenario(scn, path, tmp_path, plots=False).run_dir
    figures = measure_fps(run_dir, sizes=("640x480",), frames=10, repeats=2)
    assert set(figures) == {
        "render_fps_640x480",
        "encode_fps_640x480",
        "render_encode_fps_640x480",
        "bare_renderer_fps_640x480",
        "render_over_bare_renderer_640x480",
    }
    assert all(v > 0 for v in figures.values())
