"""Every flagged foot-point, when taken, gives stances PyBullet accepts; unflagged ones are
rejected for the reason the table gives (checked by an independent route per reason)."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.env import Reason, TubeClimbEnv
from tubeclimb.env.masks import StanceFeasibility, plan_landing_motions
from tubeclimb.env.support import project_onto_region, snap_inside, support_halfplanes
from tubeclimb.env.swing import swing_links, swing_stances
from tubeclimb.robot.pybullet_check import PyBulletStanceChecker


@pytest.fixture(scope="module")
def pybullet(tiny_env: TubeClimbEnv) -> PyBulletStanceChecker:
    checker = PyBulletStanceChecker(tiny_env.world.robot, tiny_env.world.plate.keepouts)
    yield checker
    checker.close()


def _feet_after(env: TubeClimbEnv, a: int) -> np.ndarray:
    st = env.state
    feet = env.lattice.to_xy(st["feet_ij"])
    feet[st["swing"]] = env.lattice.to_xy(env.landing_table.targets_ij[a])
    return feet


def test_flagged_landings_pass_pybullet(tiny_env: TubeClimbEnv, pybullet) -> None:
    env = tiny_env
    rng = np.random.default_rng(2024)
    env.reset(seed=2024)
    rejected = []
    for step in range(1000):
        mask = env.action_masks()
        a = int(rng.choice(np.flatnonzero(mask)))
        st = env.state
        feet = _feet_after(env, a)
        target = env.landing_table.base_target[a]
        land = pybullet.check(st["base"], env.yaw, feet)
        after = pybullet.check(target, env.yaw, feet)
        if not (land.feasible and after.feasible):
            rejected.append((step, land.reason, after.reason))
        _, _, term, trunc, info = env.step(a)
        assert np.allclose(env.state["base"], target)
        traj = info["base_trajectory"]
        assert np.allclose(traj[0], st["base"]) and np.allclose(traj[-1], target)
        assert np.all(
            np.linalg.norm(np.diff(traj, axis=0), axis=1)
            <= env.world.planner.trajectory_step + 1e-9
        )
        assert info["stability_margin"] >= env.task.stability_threshold_mm - 1e-9
        if term or trunc:
            env.reset(seed=int(rng.integers(1 << 30)))
    assert rejected == []


def _independent_reason(env: TubeClimbEnv, a: int, pybullet) -> bool:
    """Whether an independent check confirms the table's reason for unflagged action ``a``."""
    table = env.landing_table
    st = env.state
    reason = Reason(int(table.reasons[a]))
    target = table.targets_ij[a]
    plate = st["plate"]
    rows, cols = plate.outline.rows, plate.outline.columns
    if reason == Reason.NO_HOLE:  # outside the rows x columns patch (square: row j, column i)
        return not (0 <= target[1] < rows and 0 <= target[0] < cols)
    if reason == Reason.OCCUPIED:
        others = np.delete(st["feet_ij"], st["swing"], axis=0)
        return bool(
            np.any(np.all(others == target, axis=1))
            or np.array_equal(target, st["feet_ij"][st["swing"]])
        )
    feet = _feet_after(env, a)
    if reason in (Reason.OUT_OF_WORKSPACE, Reason.LANDING_INFEASIBLE):
        return not pybullet.check(st["base"], env.yaw, feet).feasible
    if reason == Reason.SWING_COLLIDES:  # a swing sample fails in PyBullet
        held = env.lattice.to_xy(st["feet_ij"])
        k = st["swing"]
        pts = swing_links(env.world.robot, k, st["base"], env.yaw, held[k], feet[k][None])[1]
        stances = swing_stances(held, k, pts)[0]
        return not all(pybullet.check(st["base"], env.yaw, f).feasible for f in stances)
    nxt = (st["swing"] + 1) % 4
    support = np.delete(feet, nxt, axis=0)[None]
    oracle = env.oracle
    centre = feet.mean(axis=0)[None] - oracle.nominal_offset
    normals, offsets = support_halfplanes(
        support, env.yaw, oracle.rect_margin, oracle.threshold, centre, oracle.max_offset
    )
    if reason == Reason.NO_STABLE_REGION:  # a dense grid over the rectangle finds no point
        lo, hi = support[0].min(axis=0), support[0].max(axis=0)
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 200), np.linspace(lo[1], hi[1], 200))
        pts = np.stack([gx.ravel(), gy.ravel()], axis=-1)
        return not np.any(np.all(pts @ normals[0].T <= offsets[0] + 1e-9, axis=1))
    if reason == Reason.NO_BASE_MOTION:  # the analytic checker (no tables) finds no motion
        dest, _ = oracle.destination(st["base"], st["goal"], st["feet_ij"][st["swing"]])
        des, region_ok = project_onto_region(dest, normals, offsets)
        des = snap_inside(des, normals, offsets, oracle.basis, oracle.subdivisions)
        exact = StanceFeasibility(env.world.checker, env.yaw)
        plan = plan_landing_motions(
            env.world.planner,
            st["base"],
            env.yaw,
            support,
            des,
            normals,
            offsets,
            lambda pts, idx: exact.legs_ok(pts, feet[None][idx]),
        )
        return bool(region_ok[0]) and not plan.ok[0]
    raise AssertionError(f"unexpected reason {reason!r}")


def test_unflagged_are_rejected_for_their_reason(tiny_env: TubeClimbEnv, pybullet) -> None:
    env = tiny_env
    rng = np.random.default_rng(77)
    env.reset(seed=77)
    seen: dict[Reason, list[bool]] = {}
    for _ in range(120):
        table = env.landing_table
        for reason in Reason:
            if reason == Reason.LANDABLE:
                continue
            pool = np.flatnonzero(table.reasons == reason)
            if len(pool) and len(seen.get(reason, [])) < 25:
                a = int(rng.choice(pool))
                seen.setdefault(reason, []).append(_independent_reason(env, a, pybullet))
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(env.action_masks()))))
        if term or trunc:
            env.reset(seed=int(rng.integers(1 << 30)))
    assert {
        Reason.OUT_OF_WORKSPACE,
        Reason.NO_HOLE,
        Reason.OCCUPIED,
        Reason.LANDING_INFEASIBLE,
        Reason.NO_BASE_MOTION,
    } <= set(seen), set(seen)
    for reason, results in seen.items():
        # The analytic model is conservative by design (0.5 mm / 0.002 rad margins), so PyBullet
        # may accept a stance very close to a limit that the mask rejects: allow 1 in 25.
        slack = 1 if reason in (Reason.LANDING_INFEASIBLE, Reason.OUT_OF_WORKSPACE) else 0
        assert results.count(False) <= slack, (reason, results)
