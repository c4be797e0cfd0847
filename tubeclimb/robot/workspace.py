"""Workspace as prior knowledge: each leg's reachable region and the foot-point action set.

The paper computes the robot's workspace offline and uses it twice: the action set of the
gait planner is the set of foot-point offsets (lattice vectors from the current foot) that can
satisfy IK at all, and the state carries one landability flag per offset. Here:

1. **Reach region** per leg, in the base frame: a raster (``spacing`` mm) of toe positions
   for which PyBullet finds an IK solution that passes the forward check, lies within the joint
   limits and keeps the leg clear of the base body. Only a coarse geometric bound (the annulus
   ``r <= l1 + l2``) is used to skip hopeless samples; the decision itself is PyBullet's.
2. **Offsets**: lattice vectors ``v`` such that, for some base pose (any position, a yaw from
   ``yaws``), the leg reaches both the current foot ``f`` and ``f + v`` with the base still,
   because the base does not move during a swing. In the base frame this is
   ``u = R(-yaw) v`` with ``f`` and ``f + u`` both in the region: a raster overlap proposes
   ``f`` (deepest inside the region), and PyBullet verifies the exact pair. The zero vector is
   excluded: a swing must move the foot.

The action set is the union over legs (action ``i`` means ``offsets[i]`` for every leg) and
``leg_valid[k, i]`` says whether leg ``k`` can make it. Results are cached under
``runs/cache/`` keyed by a hash of the robot description, the lattice, the yaws, the sampling
spacing and :data:`WORKSPACE_VERSION`, so a config change recomputes and nothing stale is used.
The lattice is duck-typed (``.kind``, ``.pitch``, ``.a1``, ``.a2``), e.g.
``tubeclimb.plate.Lattice``, to keep this module independent of the plate package.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from tubeclimb.atomic import temp_sibling
from tubeclimb.config.base import runs_dir
from tubeclimb.geometry import rot
from tubeclimb.robot.legs import LEGS
from tubeclimb.robot.model import Robot
from tubeclimb.robot.stance import Failure

#: Bump when the computation changes, so caches from older code are not reused.
WORKSPACE_VERSION = "2"

#: Default raster spacing of the reach sampling, mm (~1/4.5 of the smallest pitch we use).
DEFAULT_SPACING = 6.0

#: How many raster proposals per (leg, offset) PyBullet verifies before giving up.
_VERIFY_TRIES = 3


@dataclass(frozen=True)
class ReachRegion:
    """Per-leg reach raster in the base frame (mm)."""

    origin: np.ndarray  #: (2,) base-frame position of raster cell (0, 0), mm
    spacing: float  #: raster spacing, mm
    mask: np.ndarray  #: (4, H, W) bool, cell (r, c) at origin + spacing * (c, r)

    def points(self, leg: int) -> np.ndarray:
        """(K, 2) base-frame centres of the reachable cells of ``leg``, mm."""
        rows, cols = np.nonzero(self.mask[leg])
        return self.origin + self.spacing * np.stack([cols, rows], axis=-1)

    def area(self, leg: int) -> float:
        """Reachable area of ``leg``, mm^2."""
        return float(self.mask[leg].sum()) * self.spacing**2


@dataclass(frozen=True)
class Workspace:
    """Action set of foot-point offsets and which leg can use which (see module docstring)."""

    offsets: np.ndarray  #: (N, 2) int64 lattice vectors ij
    offsets_xy: np.ndarray  #: (N, 2) float, the same in the plate frame, mm
    leg_valid: np.ndarray  #: (4, N) bool
    witness: np.ndarray  #: (4, N, 2) base-frame foot f (mm) with f, f + R(-yaw) v verified
    witness_yaw: np.ndarray  #: (4, N) the yaw (rad) of that witness; NaN where not valid
    reach: ReachRegion
    lattice_kind: str
    pitch: float
    yaws: tuple[float, ...]
    key: str

    @property
    def n(self) -> int:
        """N, the size of the action set."""
        return int(len(self.offsets))

    def leg_offsets(self, leg: int) -> np.ndarray:
        """(K, 2) lattice vectors usable by ``leg``."""
        return self.offsets[self.leg_valid[leg]]


def _lattice_desc(lattice: Any) -> dict[str, Any]:
    return {
        "kind": str(lattice.kind),
        "pitch": float(lattice.pitch),
        "a1": [round(float(x), 9) for x in np.asarray(lattice.a1)],
        "a2": [round(float(x), 9) for x in np.asarray(lattice.a2)],
    }


def _reach_key(robot: Robot, spacing: float) -> str:
    text = json.dumps(
        {"robot": robot.config_hash, "spacing": spacing, "version": WORKSPACE_VERSION},
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def workspace_key(
    robot: Robot, lattice: Any, yaws: Sequence[float] = (0.0,), spacing: float = DEFAULT_SPACING
) -> str:
    """Cache key: hash of robot content, lattice, yaws, spacing and code version."""
    text = json.dumps(
        {
            "robot": robot.config_hash,
            "lattice": _lattice_desc(lattice),
            "yaws": [round(float(y), 12) for y in yaws],
            "spacing": float(spacing),
            "version": WORKSPACE_VERSION,
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _leg_ok(checker: Any, leg: int, foot: np.ndarray) -> bool:
    """PyBullet verdict for one toe position (base frame, base at the origin with yaw 0)."""
    sol = checker.solve_leg(leg, foot)
    return sol.code == Failure.OK and not checker.leg_body_collision(leg)


def sample_reach(
    robot: Robot, spacing: float = DEFAULT_SPACING, checker: Any = None
) -> ReachRegion:
    """Sample each leg's reach region with PyBullet on a ``spacing`` mm raster."""
    from tubeclimb.robot.pybullet_check import PyBulletStanceChecker

    own = checker is None
    pb = PyBulletStanceChecker(robot) if own else checker
    try:
        pb.set_base([0.0, 0.0], 0.0)
        reach = robot.max_reach
        lo = np.floor((robot.hips - reach[:, None]).min(axis=0) / spacing) * spacing - spacing
        hi = np.ceil((robot.hips + reach[:, None]).max(axis=0) / spacing) * spacing + spacing
        w, h = (np.round((hi - lo) / spacing).astype(int) + 1).tolist()
        cols, rows = np.meshgrid(np.arange(w), np.arange(h))
        centres = lo + spacing * np.stack([cols, rows], axis=-1)
        mask = np.zeros((4, h, w), dtype=bool)
        for leg in range(4):
            r = np.linalg.norm(centres - robot.hips[leg], axis=-1)
            cand = (r <= reach[leg] + spacing) & (
                r >= abs(robot.link1[leg] - robot.link2[leg]) - spacing
            )
            for row, col in zip(*np.nonzero(cand), strict=True):
                mask[leg, row, col] = _leg_ok(pb, leg, centres[row, col])
    finally:
        if own:
            pb.close()
    return ReachRegion(origin=lo, spacing=float(spacing), mask=mask)


