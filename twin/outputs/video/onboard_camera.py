"""Cameras carried by the robots (the UAVs' downward cameras of ``ch3_sim5_fire``), rendered off-screen as
the run goes: what an on-board detector gets to see.

The loop's process has no OpenGL context (``MUJOCO_GL`` must be chosen before MuJoCo is imported, and the
loop imports it first), so the pictures are drawn by a worker process (``python -m
twin.outputs.video.onboard_camera SCENE_XML WIDTH HEIGHT``) started with the back end of ``twin.outputs.video.gl``, as
the video's are. The worker loads the run's ``scene.xml`` once; each request (one JSON line on its stdin)
carries the world's state (``qpos``, ``mocap_pos``), the fire's geoms (``twin.physics.fire``) and the
camera's name; the worker poses the scene (``mj_kinematics``, ``mj_camlight``), renders without shadows or
anti-aliasing (``twin.outputs.video.render.tune_for_rendering``, "standard") and answers with the raw RGB bytes
(height × width × 3, rows top to bottom) on its stdout. :class:`OnboardCameras` is the loop's end of it; it
closes the worker (and the worker its renderer) on exit.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import TracebackType

import numpy as np

from twin.outputs.video.gl import RenderError, gl_backend, worker_env
from twin.physics.fire import FireGeoms


class OnboardCameras:
    """Renders named cameras of a scene at given world states (a context manager)."""

    def __init__(self, scene_xml: Path, width_px: int, height_px: int) -> None:
        self.width, self.height = width_px, height_px
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "twin.outputs.video.onboard_camera", str(scene_xml), str(width_px), str(height_px)],
            env=worker_env(gl_backend()),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )

    def capture(
        self, camera: str, qpos: np.ndarray, mocap_pos: np.ndarray | None = None, fire: FireGeoms | None = None
    ) -> np.ndarray:
        """The RGB image (height × width × 3, uint8) camera ``camera`` sees with the world in this state."""
        request = {
            "camera": camera,
            "qpos": [float(x) for x in qpos],
            "mocap_pos": [] if mocap_pos is None else [float(x) for x in np.ravel(mocap_pos)],
            "fire": None if fire is None else fire.as_json(),
        }
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.write((json.dumps(request) + "\n").encode())
        self._proc.stdin.flush()
        n = self.width * self.height * 3
        raw = self._proc.stdout.read(n)
        if len(raw) != n:
            raise RenderError(f"on-board camera worker stopped (exit status {self._proc.poll()})")
        return np.frombuffer(raw, dtype=np.uint8).reshape(self.height, self.width, 3)

    def close(self) -> None:
        if self._proc.poll() is None:
            assert self._proc.stdin is not None
            self._proc.stdin.close()
            self._proc.wait(timeout=30)

    def __enter__(self) -> OnboardCameras:
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.close()


def _worker(scene_xml: str, width: int, height: int) -> int:
    import mujoco

    from twin.outputs.video.render import tune_for_rendering

    model = mujoco.MjModel.from_xml_path(scene_xml)
    tune_for_rendering(model, width, height, "standard")
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height, width)
    try:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        for line in sys.stdin:
            request = json.loads(line)
            data.qpos[:] = request["qpos"]
            if request["mocap_pos"]:
                data.mocap_pos[:] = np.reshape(request["mocap_pos"], (-1, 3))
            if request["fire"] is not None:
                FireGeoms.from_json(request["fire"]).apply(model)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera=request["camera"])
            sys.stdout.buffer.write(renderer.render().tobytes())
            sys.stdout.buffer.flush()
    finally:
        renderer.close()
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1], int(sys.argv[2]), int(sys.argv[3])))
