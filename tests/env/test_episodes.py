"""Same seed, same episode; fixed evaluation cases; the memo changes nothing but speed."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.env import EpisodeSpec, TubeClimbEnv
from tubeclimb.geometry import triangle_margin


def _rollout(env: TubeClimbEnv, seed: int, n: int) -> list[tuple]:
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [(obs.copy(), 0.0)]
    for _ in range(n):
        a = int(rng.choice(np.flatnonzero(env.action_masks())))
        obs, r, term, trunc, _ = env.step(a)
        out.append((obs.copy(), r))
        if term or trunc:
            break
    return out


def test_same_seed_same_episode() -> None:
    a, b = TubeClimbEnv("square_patch_plugged"), TubeClimbEnv("square_patch_plugged")
    ra, rb = _rollout(a, 5, 30), _rollout(b, 5, 30)
    assert len(ra) == len(rb)
    for (oa, xa), (ob, xb) in zip(ra, rb, strict=True):
        assert np.array_equal(oa, ob) and xa == xb
    other = _rollout(a, 6, 0)
    assert not np.array_equal(other[0][0], ra[0][0])


def test_per_episode_plugging_is_redrawn_and_respected() -> None:
    env = TubeClimbEnv("square_patch_plugged")
    seeds, counts = set(), set()
    for s in range(4):
        _, info = env.reset(seed=s)
        plate = env.state["plate"]
        seeds.add(info["episode"]["plugging_seed"])
        counts.add(plate.n_plugged)
        assert plate.n_plugged > 0
        assert not np.any(plate.is_plugged(env.state["feet_ij"]))
        table = env.landing_table
        assert not np.any(plate.is_plugged(table.targets_ij[table.mask]))
    assert len(seeds) == 4


def test_evaluation_episodes_are_fixed_and_valid() -> None:
    env = TubeClimbEnv("tiny")
    cases = env.evaluation_episodes()
    assert len(cases) == env.task.evaluation.count
    again = TubeClimbEnv("tiny")  # its own cases, recomputed from the seed
    for x, y in zip(cases, again.evaluation_episodes(), strict=True):
        assert x.same_as(y)
    lo, hi = env.task.start_goal.distance_mm
    for i, case in enumerate(cases):
        obs, info = env.reset(options={"eval_index": i})
        assert np.array_equal(env.state["base"], case.start_base)
        assert info["action_mask"].any()
        # the nominal-centred start is shifted into the first support triangle (rf, rb, lb)
        feet = env.lattice.to_xy(case.feet_ij)
        assert triangle_margin(case.start_base, feet[1:]) >= env.task.stability_threshold_mm
        d = np.linalg.norm(case.goal - case.start_base)
        assert lo - 1e-9 <= d <= hi + 1e-9


def test_explicit_episode_option() -> None:
    env = TubeClimbEnv("tiny")
    case = env.evaluation_episodes()[0]
    spec = EpisodeSpec(case.start_base, case.feet_ij, case.goal + [0.0, 5.0], None)
    _, info = env.reset(options={"episode": spec})
    assert np.allclose(env.state["goal"], case.goal + [0.0, 5.0])
    # the episode is played as given: its start stance, not a drawn one
    assert np.array_equal(env.state["base"], case.start_base)
    assert np.array_equal(env.state["feet_ij"], case.feet_ij)
    assert info["episode"]["goal"] == pytest.approx((case.goal + [0.0, 5.0]).tolist())


def test_memo_gives_identical_tables() -> None:
    cached, plain = TubeClimbEnv("tiny"), TubeClimbEnv("tiny", mask_cache=False)
    assert plain.oracle is not cached.oracle
    for seed in range(3):
        ra, rb = _rollout(cached, seed, 25), _rollout(plain, seed, 25)
        # a second pass of the same episode is served from the memo
        ra2 = _rollout(cached, seed, 25)
        assert len(ra) == len(rb) == len(ra2)
        for (oa, xa), (ob, xb), (oc, xc) in zip(ra, rb, ra2, strict=True):
            assert np.array_equal(oa, ob) and np.array_equal(oa, oc)
            # memo targets are stored relative to the swing foot: equal up to rounding
            assert abs(xa - xb) < 1e-9 and abs(xa - xc) < 1e-9
    assert cached.oracle.hits > 0 and plain.oracle.hits == 0
