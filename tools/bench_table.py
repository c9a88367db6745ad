"""README's speed table from one ``twin bench --out bench.json``: every key with a target, its value, the
target and whether it is met, then the machine the run was on.

    .venv/bin/python tools/bench_table.py bench.json
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from twin.bench import TARGETS


def met(value: float, target: str) -> bool:
    match = re.fullmatch(r"([≤≥<]) ?([0-9.]+)", target)
    assert match is not None, f"a target is an operator and a number, not {target!r}"
    op, bound = match.groups()
    return {"≤": value <= float(bound), "≥": value >= float(bound), "<": value < float(bound)}[op]


if __name__ == "__main__":
    bench = json.loads(Path(sys.argv[1]).read_text())
    print("| `twin bench` key | value | target | met |\n|---|---|---|---|")
    for key, target in TARGETS.items():
        if key in bench:
            print(f"| `{key}` | {bench[key]:.3g} | {target} | {'yes' if met(bench[key], target) else 'no'} |")
    print(f"\nOne run on {bench['machine']}.")
