"""Headings in the gait state: a scene turned by a lattice symmetry plays identically.

On a square 40 x 40-hole patch (which the quarter turn about its centre maps onto itself), an
episode and its copy turned by 90 deg give the same observations (base frame), the same masks
(action i = yaw 0's offset i, rotated) and the same rewards when the same actions are played.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.config.task import load_task
from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.gait_env import DEFAULT_TASK
from tubeclimb.env.reference import build_observation
from tubeclimb.geometry import rot
from tubeclimb.robot.headings import rotation_matrix_ij

N = 40


@pytest.fixture(scope="module")
def square_task():
    task, _ = load_task(DEFAULT_TASK)
    outline = task.plate.outline.model_copy(update={"rows": N, "columns": N})
    plate = task.plate.model_copy(update={"outline": outline})
    centre = (N - 1) * 27.43 / 2
    sg = task.start_goal.model_copy(
        update={"start_region": (centre - 80, centre - 80, centre + 80, centre + 80)}
    )
    return task.model_copy(update={"plate": plate, "start_goal": sg, "name": "square40"})


def _turned(spec: EpisodeSpec, k: int, pitch: float) -> EpisodeSpec:
    """``spec`` turned by ``k`` quarter turns about the patch centre (holes onto holes)."""
    m = rotation_matrix_ij("square", k)
    centre_ij = np.array([N - 1, N - 1]) / 2.0
    feet = np.rint((spec.feet_ij - centre_ij) @ m.T + centre_ij).astype(np.int64)
    c = centre_ij * pitch
    r = rot(k * math.pi / 2)
    return EpisodeSpec(
        start_base=(np.asarray(spec.start_base) - c) @ r.T + c,
        feet_ij=feet,
        goal=(np.asarray(spec.goal) - c) @ r.T + c,
        plugging_seed=spec.plugging_seed,
    )


def test_yaw0_observation_unchanged(default_env: TubeClimbEnv) -> None:
    """At yaw 0 the heading entries are (1, 0), the reference observation as before."""
    obs, _ = default_env.reset(seed=3)
    st = default_env.state
    want = build_observation(
        st["base"],
        0.0,
        st["goal"],
        default_env.lattice.to_xy(st["feet_ij"]),
        st["swing"],
        default_env.action_masks(),
        default_env.pitch,
        default_env._bound,
    )
    assert np.array_equal(obs, want)
    assert st["yaw"] == 0.0


@pytest.mark.parametrize("k", [1, 2])
def test_quarter_turns_play_identically(square_task, k: int) -> None:
    env0 = TubeClimbEnv(square_task)
    envk = TubeClimbEnv(square_task)
    pitch = env0.pitch
    rng = np.random.default_rng(k)
    played = 0
    for seed in range(3):
        obs0, _ = env0.reset(seed=seed)
        spec = EpisodeSpec(env0.state["base"], env0.state["feet_ij"], env0.state["goal"])
        obsk, info = envk.reset(
            options={"episode": _turned(spec, k, pitch), "yaw": k * math.pi / 2}
        )
        assert info["yaw"] == pytest.approx(k * math.pi / 2)
        assert envk.n_actions == env0.n_actions
        for _ in range(12):
            assert np.array_equal(env0.action_masks(), envk.action_masks())
            np.testing.assert_allclose(obsk, obs0, atol=1e-4)
            assert obsk[2] == 1.0 and obsk[3] == 0.0
            landable = np.flatnonzero(env0.action_masks())
            a = int(rng.choice(landable))
            obs0, r0, t0, tr0, i0 = env0.step(a)
            obsk, rk, tk, trk, ik = envk.step(a)
            played += 1
            assert (t0, tr0) == (tk, trk)
            assert rk == pytest.approx(r0, abs=1e-6)
            if t0 or tr0:
                assert i0["termination_reason"] == ik["termination_reason"]
                break
    assert played >= 12


def test_set_heading_other_angle(square_task) -> None:
    """At 45 deg the action set is its own (another count); set_heading keeps the stance."""
    env = TubeClimbEnv(square_task)
    env.reset(seed=0)
    n0, base = env.n_actions, env.state["base"]
    env.set_heading(math.pi / 4)
    assert env.heading == math.pi / 4
    assert env.n_actions != n0
    assert env.action_masks().shape == (env.n_actions,)
    assert np.array_equal(env.state["base"], base)
    obs, _ = env.reset(seed=0)  # a reset returns to the task's heading
    assert env.heading == 0.0 and env.n_actions == n0 and obs[2] == 1.0


def test_sixty_degrees_on_triangular_pitch() -> None:
    """Triangular pitch, 60 deg about a central hole on a patch big enough that every hole
    within reach exists in both scenes: the same masks, action i meaning the turned offset."""
    task, _ = load_task(DEFAULT_TASK.parent / "triangular_patch.yaml")
    outline = task.plate.outline.model_copy(update={"rows": 80, "columns": 80})
    plate = task.plate.model_copy(update={"outline": outline})
    sg = task.start_goal.model_copy(update={"start_region": (900.0, 750.0, 1100.0, 950.0)})
    task = task.model_copy(update={"plate": plate, "start_goal": sg, "name": "tri80"})
    env0, env1 = TubeClimbEnv(task), TubeClimbEnv(task)
    lat = env0.lattice
    m = rotation_matrix_ij("triangular", 1)
    r = rot(math.pi / 3)
    for seed in range(6):
        env0.reset(seed=seed)
        st = env0.state
        c_ij = np.rint(lat.to_frac(st["base"])).astype(np.int64)
        c = lat.to_xy(c_ij)
        turned = EpisodeSpec(
            (st["base"] - c) @ r.T + c,
            (st["feet_ij"] - c_ij) @ m.T + c_ij,
            (st["goal"] - c) @ r.T + c,
        )
        obs1, _ = env1.reset(options={"episode": turned, "yaw": math.pi / 3})
        obs0 = env0._obs()
        assert np.array_equal(env0.action_masks(), env1.action_masks())
        np.testing.assert_allclose(obs1, obs0, atol=1e-4)


def test_state_after_a_turn(square_task) -> None:
    """A planned turn of 90 deg, applied to the state: the masks are those of the new heading
    and the stance is the turn's end."""
    from tubeclimb.planners.turn_in_place import plan_turn

    env = TubeClimbEnv(square_task)
    env.reset(seed=1)
    st = env.state
    plan = plan_turn(env.world, st["base"], 0.0, st["feet_ij"], math.pi / 2)
    assert plan.ok, plan.reason
    obs = env.set_heading(plan.yaw, plan.end_base, plan.feet_ij)
    assert obs is not None and obs[2] == 1.0 and obs[3] == 0.0
    assert env.heading == plan.yaw and np.array_equal(env.state["feet_ij"], plan.feet_ij)
    want = env.world.oracle.evaluate(env.world.plate, plan.end_base, plan.feet_ij, 0, st["goal"])
    assert np.array_equal(env.action_masks(), want.action_mask())
