"""Real-lab files written the way their tools write them, from the formats' documentation, for tests.

- :func:`write_motive_csv`: Motive's CSV export, version 1.23 (OptiTrack, "Data Export: CSV"): the
  metadata line, a blank line, the Type / Name / ID rows (label in the second cell), the component row
  (Rotation, Position, Mean Marker Error), the ``Frame,Time (Seconds),X,Y,Z,W…`` axis row, then one row per
  frame with blank cells where a body was not tracked. Y-up (Motive's default): the twin's (x, y, z) is
  Motive's (x, z, −y) and a heading ψ about z is a rotation ψ about Motive's Y. One loose marker is added
  (a reader must skip it).
- :func:`write_mat_v4`: a MAT version 4 file (MathWorks, "MAT-File Format", Level 4): per matrix a
  20-byte header of five little-endian int32 (type MOPT = 0000: little-endian IEEE, double, full numeric;
  rows; columns; imaginary flag 0; name length with its NUL), the name, then the values column by column.
  QUARC's To Host File block writes such a matrix with time in row 0 and one signal per row.
- :func:`write_ros2_poses`, :func:`write_foxglove_json_poses`: MCAP pose streams, ROS 2
  ``geometry_msgs/msg/PoseStamped`` (CDR, its message definition concatenated as ``ros2 bag`` records
  it) and Foxglove ``foxglove.PoseInFrame`` in JSON, through the MCAP project's writers.
- :func:`write_ros2_bag`: a ROS 2 bag as rosbag2's MCAP storage records it (profile ``ros2``, CDR,
  ``ros2msg`` schemas: each definition followed by its dependencies after a line of 80 ``=`` and ``MSG:
  pkg/Name``, ``builtin_interfaces/Time`` included, as in rosbag2's own test bag ``talker.mcap``) with
  ``/tf`` (``tf2_msgs/msg/TFMessage``), ``nav_msgs/msg/Odometry`` and
  ``geometry_msgs/msg/PoseWithCovarianceStamped`` topics, the fields of the ROS 2 message definitions
  (ros2/common_interfaces @ c0c0bc5, ros2/geometry2 @ 1b005c6, ros2/rcl_interfaces' builtin_interfaces).
  No real bag with a pose, TF or odometry topic could be found in a public repository.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
from mcap.writer import Writer
from mcap_ros2.writer import Writer as Ros2Writer
from scipy.spatial.transform import Rotation

from twin.outputs.runlog import table_columns
from twin.real.lab_export import quarc_matrix

MOTIVE_SCALE = {"Meters": 1.0, "Millimeters": 1000.0}


def write_motive_csv(
    run_dir: Path, path: Path, bodies: dict[str, str], units: str = "Millimeters", rotation: str = "Quaternion"
) -> None:
    """The run's ``mocap.parquet`` as a Motive take: ``bodies`` maps a robot to its rigid body's name;
    ``rotation``: ``Quaternion`` or an Euler order such as ``ZXY`` (degrees, Motive's ``Rotation Type``)."""
    scale = MOTIVE_SCALE[units]
    cols = {r: table_columns(run_dir, "mocap", r) for r in bodies}
    t = next(iter(cols.values()))["t_capture"]
    rate = 1.0 / float(np.median(np.diff(t)))
    meta = [
        ("Format Version", "1.23"),
        ("Take Name", "Take 2026-12-17 03.14.15 PM"),
        ("Take Notes", ""),
        ("Capture Frame Rate", f"{rate:.6f}"),
        ("Export Frame Rate", f"{rate:.6f}"),
        ("Capture Start Time", "2026-12-17 03.14.15.000 PM"),
        ("Total Frames in Take", str(len(t))),
        ("Total Exported Frames", str(len(t))),
        ("Rotation Type", rotation),
        ("Length Units", units),
        ("Coordinate Space", "Global"),
    ]
    types, names, ids, comps, axes = ["", "Type"], ["", "Name"], ["", "ID"], ["", ""], ["Frame", "Time (Seconds)"]
    for k, body in enumerate(bodies.values()):
        entries = (
            [("Rotation", a) for a in ("XYZW" if rotation == "Quaternion" else "XYZ")]
            + [("Position", a) for a in "XYZ"]
            + [("Mean Marker Error", "")]
        )
        for comp, axis in entries:
            types.append("Rigid Body")
            names.append(body)
            ids.append(str(k + 1))
            comps.append(comp)
            axes.append(axis)
    for axis in "XYZ":
        types.append("Marker")
        names.append("Unlabeled 1000")
        ids.append("1000")
        comps.append("Position")
        axes.append(axis)
    lines = [",".join(x for kv in meta for x in kv), "", *(",".join(r) for r in (types, names, ids, comps, axes))]
    for i, ti in enumerate(t):
        row = [str(i), f"{ti:.6f}"]
        for robot in bodies:
            c = cols[robot]
            if not c["valid"][i]:
                row += [""] * (8 if rotation == "Quaternion" else 7)
                continue
            x, y, z, yaw = (float(c[k][i]) for k in ("x", "y", "z", "yaw"))
            quat = (0.0, np.sin(yaw / 2), 0.0, np.cos(yaw / 2))  # about Motive's up axis, Y
            if rotation != "Quaternion":
                angles = Rotation.from_quat(quat).as_euler(rotation, degrees=True)
                quat = tuple(angles[rotation.index(a)] for a in "XYZ")
            row += [f"{v:.6f}" for v in quat]
            row += [f"{v * scale:.6f}" for v in (x, z, -y)]
            row.append(f"{0.0002 * scale:.6f}")
        row += [f"{v:.6f}" for v in (100.0, 5.0, -40.0)]
        lines.append(",".join(row))
    path.write_text("\r\n".join(lines) + "\r\n")


def write_mat_v4(path: Path, variables: dict[str, np.ndarray]) -> None:
    """Level-4 MAT file of 2-D float64 matrices."""
    with open(path, "wb") as f:
        for name, m in variables.items():
            m = np.asarray(m, dtype="<f8")
            f.write(struct.pack("<5i", 0, m.shape[0], m.shape[1], 0, len(name) + 1))
            f.write(name.encode("ascii") + b"\0")
            f.write(m.tobytes(order="F"))


def quarc_drive_matrix(run_dir: Path, robot: str, clock_shift_s: float) -> np.ndarray:
    """A To Host File matrix of a run's robot: time (the run's + ``clock_shift_s``), duty left/right,
    encoder counts left/right, one column per control period."""
    c = table_columns(run_dir, "control", robot)
    return np.vstack([c["t"] + clock_shift_s, c["duty_left"], c["duty_right"], c["encoder_left"], c["encoder_right"]])


_RULE = "=" * 80
POSE_STAMPED_MSGDEF = "\n".join(
    [
        "std_msgs/Header header",
        "geometry_msgs/Pose pose",
        _RULE,
        "MSG: std_msgs/Header",
        "builtin_interfaces/Time stamp",
        "string frame_id",
        _RULE,
        "MSG: geometry_msgs/Pose",
        "Point position",
        "Quaternion orientation",
        _RULE,
        "MSG: geometry_msgs/Point",
        "float64 x",
        "float64 y",
        "float64 z",
        _RULE,
        "MSG: geometry_msgs/Quaternion",
        "float64 x 0",
        "float64 y 0",
        "float64 z 0",
        "float64 w 1",
    ]
)


def _pose_dict(x: float, y: float, yaw: float) -> dict:
    quat = {"x": 0.0, "y": 0.0, "z": float(np.sin(yaw / 2)), "w": float(np.cos(yaw / 2))}
    return {"position": {"x": float(x), "y": float(y), "z": 0.078}, "orientation": quat}


def write_ros2_poses(path: Path, topic: str, t: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> None:
    """PoseStamped messages stamped at ``t`` [s], logged 5 ms later (a relay's latency)."""
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        schema = w.register_msgdef("geometry_msgs/msg/PoseStamped", POSE_STAMPED_MSGDEF)
        for ti, xi, yi, psi in zip(t, x, y, yaw):
            ns = int(round(ti * 1e9))
            stamp = {"sec": ns // 10**9, "nanosec": ns % 10**9}
            msg = {"header": {"stamp": stamp, "frame_id": "world"}, "pose": _pose_dict(xi, yi, psi)}
            w.write_message(topic, schema, msg, log_time=ns + 5_000_000, publish_time=ns)
        w.finish()


def write_foxglove_json_poses(
    path: Path, topic: str, t: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray
) -> None:
    """foxglove.PoseInFrame messages in JSON with their timestamps at ``t`` [s]."""
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        channel = w.register_channel(topic, "json", w.register_schema("foxglove.PoseInFrame", "jsonschema", b"{}"))
        for ti, xi, yi, psi in zip(t, x, y, yaw):
            ns = int(round(ti * 1e9))
            body = {"timestamp": {"sec": ns // 10**9, "nsec": ns % 10**9}, "frame_id": "world"}
            body["pose"] = _pose_dict(xi, yi, psi)
            w.add_message(channel, log_time=ns, data=json.dumps(body).encode(), publish_time=ns)
        w.finish()


def quarc_robot_matrix(run_dir: Path, robot: str) -> tuple[np.ndarray, dict[str, int]]:
    """The robot side's To Host File matrix as ``twin export --quarc-mat`` writes it
    (``twin.real.lab_export.quarc_matrix``), and its rows (field → row)."""
    matrix, fields = quarc_matrix(run_dir, robot)
    return matrix, {f: i + 1 for i, f in enumerate(fields)}


ROS2_MSGS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\nTransform transform",
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance",
    "geometry_msgs/PoseWithCovarianceStamped": "std_msgs/Header header\nPoseWithCovariance pose",
    "geometry_msgs/Twist": "Vector3  linear\nVector3  angular",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance",
    "nav_msgs/Odometry": (
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
        "geometry_msgs/TwistWithCovariance twist"
    ),
}
_POSE_WITH_COVARIANCE = [
    "std_msgs/Header",
    "builtin_interfaces/Time",
    "geometry_msgs/PoseWithCovariance",
    "geometry_msgs/Pose",
    "geometry_msgs/Point",
    "geometry_msgs/Quaternion",
]
DEPENDENCIES = {
    "tf2_msgs/TFMessage": [
        "geometry_msgs/TransformStamped",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/Transform",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
    ],
    "nav_msgs/Odometry": [
        *_POSE_WITH_COVARIANCE,
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3",
    ],
    "geometry_msgs/PoseWithCovarianceStamped": _POSE_WITH_COVARIANCE,
}


def ros2_msgdef(name: str) -> str:
    """A message's definition with its dependencies, concatenated as rosbag2 records it."""
    return "\n".join([ROS2_MSGS[name], *(f"{_RULE}\nMSG: {d}\n{ROS2_MSGS[d]}" for d in DEPENDENCIES[name])])


def _stamp(ns: int) -> dict:
    return {"sec": ns // 10**9, "nanosec": ns % 10**9}


def write_ros2_bag(
    path: Path, tracks: dict[str, tuple[str, str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]], stamped: bool = True
) -> None:
    """``tracks``: robot → (kind, name, t, x, y, yaw): kind ``tf`` (``name`` = its child frame under
    ``world``, on ``/tf`` with an unmapped ``camera`` frame beside it), ``odom`` or ``pwc`` (``name`` = the
    topic); header stamps at t [s] (zero if not ``stamped``: then only the log time, 4 ms later, says when)."""
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        schemas = {k: w.register_msgdef(k.replace("/", "/msg/"), ros2_msgdef(k)) for k in DEPENDENCIES}
        events = []
        for kind, name, t, x, y, yaw in tracks.values():
            for ti, xi, yi, psi in zip(t, x, y, yaw):
                events.append((int(round(ti * 1e9)), kind, name, _pose_dict(xi, yi, psi)))
        events.sort(key=lambda e: e[0])
        for ns, kind, name, pose in events:
            stamp = _stamp(ns if stamped else 0)
            header = {"stamp": stamp, "frame_id": "world"}
            if kind == "tf":
                tfs = []
                for child, p in ((name, pose), ("camera", _pose_dict(0.0, 0.0, 0.0))):
                    transform = {"translation": p["position"], "rotation": p["orientation"]}
                    tfs.append({"header": header, "child_frame_id": child, "transform": transform})
                w.write_message("/tf", schemas["tf2_msgs/TFMessage"], {"transforms": tfs}, log_time=ns + 4_000_000)
                continue
            cov = {"pose": pose, "covariance": [0.0] * 36}
            if kind == "odom":
                twist = {
                    "twist": {"linear": {"x": 0.0, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}},
                    "covariance": [0.0] * 36,
                }
                msg = {"header": header, "child_frame_id": "base_link", "pose": cov, "twist": twist}
                w.write_message(name, schemas["nav_msgs/Odometry"], msg, log_time=ns + 4_000_000)
            else:
                msg = {"header": header, "pose": cov}
                w.write_message(name, schemas["geometry_msgs/PoseWithCovarianceStamped"], msg, log_time=ns + 4_000_000)
        w.finish()
