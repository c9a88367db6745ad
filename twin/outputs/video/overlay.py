"""What is drawn on top of the robots in a video: decoration geoms appended to the ``mjvScene`` (reference
paths, trails, formation links, obstacle influence circles, role halos) and the OpenCV text layer (legend,
event captions, robot names)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import cv2
import mujoco
import numpy as np

from controllers.formation.avoidance import ImpedanceParams
from twin.outputs.video.cameras import project
from twin.outputs.video.gl import RenderError
from twin.outputs.video.replay import CAPTIONS, Replay
from twin.physics.validator import VALIDATOR_EVENTS

#: Obstacle-avoidance influence distance d_max [m] drawn around each obstacle (Table 3.1).
D_MAX_M = ImpedanceParams().d_max_m
#: Seconds an event caption stays on screen (``run_failed`` stays to the end).
CAPTION_HOLD_S = 4.0
# Colours, RGB in [0, 1].
LEADER = (0.10, 0.45, 0.95)
FOLLOWER = (0.15, 0.75, 0.30)
FAULTY = (0.95, 0.15, 0.10)
REFERENCE = (1.00, 0.80, 0.10)
LINK = (1.00, 1.00, 1.00)
INFLUENCE = (1.00, 0.45, 0.15)
UAV = (1.00, 0.20, 0.85)  # magenta: apart from the roles, the fire's orange and the floor's green
_CAPTION_RGB = {
    "fault_injected": FAULTY,
    "run_failed": FAULTY,
    "collision": (1.0, 0.85, 0.2),
    "fault_detected": (1.0, 0.6, 0.2),
    **{kind: FAULTY for kind in VALIDATOR_EVENTS},
}

RING_SEGMENTS = 36  # per influence circle
HALO_RADIUS_M = 0.32  # disc under each robot, in its role colour (the QGV is 0.48 m long)


def rgba(rgb: tuple[float, float, float], alpha: float = 1.0) -> np.ndarray:
    return np.array([*rgb, alpha], dtype=np.float32)


def halo(rgb: tuple[float, float, float]) -> np.ndarray:
    """A role colour paled towards the floor's grey, opaque (a transparent disc costs llvmpipe ~10 %)."""
    r, g, b = (0.55 * c + 0.45 * 0.75 for c in rgb)
    return rgba((r, g, b))


def _bgr255(rgb: tuple[float, float, float]) -> tuple[int, int, int]:
    """An OpenCV colour for the renderer's RGB frames (channel order as stored: R, G, B)."""
    r, g, b = (int(round(255 * c)) for c in rgb)
    return r, g, b


_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()


class UserGeoms:
    """Appends decoration geoms to an ``mjvScene`` (after ``update_scene``, before ``render``)."""

    def __init__(self, scene: mujoco.MjvScene, line_scale: float) -> None:
        self.scene, self.line_scale = scene, line_scale

    def _next(self, type_: int, size: np.ndarray, pos: np.ndarray, rgba: np.ndarray) -> mujoco.MjvGeom:
        if self.scene.ngeom >= self.scene.maxgeom:
            raise RenderError(f"mjvScene full ({self.scene.maxgeom} geoms)")
        g = self.scene.geoms[self.scene.ngeom]
        self.scene.ngeom += 1
        mujoco.mjv_initGeom(g, type_, size, pos, _EYE9, rgba)
        return g

    def polyline(self, points: np.ndarray, rgba: np.ndarray, width_px: float) -> None:
        """Line segments through ``points`` (n, 3) [m], ``width_px`` wide at 720 px picture height."""
        width = max(1.0, width_px * self.line_scale)
        for a, b in zip(points[:-1], points[1:]):
            g = self._next(mujoco.mjtGeom.mjGEOM_LINE, _ZERO3, a, rgba)
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, width, a, b)

    def disc(self, center_xy: np.ndarray, radius: float, z: float, rgba: np.ndarray) -> None:
        """A flat disc of ``radius`` [m] on the floor, its top at height ``z`` [m] (sizes as in MJCF:
        radius, half-height)."""
        self._next(
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            np.array([radius, 0.001, 0.0]),
            np.array([center_xy[0], center_xy[1], z - 0.001]),
            rgba,
        )

    def sphere(self, center: np.ndarray, radius: float, rgba: np.ndarray) -> None:
        self._next(mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0.0, 0.0]), center, rgba)

    def box(self, center: np.ndarray, half_sizes: np.ndarray, yaw: float, rgba: np.ndarray) -> None:
        """A box of ``half_sizes`` [m] at ``center`` [m], turned by ``yaw`` [rad] about z."""
        g = self._next(mujoco.mjtGeom.mjGEOM_BOX, half_sizes, center, rgba)
        c, s = math.cos(yaw), math.sin(yaw)
        g.mat[:] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


