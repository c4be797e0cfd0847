"""The compiled route and the numpy reference route, chosen once per task by ``compiled_masks``,
play the same episodes: the same starts, observations, rewards and endings."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.compiled.oracle import CompiledLandingOracle
from tubeclimb.env.compiled.sampler import CompiledEpisodeSampler
from tubeclimb.env.episodes import EpisodeSampler
from tubeclimb.env.gait_env import load_env_task
from tubeclimb.env.masks import LandingOracle


@pytest.mark.parametrize("task", ["tiny", "square_patch", "cpr1000_hot_legs"])
def test_both_routes_play_the_same_episodes(task: str) -> None:
    config, _, _ = load_env_task(task)
    compiled = TubeClimbEnv(task)
    reference = TubeClimbEnv(config.model_copy(update={"compiled_masks": False}))
    assert isinstance(compiled.oracle, CompiledLandingOracle)
    assert isinstance(compiled.world.sampler, CompiledEpisodeSampler)
    assert type(reference.oracle) is LandingOracle
    assert type(reference.world.sampler) is EpisodeSampler
    rng = np.random.default_rng(0)
    seed, episodes = 3, 0
    for _ in range(120):
        if seed is not None:
            (obs_c, info_c), (obs_r, info_r) = (
                env.reset(seed=seed) for env in (compiled, reference)
            )
            assert info_c["episode"] == info_r["episode"]
            np.testing.assert_allclose(obs_c, obs_r, rtol=0, atol=1e-6)
            seed = None
        action = int(rng.choice(np.flatnonzero(compiled.action_masks())))
        obs_c, rew_c, term_c, trunc_c, info_c = compiled.step(action)
        obs_r, rew_r, term_r, trunc_r, info_r = reference.step(action)
        np.testing.assert_allclose(obs_c, obs_r, rtol=0, atol=1e-6)
        assert rew_c == pytest.approx(rew_r, rel=0, abs=1e-9)
        assert (term_c, trunc_c) == (term_r, trunc_r)
        if term_c or trunc_c:
            assert info_c["termination_reason"] == info_r["termination_reason"]
            seed, episodes = int(rng.integers(1 << 20)), episodes + 1
    assert episodes >= 3
