"""Video encoding: RGB frames piped into an ffmpeg process (the binary shipped by ``imageio-ffmpeg``).

Encoding runs in its own process, so on a multi-core machine it overlaps with rendering. The output is
an MP4 that browsers play without plugins (see ``docs/video.md`` for the choice):

- ``h264`` (default): libx264, ``superfast`` preset, CRF 20, yuv420p. Plays in Chromium, Chrome, Edge,
  Firefox, Safari and in presentation software (PowerPoint, Keynote).
- ``vp9``: libvpx-vp9 in real-time mode, yuv420p, for royalty-free players (e.g. a Chromium built
  without proprietary codecs); not played by Keynote/QuickTime.

Both put the index (``moov``) at the front (``+faststart``), so a browser starts playing before the whole
file has arrived, and a key frame every two seconds, so seeking in a talk is instant. The video is written
to a hidden temporary name and renamed when ffmpeg has finished: an interrupted encode never leaves a
truncated ``video.mp4``.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from types import TracebackType

import imageio_ffmpeg
import numpy as np

#: ffmpeg output options of each codec (the input is raw rgb24 on stdin).
CODECS: dict[str, list[str]] = {
    "h264": ["-c:v", "libx264", "-preset", "superfast", "-crf", "20"],
    "vp9": ["-c:v", "libvpx-vp9", "-deadline", "realtime", "-cpu-used", "8", "-row-mt", "1", "-crf", "30", "-b:v", "0"],
}
#: Encoder threads: all cores but one, which is left to the renderer (on 2 cores a second x264 thread
#: only competes with the software rasteriser: 68 → 79 frames/s at 640×480 with one, docs/video.md).
ENCODER_THREADS = max(1, (os.cpu_count() or 2) - 1)


class EncoderError(RuntimeError):
    """ffmpeg could not encode the video (its own message is on stderr)."""


class VideoEncoder:
    """Encode RGB frames (H, W, 3) uint8 into an MP4 at ``fps`` frames per second of video time.

    Use as a context manager; leaving the block normally finishes the file, leaving it with an exception
    kills ffmpeg and removes the partial file.
    """

    def __init__(self, path: Path, width: int, height: int, fps: int, codec: str = "h264") -> None:
        if codec not in CODECS:
            raise ValueError(f"unknown codec {codec!r} (known: {', '.join(CODECS)})")
        self.path = Path(path)
        self.width, self.height, self.frames = width, height, 0
        self._tmp = self.path.with_name(f".{self.path.name}.part")
        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{width}x{height}",
            "-r",
            str(fps),
            "-i",
            "-",
            *CODECS[codec],
            "-threads",
            str(ENCODER_THREADS),
            "-pix_fmt",
            "yuv420p",
            "-g",
            str(2 * fps),
            "-movflags",
            "+faststart",
            "-an",
            "-f",
            "mp4",
            str(self._tmp),
        ]
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)

    def write(self, rgb: np.ndarray) -> None:
        """Append one frame: (height, width, 3) uint8, RGB."""
        if rgb.shape != (self.height, self.width, 3) or rgb.dtype != np.uint8:
            raise ValueError(f"frame {rgb.shape} {rgb.dtype}, expected ({self.height}, {self.width}, 3) uint8")
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(np.ascontiguousarray(rgb).data)
        except BrokenPipeError:
            raise EncoderError(f"ffmpeg stopped while encoding {self.path} (status {self._proc.wait()})") from None
        self.frames += 1

    def close(self) -> None:
        """Finish the file and move it into place; raises :class:`EncoderError` if ffmpeg failed."""
        assert self._proc.stdin is not None
        self._proc.stdin.close()
        status = self._proc.wait()
        if status != 0:
            self._tmp.unlink(missing_ok=True)
            raise EncoderError(f"ffmpeg failed (status {status}) encoding {self.path}")
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        """Stop ffmpeg and remove the partial file."""
        self._proc.kill()
        self._proc.wait()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> VideoEncoder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