RING = np.column_stack(
    [np.cos(np.linspace(0, 2 * np.pi, RING_SEGMENTS + 1)), np.sin(np.linspace(0, 2 * np.pi, RING_SEGMENTS + 1))]
)


def caption_text(event: dict[str, Any]) -> str:
    """One caption line for an event: ``t = 12.30 s  fault injected: f2 right wheel, ...`` (ASCII only,
    for OpenCV's fonts)."""
    f = {k: v for k, v in event.items() if k not in ("t", "type") and v is not None}
    kind = event["type"]
    if kind == "fault_injected":
        detail = f"{f.get('robot')} {f.get('wheel')} wheel, {f.get('kind')}"
        if f.get("kind") == "loss_of_effectiveness" and "gamma" in f:
            detail += f", gamma = {f['gamma']:.3g}"
        elif f.get("kind") == "stuck" and "stuck_duty" in f:
            detail += f" at duty {f['stuck_duty']:.3g}"
    elif kind == "collision":
        detail = f"{f.get('a')} <-> {f.get('b')}"
    elif kind == "run_failed":
        detail = str(f.get("reason", ""))
    elif kind == "fire_detected":
        detail = f"by {f.get('uav')} at ({f['centroid_m'][0]:.1f}, {f['centroid_m'][1]:.1f}) m"
    elif kind == "fire_estimate":
        detail = (
            f"wind {f['wind_m_s']:.2f} m/s to {f['wind_dir_deg']:.0f} deg, head fire {f['head_rate_m_s']:.3f} m/s, "
            f"burnt {f['burnt_area_m2']:.0f} m2"
        )
    else:
        robot = f.pop("robot", None)
        items = ", ".join(f"{k} = {v:.3g}" if isinstance(v, float) else f"{k} = {v}" for k, v in f.items())
        detail = ": ".join(str(s) for s in (robot, items) if s)
    text = f"t = {float(event['t']):.2f} s  {CAPTIONS[kind]}" + (f": {detail}" if detail else "")
    return text.encode("ascii", "replace").decode()


