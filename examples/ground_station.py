"""An external ground station for ``twin serve``: a separate program that drives one robot over the lab's
network interfaces, as it would drive the real QGV.

- Poses come from the NatNet stream, read with the ``natnet`` package from PyPI (an independent NatNet
  client, not the twin's code), unicast, Y-up as Motive sends them (``--up z`` for a Z-up stream).
- The controller is the project's own FL + LMPC station (``controllers.station``), built from the
  scenario's entry for the robot exactly as ``twin run`` builds it (``twin.run.stations``, which does not
  import the simulator).
- PWM duty goes out over UDP as two little-endian float64 to the robot's command port; the robot answers
  each command with its telemetry (six float64: t, encoder counts, wheel speeds, battery volts).

Lock-step (``twin serve --clock lockstep``): each telemetry datagram opens a control period; the station
steps on the poses received so far and that telemetry, and the duty goes back. Real time (``--clock
realtime``): the station steps on its own 20 Hz clock with the newest telemetry.

Started before the server listens (pasted after ``twin serve … &``), it asks for NatNet's server info
again every second until ``--timeout``. It ends as the server does: when the run is over (the server's
empty datagram, ``docs/serve.md``) one line and exit 0; exit 1 with a message when the run never started
(no server, no telemetry) or the server fell silent for ``--timeout`` in the middle of it.

    twin serve ch3_sim1_infinity --external leader --clock lockstep &
    python examples/ground_station.py ch3_sim1_infinity --robot leader --clock lockstep
"""

from __future__ import annotations

import argparse
import math
import socket
import struct
import sys
import textwrap
import time

import numpy as np
from natnet import DataFrame, NatNetClient

from controllers.station.contract import PoseSample
from twin.real.shadow.natnet_client import twin_pose  # Motive's Y-up (or Z-up) to the twin's axes
from twin.run.stations import make_station
from twin.scenario import load_scenario

COMMAND = struct.Struct("<2d")
TELEMETRY = struct.Struct("<6d")
NANOSECONDS = 1e9  # the twin's NatNet clock: frame stamps are nanoseconds (server info, docs/serve.md)


