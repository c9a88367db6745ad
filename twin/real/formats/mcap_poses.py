"""Poses from an MCAP file → pose tracks: ROS 2 ``geometry_msgs/msg/PoseStamped`` (CDR) and Foxglove
``foxglove.PoseInFrame`` (protobuf or JSON), one topic per robot.

Decoding is the MCAP project's own (``mcap``, ``mcap-ros2-support``, ``mcap-protobuf-support``); JSON
messages are parsed with :mod:`json`. A sample's time is its header stamp (PoseStamped) or timestamp
(PoseInFrame), the capture time; a robot is named by ``names`` (topic → robot) or by the topic's last
component (``/optitrack/leader`` → ``leader``). ROS and Foxglove are Z-up (REP 103), the default
``up``; a pose stream relayed from Motive without conversion is Y-up.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from mcap.decoder import DecoderFactory
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoders
from mcap_ros2.decoder import DecoderFactory as Ros2Decoders

from twin.real.formats.tracks import LogFormatError, PoseTrack, Up, pose_track

POSE_SCHEMAS = ("geometry_msgs/msg/PoseStamped", "foxglove.PoseInFrame")


class _JsonDecoders(DecoderFactory):
    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Callable[[bytes], Any] | None:
        return json.loads if message_encoding == "json" else None


def _pose(schema: str, m: Any) -> tuple[float, list[float], list[float]]:
    """(capture time [s], position, quaternion x y z w) of one decoded message."""
    if isinstance(m, dict):  # JSON PoseInFrame
        ts, p, q = m["timestamp"], m["pose"]["position"], m["pose"]["orientation"]
        return ts["sec"] + 1e-9 * ts["nsec"], [p["x"], p["y"], p["z"]], [q["x"], q["y"], q["z"], q["w"]]
    if schema == "geometry_msgs/msg/PoseStamped":
        t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
    else:
        t = m.timestamp.seconds + 1e-9 * m.timestamp.nanos
    p, q = m.pose.position, m.pose.orientation
    return t, [p.x, p.y, p.z], [q.x, q.y, q.z, q.w]


def read_mcap_poses(path: Path, names: dict[str, str], up: Up = "z") -> list[PoseTrack]:
    """One pose track per pose topic of the file (other topics are skipped)."""
    samples: dict[str, list[tuple[float, list[float], list[float]]]] = {}
    factories: list[DecoderFactory] = [Ros2Decoders(), ProtobufDecoders(), _JsonDecoders()]
    decoders: dict[int, Callable[[bytes], Any]] = {}
    try:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f, validate_crcs=True).iter_messages(log_time_order=True):
                if schema is None or schema.name not in POSE_SCHEMAS:
                    continue
                if channel.id not in decoders:
                    found = (d.decoder_for(channel.message_encoding, schema) for d in factories)
                    decoder = next((d for d in found if d is not None), None)
                    if decoder is None:
                        raise LogFormatError(
                            path, f"topic {channel.topic!r}", f"encoding {channel.message_encoding!r} is not decoded"
                        )
                    decoders[channel.id] = decoder
                try:
                    samples.setdefault(channel.topic, []).append(_pose(schema.name, decoders[channel.id](message.data)))
                except (KeyError, TypeError, AttributeError) as e:
                    raise LogFormatError(
                        path, f"topic {channel.topic!r}, log time {message.log_time} ns", f"{schema.name} without {e}"
                    ) from None
    except LogFormatError:
        raise
    except (McapError, ValueError, EOFError, struct.error) as e:
        raise LogFormatError(path, "records", f"not a readable MCAP file ({e})") from None
    if not samples:
        raise LogFormatError(path, "channels", f"no pose topic (schemas {', '.join(POSE_SCHEMAS)})")
    tracks = []
    for topic, rows in samples.items():
        rows.sort(key=lambda r: r[0])
        t = np.array([r[0] for r in rows])
        robot = names.get(topic, topic.rstrip("/").rsplit("/", 1)[-1])
        tracks.append(
            pose_track(
                robot,
                t,
                np.array([r[1] for r in rows], dtype=float),
                np.array([r[2] for r in rows], dtype=float),
                up,
                np.full(len(t), np.nan),
                f"{path.name}: {topic}",
            )
        )
    return tracks
