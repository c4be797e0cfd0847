"""Pictures of a plan: a PNG on the plate, an animated top view (GIF), PyBullet replay frames.

The PNG is the one-look summary an inspection engineer wants: the holes (plugged ones
filled), every hole each leg held (one colour per leg), the base path, the robot at start and
end, a mark at each turn, the legend and axes in mm. The GIF and the PyBullet frames replay the
keyframes one by one with the project's stance renderers (:mod:`tubeclimb.env.render`), so a
plan looks exactly like the environment it came from. Everything renders headless (Agg,
TinyRenderer in ``p.DIRECT``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.geometry import to_world
from tubeclimb.mission.builder import keyframe_ij
from tubeclimb.mission.schema import BaseRotation, BaseTranslation, FootSwing, Keyframe, Plan
from tubeclimb.mission.validate import resolve_world
from tubeclimb.plate.plate import TubePlate
from tubeclimb.robot.legs import LEG_INDEX, LEGS
from tubeclimb.robot.model import Robot

FloatArray = NDArray[np.float64]

LEG_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")
#: Foothold markers per leg: shapes, so that no leg looks like a (filled, round) plugged hole.
LEG_MARKERS = ("^", "v", "s", "D")


@dataclass(frozen=True)
class Frame:
    """One keyframe to draw: base pose (mm, rad), feet (4, 2) mm, the leg that just swung."""

    base: FloatArray
    yaw: float
    feet_xy: FloatArray
    swing: int | None
    title: str


def base_path(plan: Plan) -> FloatArray:
    """(P, 2) base centre along the whole plan, mm (samples and rotation poses in order)."""
    pts = [(plan.start.pose.x, plan.start.pose.y)]
    for ev in plan.events:
        if isinstance(ev, BaseTranslation):
            pts += [(p.x, p.y) for p in ev.samples[1:]]
        elif isinstance(ev, BaseRotation):
            pts += [(p.x, p.y) for p in ev.poses[1:]]
    return np.array(pts, dtype=np.float64)


def frames(plan: Plan, plate: TubePlate) -> list[Frame]:
    """The start keyframe and the keyframe after every event."""

    def frame(kf: Keyframe, swing: int | None, title: str) -> Frame:
        feet = plate.lattice.to_xy(keyframe_ij(plate, kf))
        return Frame(np.array([kf.pose.x, kf.pose.y]), kf.pose.yaw, feet, swing, title)

    out = [frame(plan.start, None, "start")]
    for i, ev in enumerate(plan.events):
        swing = LEG_INDEX[ev.leg] if isinstance(ev, FootSwing) else None
        what = f"swing {ev.leg}" if isinstance(ev, FootSwing) else ev.kind.replace("_", " ")
        out.append(frame(ev.keyframe, swing, f"event {i}: {what}"))
    return out


def _body(robot: Robot, base: FloatArray, yaw: float) -> FloatArray:
    hx, hy = robot.base_half_size
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return to_world(corners, base, yaw)


def turn_marks(plan: Plan) -> list[tuple[float, float, float]]:
    """(x mm, y mm, angle rad) of each turn: the whole-path planner's turns when the plan
    records them (one per corner, however many rotation events it took), else each rotation."""
    if plan.route is not None:
        return [(t.at.x, t.at.y, t.to_yaw - t.from_yaw) for t in plan.route.turns]
    return [
        (ev.start.x, ev.start.y, ev.angle) for ev in plan.events if isinstance(ev, BaseRotation)
    ]


def save_plan_png(plan: Plan, path: str | Path, size_in: float = 8.0, dpi: int = 120) -> Path:
    """Draw ``plan`` on its plate to a PNG (axes and legend in mm)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    from tubeclimb.plate.plot import draw_plate

    plate, robot = resolve_world(plan, "plan")
    shots = frames(plan, plate)
    path_xy = base_path(plan)
    feet = np.concatenate([f.feet_xy for f in shots])
    reach = float(np.max(robot.max_reach)) + float(np.max(np.abs(robot.hips)))
    lo = np.minimum(path_xy.min(axis=0) - reach, feet.min(axis=0))
    hi = np.maximum(path_xy.max(axis=0) + reach, feet.max(axis=0))
    aspect = float(np.clip((hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-9), 0.3, 3.0))
    fig = Figure(figsize=(size_in, size_in * aspect + 0.8), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    s = plan.summary
    marks = turn_marks(plan)
    draw_plate(
        ax,
        plate,
        title=(
            f"{plate.name}: {s.foot_moves} foot moves, {s.distance_mm:.0f} mm, "
            f"{len(marks)} turns, ~{s.duration_s:.0f} s"
        ),
    )
    x0, y0, x1, y1 = plate.bounds
    pad = plate.lattice.pitch
    ax.set_xlim(max(lo[0], x0 - pad), min(hi[0], x1 + pad))
    ax.set_ylim(max(lo[1], y0 - pad), min(hi[1], y1 + pad))
    ax.plot([], [], "o", ms=8, color="#c0392b", label="plugged hole")
    for k, name in enumerate(LEGS):
        held = np.unique(np.array([f.feet_xy[k] for f in shots]), axis=0)
        ax.scatter(
            held[:, 0],
            held[:, 1],
            s=30,
            color=LEG_COLOURS[k],
            marker=LEG_MARKERS[k],
            edgecolors="k",
            linewidths=0.4,
            zorder=4,
            label=f"{name} footholds",
        )
    for shot, style in ((shots[0], "--"), (shots[-1], "-")):
        ax.add_patch(
            Polygon(
                _body(robot, shot.base, shot.yaw),
                closed=True,
                fill=False,
                edgecolor="#4c72b0",
                ls=style,
                lw=1.2,
                zorder=5,
            )
        )
    ax.plot(*path_xy.T, color="#ff7f0e", lw=2.0, zorder=6, label="base path")
    ax.plot(*path_xy[0], "s", color="k", ms=6, zorder=7, label="start")
    ax.plot(*path_xy[-1], "*", color="#e6b800", mec="k", ms=13, zorder=7, label="end")
    for n, (x, y, angle) in enumerate(marks):
        ax.plot(x, y, "D", color="#8e44ad", ms=8, zorder=8, label="turn" if n == 0 else None)
        ax.annotate(
            f"{np.degrees(angle):+.0f} deg",
            (x, y),
            textcoords="offset points",
            xytext=(6, 6),
            fontsize=8,
            color="#8e44ad",
        )
    if plan.route is not None:
        waypoints = np.array([(p.x, p.y) for p in plan.route.path])
        ax.plot(*waypoints.T, "k--", lw=1.0, marker="x", ms=6, zorder=6, label="inspection path")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out


def _scene(plan_plate: TubePlate, robot: Robot, shot: Frame, trace: FloatArray) -> Any:
    from tubeclimb.env.render import Scene

    return Scene(
        plate=plan_plate,
        robot=robot,
        base=shot.base,
        yaw=shot.yaw,
        feet_xy=shot.feet_xy,
        swing=shot.swing,
        trace=trace,
        title=shot.title,
    )


def _same_size(images: list[NDArray[np.uint8]]) -> list[NDArray[np.uint8]]:
    """Pad images with white to a common size (large plates get a view box per frame)."""
    h = max(i.shape[0] for i in images)
    w = max(i.shape[1] for i in images)
    out = []
    for img in images:
        canvas = np.full((h, w, 3), 255, dtype=np.uint8)
        canvas[: img.shape[0], : img.shape[1]] = img
        out.append(canvas)
    return out


def top_view_images(plan: Plan, size_px: int = 480) -> list[NDArray[np.uint8]]:
    """The top view (:func:`tubeclimb.env.render.top_view`) of every keyframe."""
    from tubeclimb.env.render import top_view

    plate, robot = resolve_world(plan, "plan")
    shots = frames(plan, plate)
    trace = np.array([s.base for s in shots])
    return _same_size(
        [
            top_view(_scene(plate, robot, s, trace[: i + 1]), size_px=size_px)
            for i, s in enumerate(shots)
        ]
    )


def save_plan_gif(plan: Plan, path: str | Path, fps: float = 3.0, size_px: int = 480) -> Path:
    """An animated GIF of the top view, one frame per keyframe (looping)."""
    import imageio.v2 as imageio

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    frames: list[Any] = list(top_view_images(plan, size_px))
    imageio.mimsave(out, frames, format="GIF", duration=1.0 / fps, loop=0)
    return out


def save_pybullet_frames(
    plan: Plan, folder: str | Path, width: int = 480, height: int = 360
) -> list[Path]:
    """The PyBullet replay (TinyRenderer) of every keyframe as ``folder/frame_NNNN.png``."""
    from tubeclimb.env.render import PyBulletView, save_png

    plate, robot = resolve_world(plan, "plan")
    out_dir = Path(folder)
    paths = []
    shots = frames(plan, plate)
    view = PyBulletView(robot)
    try:
        view.show_plate_around(plate, np.array([shot.base for shot in shots]))
        for i, shot in enumerate(shots):
            image = view.image(_scene(plate, robot, shot, np.zeros((0, 2))), width, height)
            paths.append(save_png(image, out_dir / f"frame_{i:04d}.png"))
    finally:
        view.close()
    return paths
