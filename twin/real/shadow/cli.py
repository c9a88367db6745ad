"""``twin shadow``'s command line (``docs/shadow.md``):

    twin shadow SCENARIO --natnet HOST[:PORT] [--multicast GROUP] [--up y|z]
        --proxy ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT [...]
        [--calibration FILE] [--horizon S] [--host H] [--duration S] [--out DIR] [--foxglove [PORT]]

Everything given is checked before anything is bound or written (exit 2, one line naming the option and
the value); then the proxy binds, the NatNet client connects and the live view starts (exit 1 with the
reason if one cannot: a port in use, no server answering, a robot the server does not stream; nothing is
written). Once all of it stands, the run directory is made and one JSON line names every port
(``{"ready": {...}}``). The shadow stops after ``--duration`` seconds of wall time, or on SIGINT or SIGTERM,
and writes everything it holds.
"""

from __future__ import annotations

import argparse
import ipaddress
import json
import signal
import sys
from pathlib import Path
from typing import Any

import yaml

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2
DEFAULT_NATNET_PORT = 1510


def add_parser(sub: Any) -> None:
    s = sub.add_parser(
        "shadow", help="the live twin beside the real lab: proxy, predictions, gap alarms (docs/shadow.md)"
    )
    s.add_argument("scenario", metavar="SCENARIO", help="the scenario the lab runs (id or YAML): its robots and twin")
    s.add_argument(
        "--natnet",
        required=True,
        metavar="HOST[:PORT]",
        help="Motive or twin serve (required; PORT: its command port, default 1510)",
    )
    s.add_argument("--multicast", metavar="GROUP", help="receive the frames on this multicast group (default unicast)")
    s.add_argument("--up", choices=("y", "z"), default="y", help="the NatNet frame: y (Motive's default) or z")
    s.add_argument(
        "--proxy",
        nargs="+",
        required=True,
        metavar="ROBOT=LISTEN_PORT:ROBOT_HOST:ROBOT_PORT",
        help="a robot's command link, through a port of the shadow (required, one per robot)",
    )
    s.add_argument(
        "--calibration",
        type=Path,
        metavar="FILE",
        help="a twin identify file: the robots' hardware (default: the scenario's)",
    )
    s.add_argument("--horizon", type=float, default=1.0, metavar="S", help="prediction horizon (default 1 s)")
    s.add_argument("--host", default="127.0.0.1", help="address the proxy and live view bind (default 127.0.0.1)")
    s.add_argument("--duration", type=float, metavar="S", help="stop after S seconds of wall time (default: SIGINT)")
    s.add_argument(
        "--out", type=Path, default=Path("shadow"), help="output root: the run in OUT/<id>/ (default shadow/)"
    )
    s.add_argument("--foxglove", type=int, nargs="?", const=8765, metavar="PORT", help="live view (default port 8765)")
    s.add_argument(
        "--connect-timeout", type=float, default=10.0, metavar="S", help="wait for the NatNet server (default 10 s)"
    )


def _natnet(value: str) -> tuple[str, int]:
    host, _, port = value.rpartition(":") if ":" in value else (value, "", str(DEFAULT_NATNET_PORT))
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--natnet: value {value!r}: expected HOST or HOST:PORT (PORT 1–65535)")
    return host, int(port)


