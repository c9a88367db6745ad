"""Writes ``examples/lab/``: a Motive take and a QUARC log of one hidden robot, the files the sim-to-real
commands of ``docs/sim_to_real.md`` start from.

``python tools/make_lab_sample.py``: runs ``ch3_exp1_infinity`` (30 s, the lab's sensors, seed 77) on
the hardware in ``HIDDEN`` (not the nominal robot: what ``twin identify`` should find), and writes it as
the lab would log it with ``twin export --motive-csv take.csv --body leader=QGV1 --quarc-mat robot.mat``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from twin.cli import main as twin  # noqa: E402
from twin.run.runner import run_scenario  # noqa: E402
from twin.scenario import load_scenario  # noqa: E402

HIDDEN = {
    "mass_kg": 12.4,
    "battery_v": 11.6,
    "battery_internal_resistance_ohm": 0.07,
    "wheel_coulomb_friction_nm": 0.02,
}
OUT = ROOT / "examples" / "lab"


def main() -> int:
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_exp1_infinity.yaml").read_text())
    raw.update(id="take1", seed=77, hardware=HIDDEN)
    with tempfile.TemporaryDirectory() as work:
        (Path(work) / "take1.yaml").write_text(yaml.safe_dump(raw))
        scn, p = load_scenario(str(Path(work) / "take1.yaml"))
        run = run_scenario(scn, p, Path(work) / "runs", plots=False).run_dir
        for f in ("take.csv", "robot.mat"):
            (OUT / f).unlink(missing_ok=True)
        args = ["export", str(run), "--motive-csv", str(OUT / "take.csv"), "--body", "leader=QGV1"]
        return twin([*args, "--quarc-mat", str(OUT / "robot.mat")])


if __name__ == "__main__":
    sys.exit(main())
