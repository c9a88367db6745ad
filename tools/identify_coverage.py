"""Coverage campaign of ``twin identify``'s intervals (``docs/identify_coverage.md``).

``python tools/identify_coverage.py [--robots 20] [--first-seed 2001] [--duration 20] [--out DIR]``: for
each of N hidden robots, on seeds no choice of the identification used (2001 on; the tuning used 9, 11,
23, 37 and 53), draws at random the mass, the battery's E and R_int, each motor's R and K and the wheels'
Coulomb friction (ranges in ``DRAWS``), runs ``ch3_exp1_infinity`` on that hardware with the lab's
sensors, writes the run as the lab would log it (``twin export --motive-csv --quarc-mat``), imports it
(``twin import``) and identifies it (``twin identify``, default values). It records, per value, the
truth, the fitted value, its 95 % interval (``ci95_total``, the one ``twin identify`` reports) and
whether the logs pinned it down; then writes ``coverage.json`` and ``coverage.md`` (coverage, bias, mean
half-width per value) into ``--out``. Sequential: about 2–3 min per robot on one core. ``--compare-rates
SEED``: instead, one hidden robot identified from a 100 Hz and from a 120 Hz take (``rates.md``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from twin.cli import main as twin  # noqa: E402
from twin.scenario import HardwareCfg  # noqa: E402

DRAWS = {
    "mass_kg": (10.5, 14.0),
    "battery_v": (10.8, 12.6),
    "battery_internal_resistance_ohm": (0.02, 0.12),
    "motor_resistance_ohm": (0.9, 1.1),  # × nominal, each motor
    "motor_torque_constant_nm_per_a": (0.9, 1.1),  # × nominal, each motor
    "wheel_coulomb_friction_nm": (0.0, 0.05),
}


def hidden_hardware(rng: np.random.Generator) -> dict:
    nominal = HardwareCfg()
    hw: dict = {}
    for key, (lo, hi) in DRAWS.items():
        if key.startswith("motor_"):
            hw[key] = [float(v * rng.uniform(lo, hi)) for v in getattr(nominal, key)]
        else:
            hw[key] = float(rng.uniform(lo, hi))
    return hw


def _twin(seed: int, *args: str) -> None:
    """``twin ARGS…`` in this process; a command that fails stops the campaign, naming the seed."""
    if (code := twin(list(args))) != 0:
        raise SystemExit(f"seed {seed}: twin {args[0]} exited {code}")


def one_robot(seed: int, duration: float, work: Path, capture_hz: float = 100.0) -> dict:
    from twin.run.runner import run_scenario
    from twin.scenario import load_scenario

    hw = hidden_hardware(np.random.default_rng(seed))
    raw = yaml.safe_load((ROOT / "scenarios" / "ch3_exp1_infinity.yaml").read_text())
    raw.update(id=f"hidden_{seed}", seed=seed, duration_s=duration, hardware=hw)
    if capture_hz != 100.0:  # a physics step that divides both the capture's period and the 10 ms control one
        raw["timing"] = {**raw.get("timing", {}), "physics_dt_s": 1.0 / (10 * capture_hz)}
        raw["mocap"] = {**raw.get("mocap", {}), "rate_hz": capture_hz}
    (work / "real.yaml").write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(work / "real.yaml"))
    run = run_scenario(scn, p, work / "runs", plots=False).run_dir
    take, mat = work / "take.csv", work / "robot.mat"
    _twin(seed, "export", str(run), "--motive-csv", str(take), "--quarc-mat", str(mat))
    from twin.real.lab_export import quarc_matrix

    _, fields = quarc_matrix(run, "leader")
    rows = [f"leader.{f}={i + 1}" for i, f in enumerate(fields)]
    imported = work / "imported"
    _twin(seed, "import", str(take), str(mat), "--map", "leader=LEADER", "--rows", *rows, "--out", str(imported))
    cal = work / "calibration.yaml"
    _twin(seed, "identify", str(imported), "--out", str(cal))
    res = yaml.safe_load(cal.read_text())["robots"]["leader"]
    out = {"seed": seed, "hidden": hw, "values": {}, "segments": res["segments"]}
    for key, f in res["fitted"].items():
        truth, value = np.atleast_1d(hw[key]), np.atleast_1d(f["value"])
        ci = np.atleast_1d(f["ci95_total"])
        stat = np.atleast_1d(f.get("ci95_segments", f["ci95"]))
        out["values"][key] = {
            "truth": truth.tolist(),
            "value": value.tolist(),
            "ci95": ci.tolist(),
            "ci95_statistical": stat.tolist(),
            "covered": (np.abs(value - truth) <= ci).tolist(),
            "identifiable": bool(f["identifiable"]),
        }
    out["segment_rmse_m"] = res["segment_rmse_m"]
    out["drive_clock_shift_s"] = res["drive_clock_shift_s"]
    return out


def summary(results: list[dict]) -> list[dict]:
    rows = []
    for key in results[0]["values"]:
        err, ci, stat, cov, ident = [], [], [], [], []
        for r in results:
            v = r["values"][key]
            err += list(np.subtract(v["value"], v["truth"]))
            ci += v["ci95"]
            stat += v.get("ci95_statistical", v["ci95"])
            cov += v["covered"]
            ident += [v["identifiable"]] * len(v["value"])
        err_a, ci_a, cov_a, stat_a = np.array(err), np.array(ci), np.array(cov), np.array(stat)
        ratio = np.abs(err_a) / np.maximum(stat_a, 1e-300)
        rows.append(
            {
                "value": key,
                "n": len(err),
                "coverage": float(cov_a.mean()),
                "coverage_statistical": float(np.mean(ratio <= 1.0)),
                "error_over_statistical_p95": float(np.percentile(ratio, 95)),
                "bias": float(err_a.mean()),
                "bias_se": float(err_a.std(ddof=1) / np.sqrt(len(err))) if len(err) > 1 else float("nan"),
                "rms_error": float(np.sqrt(np.mean(err_a**2))),
                "mean_ci95": float(ci_a.mean()),
                "not_identifiable": int(len(ident) - sum(ident)),
            }
        )
    return rows


def write_markdown(path: Path, rows: list[dict], results: list[dict], args: argparse.Namespace) -> None:
    lines = [
        f"{len(results)} hidden robots, seeds {results[0]['seed']}–{results[-1]['seed']}, ch3_exp1_infinity "
        f"{args.duration:g} s with the lab's sensors; per value: how often its 95 % interval holds the truth, the "
        "mean error (± its standard error), the RMS error and the mean half-width.",
        "",
        "| value | n | coverage of the 95 % interval | (statistical alone) | bias ± s.e. | RMS error | mean half-width "
        "| 95th pct of error / statistical | not identifiable |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['value']} | {r['n']} | {100 * r['coverage']:.0f} % | {100 * r['coverage_statistical']:.0f} % | "
            f"{r['bias']:+.4g} ± {r['bias_se']:.2g} | {r['rms_error']:.4g} | {r['mean_ci95']:.4g} | "
            f"{r['error_over_statistical_p95']:.3g} | {r['not_identifiable']} |"
        )
    path.write_text("\n".join(lines) + "\n")


def compare_rates(seed: int, duration: float, out: Path) -> None:
    """One hidden robot identified from a 100 Hz and from a 120 Hz take: each value's difference against
    the two intervals combined (√(a² + b²)), into ``rates.json`` and ``rates.md``."""
    takes = {}
    for hz in (100.0, 120.0):
        with tempfile.TemporaryDirectory() as work:
            takes[hz] = one_robot(seed, duration, Path(work), hz)
    lines = [
        f"Seed {seed}, {duration:g} s: the same hidden robot from a 100 Hz and a 120 Hz take.",
        "",
        "| value | truth | 100 Hz ± 95 % | 120 Hz ± 95 % | difference | combined half-width |",
        "|---|---|---|---|---|---|",
    ]
    for key, a in takes[100.0]["values"].items():
        b = takes[120.0]["values"][key]
        for j in range(len(a["value"])):
            diff = b["value"][j] - a["value"][j]
            both = float(np.hypot(a["ci95"][j], b["ci95"][j]))
            lines.append(
                f"| {key}{'' if len(a['value']) == 1 else f' [{j}]'} | {a['truth'][j]:.5g} | {a['value'][j]:.5g} ± "
                f"{a['ci95'][j]:.2g} | {b['value'][j]:.5g} ± {b['ci95'][j]:.2g} | {diff:+.3g} | {both:.3g} |"
            )
    (out / "rates.json").write_text(json.dumps(takes, indent=1))
    (out / "rates.md").write_text("\n".join(lines) + "\n")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--compare-rates", type=int, metavar="SEED", help="only: one robot at 100 and 120 Hz")
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--first-seed", type=int, default=2001)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "identify_coverage")
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.compare_rates is not None:
        compare_rates(args.compare_rates, args.duration, args.out)
        return 0
    results = []
    for seed in range(args.first_seed, args.first_seed + args.robots):
        with tempfile.TemporaryDirectory() as work:
            results.append(one_robot(seed, args.duration, Path(work)))
        figures = summary(results)
        (args.out / "coverage.json").write_text(json.dumps({"results": results, "summary": figures}, indent=1))
        write_markdown(args.out / "coverage.md", figures, results, args)
        print(f"seed {seed}: done ({len(results)}/{args.robots})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