def _basis(lattice: Any) -> np.ndarray:
    """(2, 2) matrix with columns a1, a2 (mm): ``xy = ij @ basis.T``."""
    return np.column_stack([np.asarray(lattice.a1, float), np.asarray(lattice.a2, float)])


def _lattice_vectors(lattice: Any, radius: float) -> np.ndarray:
    """All lattice vectors ij (K,2) with |i a1 + j a2| <= radius, excluding 0."""
    basis = _basis(lattice)
    # |i|, |j| are bounded by radius times the row norms of the inverse basis.
    bound = np.ceil(radius * np.linalg.norm(np.linalg.inv(basis), axis=1)).astype(int) + 1
    ii, jj = np.meshgrid(np.arange(-bound[0], bound[0] + 1), np.arange(-bound[1], bound[1] + 1))
    ij = np.stack([ii.ravel(), jj.ravel()], axis=-1).astype(np.int64)
    xy = ij @ basis.T
    keep = (np.linalg.norm(xy, axis=1) <= radius) & np.any(ij != 0, axis=1)
    return ij[keep]


def compute_workspace(
    robot: Robot,
    lattice: Any,
    yaws: Sequence[float] = (0.0,),
    spacing: float = DEFAULT_SPACING,
    reach: ReachRegion | None = None,
) -> Workspace:
    """Compute the workspace with PyBullet (no cache; see :func:`compute_or_load_workspace`)."""
    from tubeclimb.robot.pybullet_check import PyBulletStanceChecker

    yaws = tuple(float(y) for y in yaws)
    with PyBulletStanceChecker(robot) as pb:
        if reach is None:
            reach = sample_reach(robot, spacing, pb)
        pb.set_base([0.0, 0.0], 0.0)
        g = reach.spacing
        # Depth of each reachable cell inside its region: proposals far from the boundary are
        # the ones most likely to survive the exact check.
        depth = np.stack([ndimage.distance_transform_edt(m) for m in reach.mask])
        diam = max(
            float(np.ptp(reach.points(k), axis=0).max()) * np.sqrt(2.0) + 2 * g
            for k in range(4)
            if reach.mask[k].any()
        )
        cand = _lattice_vectors(lattice, diam)
        basis = _basis(lattice)
        cand_xy = cand @ basis.T
        valid = np.zeros((4, len(cand)), dtype=bool)
        witness = np.full((4, len(cand), 2), np.nan)
        witness_yaw = np.full((4, len(cand)), np.nan)
        index = {(int(i), int(j)): n for n, (i, j) in enumerate(cand)}
        neg = np.array([index[(-int(i), -int(j))] for i, j in cand], dtype=np.int64)
        h, w = reach.mask.shape[1:]
        for yaw in yaws:
            u_all = cand_xy @ rot(-yaw).T  # base-frame displacement of each offset
            for leg in range(4):
                m, dep = reach.mask[leg], depth[leg]
                for n, u in enumerate(u_all):
                    if valid[leg, n]:
                        continue
                    dc, dr = np.round(u / g).astype(int)
                    if abs(dc) >= w or abs(dr) >= h:
                        continue
                    # Cells f (rows r, cols c) with f in the region and f + u in the region.
                    src = m[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)]
                    dst = m[max(0, dr) : h - max(0, -dr), max(0, dc) : w - max(0, -dc)]
                    both = src & dst
                    if not both.any():
                        continue
                    d_src = dep[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)]
                    d_dst = dep[max(0, dr) : h - max(0, -dr), max(0, dc) : w - max(0, -dc)]
                    score = np.where(both, np.minimum(d_src, d_dst), -1.0)
                    order = np.argsort(score, axis=None)[::-1][:_VERIFY_TRIES]
                    for flat in order:
                        if score.flat[flat] < 0:
                            break
                        r, c = np.unravel_index(flat, score.shape)
                        f = reach.origin + g * np.array([c + max(0, -dc), r + max(0, -dr)])
                        if _leg_ok(pb, leg, f) and _leg_ok(pb, leg, f + u):
                            # The same verified pair, read backwards, is a witness for -v.
                            valid[leg, [n, neg[n]]] = True
                            witness[leg, n], witness[leg, neg[n]] = f, f + u
                            witness_yaw[leg, [n, neg[n]]] = yaw
                            break
    used = valid.any(axis=0)
    offsets = cand[used]
    return Workspace(
        offsets=offsets,
        offsets_xy=offsets @ basis.T,
        leg_valid=valid[:, used],
        witness=witness[:, used],
        witness_yaw=witness_yaw[:, used],
        reach=reach,
        lattice_kind=str(lattice.kind),
        pitch=float(lattice.pitch),
        yaws=yaws,
        key=workspace_key(robot, lattice, yaws, spacing),
    )


