"""Poses from an MCAP file → pose tracks, one per robot: ROS 2 bags (rosbag2's MCAP storage: CDR
messages, ``ros2msg`` schemas) and Foxglove streams.

- ``geometry_msgs/msg/PoseStamped``, ``geometry_msgs/msg/PoseWithCovarianceStamped`` and
  ``nav_msgs/msg/Odometry`` (its pose; the twist is not read): one topic per robot, named by ``names``
  (topic → robot) or by the topic's last component (``/optitrack/leader`` → ``leader``);
- ``tf2_msgs/msg/TFMessage`` (``/tf``; ``/tf_static`` is not motion): the transforms whose child frame
  ``names`` maps to a robot (frame → robot, ``--map ROBOT=FRAME``) and whose parent is ``tf_parent``
  (default: the one parent those transforms share), each one a direct parent → child transform (a chain
  is not composed);
- ``foxglove.PoseInFrame`` (protobuf or JSON).

Decoding is the MCAP project's own (``mcap``, ``mcap-ros2-support``, ``mcap-protobuf-support``); JSON
messages are parsed with :mod:`json`. A sample's time is its header stamp (the capture time); a topic
whose stamps are all zero (a publisher that never set them) is timed by the messages' log times instead,
and its track says so (``PoseTrack.clock``). Samples at a time already seen are dropped. ROS and
Foxglove are Z-up (REP 103), the default ``up``; a pose stream relayed from Motive without conversion is
Y-up.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable, Iterator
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

TOPIC_SCHEMAS = (
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "nav_msgs/msg/Odometry",
    "foxglove.PoseInFrame",
)
TF_SCHEMA = "tf2_msgs/msg/TFMessage"
POSE_SCHEMAS = (*TOPIC_SCHEMAS, TF_SCHEMA)
Sample = tuple[float, int, list[float], list[float]]
"""(header stamp [s], log time [ns], position, quaternion x y z w)."""


class _JsonDecoders(DecoderFactory):
    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Callable[[bytes], Any] | None:
        return json.loads if message_encoding == "json" else None


def _stamp(s: Any) -> float:
    return s.sec + 1e-9 * s.nanosec


def _poses(schema: str, topic: str, m: Any, log_time: int) -> Iterator[tuple[str, str | None, Sample]]:
    """(key: the topic or the TF child frame, the TF parent frame or None, sample) of one message."""
    if isinstance(m, dict):  # JSON PoseInFrame
        ts, p, q = m["timestamp"], m["pose"]["position"], m["pose"]["orientation"]
        t = ts["sec"] + 1e-9 * ts["nsec"]
        yield topic, None, (t, log_time, [p["x"], p["y"], p["z"]], [q["x"], q["y"], q["z"], q["w"]])
        return
    if schema == TF_SCHEMA:
        for tf in m.transforms:
            v, q = tf.transform.translation, tf.transform.rotation
            sample = (_stamp(tf.header.stamp), log_time, [v.x, v.y, v.z], [q.x, q.y, q.z, q.w])
            yield tf.child_frame_id, tf.header.frame_id, sample
        return
    if schema == "foxglove.PoseInFrame":
        t, pose = m.timestamp.seconds + 1e-9 * m.timestamp.nanos, m.pose
    else:
        t = _stamp(m.header.stamp)
        pose = m.pose if schema == "geometry_msgs/msg/PoseStamped" else m.pose.pose
    p, q = pose.position, pose.orientation
    yield topic, None, (t, log_time, [p.x, p.y, p.z], [q.x, q.y, q.z, q.w])


def _read(path: Path) -> tuple[dict[str, list[Sample]], dict[str, dict[str, list[Sample]]]]:
    """Samples per pose topic, and per TF parent and child frame."""
    topics: dict[str, list[Sample]] = {}
    tf: dict[str, dict[str, list[Sample]]] = {}
    factories: list[DecoderFactory] = [Ros2Decoders(), ProtobufDecoders(), _JsonDecoders()]
    decoders: dict[int, Callable[[bytes], Any]] = {}
    try:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f, validate_crcs=True).iter_messages(log_time_order=True):
                if schema is None or schema.name not in POSE_SCHEMAS or channel.topic == "/tf_static":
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
                    decoded = decoders[channel.id](message.data)
                    for key, parent, sample in _poses(schema.name, channel.topic, decoded, message.log_time):
                        if parent is None:
                            topics.setdefault(key, []).append(sample)
                        else:
                            tf.setdefault(parent, {}).setdefault(key, []).append(sample)
                except (KeyError, TypeError, AttributeError) as e:
                    raise LogFormatError(
                        path, f"topic {channel.topic!r}, log time {message.log_time} ns", f"{schema.name} without {e}"
                    ) from None
    except LogFormatError:
        raise
    except (McapError, ValueError, EOFError, struct.error) as e:
        raise LogFormatError(path, "records", f"not a readable MCAP file ({e})") from None
    return topics, tf


def read_mcap_poses(path: Path, names: dict[str, str], up: Up = "z", tf_parent: str | None = None) -> list[PoseTrack]:
    """One pose track per pose topic of the file and per mapped TF child frame (other topics are skipped)."""
    topics, tf = _read(path)
    if not topics and not tf:
        raise LogFormatError(path, "channels", f"no pose topic (schemas {', '.join(POSE_SCHEMAS)})")
    tracks = []
    for topic, rows in topics.items():
        tracks.append(_track(path, names.get(topic, topic.rstrip("/").rsplit("/", 1)[-1]), topic, rows, up))
    mapped = {frame for children in tf.values() for frame in children if frame in names}
    if tf and not topics and not mapped:
        frames = sorted({f for children in tf.values() for f in children})
        raise LogFormatError(
            path, "topic '/tf'", f"no child frame is mapped to a robot (--map ROBOT=FRAME; frames {frames})"
        )
    if mapped:
        parents = sorted(p for p, children in tf.items() if mapped & set(children))
        parent = tf_parent if tf_parent is not None else (parents[0] if len(parents) == 1 else None)
        if parent is None or parent not in tf:
            raise LogFormatError(
                path, "topic '/tf', parent frame", f"{tf_parent!r}: choose one of {parents} (--tf-parent FRAME)"
            )
        for frame in sorted(mapped & set(tf[parent])):
            tracks.append(_track(path, names[frame], f"/tf {parent} → {frame}", tf[parent][frame], up))
    return tracks


def _track(path: Path, robot: str, what: str, rows: list[Sample], up: Up) -> PoseTrack:
    stamps = np.array([r[0] for r in rows])
    clock = "header stamp"
    t = stamps
    if not np.any(stamps != 0.0):
        t, clock = np.array([r[1] * 1e-9 for r in rows]), "log time (its header stamps are all zero)"
    order = np.argsort(t, kind="stable")
    t = t[order]
    keep = np.concatenate([[True], np.diff(t) > 0])
    order, t = order[keep], t[keep]
    track = pose_track(
        robot,
        t,
        np.array([rows[i][2] for i in order], dtype=float),
        np.array([rows[i][3] for i in order], dtype=float),
        up,
        np.full(len(t), np.nan),
        f"{path.name}: {what}",
    )
    track.clock = clock
    return track
