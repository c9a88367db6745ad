"""``twin bench``'s video figures: frames per wall second of ``twin render`` against a bare ``mujoco.Renderer``.

``render_fps_<size>``, ``encode_fps_<size>``, ``render_encode_fps_<size>`` (640x480, 1280x720): frames of a
run's video drawn (``twin.outputs.video.render.FrameSource``, with every decoration: paths, trails, halos, text),
encoded, and both together, per wall second (150 frames, default video options);
``bare_renderer_fps_<size>``: a bare ``mujoco.Renderer`` loop over the same scene, states and views (pose,
``mj_forward``, the video's camera, ``update_scene``, ``render``; no decoration, overlay or encoding); the two
last timed in turn, round after round (``twin.bench.interleave``), and ``render_over_bare_renderer`` the
median of the rounds' ratios at 640×480: how close ``twin render`` comes to the renderer's own limit. It runs
in a worker process with the render worker's OpenGL back end (``python -m twin.bench.video PAYLOAD``).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import mujoco

from twin.bench.interleave import median, paired_ratio, rounds
from twin.outputs.video.encoding import VideoEncoder
from twin.outputs.video.render import FrameSource, RenderOptions, check_render_input, run_worker


def measure_fps(
    run_dir: Path, sizes: tuple[str, ...] = ("640x480", "1280x720"), frames: int = 150, repeats: int = 1
) -> dict[str, float]:
    """The module docstring's keys for the run in ``run_dir``, measured in a worker process."""
    check_render_input(run_dir, RenderOptions())
    payload = {"run_dir": str(run_dir), "sizes": list(sizes), "frames": frames, "repeats": repeats}
    return run_worker(__name__, [json.dumps(payload)], f"measuring render speed on {run_dir}")


def _bench_task(p: dict[str, Any]) -> dict[str, float]:
    results: dict[str, float] = {}
    for size in p["sizes"]:
        results |= _size_figures(Path(p["run_dir"]), size, int(p["frames"]), int(p["repeats"]))
    return results


def _size_figures(run_dir: Path, size: str, n: int, repeats: int) -> dict[str, float]:
    """The module docstring's keys at one size, over the first ``n`` frames of the run's video."""
    options = RenderOptions(size=size)
    out: dict[str, float] = {}
    with FrameSource(run_dir, options) as src, tempfile.TemporaryDirectory() as tmp:
        frames = min(n, len(src))
        start = time.perf_counter()
        kept = [img for j, img in enumerate(src.frames(n)) if j < 30]
        out[f"render_fps_{size}"] = frames / (time.perf_counter() - start)
        start = time.perf_counter()
        with VideoEncoder(Path(tmp) / "encode.mp4", options.width, options.height, options.fps) as enc:
            for j in range(frames):
                enc.write(kept[j % len(kept)])
        out[f"encode_fps_{size}"] = frames / (time.perf_counter() - start)

        def both() -> float:
            start = time.perf_counter()
            with VideoEncoder(Path(tmp) / "both.mp4", options.width, options.height, options.fps) as enc:
                for img in src.frames(n):
                    enc.write(img)
            return frames / (time.perf_counter() - start)

        side = rounds([("both", both), ("bare", lambda: _bare_fps(src, frames))], repeats)
    out[f"render_encode_fps_{size}"] = median(side["both"])
    out[f"bare_renderer_fps_{size}"] = median(side["bare"])
    out[f"render_over_bare_renderer_{size}"] = paired_ratio(side["both"], side["bare"])
    return out


def _bare_fps(src: FrameSource, frames: int) -> float:
    """Frames per wall second of the bare renderer loop (module docstring) over ``src``'s scene, size and states."""
    r, m, d = src.replay, src.model, src.data
    renderer = mujoco.Renderer(m, src.options.height, src.options.width)
    try:
        camera = mujoco.MjvCamera()
        start = time.perf_counter()
        for k in range(frames):
            d.qpos[:] = r.qpos[k]
            d.mocap_pos[:] = r.mocap_pos[k]
            mujoco.mj_forward(m, d)
            src.aim(camera, k)
            renderer.update_scene(d, camera=camera)
            renderer.render()
        return frames / (time.perf_counter() - start)
    finally:
        renderer.close()


if __name__ == "__main__":
    print(json.dumps(_bench_task(json.loads(sys.argv[1]))))
