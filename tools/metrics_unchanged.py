"""Check that a change leaves behaviour unchanged: every shipped scenario's ``metrics.json``, timing keys
aside, is identical before and after on the same seed.

    python tools/metrics_unchanged.py snapshot OUT.json [--tree DIR] [--jobs N] [--seed S]
    python tools/metrics_unchanged.py compare BEFORE.json AFTER.json
    python tools/metrics_unchanged.py check REF [--jobs N]     # snapshot of git REF and of this tree, compare

``snapshot`` runs ``twin run`` for every scenario id of the tree (``twin list``) in that tree's own code
(``--tree`` defaults to this checkout; ``check`` makes a throw-away ``git worktree`` of REF) and writes
{scenario id: metrics without timing keys}. ``compare`` prints every key that differs and exits 1 if any
does. Wall-clock keys (``wall_s``, ``real_time_factor``, ``*_us_*``, ``pso_compute_s``, ``control_overruns``)
are left out: they are measurements of the machine, not of the run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from twin.outputs.metrics import is_timing_key  # noqa: E402 - the checkout's own package, after its path


def _twin(tree: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``python -m twin.cli ARGS`` with the tree's own packages first on the path."""
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "twin.cli", *args], cwd=tree, env=env, capture_output=True, text=True)


def snapshot(tree: Path, jobs: int, seed: int | None) -> dict[str, Any]:
    listed = _twin(tree, "list")
    if listed.returncode != 0:
        raise SystemExit(f"twin list failed in {tree}:\n{listed.stderr}")
    ids = [line.split()[0] for line in listed.stdout.splitlines() if line.strip()]
    out_root = Path(tempfile.mkdtemp(prefix="metrics_"))

    def run(sid: str) -> tuple[str, dict[str, Any]]:
        extra = [] if seed is None else ["--seed", str(seed)]
        proc = _twin(tree, "run", sid, "--out", str(out_root), *extra)
        metrics_file = out_root / sid / "metrics.json"
        if not metrics_file.exists():
            return sid, {"error": proc.stderr.strip().splitlines()[-1:]}
        metrics = json.loads(metrics_file.read_text())
        print(f"{sid}: {metrics.get('status')}", file=sys.stderr)
        return sid, {k: v for k, v in metrics.items() if not is_timing_key(k)}

    with ThreadPoolExecutor(jobs) as pool:
        return dict(pool.map(run, ids))


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def compare(before: dict[str, Any], after: dict[str, Any]) -> list[str]:
    diffs = []
    for sid in sorted(set(before) | set(after)):
        a, b = before.get(sid), after.get(sid)
        if a is None or b is None:
            diffs.append(f"{sid}: only {'after' if a is None else 'before'}")
            continue
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b or not _same(a[key], b[key]):
                diffs.append(f"{sid}: {key}: {a.get(key, '<missing>')!r} → {b.get(key, '<missing>')!r}")
    return diffs


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("snapshot")
    s.add_argument("out", type=Path)
    s.add_argument("--tree", type=Path, default=ROOT)
    s.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    s.add_argument("--seed", type=int)
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    k = sub.add_parser("check")
    k.add_argument("ref")
    k.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = p.parse_args()
    if args.cmd == "snapshot":
        args.out.write_text(json.dumps(snapshot(args.tree.resolve(), args.jobs, args.seed), indent=1, sort_keys=True))
        return 0
    if args.cmd == "compare":
        before, after = (json.loads(f.read_text()) for f in (args.before, args.after))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            tree = Path(tmp) / "before"
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), args.ref],
                check=True,
                capture_output=True,
            )
            try:
                before = snapshot(tree, args.jobs, None)
            finally:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=True)
        after = snapshot(ROOT, args.jobs, None)
    diffs = compare(before, after)
    for line in diffs:
        print(line)
    print(f"{len(before)} scenarios, {len(diffs)} differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