class Overlay:
    """The 2-D layer drawn with OpenCV on each rendered frame: legend, captions, robot names."""

    FONT = cv2.FONT_HERSHEY_SIMPLEX

    def __init__(
        self,
        replay: Replay,
        width: int,
        height: int,
        fps: int,
        extra_keys: tuple[tuple[str, tuple[float, float, float], str], ...] = (),
    ) -> None:
        """``extra_keys``: legend entries (label, colour, "box" | "line" | "ring") after the robots'."""
        self.replay, self.width, self.height = replay, width, height
        self.hold = round(CAPTION_HOLD_S * fps)  # frames a caption stays
        self.s = s = height / 720  # text and line sizes are given for a 720 px high picture
        self.thick = max(1, round(1.4 * s))
        self.line_h, self.pad = round(26 * s), round(10 * s)
        scn, team = replay.scenario, len(replay.robots) > 1
        keys: list[tuple[str, tuple[float, float, float], str]] = [
            ("leader" if team else scn.robot_names[0], LEADER, "box")
        ]
        if team:
            keys += [("follower", FOLLOWER, "box"), ("formation link", LINK, "line")]
        if replay.faulty_from:
            keys.append(("faulty", FAULTY, "box"))
        keys += list(extra_keys)
        keys.append(("trail", LEADER, "line"))
        if any(len(r) for r in replay.reference):
            keys.append(("reference", REFERENCE, "line"))
        if scn.obstacles:
            keys.append((f"d_max = {D_MAX_M:g} m", INFLUENCE, "ring"))
        if scn.aerial is not None:
            keys.append(("UAV and its path", UAV, "ring"))
        self.keys = keys
        self.subtitle = f"{scn.plant} plant, {scn.sensors} sensors"
        self.key_w = max(round(28 * s) + self._size(label, 0.55)[0] for label, _, _ in keys) + self.pad
        self.legend_w = max(
            self._size(scn.id, 0.75, 1)[0], 2 * self.key_w, self._size(f"t = 9999.99 s   {self.subtitle}", 0.55)[0]
        )

    def _size(self, text: str, scale: float, bold: int = 0) -> tuple[int, int]:
        """Width and height [px] of ``text`` at ``scale`` (for a 720 px picture)."""
        width, height = cv2.getTextSize(text, self.FONT, scale * self.s, self.thick + bold)[0]
        return width, height

    def _text(
        self,
        img: np.ndarray,
        text: str,
        org: tuple[int, int],
        scale: float,
        rgb: tuple[float, float, float] = (1, 1, 1),
        thick: int | None = None,
    ) -> None:
        cv2.putText(img, text, org, self.FONT, scale * self.s, _bgr255(rgb), thick or self.thick, cv2.LINE_AA)

    def _panel(self, img: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> None:
        """Darken a rectangle (a translucent panel behind text)."""
        x0, y0, x1, y1 = max(0, x0), max(0, y0), min(self.width, x1), min(self.height, y1)
        roi = img[y0:y1, x0:x1]
        roi[:] = roi // 3

    def draw(
        self, img: np.ndarray, k: int, cam: mujoco.MjvGLCamera, more: Sequence[tuple[str, np.ndarray]] = ()
    ) -> None:
        """The layer of frame ``k``; ``more``: other named points to label, (name, position (3,) [m])."""
        self._names(img, k, cam, more)
        self._legend(img, k)
        self._captions(img, k)

    def _names(self, img: np.ndarray, k: int, cam: mujoco.MjvGLCamera, more: Sequence[tuple[str, np.ndarray]]) -> None:
        names: list[str] = [name for name, _ in more]
        points = [p + np.array([0.0, 0.0, 1.0]) for _, p in more]
        if len(self.replay.robots) > 1:
            names += self.replay.robots
            points += [np.array([x, y, 0.55]) for x, y in self.replay.pose[k, :, :2]]
        if not names:
            return
        for name, (u, v) in zip(names, project(cam, np.array(points), self.width, self.height)):
            if np.isfinite(u) and 0 <= u < self.width and 0 <= v < self.height:
                org = (int(u - self._size(name, 0.6)[0] / 2), int(v))
                self._text(img, name, org, 0.6, (0, 0, 0), self.thick + 2)
                self._text(img, name, org, 0.6)

    @property
    def legend_bottom_px(self) -> int:
        """The legend panel's lower edge [px from the top]."""
        return 2 * self.pad + (2 + math.ceil(len(self.keys) / 2)) * self.line_h + self.pad

    def _legend(self, img: np.ndarray, k: int) -> None:
        s, lh, pad = self.s, self.line_h, self.pad
        x, y = 2 * pad, 2 * pad
        self._panel(img, x - pad, y - pad, x + self.legend_w + pad, self.legend_bottom_px)
        self._text(img, self.replay.scenario.id, (x, y + round(0.8 * lh)), 0.75, thick=self.thick + 1)
        self._text(img, f"t = {self.replay.t[k]:7.2f} s   {self.subtitle}", (x, y + round(1.8 * lh)), 0.55)
        for j, (label, rgb, shape) in enumerate(self.keys):
            kx, ky = x + (j % 2) * self.key_w, y + round((2.5 + j // 2) * lh)
            c, sw = _bgr255(rgb), round(18 * s)
            if shape == "box":
                cv2.rectangle(img, (kx, ky - sw // 2), (kx + sw, ky + sw // 2), c, -1)
            elif shape == "line":
                cv2.line(img, (kx, ky), (kx + sw, ky), c, max(2, round(3 * s)), cv2.LINE_AA)
            else:
                cv2.circle(img, (kx + sw // 2, ky), sw // 2, c, max(1, round(2 * s)), cv2.LINE_AA)
            self._text(img, label, (kx + round(28 * s), ky + round(7 * s)), 0.55)

    def _captions(self, img: np.ndarray, k: int) -> None:
        """The last four events shown at frame k, newest at the bottom, cut to the picture's width."""
        shown = [e for k0, e in self.replay.events if k0 <= k and (k < k0 + self.hold or e["type"] == "run_failed")][
            -4:
        ]
        pad, lh = self.pad, self.line_h
        for j, e in enumerate(reversed(shown)):
            text = caption_text(e)
            while self._size(text, 0.6)[0] > self.width - 4 * pad and len(text) > 4:
                text = text[:-4] + "..."
            y = self.height - 2 * pad - j * (lh + pad // 2)
            right = 2 * pad + self._size(text, 0.6)[0] + pad // 2
            self._panel(img, 2 * pad - pad // 2, y - lh + pad // 2, right, y + pad)
            self._text(img, text, (2 * pad, y), 0.6, _CAPTION_RGB.get(e["type"], (1, 1, 1)))
