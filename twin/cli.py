"""The ``twin`` command line.

    twin list [--campaigns]
    twin run SCENARIO [SCENARIO ...] [--out DIR] [--seed N] [--plant mujoco|kinematic]
             [--sensors ideal|lab] [--duration S] [--video/--no-video]
    twin show SCENARIO [--seed N] [--plant ...] [--sensors ...] [--duration S]
    twin schema [--out FILE]
    twin plot RUN_DIR
    twin render RUN_DIR [--camera team|top|chase[:ROBOT]|NAME] [--size WxH] [--fps N] [--codec C]
             [--quality standard|high] [--out FILE]
    twin serve SCENARIO [--external ROBOT ...] [--clock realtime|lockstep] [--host H] [--command-port BASE]
               [--natnet-command-port P] [--natnet-data-port P] [--up y|z] [--multicast [GROUP]]
               [--natnet-version 4.0|4.1] [--allow HOST ...] [--out DIR] ...
    twin bench [--out FILE] [--only KEY|GROUP ...] [--repeats N]
    twin import | compare | export | identify | gap | shadow ...   (sim-to-real and the live twin: twin.real.cli)

Exit codes: 0 success; 2 invalid input (the message names the file, the field and the value, and nothing
is written); 1 a run failed (e.g. the physics diverged): its logs are kept and the failure is an event.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from twin.outputs import progress as progress_output
from twin.outputs.progress import Progress
from twin.real import cli as real_cli
from twin.real.serve import cli as serve_cli
from twin.scenario import SCENARIO_DIR, ScenarioError, list_scenarios, load_scenario
from twin.scenario.files import CAMPAIGN_DIR
from twin.sweep import cli as sweep_cli

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2

_SUMMARY_KEYS = (
    "tracking_rmse_m",
    "max_tracking_error_m",
    "real_time_factor",
    "collisions",
    "mocap_dropouts",
    "solver_fallbacks",
)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="twin", description="The QGV digital twin.")
    p.add_argument("--version", action="version", version=f"twin {_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    listing = sub.add_parser("list", help="scenario ids and one-line descriptions")
    listing.add_argument("--campaigns", action="store_true", help="the campaigns' scenario files instead")
    run = sub.add_parser("run", help="run scenarios (ids from scenarios/ or YAML paths)")
    run.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario ids (twin list) or YAML files")
    run.add_argument(
        "--out", type=Path, default=Path("runs"), help="output root: each run in OUT/<id>/ (default runs/)"
    )
    _override_arguments(run)
    run.add_argument(
        "--video",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="render RUN_DIR/video.mp4 from the logs at the end (default: no)",
    )
    run.add_argument(
        "--plots",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="draw RUN_DIR/plots/*.png at the end (default: yes; twin plot draws them later)",
    )
    show = sub.add_parser("show", help="the scenario fully resolved, every default filled in, as YAML")
    show.add_argument("scenario", metavar="SCENARIO", help="scenario id (twin list) or YAML file")
    _override_arguments(show)
    schema = sub.add_parser("schema", help="the JSON Schema of scenario files (docs/scenario_files.md)")
    schema.add_argument("--out", type=Path, metavar="FILE", help="write it to FILE (default: standard output)")
    plot = sub.add_parser("plot", help="redraw the plots of a run directory from its logs")
    plot.add_argument("run_dir", type=Path)
    render = sub.add_parser("render", help="render RUN_DIR/video.mp4 from a (finished or killed) run's logs")
    render.add_argument("run_dir", type=Path)
    render.add_argument(
        "--camera",
        default="team",
        help="team (default), top, chase, chase:ROBOT, or a camera of scene.xml (e.g. overview)",
    )
    render.add_argument("--size", default="1280x720", help="640x480, 1280x720 (default) or 1920x1080")
    render.add_argument("--fps", type=int, default=30, help="frames per simulated second (default 30)")
    render.add_argument("--codec", default="h264", help="h264 (default) or vp9")
    render.add_argument("--quality", default="standard", help="standard (default) or high (MSAA, shadows)")
    render.add_argument("--out", type=Path, help="output file (default RUN_DIR/video.mp4)")
    serve_cli.add_parser(sub)
    sweep_cli.add_parser(sub)
    real_cli.add_commands(sub)
    bench = sub.add_parser("bench", help="performance figures: a table on stdout, JSON to --out")
    bench.add_argument("--out", type=Path, default=Path("bench.json"), help="the figures as JSON (default bench.json)")
    bench.add_argument(
        "--only",
        nargs="+",
        metavar="KEY",
        help="only the groups that give these keys or groups (twin.bench.GROUPS; default: all)",
    )
    bench.add_argument(
        "--repeats", type=int, default=3, metavar="N", help="rounds of each ratio's two sides (default 3)"
    )
    for name in ("sweep", "identify", "gap"):  # the commands whose libraries print (Ray, mujoco.sysid)
        sub.choices[name].add_argument(
            "--verbose", action="store_true", help="show the libraries' own output (e.g. solver iteration tables)"
        )
    return p


def _override_arguments(p: argparse.ArgumentParser) -> None:
    """The scenario keys a command line may set (``twin run``, ``twin show``)."""
    p.add_argument(
        "--seed", type=int, help="the run seed: every noise stream derives from it (default: the scenario's)"
    )
    p.add_argument(
        "--plant",
        choices=("mujoco", "kinematic"),
        help="physics twin or the thesis's ideal unicycle (default: the scenario's)",
    )
    p.add_argument("--sensors", choices=("ideal", "lab"), help="sensor and radio profile (default: the scenario's)")
    p.add_argument(
        "--duration",
        type=float,
        dest="duration_s",
        metavar="S",
        help="simulated seconds to run (default: the scenario's duration_s)",
    )


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    return {"seed": args.seed, "plant": args.plant, "sensors": args.sensors, "duration_s": args.duration_s}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("qgv-twin")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown"


def _cmd_list(campaigns: bool) -> int:
    for sid, desc in list_scenarios(CAMPAIGN_DIR if campaigns else SCENARIO_DIR):
        print(f"{sid:28s} {desc}")
    return EXIT_OK


def _cmd_show(args: argparse.Namespace) -> int:
    from twin.scenario.resolved import scenario_yaml

    try:
        scn, path = load_scenario(args.scenario, _overrides(args))
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    header = f"# twin show {args.scenario}: every key resolved (twin schema describes each); twin run this file\n"
    sys.stdout.write(scenario_yaml(scn, path, header))
    return EXIT_OK


def _cmd_schema(out: Path | None) -> int:
    from twin.scenario.json_schema import write_schema

    try:
        text = write_schema(out)
    except OSError as e:
        print(f"error: --out: value {str(out)!r}: cannot be written ({e.strerror})", file=sys.stderr)
        return EXIT_INVALID
    if out is None:
        sys.stdout.write(text)
    else:
        print(f"JSON Schema written to {out}")
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    overrides = _overrides(args)
    loaded = []
    try:  # validate everything before writing anything
        for ref in args.scenarios:
            loaded.append(load_scenario(ref, overrides))
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    from twin.outputs.plots.worker import PlotError
    from twin.outputs.video.gl import RenderError, gl_backend
    from twin.physics.validator import VALIDATOR_EVENTS
    from twin.run.runner import composed_scene, run_scenario  # heavy imports only once the input is valid
    from twin.run.stations import check_controllers

    try:  # scenes whose bodies overlap at t = 0, and plug-ins that cannot be found, are bad input too
        for scn, path in loaded:
            composed_scene(scn, path)
            check_controllers(scn, path)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID

    if args.video:
        try:  # before anything is run: a missing OpenGL library is named now, not after the runs
            gl_backend()
        except RenderError as e:
            print(f"error: {e}", file=sys.stderr)
            return EXIT_FAILED
    status = EXIT_OK
    for scn, path in loaded:
        try:
            outcome = run_scenario(scn, path, args.out, Progress(scn.id), video=args.video, plots=args.plots)
        except ScenarioError as e:  # a plug-in controller that cannot be built: nothing was written
            print(f"error: {e}", file=sys.stderr)
            status = max(status, EXIT_INVALID)
            continue
        except (RenderError, PlotError) as e:
            print(f"error: {scn.id}: {e}", file=sys.stderr)
            status = EXIT_FAILED
            continue
        m = outcome.metrics
        summary = ", ".join(f"{k}={_fmt(m[k])}" for k in _SUMMARY_KEYS if k in m)
        print(f"{scn.id}: {m['status']} → {outcome.run_dir}  ({summary})")
        if outcome.failed:
            reason = m.get("failure") or ", ".join(f"{k}={m[k]}" for k in VALIDATOR_EVENTS if m.get(k))
            print(f"error: {scn.id}: {m['status']}: {reason}", file=sys.stderr)
            status = EXIT_FAILED
    return status


def _fmt(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _cmd_plot(run_dir: Path) -> int:
    from twin.outputs.plots.worker import draw

    try:
        written = draw(run_dir)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    for p in written:
        print(p)
    return EXIT_OK


def _cmd_render(args: argparse.Namespace) -> int:
    from twin.outputs.video.render import RenderError, RenderInputError, RenderOptions, render_run

    try:
        options = RenderOptions(
            camera=args.camera, size=args.size, fps=args.fps, codec=args.codec, quality=args.quality
        )
        result = render_run(args.run_dir, options, args.out, progress=args.run_dir.name)
    except RenderInputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except RenderError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_FAILED
    print(
        f"{result.path}: {result.frames} frames in {result.wall_s:.1f} s ({result.fps:.0f} frames/s, "
        f"MUJOCO_GL={result.backend})"
    )
    return EXIT_OK


def _cmd_bench(out: Path, only: list[str] | None, repeats: int) -> int:
    from twin.bench import groups_for, run_bench

    try:
        groups_for(only)
        if repeats < 1:
            raise ValueError(f"--repeats: value {repeats}: at least 1 round")
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    results = run_bench(repeats, only, progress=Progress("bench"))
    out.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
    print(f"JSON written to {out}")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    progress_output.VERBOSE = bool(getattr(args, "verbose", False))
    if args.command == "list":
        return _cmd_list(args.campaigns)
    if args.command == "show":
        return _cmd_show(args)
    if args.command == "schema":
        return _cmd_schema(args.out)
    if args.command == "run":
        return _cmd_run(args)
    if args.command == "plot":
        return _cmd_plot(args.run_dir)
    if args.command == "render":
        return _cmd_render(args)
    if args.command == "serve":
        return serve_cli.run(args)
    if args.command == "sweep":
        return sweep_cli.run(args)
    if args.command in real_cli.COMMANDS:
        return real_cli.run_command(args)
    return _cmd_bench(args.out, args.only, args.repeats)


def entry() -> None:
    """The ``twin`` command (``[project.scripts]``, ``python -m twin.cli``): :func:`main`; after ``twin run``, whose
    files are all written and closed when it returns, the process ends without the interpreter's teardown
    (freeing every module and object of MuJoCo, OSQP, Arrow and pydantic: 0.15-0.5 s, measured), so the
    prompt returns when the result is printed."""
    status = main()
    if len(sys.argv) > 1 and sys.argv[1] == "run":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    entry()
