"""Videos rendered off-screen from run logs: the CLI paths, killed and kinematic runs, what a frame
shows (checked against truth through independently built camera matrices), the camera's smoothing,
the choice of OpenGL back end, the gallery in a headless browser."""

from __future__ import annotations

import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import mujoco
import numpy as np
import pytest

import twin.outputs.video.gl as gl
import twin.outputs.video.overlay as overlay
from twin.outputs.gallery import build_gallery
from twin.outputs.runlog import table_columns
from twin.outputs.video.cameras import CameraTrack, critically_damped, team_camera
from twin.outputs.video.gl import GLBackendError
from twin.outputs.video.overlay import caption_text
from twin.outputs.video.render import (
    RenderInputError,
    RenderOptions,
    camera_track,
    check_render_input,
    render_run,
)
from twin.outputs.video.replay import frame_times
from twin.run.runner import run_scenario
from twin.scenario import load_scenario


def _headless_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return {**env, "MPLBACKEND": "Agg"}


def _twin(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """The CLI in a fresh process without a display."""
    return subprocess.run(
        [sys.executable, "-m", "twin.cli", *args], env=_headless_env(), capture_output=True, text=True, timeout=timeout
    )


def _frames(video: Path) -> tuple[list[np.ndarray], float, str]:
    """All frames (RGB), the frame rate and the codec's fourcc, decoded by OpenCV."""
    cap = cv2.VideoCapture(str(video))
    fps = cap.get(cv2.CAP_PROP_FPS)
    fourcc = int(cap.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode(errors="replace")
    frames = []
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    cap.release()
    return frames, fps, fourcc


def _free_camera_pixel(
    track: CameraTrack, k: int, fovy_deg: float, p: np.ndarray, width: int, height: int
) -> np.ndarray:
    """Pixel of world point p seen by frame k of a free-camera track, from MuJoCo's documented free-camera
    geometry (forward from azimuth/elevation, the camera ``distance`` behind ``lookat``) and fovy."""
    az, el = math.radians(track.azimuth[k]), math.radians(track.elevation[k])
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    d = p - (track.lookat[k] - track.distance[k] * forward)
    f = height / 2 / math.tan(math.radians(fovy_deg) / 2)
    return np.array(
        [width / 2 + f * (d @ np.cross(forward, up)) / (d @ forward), height / 2 - f * (d @ up) / (d @ forward)]
    )


def _fixed_camera_pixel(model: mujoco.MjModel, camera: str, p: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel of world point p seen by a camera of the model (it looks along its −z axis, y up)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = model.camera(camera).id
    rel = data.cam_xmat[cam].reshape(3, 3).T @ (p - data.cam_xpos[cam])
    f = height / 2 / math.tan(math.radians(model.cam_fovy[cam]) / 2)
    return np.array([width / 2 + f * rel[0] / -rel[2], height / 2 - f * rel[1] / -rel[2]])


def _role_pixels(img: np.ndarray, rgb: tuple[float, float, float]) -> np.ndarray:
    """Mask of the pixels of a role colour's hue (lit, shaded or half-transparent over the grey floor),
    outside the legend panel (top left) and the event captions (bottom)."""
    hsv = cv2.cvtColor(img.astype(np.float32) / 255, cv2.COLOR_RGB2HSV)
    target = cv2.cvtColor(np.float32([[rgb]]), cv2.COLOR_RGB2HSV)[0, 0, 0]
    mask = (np.abs((hsv[..., 0] - target + 180) % 360 - 180) < 20) & (hsv[..., 1] > 0.3) & (hsv[..., 2] > 0.2)
    h, w = mask.shape
    mask[: h // 4, : round(0.4 * w)] = False
    mask[round(0.85 * h) :] = False
    return mask


def _blob(img: np.ndarray, rgb: tuple[float, float, float]) -> tuple[np.ndarray, int]:
    """Centroid [px] and size [px] of the pixels of a role colour (the robot's halo and chassis)."""
    ys, xs = np.nonzero(_role_pixels(img, rgb))
    return np.array([xs.mean(), ys.mean()]) if len(xs) else np.full(2, np.nan), len(xs)


def _assert_robot_at(img: np.ndarray, px: np.ndarray, rgb: tuple[float, float, float]) -> None:
    """The role-coloured blob (halo centred on q, chassis behind it) is where q projects."""
    centroid, size = _blob(img, rgb)
    h = img.shape[0]
    assert size > 0.001 * img.shape[0] * img.shape[1], size
    assert np.hypot(*(centroid - px)) < 0.06 * h, (centroid, px)


def _truth_point(run_dir: Path, robot: str, t: float) -> np.ndarray:
    truth = table_columns(run_dir, "truth", robot)
    i = int(np.searchsorted(truth["t"], t + 1e-9, side="right") - 1)
    return np.array([truth["x"][i], truth["y"][i], truth["z"][i]])


@pytest.fixture(scope="module")
def cli_video(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """``twin run ch3_sim1_infinity --duration 2 --video`` without a display: (run dir, stderr)."""
    out = tmp_path_factory.mktemp("runs")
    proc = _twin("run", "ch3_sim1_infinity", "--duration", "2", "--out", str(out), "--video")
    assert proc.returncode == 0, proc.stderr
    return out / "ch3_sim1_infinity", proc.stderr


def test_run_with_video_decodes_with_the_scenarios_length(cli_video: tuple[Path, str]) -> None:
    run_dir, stderr = cli_video
    frames, fps, fourcc = _frames(run_dir / "video.mp4")
    assert fps == 30 and len(frames) == 2 * 30  # duration × fps
    assert frames[0].shape == (720, 1280, 3)
    assert fourcc.lower() in ("h264", "avc1")
    assert np.abs(frames[-1].astype(int) - frames[0]).mean() > 1.0  # the picture changes over time
    assert "Traceback" not in stderr and "rror" not in stderr  # renderer and encoder closed cleanly


def test_frames_show_the_robot_where_truth_says(cli_video: tuple[Path, str]) -> None:
    """First and last frame: the leader's logged position, projected with the video's team camera (the
    render's own track, its projection from MuJoCo's documented free-camera geometry and the model's fovy),
    falls on leader-coloured pixels; a point 1 m away does not."""
    run_dir, _ = cli_video
    frames, fps, _ = _frames(run_dir / "video.mp4")
    model = mujoco.MjModel.from_xml_path(str(run_dir / "scene.xml"))
    fovy = float(model.vis.global_.fovy)
    t = frame_times(2.0, 30)
    track = camera_track(run_dir, RenderOptions())
    assert track is not None
    for k in (0, len(frames) - 1):
        p = _truth_point(run_dir, "leader", t[k])
        px = _free_camera_pixel(track, k, fovy, p, 1280, 720)
        _assert_robot_at(frames[k], px, overlay.LEADER)
        away = _free_camera_pixel(track, k, fovy, p + np.array([1.0, 0.0, 0.0]), 1280, 720)
        assert np.hypot(*(_blob(frames[k], overlay.LEADER)[0] - away)) > 0.2 * 720


def test_a_moved_run_directory_loads_and_renders(tmp_path: Path) -> None:
    """A run directory copied elsewhere and its original deleted: ``scene.xml`` names no file outside the
    folder (meshes in its ``assets/``), MuJoCo loads the copy with every mesh, and ``twin render`` films it."""
    scn, path = load_scenario("ch3_exp2_triangle", {"duration_s": 1.0})
    original = run_scenario(scn, path, tmp_path / "lab").run_dir
    moved = tmp_path / "elsewhere" / "triangle"
    shutil.copytree(original, moved)
    shutil.rmtree(tmp_path / "lab")
    text = (moved / "scene.xml").read_text()
    files = re.findall(r'file="([^"]+)"', text)
    assert files and all(not Path(f).is_absolute() and (moved / f).is_file() for f in files)
    assert str(Path(__file__).resolve().parents[4]) not in text
    model = mujoco.MjModel.from_xml_path(str(moved / "scene.xml"))
    assert model.nmesh == 3 * 10  # three robots, ten part meshes each
    proc = _twin("render", str(moved), "--size", "640x480", "--fps", "10")
    assert proc.returncode == 0, proc.stderr
    assert len(_frames(moved / "video.mp4")[0]) == 10


def test_killed_run_renders_what_was_logged(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "twin.cli", "run", "ch3_sim1_infinity", "--duration", "600", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=_headless_env(),
    )
    run_dir = out / "ch3_sim1_infinity"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not all(
        any((run_dir / f"{t}.parquet").glob("part-*.parquet")) for t in ("truth", "state", "control")
    ):
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (run_dir / "metrics.json").exists()
    result = _twin("render", str(run_dir), "--size", "640x480", "--fps", "5", "--codec", "vp9")
    assert result.returncode == 0, result.stderr
    t_end = min(table_columns(run_dir, name)["t"][-1] for name in ("truth", "state"))
    frames, fps, fourcc = _frames(run_dir / "video.mp4")
    assert fps == 5 and len(frames) == math.floor(t_end * 5 + 1e-6) > 0
    assert frames[0].shape == (480, 640, 3) and fourcc.lower() in ("vp90", "vp09")


def test_kinematic_run_is_posed_from_truth(tmp_path: Path) -> None:
    """No state.parquet: the free joint follows truth (seen through the arena's fixed overview camera)."""
    scn, path = load_scenario("ch3_sim1_infinity", {"plant": "kinematic", "duration_s": 3.0})
    run_dir = run_scenario(scn, path, tmp_path).run_dir
    assert not any((run_dir / "state.parquet").glob("part-*"))
    result = render_run(run_dir, RenderOptions(camera="overview", size="640x480", fps=10))
    frames, _, _ = _frames(result.path)
    assert len(frames) == result.frames == 30
    model = mujoco.MjModel.from_xml_path(str(run_dir / "scene.xml"))
    px = [_fixed_camera_pixel(model, "overview", _truth_point(run_dir, "leader", k / 10), 640, 480) for k in (0, 29)]
    assert np.hypot(*(px[1] - px[0])) > 15  # the robot went somewhere
    _assert_robot_at(frames[0], px[0], overlay.LEADER)
    _assert_robot_at(frames[29], px[1], overlay.LEADER)


def test_faulty_robot_is_marked_from_its_fault(tmp_path: Path, write_scenario) -> None:
    scenario = write_scenario(
        "ch3_sim1_infinity",
        duration_s=2.0,
        plant="kinematic",
        faults=[{"robot": "leader", "wheel": "left", "t_s": 1.0, "kind": "outage"}],
    )
    scn, path = load_scenario(str(scenario))
    run_dir = run_scenario(scn, path, tmp_path).run_dir
    result = render_run(run_dir, RenderOptions(camera="top", size="640x480", fps=5))
    frames, _, _ = _frames(result.path)
    fovy = float(mujoco.MjModel.from_xml_path(str(run_dir / "scene.xml")).vis.global_.fovy)
    t = frame_times(2.0, 5)
    q = np.array([_truth_point(run_dir, "leader", tk) for tk in t])
    track = camera_track(run_dir, RenderOptions(camera="top", size="640x480", fps=5))
    assert track is not None
    for k, tk in enumerate(t):
        px = _free_camera_pixel(track, k, fovy, q[k], 640, 480)
        role, other = (overlay.FAULTY, overlay.LEADER) if tk >= 1.0 else (overlay.LEADER, overlay.FAULTY)
        _assert_robot_at(frames[k], px, role)
        assert _blob(frames[k], other)[1] < 0.001 * 640 * 480, k


def test_captions_name_the_event_and_its_time() -> None:
    text = caption_text(
        {
            "t": 12.3,
            "type": "fault_injected",
            "robot": "f2",
            "wheel": "right",
            "kind": "loss_of_effectiveness",
            "gamma": 0.3,
            "stuck_duty": 0.0,
        }
    )
    assert text == "t = 12.30 s  fault injected: f2 right wheel, loss_of_effectiveness, gamma = 0.3"
    assert (
        caption_text({"t": 1, "type": "collision", "a": "leader", "b": "wall"})
        == "t = 1.00 s  collision: leader <-> wall"
    )
    assert (
        caption_text({"t": 2, "type": "decision", "robot": "f1", "action": "reconfigure"})
        == "t = 2.00 s  decision: f1: action = reconfigure"
    )


def test_team_camera_is_smooth_and_keeps_the_team_in_view() -> None:
    step = critically_damped(np.r_[np.zeros(10), np.ones(290)][:, None], 1 / 30, 1.5)[:, 0]
    assert np.all(np.diff(step) >= -1e-12) and step.max() <= 1.0  # no overshoot, no jitter
    assert step[10 + round(6 / 1.5 * 30)] > 0.98  # settled within 6/ω
    rng = np.random.default_rng(0)
    t = frame_times(20.0, 30)
    xy = np.cumsum(rng.normal(0, 0.01, (len(t), 3, 2)), axis=0) + np.array([[0, 0], [1.0, -0.5], [-0.8, 0.6]])
    xy += np.outer(t, [0.15, 0.05])[:, None, :]  # the team drives off at 0.16 m/s
    for top in (False, True):
        track = team_camera(t, xy, 45.0, 1280 / 720, top=top)
        px = np.array(
            [[_free_camera_pixel(track, k, 45.0, np.r_[p, 0.0], 1280, 720) for p in xy[k]] for k in range(len(t))]
        )
        assert np.all((px[..., 0] > 0) & (px[..., 0] < 1280) & (px[..., 1] > 0) & (px[..., 1] < 720))


@pytest.mark.parametrize(("width", "height"), [(1280, 720), (640, 480)])
def test_team_camera_keeps_uavs_in_the_air_in_view(width: int, height: int) -> None:
    """The fire mission's framing: three QGVs on the floor and three UAVs circling a 10 m perimeter 12–15 m
    above it, 120° apart; every vehicle stays inside the picture, the UAVs included (framed by their ground
    position alone, the oblique camera put them above the top edge)."""
    t = frame_times(30.0, 10)
    phase = 0.1 * t[:, None] + np.array([0.0, 2.0944, 4.1888])
    uav = np.stack([10 * np.cos(phase), 10 * np.sin(phase) + 12, np.full_like(phase, 13.5)], axis=2)
    uav[..., 2] += 1.5 * np.sin(0.3 * t)[:, None]
    qgv = np.broadcast_to(np.array([[0.0, 0.0, 0.0], [-0.75, -0.75, 0.0], [0.75, -0.75, 0.0]]), (len(t), 3, 3))
    points = np.concatenate([qgv, uav], axis=1)
    for top in (False, True):
        track = team_camera(t, points, 45.0, width / height, top=top)
        px = np.array(
            [[_free_camera_pixel(track, k, 45.0, p, width, height) for p in points[k]] for k in range(len(t))]
        )
        assert np.all((px[..., 0] > 0) & (px[..., 0] < width) & (px[..., 1] > 0) & (px[..., 1] < height)), top
    flat = team_camera(t, points[..., :2], 45.0, width / height)  # the same, framed by ground positions only
    px = np.array([_free_camera_pixel(flat, k, 45.0, p, width, height) for k in range(len(t)) for p in uav[k]])
    assert np.any(px[:, 1] < 0)  # what the mission's video did: UAVs cut off at the top


@pytest.fixture
def fresh_probe():
    gl._probe_backends.cache_clear()
    yield
    gl._probe_backends.cache_clear()


def test_explicit_mujoco_gl_wins_and_a_bad_one_is_named(monkeypatch, fresh_probe) -> None:
    monkeypatch.setenv("MUJOCO_GL", "nosuchgl")
    with pytest.raises(GLBackendError, match="MUJOCO_GL=nosuchgl.*unset MUJOCO_GL"):
        gl.gl_backend()


def test_egl_first_then_osmesa_else_the_packages_are_named(monkeypatch, fresh_probe) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    tried = []
    monkeypatch.setattr(gl, "_probe", lambda b: tried.append(b) or (None if b == "osmesa" else "no EGL device"))
    assert gl.gl_backend() == "osmesa" and tried == ["egl", "osmesa"]
    gl._probe_backends.cache_clear()
    monkeypatch.setattr(gl, "_probe", lambda b: "cannot load library")
    with pytest.raises(GLBackendError) as e:
        gl.gl_backend()
    assert "libegl1" in str(e.value) and "libosmesa6" in str(e.value)


def test_bad_render_input_is_refused_before_rendering(tmp_path: Path, cli_video: tuple[Path, str]) -> None:
    run_dir, _ = cli_video
    with pytest.raises(RenderInputError, match="size"):
        RenderOptions(size="800x600")
    with pytest.raises(RenderInputError, match="no robot 'f9'"):
        check_render_input(run_dir, RenderOptions(camera="chase:f9"))
    assert _twin("render", str(run_dir), "--camera", "nosuchcam").returncode == 2
    assert _twin("render", str(tmp_path)).returncode == 2


def test_gallery_plays_in_headless_chromium(tmp_path: Path, browser_dom: Callable[[Path, str], str]) -> None:
    root = tmp_path / "renders"
    for ref in ("ch3_sim1_infinity", "spin_in_place"):
        scn, path = load_scenario(ref, {"duration_s": 1.5})
        render_run(run_scenario(scn, path, root).run_dir, RenderOptions(size="640x480"))
    page = build_gallery(root)
    assert all((root / ref / "poster.jpg").exists() for ref in ("ch3_sim1_infinity", "spin_in_place"))
    dom = browser_dom(root, page.name)
    videos = re.findall(r"<video[^>]*>", dom)
    assert len(videos) == 2 and not any("data-error" in v for v in videos)
    durations = [float(d) for d in re.findall(r'data-duration="([0-9.]+)"', dom)]
    assert durations == pytest.approx([1.5, 1.5], abs=0.05)