def workspace_cache_path(key: str, cache_dir: Path | None = None) -> Path:
    """``runs/cache/workspace-<key>.npz`` (or under ``cache_dir``)."""
    return (cache_dir or runs_dir() / "cache") / f"workspace-{key}.npz"


def _save(ws: Workspace, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_sibling(path)
    np.savez_compressed(
        tmp,
        offsets=ws.offsets,
        offsets_xy=ws.offsets_xy,
        leg_valid=ws.leg_valid,
        witness=ws.witness,
        witness_yaw=ws.witness_yaw,
        reach_origin=ws.reach.origin,
        reach_spacing=np.float64(ws.reach.spacing),
        reach_mask=ws.reach.mask,
        meta=np.array(
            json.dumps(
                {"kind": ws.lattice_kind, "pitch": ws.pitch, "yaws": list(ws.yaws), "key": ws.key}
            )
        ),
    )
    tmp.replace(path)  # atomic: a concurrent reader never sees half a file


def _load(path: Path) -> Workspace:
    with np.load(path) as data:  # a file from older code lacks keys: KeyError = cache miss
        meta = json.loads(str(data["meta"]))
        return Workspace(
            offsets=data["offsets"].astype(np.int64),
            offsets_xy=data["offsets_xy"],
            leg_valid=data["leg_valid"].astype(bool),
            witness=data["witness"],
            witness_yaw=data["witness_yaw"],
            reach=ReachRegion(
                origin=data["reach_origin"],
                spacing=float(data["reach_spacing"]),
                mask=data["reach_mask"].astype(bool),
            ),
            lattice_kind=meta["kind"],
            pitch=float(meta["pitch"]),
            yaws=tuple(meta["yaws"]),
            key=meta["key"],
        )


def compute_or_load_workspace(
    robot: Robot,
    lattice: Any,
    yaws: Sequence[float] = (0.0,),
    spacing: float = DEFAULT_SPACING,
    cache_dir: Path | None = None,
) -> Workspace:
    """The workspace for ``robot`` on ``lattice``, from the cache or computed and cached.

    The reach raster does not depend on the lattice, so it is cached on its own
    (``reach-<key>.npz``) and shared by every lattice.
    """
    key = workspace_key(robot, lattice, yaws, spacing)
    path = workspace_cache_path(key, cache_dir)
    if path.is_file():
        with _ignore_bad_cache():
            ws = _load(path)
            if ws.key == key:
                return ws
    reach_path = path.parent / f"reach-{_reach_key(robot, spacing)}.npz"
    reach = None
    if reach_path.is_file():
        with _ignore_bad_cache(), np.load(reach_path) as data:
            reach = ReachRegion(data["origin"], float(data["spacing"]), data["mask"].astype(bool))
    if reach is None:
        reach = sample_reach(robot, spacing)
        reach_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = temp_sibling(reach_path)
        np.savez_compressed(
            tmp, origin=reach.origin, spacing=np.float64(reach.spacing), mask=reach.mask
        )
        tmp.replace(reach_path)
    ws = compute_workspace(robot, lattice, yaws, spacing, reach=reach)
    _save(ws, path)
    return ws


class _ignore_bad_cache:  # noqa: N801 - used like contextlib.suppress
    """Treat an unreadable cache file as a miss (it is then recomputed and overwritten)."""

    def __enter__(self) -> None:
        return None

    def __exit__(self, exc_type: type | None, *_: object) -> bool:
        return exc_type is not None and issubclass(exc_type, (OSError, ValueError, KeyError))


def plot_workspace(
    ws: Workspace, robot: Robot, lattice: Any, path: str | Path | None = None
) -> Path:
    """PNG of each leg's reach region over the lattice (base frame, mm, base at rest).

    The lattice is anchored so that a hole sits under each nominal foot; holes inside the
    region are the ones the leg can hold without moving the base.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    out = (
        Path(path)
        if path is not None
        else (runs_dir() / "workspace" / f"{robot.name}-{ws.lattice_kind}-{ws.pitch:g}.png")
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    basis = _basis(lattice)
    g = ws.reach.spacing
    fig, axes = plt.subplots(2, 2, figsize=(10, 10), sharex=True, sharey=True)
    panel = {0: (0, 1), 1: (1, 1), 2: (1, 0), 3: (0, 0)}  # lf top-right, lb top-left, ...
    for leg, name in enumerate(LEGS):
        ax = axes[panel[leg]]
        pts = ws.reach.points(leg)
        ax.scatter(pts[:, 0], pts[:, 1], s=4, marker="s", color="#bcd7f0", label="reach")
        nominal = robot.nominal_feet[leg]
        ij = _lattice_vectors(lattice, 320.0)
        holes = np.vstack([nominal, nominal + ij @ basis.T])
        cell = np.floor((holes - ws.reach.origin) / g + 0.5).astype(int)
        h, w = ws.reach.mask.shape[1:]
        inb = (cell[:, 0] >= 0) & (cell[:, 0] < w) & (cell[:, 1] >= 0) & (cell[:, 1] < h)
        inside = np.zeros(len(holes), dtype=bool)
        inside[inb] = ws.reach.mask[leg, cell[inb, 1], cell[inb, 0]]
        ax.scatter(holes[~inside, 0], holes[~inside, 1], s=3, color="0.75")
        ax.scatter(holes[inside, 0], holes[inside, 1], s=8, color="#1f5fa0", label="holdable hole")
        hx, hy = robot.base_half_size
        ax.add_patch(Rectangle((-hx, -hy), 2 * hx, 2 * hy, fill=False, color="k"))
        ax.plot(*robot.hips[leg], "k^", ms=6, label="hip")
        ax.plot(*nominal, "rx", ms=9, mew=2, label="nominal foot")
        ax.set_title(f"{name}: {int(inside.sum())} holes, {int(ws.leg_valid[leg].sum())} offsets")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("base x (mm)")
    for ax in axes[:, 0]:
        ax.set_ylabel("base y (mm)")
    axes[0, 1].legend(loc="lower right", fontsize=8)
    fig.suptitle(
        f"{robot.name} workspace on {ws.lattice_kind} lattice, pitch {ws.pitch:g} mm: N = {ws.n}"
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main() -> None:
    """Compute (or load) the reference robot's workspace on the CPR1000 and AP1000 lattices,
    write one PNG per lattice under ``runs/workspace/`` and print N."""
    import time

    from tubeclimb.plate import Lattice  # runtime import: the plate package is optional here
    from tubeclimb.plate.lattice import LatticeKind
    from tubeclimb.robot.model import load_robot

    robot = load_robot()
    kinds: tuple[tuple[LatticeKind, float], ...] = (("square", 27.43), ("triangular", 24.89))
    for kind, pitch in kinds:
        lattice = Lattice(kind, pitch)
        t0 = time.perf_counter()
        ws = compute_or_load_workspace(robot, lattice)
        png = plot_workspace(ws, robot, lattice)
        per_leg = ws.leg_valid.sum(axis=1).tolist()
        print(
            f"{kind} {pitch} mm: N = {ws.n} (per leg {per_leg}), "
            f"{time.perf_counter() - t0:.1f} s, {png}"
        )


if __name__ == "__main__":
    main()
