"""Pictures of a stance: a matplotlib top view and a PyBullet camera view, both as RGB arrays.

The top view is what a person debugging a policy wants: holes (free, plugged, in a keep-out),
keep-out zones, the base outline, each leg (hip - knee - foot), the support triangle of the
current swing, the goal and the base trace. It draws with the Agg canvas directly (no pyplot
state), so it works headless and in parallel environments. On a large plate only a window around
the robot, start and goal is drawn, or a full SG sheet would cost seconds per frame.

The PyBullet view loads the robot URDF generated from the robot YAML into a DIRECT client,
poses the joints by analytic IK and renders with TinyRenderer (no GUI, no OpenGL needed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.geometry import to_world
from tubeclimb.robot.legs import LEGS

FloatArray = NDArray[np.float64]

_LEG_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")
#: Plates with more holes than this are drawn only around the robot, start and goal.
_FULL_VIEW_MAX_HOLES = 2500


@dataclass
class Scene:
    """What a picture shows: one stance on one plate (mm, rad), plus the task's context."""

    plate: Any
    robot: Any
    base: FloatArray
    yaw: float
    feet_xy: FloatArray
    swing: int | None = None
    goal: FloatArray | None = None
    start: FloatArray | None = None
    trace: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    title: str = ""


def leg_polylines(robot: Any, base: FloatArray, yaw: float, feet_xy: FloatArray) -> FloatArray:
    """Hip, knee and foot of each leg in the plate frame, (4, 3, 2) mm.

    The knee comes from the analytic IK; a leg without an IK solution is drawn straight from hip
    to foot (its knee at the midpoint) so an infeasible stance still shows.
    """
    from tubeclimb.geometry import to_base
    from tubeclimb.robot import leg_fk, leg_ik

    hips = to_world(np.asarray(robot.hips, dtype=np.float64), base, yaw)
    out = np.zeros((4, 3, 2))
    for leg in range(4):
        foot_b = to_base(feet_xy[leg], base, yaw)
        q, ok = leg_ik(robot, leg, foot_b)
        if bool(np.all(ok)):
            knee_b, _ = leg_fk(robot, leg, q)
            knee = to_world(np.asarray(knee_b, dtype=np.float64), base, yaw)
        else:
            knee = 0.5 * (hips[leg] + feet_xy[leg])
        out[leg] = (hips[leg], knee, feet_xy[leg])
    return out