def parser() -> argparse.ArgumentParser:
    """The command line; every option's help names its default."""
    p = argparse.ArgumentParser(
        description=textwrap.fill(" ".join(__doc__.split("\n\n")[0].split()), 100),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example (docs/serve.md):\n" + __doc__.rstrip().rsplit("\n\n", 1)[-1],
    )
    p.add_argument("scenario", help="the scenario the robot's controller comes from (id or YAML)")
    p.add_argument("--robot", required=True, help="the robot this station drives (required)")
    p.add_argument("--host", default="127.0.0.1", help="the server's address (default 127.0.0.1)")
    p.add_argument("--natnet-port", type=int, default=1510, help="the server's NatNet command port (default 1510)")
    p.add_argument("--command-port", type=int, default=18000, help="BASE: robot i listens at BASE + i (default 18000)")
    p.add_argument("--robot-port", type=int, help="this robot's command port (default BASE + its row)")
    p.add_argument(
        "--clock", choices=("realtime", "lockstep"), default="realtime", help="as twin serve's (default realtime)"
    )
    p.add_argument("--up", choices=("y", "z"), default="y", help="the NatNet stream's up axis (default y)")
    p.add_argument("--duration", type=float, help="simulated seconds, as given to twin serve (default: the scenario's)")
    p.add_argument(
        "--timeout", type=float, default=10.0, help="wait this long for the server, and for telemetry [s] (default 10)"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)

    scn, path = load_scenario(args.scenario, {"duration_s": args.duration})
    row = scn.robot_names.index(args.robot)
    station = make_station(scn.robots[row], scn, path)
    period = scn.timing.control_period_s
    body_id = row + 1  # the twin names rigid body row + 1 after the robot (model definitions)

    def on_frame(frame: DataFrame) -> None:
        for rb in frame.rigid_bodies:
            if rb.id_num != body_id:
                continue
            valid = bool(rb.tracking_valid)
            x, y, z, yaw = twin_pose(rb.pos, rb.rot, args.up) if valid else (math.nan,) * 4
            t_arrival = frame.suffix.stamp_transmit / NANOSECONDS
            station.on_measurement(
                PoseSample(row, frame.suffix.timestamp, t_arrival, x, y, z, yaw, valid, rb.marker_error)
            )

    client = NatNetClient(
        server_ip_address=args.host, local_ip_address=args.host, command_port=args.natnet_port, use_multicast=False
    )
    client.on_data_frame_received_event.handlers.append(on_frame)
    deadline = time.monotonic() + args.timeout
    while not _connected(client, deadline):
        if time.monotonic() >= deadline:
            return _fail(f"no twin serve answered NatNet at {args.host}:{args.natnet_port} within {args.timeout:g} s")
    link = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    link.connect((args.host, args.robot_port or args.command_port + row))  # a closed port then raises
    try:
        steps, t, duty = 0, 0.0, (0.0, 0.0)  # the first datagram names this station the robot's peer
        answer = _first_answer(link, deadline)
        if not isinstance(answer, np.ndarray):
            return _fail(f"the run never started: {answer} from the robot's port {link.getpeername()}")
        telemetry, wall0 = answer, time.monotonic()
        while True:
            client.update_sync()  # every NatNet frame received so far reaches the station
            t = float(telemetry[0] if args.clock == "lockstep" else answer[0] + time.monotonic() - wall0)
            duty = tuple(np.asarray(station.step(t, telemetry[1:3], telemetry[3:5]).duty, dtype=float))
            steps += 1
            reply = _exchange(link, duty, args.timeout, newest=args.clock == "realtime")
            if reply is END or (not isinstance(reply, np.ndarray) and t + period >= scn.duration_s - 1e-9):
                print(f"{args.robot}: the run is over at t = {t:.2f} s: {steps} commands sent", file=sys.stderr)
                return 0
            if not isinstance(reply, np.ndarray):
                return _fail(f"{reply} at t = {t:.2f} s, before the end of the run ({steps} commands sent)")
            telemetry = reply
            if args.clock == "realtime":  # the station's own 20 Hz clock
                time.sleep(max(0.0, wall0 + steps * period - time.monotonic()))
    finally:
        client.shutdown()
        link.close()


END, GONE = "the run is over", "the server closed its port"


def _connected(client: NatNetClient, deadline: float) -> bool:
    """One NatNet connect (its server-info request), waiting at most a second."""
    try:
        client.connect(timeout=max(0.1, min(1.0, deadline - time.monotonic())))
    except (TimeoutError, OSError):
        return False
    return True


def _exchange(link: socket.socket, duty: tuple[float, ...], timeout_s: float, newest: bool = False) -> np.ndarray | str:
    """Send the duty; the telemetry that answers it (with ``newest``, the newest of those waiting), or what
    came instead: END (the server's empty datagram), GONE (its port is closed) or a silence of ``timeout_s``."""
    link.settimeout(timeout_s)
    found: np.ndarray | str = f"no telemetry for {timeout_s:g} s"
    try:
        link.send(COMMAND.pack(*duty))
        while True:
            data = link.recv(64)
            if not data:
                return END
            if len(data) == TELEMETRY.size:
                found = np.array(TELEMETRY.unpack(data))
                if not newest:
                    return found
                link.setblocking(False)
    except (BlockingIOError, TimeoutError):
        return found
    except ConnectionRefusedError:
        return GONE


def _first_answer(link: socket.socket, deadline: float) -> np.ndarray | str:
    """The telemetry that answers the first (zero) duty. A closed port is asked again every 0.2 s until the
    deadline: the port may belong to a program still starting (``twin shadow``'s proxy in front of it)."""
    while True:
        answer = _exchange(link, (0.0, 0.0), max(0.1, deadline - time.monotonic()))
        if answer is not GONE or time.monotonic() >= deadline:
            return answer
        time.sleep(0.2)


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
