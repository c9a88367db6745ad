"""The video gallery: ``ROOT/index.html`` for every run directory under ROOT that has a ``video.mp4``.

    python -m twin.outputs.gallery renders        # what `make videos` runs after `twin run … --out renders --video`

Each card shows the video (its poster is the last frame, where the whole trail is drawn, saved as
``poster.jpg`` next to it), the scenario id and description, and the run's key metrics from
``metrics.json``. A small script writes each video's duration into the page once the browser has read
its metadata (``data-duration`` on the ``<video>``, or ``data-error`` if it cannot play it), which the
gallery's browser test reads back.
"""

from __future__ import annotations

import html
import json
import sys
from pathlib import Path
from typing import Any

import cv2
import yaml

from twin.physics.validator import VALIDATOR_EVENTS

#: Metrics shown on a card, in order; a key also matches its per-robot variants (``key.<robot>``).
BAD_STATUS = {
    "failed": "run failed",
    "invalid": "invalid: not physics",
    "killed": "run killed",
}
"""A run's ``status`` other than ``ok``, and the banner its card carries."""
KEY_METRICS = (
    "status",
    "duration_s",
    "tracking_rmse_m",
    "max_tracking_error_m",
    "formation_distance_error_m",
    "formation_angle_error_deg",
    "min_robot_distance_m",
    "min_obstacle_distance_m",
    "collisions",
    "fault_detect_delay_s",
    "assignment",
    "real_time_factor",
)

_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>QGV twin: videos</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 1.5rem; background: #111; color: #eee; }}
main {{ display: grid; grid-template-columns: repeat(auto-fill, minmax(420px, 1fr)); gap: 1.2rem; }}
article {{ background: #1d1d1d; border-radius: 8px; padding: 0.8rem; }}
video {{ width: 100%; border-radius: 4px; background: #000; }}
h2 {{ font-size: 1.05rem; margin: 0.5rem 0 0.2rem; font-family: ui-monospace, monospace; }}
p {{ margin: 0.2rem 0 0.5rem; color: #bbb; font-size: 0.9rem; }}
table {{ font-size: 0.82rem; border-collapse: collapse; }}
td {{ padding: 0.05rem 0.8rem 0.05rem 0; }} td:first-child {{ color: #999; }}
.failed {{ color: #f66; }}
article.failed, article.invalid, article.killed {{ outline: 3px solid #c33; }}
.banner {{ background: #c33; color: #fff; font-weight: 600; padding: 0.3rem 0.6rem; border-radius: 4px; }}
</style>
</head>
<body>
<h1>QGV digital twin: {count} runs</h1>
<main>
{cards}
</main>
<script>
for (const v of document.querySelectorAll("video")) {{
  const show = () => {{
    v.dataset.duration = v.duration.toFixed(3);
    v.parentElement.querySelector(".length").textContent = "(" + v.duration.toFixed(1) + " s video)";
  }};
  if (v.readyState >= 1) show(); else v.addEventListener("loadedmetadata", show);
  v.addEventListener("error", () => {{ v.dataset.error = v.error ? v.error.code : "unknown"; }});
}}
</script>
</body>
</html>
"""

_CARD = """<article id="{id}"{marked}>
{banner}
<video src="{id}/video.mp4" poster="{id}/poster.jpg" controls muted playsinline preload="metadata"></video>
<h2>{id}</h2>
<p>{description} <span class="length"></span></p>
<table>
{rows}
</table>
</article>"""


def write_poster(video: Path, poster: Path) -> None:
    """Save the video's last frame as a JPEG."""
    cap = cv2.VideoCapture(str(video))
    try:
        cap.set(cv2.CAP_PROP_POS_FRAMES, max(0, int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) - 1))
        ok, frame = cap.read()
    finally:
        cap.release()
    if not ok:
        raise RuntimeError(f"{video}: cannot read its last frame")
    cv2.imwrite(str(poster), frame, [cv2.IMWRITE_JPEG_QUALITY, 88])


def key_metrics(metrics: dict[str, Any]) -> list[tuple[str, Any]]:
    """The :data:`KEY_METRICS` present in ``metrics``, per-robot variants after their base key."""
    return [(k, metrics[k]) for base in KEY_METRICS for k in sorted(metrics) if k == base or k.startswith(base + ".")]


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _card(run_dir: Path) -> str:
    metrics_file, scenario_file = run_dir / "metrics.json", run_dir / "scenario.yaml"
    metrics = json.loads(metrics_file.read_text()) if metrics_file.exists() else {"status": "killed"}
    scenario = yaml.safe_load(scenario_file.read_text()) if scenario_file.exists() else {}
    rows = "\n".join(
        f"<tr><td>{html.escape(k)}</td><td{' class=failed' if v in BAD_STATUS else ''}>{html.escape(_fmt(v))}</td></tr>"
        for k, v in key_metrics(metrics)
    )
    description = html.escape(str(scenario.get("description", "")))
    status = str(metrics.get("status", "killed"))
    marked, banner = "", ""
    if status in BAD_STATUS:
        reasons = [f"{k} {metrics[k]}" for k in VALIDATOR_EVENTS if metrics.get(k)] or [str(metrics.get("failure", ""))]
        marked = f' class="{status}"'
        why = ", ".join(r for r in reasons if r)
        banner = f'<p class="banner">{html.escape(BAD_STATUS[status])}: {html.escape(why)}</p>'
    return _CARD.format(id=html.escape(run_dir.name), description=description, rows=rows, marked=marked, banner=banner)


def build_gallery(root: Path) -> Path:
    """Write ``root/index.html`` (and each run's ``poster.jpg``); returns the page's path."""
    root = Path(root)
    runs = sorted(p for p in root.iterdir() if (p / "video.mp4").is_file())
    for run_dir in runs:
        write_poster(run_dir / "video.mp4", run_dir / "poster.jpg")
    page = root / "index.html"
    page.write_text(_PAGE.format(count=len(runs), cards="\n".join(_card(r) for r in runs)), encoding="utf-8")
    return page


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or not Path(args[0]).is_dir():
        print("usage: python -m twin.outputs.gallery DIR (a folder of run directories with video.mp4)", file=sys.stderr)
        return 2
    print(build_gallery(Path(args[0])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
