"""Off-screen OpenGL for the video renderer: which ``MUJOCO_GL`` back end works on this machine.

MuJoCo binds its OpenGL back end when it is first imported, which in a ``twin`` process has already
happened by the time a video is wanted. So frames are drawn in a worker process started with the back end
chosen by :func:`gl_backend`: an explicit ``MUJOCO_GL`` wins; otherwise EGL, else OSMesa, each probed in a
throw-away process; when none works, :class:`GLBackendError` names the system package to install.
"""

from __future__ import annotations

import os
import subprocess
import sys
from functools import cache


class RenderError(RuntimeError):
    """A video could not be rendered (the worker's own messages are on stderr)."""


class GLBackendError(RenderError):
    """No off-screen OpenGL back end works; the message names the system package to install."""


_PROBE = "import mujoco; c = mujoco.GLContext(64, 64); c.make_current(); c.free()"
_INSTALL_HINT = {
    "egl": "EGL needs libEGL with a Mesa or GPU driver (Debian: apt-get install libegl1 libgl1-mesa-dri)",
    "osmesa": "OSMesa needs libOSMesa (Debian: apt-get install libosmesa6)",
}


def gl_backend() -> str:
    """The ``MUJOCO_GL`` value the render worker runs with (probed once per process and setting)."""
    return _probe_backends(os.environ.get("MUJOCO_GL") or None)


@cache
def _probe_backends(explicit: str | None) -> str:
    candidates = [explicit] if explicit else ["egl", "osmesa"]
    failures = []
    for backend in candidates:
        error = _probe(backend)
        if error is None:
            return backend
        hint = _INSTALL_HINT.get(backend, "unset MUJOCO_GL to let twin choose EGL or OSMesa")
        failures.append(f"MUJOCO_GL={backend}: {error}. {hint}")
    raise GLBackendError("no off-screen OpenGL for rendering videos:\n  " + "\n  ".join(failures))


def _probe(backend: str) -> str | None:
    """None if MuJoCo can make an OpenGL context with ``backend`` in a fresh process, else the error."""
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE], env=worker_env(backend), capture_output=True, text=True, timeout=120
    )
    if proc.returncode == 0:
        return None
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def worker_env(backend: str) -> dict[str, str]:
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)  # MuJoCo's EGL / OSMesa modules set the matching one
    return env
