"""The sim-to-real commands of the ``twin`` command line (``docs/sim_to_real.md``):

twin import FILE [FILE ...] --out RUN_DIR [--format F [F ...]] [--map ROBOT=NAME ...]
            [--rows ROBOT.FIELD=ROW ...] [--mat-variable V] [--up y|z] [--tf-parent FRAME] [--robot NAME]
            [--clock-offset S] [--counts-per-rev N]
twin compare REFERENCE CANDIDATE [CANDIDATE ...] --out DIR [--align se2|none] [--time-offset S]
twin export RUN_DIR [--mcap FILE] [--motive-csv FILE [--body ROBOT=NAME ...]] [--quarc-mat FILE]
twin identify RUN_DIR [RUN_DIR ...] --out calibration.yaml [--params KEY ...] [--robot NAME ...] [--report DIR]
twin gap REAL_RUN --scenario ID --out DIR
twin shadow SCENARIO --natnet HOST[:PORT] --proxy ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT ... (twin.real.shadow.cli)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from twin.outputs.progress import Progress, quiet
from twin.real.shadow import cli as shadow_cli

EXIT_OK, EXIT_INVALID = 0, 2


def add_commands(sub: argparse._SubParsersAction) -> None:
    imp = sub.add_parser("import", help="real lab logs (Motive CSV, QUARC MAT, CSV, MCAP) → a run directory")
    imp.add_argument("files", type=Path, nargs="+", metavar="FILE")
    imp.add_argument("--out", type=Path, required=True, help="the run directory to write, new or empty (required)")
    imp.add_argument(
        "--format",
        nargs="+",
        choices=["motive-csv", "quarc-mat", "csv", "mcap"],
        help="one per file, or one for all (default: from each file's name and contents)",
    )
    imp.add_argument(
        "--map",
        nargs="+",
        default=[],
        metavar="ROBOT=NAME",
        help="which rigid body or topic is which robot (default: names as they are)",
    )
    imp.add_argument(
        "--rows",
        nargs="+",
        default=[],
        metavar="ROBOT.FIELD=ROW",
        help="QUARC MAT: which row is which signal, e.g. leader.duty_left=1 (default: none)",
    )
    imp.add_argument("--mat-variable", help="QUARC MAT: the matrix to read (default: the file's only one)")
    imp.add_argument("--up", choices=["y", "z"], help="the capture's up axis (default y for Motive, else z)")
    imp.add_argument("--tf-parent", metavar="FRAME", help="MCAP /tf: the robots' parent frame (default: theirs)")
    imp.add_argument("--robot", default="leader", help="the robot of a CSV without a robot column (default leader)")
    imp.add_argument(
        "--clock-offset",
        type=float,
        metavar="S",
        help="drive log time + S = capture time (default: found by cross-correlation)",
    )
    imp.add_argument("--counts-per-rev", type=float, help="encoder counts per wheel revolution (default: nominal)")

    cmp = sub.add_parser("compare", help="the gap between runs: time offset, alignment, APE, RPE, path shape")
    cmp.add_argument("reference", type=Path, help="a run directory (e.g. a real run from twin import)")
    cmp.add_argument("candidates", type=Path, nargs="+", metavar="CANDIDATE", help="run directories to compare")
    cmp.add_argument(
        "--out", type=Path, required=True, help="folder for compare.json, plots and report.html (required)"
    )
    cmp.add_argument("--align", choices=["se2", "none"], default="se2", help="planar alignment (default se2)")
    cmp.add_argument(
        "--time-offset",
        type=float,
        metavar="S",
        help="candidate time + S = reference time (default: found by cross-correlation)",
    )

    exp = sub.add_parser("export", help="a run as MCAP (Foxglove), a Motive take, a QUARC log (docs/sim_to_real.md)")
    exp.add_argument("run_dir", type=Path)
    exp.add_argument(
        "--mcap", type=Path, metavar="FILE", help="an MCAP file for Foxglove, Lichtblick, PlotJuggler (default: none)"
    )
    exp.add_argument(
        "--motive-csv", type=Path, metavar="FILE", help="the motion capture as a Motive CSV take (default: none)"
    )
    exp.add_argument(
        "--quarc-mat", type=Path, metavar="FILE", help="the drive logs as a QUARC To Host File MAT (default: none)"
    )
    exp.add_argument(
        "--body", nargs="+", default=[], metavar="ROBOT=NAME", help="Motive: a robot's rigid-body name (default ROBOT)"
    )

    idf = sub.add_parser("identify", help="fit the robots' hardware values from their logs → a calibration file")
    idf.add_argument("runs", type=Path, nargs="+", metavar="RUN_DIR", help="run directories (e.g. from twin import)")
    idf.add_argument("--out", type=Path, required=True, help="the calibration YAML to write (required)")
    idf.add_argument("--params", nargs="+", help="hardware keys to fit (default: docs/sim_to_real.md)")
    idf.add_argument("--robot", nargs="+", help="robots to identify (default: every robot with a drive log)")
    idf.add_argument("--report", type=Path, help="folder for mujoco.sysid's HTML report (default: none)")

    gap = sub.add_parser("gap", help="the whole chain: nominal twin vs real, identification, calibrated twin vs real")
    gap.add_argument("real_run", type=Path, help="a real run imported with twin import")
    gap.add_argument("--scenario", required=True, help="the scenario the real run executed, id or YAML (required)")
    gap.add_argument(
        "--out", type=Path, required=True, help="folder for calibration.yaml, runs, gap.json, report (required)"
    )
    shadow_cli.add_parser(sub)


COMMANDS = ("import", "compare", "export", "identify", "gap", "shadow")


def _pairs(values: list[str], option: str) -> list[tuple[str, str]]:
    out = []
    for v in values:
        key, sep, value = v.partition("=")
        if not sep or not key or not value:
            raise ValueError(f"{option}: value {v!r}: expected KEY=VALUE")
        out.append((key.strip(), value.strip()))
    return out


def _cmd_import(args: argparse.Namespace) -> int:
    from twin.real.formats.tracks import LogFormatError
    from twin.real.importer import ImportOptions, import_run

    try:
        rows: dict[str, dict[str, int]] = {}
        for key, value in _pairs(args.rows, "--rows"):
            robot, dot, fld = key.partition(".")
            if not dot or not value.isdigit():
                raise ValueError(f"--rows: value {key}={value!r}: expected ROBOT.FIELD=ROW (a row number)")
            rows.setdefault(robot, {})[fld] = int(value)
        options = ImportOptions(
            formats=list(args.format or []),
            names={name: robot for robot, name in _pairs(args.map, "--map")},
            rows=rows,
            mat_variable=args.mat_variable,
            up=args.up,
            tf_parent=args.tf_parent,
            robot=args.robot,
            clock_offset_s=args.clock_offset,
        )
        if args.counts_per_rev is not None:
            options.counts_per_rev = args.counts_per_rev
        source = import_run(args.files, args.out, options)
    except LogFormatError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except Exception as e:  # a file its reader cannot make sense of (e.g. truncated or corrupted): bad input
        print(f"error: {_culprit(e, args.files)}: cannot be imported: {_first_line(e)}", file=sys.stderr)
        return EXIT_INVALID
    for robot, p in source["poses"].items():
        clock = "" if p["clock"] in ("capture", "header stamp") else f", timed by {p['clock']}"
        print(f"{robot}: {p['frames']} frames ({p['valid']} valid) from {p['source']}{clock}")
    for src, off in source["clock_offsets"].items():
        print(f"{src}: clock offset {off['offset_s']:+.3f} s ({off['method']})")
    print(args.out)
    return EXIT_OK


def _culprit(e: BaseException, files: list[Path]) -> str:
    """The file being read when ``e`` was raised (a reader's ``Path`` argument in its traceback), else all
    the files: the importer reads every file before it writes anything."""
    given = {f.resolve(): f for f in files}
    found = None
    tb = e.__traceback__
    while tb is not None:
        for value in tb.tb_frame.f_locals.values():
            if isinstance(value, Path) and value.resolve() in given:
                found = given[value.resolve()]
        tb = tb.tb_next
    return str(found) if found is not None else ", ".join(map(str, files))


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0]}" if text else type(e).__name__


def _cmd_compare(args: argparse.Namespace) -> int:
    from twin.real.compare import CompareError, compare_runs
    from twin.real.compare_report import write_outputs

    results, assoc = [], []
    try:
        for run in [args.reference, *args.candidates]:
            if not (run / "truth.parquet").is_dir():
                raise CompareError(f"{run}: not a run directory (no truth.parquet)")
        for cand in args.candidates:
            res, paths = compare_runs(args.reference, cand, args.align, args.time_offset)
            results.append(res)
            assoc.append(paths)
    except CompareError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    write_outputs(args.out, results, assoc)
    for res in results:
        off = res["time_offset"]["offset_s"]
        print(f"{res['candidate']}: APE RMSE {res['ape_rmse_m']:.4f} m (time offset {off:+.3f} s)")
    print(args.out / "report.html")
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from twin.real.lab_export import LabExportError, write_motive_csv, write_quarc_mat
    from twin.real.mcap_export import ExportError, export_mcap

    outputs = [f for f in (args.mcap, args.motive_csv, args.quarc_mat) if f is not None]
    fresh: list[Path] = []  # outputs that did not exist: removed again if the export fails
    try:
        if not outputs:
            raise ExportError("twin export: name a file to write (--mcap, --motive-csv or --quarc-mat)")
        if not (args.run_dir / "mocap.parquet").is_dir():
            raise ExportError(f"{args.run_dir}: not a run directory (no mocap.parquet)")
        for f in outputs:
            if f.exists():
                raise ExportError(f"{f}: exists; choose a new file")
        fresh = outputs
        if args.mcap is not None:
            counts = export_mcap(args.run_dir, args.mcap)
            print(f"{args.mcap}: {sum(counts.values())} messages on {len(counts)} topics")
        if args.motive_csv is not None:
            bodies = write_motive_csv(args.run_dir, args.motive_csv, dict(_pairs(args.body, "--body")) or None)
            maps = " ".join(f"{robot}={body}" for robot, body in bodies.items())
            print(f"{args.motive_csv}: Motive 1.23 take of {len(bodies)} rigid bodies (twin import --map {maps})")
        if args.quarc_mat is not None:
            rows = write_quarc_mat(args.run_dir, args.quarc_mat)
            spec = " ".join(f"{r}.{f}={i}" for r, fields in rows.items() for f, i in fields.items())
            print(f"{args.quarc_mat}: QUARC matrix 'data' (twin import --rows {spec})")
    except (ExportError, LabExportError, ValueError) as e:
        for f in fresh:
            f.unlink(missing_ok=True)
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def _cmd_identify(args: argparse.Namespace) -> int:
    from twin.outputs.runlog import table_robots
    from twin.real.identify import DEFAULT_PARAMS, IdentifyError, identify, write_calibration

    try:
        for run in args.runs:
            if not (run / "mocap.parquet").is_dir():
                raise IdentifyError(f"{run}: not a run directory (no mocap.parquet)")
        robots = args.robot or table_robots(args.runs[0], "motors")
        if not robots:
            raise IdentifyError(f"{args.runs[0]}: no robot has a drive log (motors.parquet)")
        results = {}
        for robot in robots:
            if args.report is not None:
                args.report.mkdir(parents=True, exist_ok=True)
            report = None if args.report is None else args.report / f"{robot}.html"
            with Progress(robot).phase("identify"), quiet():
                results[robot] = identify(args.runs, robot, list(args.params or DEFAULT_PARAMS), report)
    except IdentifyError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    write_calibration(args.out, results)
    for robot, res in results.items():
        for key, f in res["fitted"].items():
            ci = f["ci95_total"]
            tail = "" if f["identifiable"] else f"; {f['note']}, not applied"
            print(f"{robot}.{key} = {_show(f['value'])} ± {_show(ci)} ({f['method']}{tail})")
        shift = res["drive_clock_shift_s"]
        print(f"{robot}: drive log clock shift {1000 * shift['value']:+.1f} ms ({shift['method']})")
        rmse = res["segment_rmse_m"]
        print(
            f"{robot}: {res['segments']} segments replayed, position RMSE nominal {1000 * rmse['nominal']:.2f} mm, "
            f"calibrated {1000 * rmse['calibrated']:.2f} mm"
        )
        if rmse["calibrated"] > 0.8 * rmse["nominal"]:
            print(
                f"warning: {robot}: the calibrated robot replays its logs barely better than the nominal one: the "
                "values asked for (--params) cannot explain them, so their intervals mean little",
                file=sys.stderr,
            )
    print(args.out)
    return EXIT_OK


def _show(v: object) -> str:
    return ", ".join(f"{x:.5g}" for x in v) if isinstance(v, list) else f"{v:.5g}"


def _cmd_gap(args: argparse.Namespace) -> int:
    from twin.real.gap import gap_report
    from twin.real.identify import IdentifyError
    from twin.scenario import ScenarioError, scenario_path

    try:
        scenario_path(args.scenario)
        with Progress(args.real_run.name).phase("gap: nominal runs, identification, calibrated runs"), quiet():
            gap = gap_report(args.real_run, args.scenario, args.out)
    except (IdentifyError, ScenarioError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    for robot, ident in gap["identification"].items():
        rmse = ident["segment_rmse_m"]
        print(f"{robot}: segment replay {1000 * rmse['nominal']:.2f} mm nominal → {1000 * rmse['calibrated']:.2f} mm")
    for name, ape in gap["ape_rmse_m"].items():
        print(f"{name}: APE RMSE {ape:.4f} m")
    print(args.out / "report.html")
    return EXIT_OK


def run_command(args: argparse.Namespace) -> int:
    commands = {
        "import": _cmd_import,
        "compare": _cmd_compare,
        "export": _cmd_export,
        "identify": _cmd_identify,
        "gap": _cmd_gap,
        "shadow": shadow_cli.run,
    }
    return commands[args.command](args)
