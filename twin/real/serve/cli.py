"""``twin serve``'s command line (``twin.cli`` adds it): the arguments, and the command, which prints one JSON
line ``{"ready": endpoints}`` once every socket is bound (``docs/serve.md``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from twin.scenario import ScenarioError, load_scenario

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2


def add_parser(sub: Any) -> None:
    """``twin serve``'s arguments (``docs/serve.md``)."""
    s = sub.add_parser(
        "serve",
        help="run a scenario behind the lab's interfaces: NatNet out, UDP commands in (docs/serve.md)",
    )
    s.add_argument("scenario", metavar="SCENARIO", help="scenario id (twin list) or YAML file")
    s.add_argument(
        "--external",
        nargs="+",
        default=[],
        metavar="ROBOT",
        help="robots driven from outside, besides type: external (default: none)",
    )
    s.add_argument("--clock", choices=("realtime", "lockstep"), default="realtime", help="default realtime")
    s.add_argument("--host", default="127.0.0.1", help="address every socket binds (default 127.0.0.1)")
    s.add_argument(
        "--command-port",
        type=int,
        default=18000,
        metavar="BASE",
        help="robot i at BASE + i (0: free ports; default 18000)",
    )
    s.add_argument("--natnet-command-port", type=int, default=1510, metavar="P", help="default 1510 (0: free)")
    s.add_argument("--natnet-data-port", type=int, default=1511, metavar="P", help="default 1511 (0: free)")
    s.add_argument("--up", choices=("y", "z"), default="y", help="NatNet frame: y (Motive's default) or z")
    s.add_argument(
        "--multicast",
        nargs="?",
        const="239.255.42.99",
        metavar="GROUP",
        help="NatNet frames to a multicast group on --host, as Motive (default group 239.255.42.99)",
    )
    s.add_argument(
        "--natnet-version",
        choices=("4.0", "4.1"),
        default="4.0",
        help="the multicast stream's NatNet bitstream (default 4.0)",
    )
    s.add_argument("--allow", nargs="+", metavar="HOST", help="hosts whose commands are accepted (default: --host)")
    s.add_argument(
        "--connect-timeout", type=float, default=60.0, metavar="S", help="wait for ground stations (default 60 s)"
    )
    s.add_argument(
        "--wait", type=float, default=5.0, metavar="S", help="lockstep: wall time to wait for a command (default 5 s)"
    )
    s.add_argument("--watchdog", type=float, default=None, metavar="S", help="firmware watchdog (default 0.5 s)")
    s.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=8765,
        metavar="PORT",
        help="live view: a Foxglove server on PORT (default: none; PORT 8765)",
    )
    s.add_argument("--out", type=Path, default=Path("runs"), help="output root (default runs/)")
    s.add_argument("--seed", type=int, help="the run seed (default: the scenario's)")
    s.add_argument("--sensors", choices=("ideal", "lab"), help="sensor and radio profile (default: the scenario's)")
    s.add_argument(
        "--duration", type=float, dest="duration_s", metavar="S", help="simulated seconds (default: the scenario's)"
    )
    s.add_argument("--plots", action=argparse.BooleanOptionalAction, default=False, help="draw plots (default no)")


def run(args: argparse.Namespace) -> int:
    """``twin serve``: exit 0 when the run finished, 1 when it failed or could not bind, 2 on bad input."""
    overrides = {"seed": args.seed, "sensors": args.sensors, "duration_s": args.duration_s}
    from twin.outputs.plots.worker import PlotError
    from twin.real.serve.served_run import DEFAULT_WATCHDOG_S, serve_scenario, with_external
    from twin.real.serve.server import ServeOptions

    try:
        scn, path = load_scenario(args.scenario, overrides)
        scn = with_external(scn, path, args.external, args.watchdog or DEFAULT_WATCHDOG_S)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    options = ServeOptions(
        host=args.host,
        natnet_command_port=args.natnet_command_port,
        natnet_data_port=args.natnet_data_port,
        command_port_base=args.command_port,
        clock=args.clock,
        up=args.up,
        multicast=args.multicast,
        natnet_version=(4, int(args.natnet_version[-1])),
        allowed_hosts=tuple(args.allow or [args.host]),
        connect_timeout_s=args.connect_timeout,
        wait_s=args.wait,
        foxglove_port=args.foxglove,
    )

    def ready(endpoints: dict[str, Any]) -> None:
        print(json.dumps({"ready": endpoints}), flush=True)

    try:
        outcome = serve_scenario(scn, path, args.out, options, ready, plots=args.plots)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except PlotError as e:  # the run is over and its logs kept; only its plots failed
        print(f"error: {scn.id}: {e}", file=sys.stderr)
        return EXIT_FAILED
    except (OSError, RuntimeError) as e:  # a port in use, an address not on this machine, no foxglove-sdk
        print(f"error: {scn.id}: cannot serve on {args.host}: {e}", file=sys.stderr)
        return EXIT_FAILED
    m = outcome.metrics
    print(f"{scn.id}: {m['status']} → {outcome.run_dir}", flush=True)
    if outcome.failed:
        print(f"error: {scn.id}: {m['status']}: {m.get('failure', '')}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
