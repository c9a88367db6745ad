"""``twin import`` of ROS 2 bags recorded by rosbag2's MCAP storage: ``/tf`` (a chosen child frame under a
chosen parent, ``--map ROBOT=FRAME``), ``nav_msgs/Odometry`` and ``geometry_msgs/PoseWithCovarianceStamped``
topics give the run's poses exactly, at their header stamps or, where those are all zero, at the log times
(reported as such); rosbag2's own test bag, which has no pose topic, is refused in one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from twin.cli import EXIT_INVALID, EXIT_OK, main
from twin.outputs.runlog import table_columns
from twin.run.runner import run_scenario
from twin.scenario import load_scenario

from .external import SOURCES, external_file
from .lab_files import write_ros2_bag

KINDS = {"leader": ("tf", "qgv_leader"), "f1": ("odom", "/f1/odom"), "f2": ("pwc", "/f2/amcl_pose")}


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("bag")
    raw = yaml.safe_load(Path("scenarios/ch3_exp2_triangle.yaml").read_text())
    raw.update(id="bag_run", seed=5, duration_s=4, sensors="ideal")
    (root / "s.yaml").write_text(yaml.safe_dump(raw))
    scn, p = load_scenario(str(root / "s.yaml"))
    return run_scenario(scn, p, root / "runs", plots=False).run_dir


def _bag(run: Path, path: Path, stamped: bool = True) -> None:
    tracks = {}
    for robot, (kind, name) in KINDS.items():
        c = table_columns(run, "mocap", robot)
        ok = c["valid"]
        tracks[robot] = (kind, name, c["t_capture"][ok] + 100.0, c["x"][ok], c["y"][ok], c["yaw"][ok])
    write_ros2_bag(path, tracks, stamped)


@pytest.mark.parametrize("stamped", [True, False], ids=["header stamps", "zero stamps"])
def test_tf_odometry_and_pose_with_covariance_give_the_poses(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture, stamped: bool
) -> None:
    bag = tmp_path / "lab.mcap"
    _bag(run, bag, stamped)
    out = tmp_path / "imported"
    maps = ["leader=qgv_leader", "f1=/f1/odom", "f2=/f2/amcl_pose"]
    assert main(["import", str(bag), "--map", *maps, "--out", str(out)]) == EXIT_OK
    printed = capsys.readouterr().out
    source = json.loads((out / "source.json").read_text())
    firsts = [table_columns(run, "mocap", r) for r in KINDS]
    t0 = min(float(c["t_capture"][c["valid"]][0]) for c in firsts)
    for robot in KINDS:
        ref, got = table_columns(run, "mocap", robot), table_columns(out, "mocap", robot)
        ok = ref["valid"]
        np.testing.assert_allclose(got["x"], ref["x"][ok], rtol=0, atol=1e-12)  # float64 in the bag
        np.testing.assert_allclose(got["y"], ref["y"][ok], rtol=0, atol=1e-12)
        assert np.abs(np.angle(np.exp(1j * (got["yaw"] - ref["yaw"][ok])))).max() < 1e-12
        # the log times are the stamps + 4 ms for every message: from the run's first sample on, the same times
        np.testing.assert_allclose(got["t_capture"], ref["t_capture"][ok] - t0, rtol=0, atol=1e-6)
        clock = source["poses"][robot]["clock"]
        assert clock == ("header stamp" if stamped else "log time (its header stamps are all zero)")
    assert "camera" not in source["poses"] and source["poses"]["leader"]["source"].endswith("/tf world → qgv_leader")
    assert ("timed by log time" in printed) == (not stamped)


def test_a_tf_parent_not_in_the_bag_and_an_unmapped_tf_are_refused(run: Path, tmp_path: Path, capsys) -> None:
    bag = tmp_path / "tf.mcap"
    _bag(run, bag)
    args = ["import", str(bag), "--map", "leader=qgv_leader", "--tf-parent", "map", "--out", str(tmp_path / "a")]
    assert main(args) == EXIT_INVALID
    assert "parent frame: 'map': choose one of ['world'] (--tf-parent FRAME)" in capsys.readouterr().err
    tf_only = tmp_path / "only_tf.mcap"
    c = table_columns(run, "mocap", "leader")
    write_ros2_bag(tf_only, {"leader": ("tf", "qgv_leader", c["t_capture"] + 1, c["x"], c["y"], c["yaw"])})
    assert main(["import", str(tf_only), "--out", str(tmp_path / "b")]) == EXIT_INVALID
    assert "no child frame is mapped to a robot (--map ROBOT=FRAME; frames ['camera', 'qgv_leader'])" in (
        capsys.readouterr().err
    )
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_rosbag2s_own_test_bag_without_a_pose_topic_is_refused(tmp_path: Path, capsys) -> None:
    entry = SOURCES["mcap"][0]
    bag = external_file(f"real/{entry['file']}", entry["sha256"])
    assert main(["import", str(bag), "--out", str(tmp_path / "run")]) == EXIT_INVALID
    err = capsys.readouterr().err.strip()
    assert "channels: no pose topic" in err and len(err.splitlines()) == 1 and not (tmp_path / "run").exists()
