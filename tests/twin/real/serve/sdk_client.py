"""Runs OptiTrack's NatNet SDK Python sample client, unmodified, against a server and writes what it decoded.

``python sdk_client.py SDK_DIR OUT.json --command-port P --data-port D [--multicast GROUP --local ADDR]
--seconds S``: imports ``NatNetClient`` from SDK_DIR (``tests/twin/real/external.py`` finds it), sets only
the attributes and listeners its own sample sets (server and local address, ports, unicast or multicast,
``rigid_body_listener``, ``new_frame_listener``, the print level), asks for the model definitions as its
sample does, listens for S seconds and writes JSON: the server's application name and NatNet version as
the client read them, the frames (number, timestamp, wall-clock receipt time, each body's id, position,
rotation as the listener got them) and, from the client's own printout of each frame (the only place it
reports them), the bodies' tracking-valid flags and the model definitions' names and ids.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import sys
import threading
import time


class _Capture(io.TextIOBase):
    """Collects what the client prints (from its threads too)."""

    def __init__(self) -> None:
        self.parts: list[str] = []
        self.lock = threading.Lock()

    def write(self, s: str) -> int:
        with self.lock:
            self.parts.append(s)
        return len(s)


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("sdk")
    p.add_argument("out")
    p.add_argument("--command-port", type=int, required=True)
    p.add_argument("--data-port", type=int, required=True)
    p.add_argument("--multicast")
    p.add_argument("--local", default="127.0.0.1")
    p.add_argument("--seconds", type=float, default=5.0)
    args = p.parse_args()
    sys.path.insert(0, args.sdk)
    from NatNetClient import NatNetClient  # type: ignore[import-not-found]

    frames: list[dict] = []
    bodies: list[list] = []

    def on_body(new_id: int, pos: tuple, rot: tuple) -> None:
        bodies.append([new_id, list(pos), list(rot)])

    def on_frame(d: dict) -> None:
        frames.append({"frame": d["frame_number"], "timestamp": d["timestamp"], "wall": time.monotonic()})
        frames[-1]["bodies"] = bodies.copy()
        bodies.clear()

    client = NatNetClient()
    client.set_client_address(args.local)
    client.set_server_address("127.0.0.1")
    client.set_use_multicast(args.multicast is not None)
    if args.multicast is not None:
        client.multicast_address = args.multicast
    client.command_port, client.data_port = args.command_port, args.data_port
    client.rigid_body_listener, client.new_frame_listener = on_body, on_frame
    client.set_print_level(1)
    capture, stdout = _Capture(), sys.stdout
    sys.stdout = capture
    try:
        if not client.run():
            raise RuntimeError("the client could not open its sockets")
        deadline = time.monotonic() + 10
        while not client.connected() and time.monotonic() < deadline:
            time.sleep(0.05)
        client.send_request(client.command_socket, client.NAT_REQUEST_MODELDEF, "", ("127.0.0.1", args.command_port))
        print("CONNECTED", file=stdout, flush=True)
        time.sleep(args.seconds)
        connected = client.connected()
    finally:
        sys.stdout = stdout
    text = "".join(capture.parts)
    result = {
        "connected": connected,
        "application": client.get_application_name(),
        "natnet_version": list(client.get_nat_net_version_server()),
        "frames": frames,
        "valid": [v == "True" for v in re.findall(r"Tracking Valid: (True|False)", text)],
        "model_names": re.findall(r"Rigid Body Name\s*: (.*)", text),
        "model_ids": [int(i) for i in re.findall(r"Rigid Body Name\s*: .*\n\s*Rigid Body ID\s*: (-?\d+)", text)],
        "errors": [line for line in text.splitlines() if "ERROR" in line or "Traceback" in line],
    }
    with open(args.out, "w") as f:
        json.dump(result, f)
    # the client's shutdown() closes its sockets to wake its threads, which on Windows interrupts their
    # blocking reads and on Linux does not: the process ends here, its threads with it
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