def _view_box(scene: Scene, pitch: float) -> tuple[float, float, float, float]:
    plate = scene.plate
    if plate.n_holes <= _FULL_VIEW_MAX_HOLES:
        x0, y0, x1, y1 = plate.bounds
        return x0 - pitch, y0 - pitch, x1 + pitch, y1 + pitch
    pts = [scene.base[None], scene.feet_xy]
    for extra in (scene.goal, scene.start):
        if extra is not None:
            pts.append(np.asarray(extra)[None])
    if len(scene.trace):
        pts.append(scene.trace)
    allp = np.vstack(pts)
    pad = 6 * pitch
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def top_view(scene: Scene, size_px: int = 640, dpi: int = 100) -> NDArray[np.uint8]:
    """The scene seen from above as an (H, W, 3) uint8 image; axes in mm."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PatchCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon, Rectangle

    plate = scene.plate
    lattice = plate.lattice
    pitch = float(lattice.pitch)
    x0, y0, x1, y1 = _view_box(scene, pitch)
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    width = size_px / dpi
    fig = Figure(figsize=(width, width * float(np.clip(aspect, 0.35, 3.0))), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.09, 0.08, 0.88, 0.84))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")

    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    radius = float(np.hypot(x1 - x0, y1 - y0)) / 2
    holes = plate.holes_within(centre, radius + pitch)
    xy = lattice.to_xy(holes) if len(holes) else np.zeros((0, 2))
    r_hole = plate.hole_diameter / 2
    plugged = plate.is_plugged(holes) if len(holes) else np.zeros(0, bool)
    blocked = plate.in_keepout(holes) if len(holes) else np.zeros(0, bool)
    free = ~plugged & ~blocked
    for sel, face in ((free, "#e8e8e8"), (plugged, "#303030"), (blocked & ~plugged, "#f4b6b6")):
        if sel.any():
            ax.add_collection(
                PatchCollection(
                    [Circle(tuple(p), r_hole) for p in xy[sel]],
                    facecolor=face,
                    edgecolor="#909090",
                    linewidth=0.4,
                )
            )
    ko = plate.keepouts
    for cx, cy, r in ko.circles:
        ax.add_patch(Circle((cx, cy), r, facecolor="#ff000022", edgecolor="#c00000", hatch="//"))
    for rx0, ry0, rx1, ry1 in ko.rects:
        ax.add_patch(
            Rectangle(
                (rx0, ry0),
                rx1 - rx0,
                ry1 - ry0,
                facecolor="#ff000022",
                edgecolor="#c00000",
                hatch="//",
            )
        )

    if scene.start is not None and scene.goal is not None:
        ax.plot(*np.vstack([scene.start, scene.goal]).T, ls=":", color="#555555", lw=1)
    if len(scene.trace) > 1:
        ax.plot(*scene.trace.T, color="#ff7f0e", lw=1.5, label="base trace")
    if scene.goal is not None:
        ax.plot(*scene.goal, marker="*", ms=14, color="#e6b800", mec="k", label="goal")

    half = np.asarray(scene.robot.base_half_size, dtype=np.float64)
    corners = np.array(
        [[half[0], half[1]], [-half[0], half[1]], [-half[0], -half[1]], [half[0], -half[1]]]
    )
    ax.add_patch(
        Polygon(
            to_world(corners, scene.base, scene.yaw),
            closed=True,
            facecolor="#4c72b033",
            edgecolor="#4c72b0",
            lw=1.5,
        )
    )
    nose = to_world(np.array([[0.0, 0.0], [half[0], 0.0]]), scene.base, scene.yaw)
    ax.plot(*nose.T, color="#4c72b0", lw=1.5)
    if scene.swing is not None:
        support = np.delete(scene.feet_xy, scene.swing, axis=0)
        ax.add_patch(
            Polygon(support, closed=True, facecolor="#2ca02c22", edgecolor="#2ca02c", ls="--", lw=1)
        )
    legs = leg_polylines(scene.robot, scene.base, scene.yaw, scene.feet_xy)
    for leg in range(4):
        lw = 3.0 if leg == scene.swing else 2.0
        ax.plot(
            *legs[leg].T,
            color=_LEG_COLOURS[leg],
            lw=lw,
            marker="o",
            ms=3,
            label=LEGS[leg] + (" (swing)" if leg == scene.swing else ""),
        )
        ax.add_patch(Circle(tuple(scene.feet_xy[leg]), r_hole * 0.8, facecolor=_LEG_COLOURS[leg]))
    ax.plot(*scene.base, marker="+", ms=10, color="k")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    if scene.title:
        ax.set_title(scene.title, fontsize=9)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())  # type: ignore[attr-defined]  # Agg canvas
    return np.ascontiguousarray(rgba[..., :3])


def save_png(image: NDArray[np.uint8], path: str | Path) -> Path:
    """Write an RGB array as a PNG (matplotlib's writer; no extra dependency)."""
    from matplotlib.image import imsave

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    imsave(out, image)
    return out


#: Half-size (mm) of the plate shown around the robot in a PyBullet view.
PLATE_VIEW_RADIUS = 420.0


class PyBulletView:
    """A PyBullet DIRECT scene of one plate and the robot, rendered with TinyRenderer.

    The robot is the URDF generated from its YAML (through the PyBullet stance checker, which
    loads it); joints are set from the analytic IK, toes inserted. The plate is a thin slab with
    dark discs for free holes and grey ones for plugged holes, around the robot only.
    """

    def __init__(self, robot: Any) -> None:
        from tubeclimb.robot.pybullet_check import PyBulletStanceChecker, pybullet_module

        self.robot = robot
        self.p = pybullet_module()
        self.sim = PyBulletStanceChecker(robot)
        self._plate_key: tuple | str | None = None  # "fixed": shown once for a replay
        self._plate_bodies: list[int] = []

    def close(self) -> None:
        """Disconnect the client."""
        self.sim.close()

    def show_plate_around(self, plate: Any, points: NDArray[np.float64]) -> None:
        """Show the plate around every point of ``points`` (K, 2) mm, once, for a whole replay.

        Removing plate bodies fails in PyBullet 3.2.7 once the robot has moved ("Remove body
        failed", then the robot's joints are gone), so a view that follows a moving robot
        shows, up front, everything any of its frames will see, and never removes it.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        lo, hi = pts.min(axis=0) - PLATE_VIEW_RADIUS, pts.max(axis=0) + PLATE_VIEW_RADIUS
        centre, half = (lo + hi) / 2.0, float(np.max(hi - lo)) / 2.0
        self._add_plate(plate, centre, half * math.sqrt(2.0), half)
        self._plate_key = "fixed"

    def _show_plate(self, scene: Scene) -> None:
        if self._plate_key == "fixed":
            return
        p, cid = self.p, self.sim.cid
        centre = np.round(scene.base / scene.plate.lattice.pitch).astype(int)
        key = (id(scene.plate), int(centre[0]), int(centre[1]))
        if key == self._plate_key:
            return
        for body in self._plate_bodies:
            p.removeBody(body, physicsClientId=cid)
        self._plate_bodies = []
        self._add_plate(scene.plate, scene.base, PLATE_VIEW_RADIUS, PLATE_VIEW_RADIUS)
        self._plate_key = key

    def _add_plate(
        self, plate: Any, centre: NDArray[np.float64], radius: float, half: float
    ) -> None:
        """A slab of half-size ``half`` mm and the hole discs within ``radius`` of ``centre``."""
        from tubeclimb.robot.urdf import MM

        p, cid = self.p, self.sim.cid
        slab = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=[half * MM, half * MM, 0.002],
            rgbaColor=[0.72, 0.72, 0.75, 1],
            physicsClientId=cid,
        )
        self._plate_bodies.append(
            p.createMultiBody(
                baseVisualShapeIndex=slab,
                basePosition=[*(np.asarray(centre) * MM), -0.0021],
                physicsClientId=cid,
            )
        )
        holes = plate.holes_within(centre, radius)
        xy = plate.lattice.to_xy(holes)
        plugged = plate.is_plugged(holes)
        r = plate.hole_diameter / 2 * MM
        for sel, colour in ((~plugged, [0.08, 0.08, 0.1, 1]), (plugged, [0.45, 0.3, 0.2, 1])):
            if not sel.any():
                continue
            disc = p.createVisualShape(
                p.GEOM_CYLINDER, radius=r, length=0.0005, rgbaColor=colour, physicsClientId=cid
            )
            batch = [[x * MM, y * MM, 0.0003] for x, y in xy[sel]]
            for k in range(0, len(batch), 512):
                got = p.createMultiBody(
                    baseVisualShapeIndex=disc,
                    batchPositions=batch[k : k + 512],
                    physicsClientId=cid,
                )
                self._plate_bodies.extend(got if isinstance(got, list | tuple) else [got])

    def image(self, scene: Scene, width: int = 640, height: int = 480) -> NDArray[np.uint8]:
        """RGB (H, W, 3) of the scene seen from behind and above the robot."""
        from tubeclimb.geometry import to_base
        from tubeclimb.robot import leg_ik
        from tubeclimb.robot.urdf import MM

        p, cid, body, rb = self.p, self.sim.cid, self.sim.body, self.robot
        self._show_plate(scene)
        self.sim.set_base(scene.base, scene.yaw)
        for leg in range(4):
            q, ok = leg_ik(rb, leg, to_base(scene.feet_xy[leg], scene.base, scene.yaw))
            q = np.nan_to_num(q)
            lifted = leg == scene.swing
            p.resetJointState(body, 3 * leg, float(q[0]), physicsClientId=cid)
            p.resetJointState(body, 3 * leg + 1, float(q[1]), physicsClientId=cid)
            toe = 0.0 if lifted else rb.toe_hold_extension
            p.resetJointState(body, 3 * leg + 2, toe * MM, physicsClientId=cid)
        target = [*(scene.base * MM), 0.0]
        view = p.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=target,
            distance=0.9,
            yaw=float(np.degrees(scene.yaw)) - 90.0,
            pitch=-50.0,
            roll=0.0,
            upAxisIndex=2,
            physicsClientId=cid,
        )
        proj = p.computeProjectionMatrixFOV(
            fov=50.0, aspect=width / height, nearVal=0.05, farVal=5.0, physicsClientId=cid
        )
        _, _, rgba, _, _ = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=cid
        )
        img = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        return np.ascontiguousarray(img[..., :3])


_VIEWS: dict[int, PyBulletView] = {}


def pybullet_view(scene: Scene, width: int = 640, height: int = 480) -> NDArray[np.uint8]:
    """The PyBullet camera image of ``scene`` (one reusable client per robot)."""
    view = _VIEWS.get(id(scene.robot))
    if view is None:
        view = _VIEWS[id(scene.robot)] = PyBulletView(scene.robot)
    return view.image(scene, width, height)


def save_stance_png(
    path: str | Path, task: Any = None, seed: int = 0, pybullet: bool = False
) -> Path:
    """PNG of the robot standing on a plate: the start stance of a task's episode.

    ``task`` is a task path/name (default: the default task); ``pybullet`` picks the PyBullet
    camera view instead of the top view. Used for the README picture.
    """
    from tubeclimb.env.gait_env import TubeClimbEnv

    env = TubeClimbEnv(task, render_mode="pybullet" if pybullet else "rgb_array")
    env.reset(seed=seed)
    image = env.render()
    assert image is not None
    return save_png(image, path)
