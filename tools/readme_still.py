"""The README's picture: one frame of a run's video, as a WebP image small enough to commit.

    python tools/readme_still.py RUN_DIR T_S OUT.webp [--camera team] [--size 1280x720] [--quality 80]

Renders the frame at simulated time ``T_S`` [s] of ``RUN_DIR`` exactly as ``twin render`` draws it (the
same ``FrameSource``: robots by role, trails, reference paths, obstacles with their influence circles, the
legend), in a process with the GL back end the render worker uses. README's picture is
``ch3_sim3_static_obstacles`` at t = 38 s: ``twin run ch3_sim3_static_obstacles --out runs`` then
``python tools/readme_still.py runs/ch3_sim3_static_obstacles 38 docs/images/formation.webp``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("t_s", type=float, help="simulated time of the frame [s]")
    p.add_argument("out", type=Path, help="the image (.webp)")
    p.add_argument("--camera", default="team", help="as twin render --camera (default team)")
    p.add_argument("--size", default="1280x720", help="as twin render --size (default 1280x720)")
    p.add_argument("--quality", type=int, default=80, help="WebP quality, 1-100 (default 80)")
    args = p.parse_args(argv)
    if "MUJOCO_GL" not in os.environ:  # choose the back end before mujoco is imported, as the worker does
        from twin.outputs.video.gl import gl_backend, worker_env

        os.execve(sys.executable, [sys.executable, __file__, *(argv or sys.argv[1:])], worker_env(gl_backend()))
    import cv2

    from twin.outputs.video.render import FrameSource, RenderOptions

    with FrameSource(args.run_dir, RenderOptions(camera=args.camera, size=args.size)) as src:
        k = min(int(round(args.t_s * src.options.fps)), len(src) - 1)
        rgb = src.frame(k)
    ok = cv2.imwrite(str(args.out), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_WEBP_QUALITY, args.quality])
    if not ok:
        print(f"error: {args.out}: cannot be written as WebP", file=sys.stderr)
        return 1
    print(f"{args.out}: frame {k} (t = {k / src.options.fps:.2f} s), {args.out.stat().st_size / 1000:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