def _options(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """(scenario, its file, ShadowOptions), or ``ValueError``/``ScenarioError`` naming what is wrong."""
    from twin.real.shadow.proxy import parse_proxy
    from twin.real.shadow.session import ShadowOptions
    from twin.scenario import load_scenario

    natnet = _natnet(args.natnet)
    if args.multicast is not None:
        try:
            ok = ipaddress.IPv4Address(args.multicast).is_multicast
        except ValueError:
            ok = False
        if not ok:
            raise ValueError(f"--multicast: value {args.multicast!r}: expected an IPv4 multicast group (224.0.0.0/4)")
    if not 0.1 <= args.horizon <= 10.0:
        raise ValueError(f"--horizon: value {args.horizon!r}: expected 0.1 ≤ S ≤ 10 [s]")
    for name, v in (("--duration", args.duration), ("--connect-timeout", args.connect_timeout)):
        if v is not None and not v > 0:
            raise ValueError(f"{name}: value {v!r}: expected S > 0 [s]")
    fitted: dict[str, dict[str, Any]] = {}
    overrides: dict[str, Any] = {}
    if args.calibration is not None:
        if not args.calibration.is_file():
            raise ValueError(f"--calibration: value {str(args.calibration)!r}: no such file")
        overrides["calibration"] = str(args.calibration.resolve())
    scn, path = load_scenario(args.scenario, overrides)  # a calibration file that cannot be applied: ScenarioError
    if args.calibration is not None:
        cal = yaml.safe_load(args.calibration.read_text(encoding="utf-8"))
        robots = cal.get("robots") if isinstance(cal, dict) else None
        for name, body in (robots or {}).items():
            if isinstance(body, dict) and isinstance(body.get("fitted"), dict):
                fitted[name] = body["fitted"]
    specs = [parse_proxy(p, args.host) for p in args.proxy]
    for p, spec in zip(args.proxy, specs):
        if spec.robot not in scn.robot_names:
            raise ValueError(
                f"--proxy: value {p!r}: robot {spec.robot!r} is not in {path} (robots: {', '.join(scn.robot_names)})"
            )
    seen = [s.robot for s in specs]
    if len(set(seen)) < len(seen):
        raise ValueError(f"--proxy: robot {next(r for r in seen if seen.count(r) > 1)!r} is given twice")
    ports = [s.listen_port for s in specs if s.listen_port]
    if len(set(ports)) < len(ports):
        raise ValueError(f"--proxy: LISTEN_PORT {next(p for p in ports if ports.count(p) > 1)} is given twice")
    run_dir = args.out / scn.id
    if run_dir.exists() and (not run_dir.is_dir() or any(run_dir.iterdir())):
        raise ValueError(f"--out: value {str(args.out)!r}: {run_dir} exists and is not empty: choose another --out")
    options = ShadowOptions(
        natnet=natnet,
        proxies=tuple(specs),
        host=args.host,
        multicast=args.multicast,
        up=args.up,
        horizon_s=args.horizon,
        duration_s=args.duration,
        foxglove_port=args.foxglove,
        connect_timeout_s=args.connect_timeout,
        calibration=None if args.calibration is None else args.calibration.resolve(),
        fitted={k: v for k, v in fitted.items() if k in seen},
    )
    return scn, path, options


def run(args: argparse.Namespace) -> int:
    from twin.real.shadow.links import ProxyError
    from twin.real.shadow.natnet_client import NatNetError
    from twin.real.shadow.rundir import ShadowLog
    from twin.real.shadow.session import Shadow
    from twin.scenario import ScenarioError

    try:
        scn, path, options = _options(args)
    except (ValueError, ScenarioError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    try:
        shadow = Shadow(scn, options)  # each robot's bound, from the calibration's intervals
    except ValueError as e:
        print(f"error: --calibration: value {str(options.calibration)!r}: {e}", file=sys.stderr)
        return EXIT_INVALID
    try:
        shadow.open()
    except (ProxyError, NatNetError, OSError, RuntimeError) as e:
        where = "--proxy" if isinstance(e, ProxyError) else ("--natnet" if isinstance(e, NatNetError) else "--host")
        text = str(e) if str(e).startswith("--") else f"{where}: {e}"
        print(f"error: {scn.id}: cannot shadow: {text}", file=sys.stderr)
        return EXIT_FAILED
    stopping = {"now": False}

    def stop(_signum: int, _frame: Any) -> None:
        stopping["now"] = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, stop)
    run_dir = args.out / scn.id
    header = f"# twin shadow {args.scenario}: the scenario the shadow predicted with (calibration applied)\n"
    try:
        log = ShadowLog(run_dir, scn, path, header)
        print(json.dumps({"ready": shadow.endpoints() | {"run_dir": str(run_dir)}}), flush=True)
        try:
            metrics = shadow.run(log, lambda: stopping["now"])
        except Exception as e:  # a bug or a broken source: what was logged stays, the failure is an event
            log.event(0.0, "run_failed", reason=f"{type(e).__name__}: {e}")
            log.finish({"status": "failed", "scenario": scn.id, "failure": f"{type(e).__name__}: {e}"})
            print(
                f"error: {scn.id}: the shadow failed: {type(e).__name__}: {e} (logs kept in {run_dir})", file=sys.stderr
            )
            return EXIT_FAILED
        log.finish(metrics)
    finally:
        shadow.close()
    robots = [s.robot for s in options.proxies]
    errors = ", ".join(
        f"{r} {1000 * metrics[f'shadow_horizon_error_m_median.{r}']:.1f} mm"
        for r in robots
        if metrics.get(f"shadow_horizon_error_m_median.{r}") is not None
    )
    print(
        f"{scn.id}: {metrics['predictions_run']} predictions ({metrics['predictions_skipped']} skipped), median "
        f"horizon error {errors or 'none'}, {metrics['gap_alarms']} gap alarms, {metrics['proxy_forwarded']} "
        f"datagrams forwarded ({metrics['proxy_malformed']} malformed) → {run_dir}",
        flush=True,
    )
    return EXIT_OK
