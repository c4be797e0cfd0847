"""A heavily plugged random task redraws a plugging that leaves no start, instead of failing.

The CI task with 25 % uniform random plugging: its small start region is blocked by about one
plugging in fifty, which used to end training with "no valid start and goal" (the first time
at reset seed 103). Now such a plugging is redrawn from the reset's generator, so the
reset still depends on its seed alone.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml
from gymnasium.utils import seeding

from tubeclimb.config.base import PROJECT_ROOT, ConfigError
from tubeclimb.env import TubeClimbEnv

TINY = yaml.safe_load((PROJECT_ROOT / "envs" / "tasks" / "tiny.yaml").read_text(encoding="utf-8"))
FRACTION = 0.25


def _task(tmp_path: Path, **plugging: object) -> Path:
    data = copy.deepcopy(TINY)
    data["plugging"] = {"fraction": FRACTION, **plugging}
    path = tmp_path / "tiny_plugged.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def plugged_env(tmp_path_factory: pytest.TempPathFactory) -> TubeClimbEnv:
    return TubeClimbEnv(_task(tmp_path_factory.mktemp("plugged")))


def _first_plugging_seed(seed: int) -> int:
    """The plugging seed a reset draws first: the first number of gymnasium's generator."""
    rng, _ = seeding.np_random(seed)
    return int(rng.integers(0, 2**31 - 1))


def test_many_resets_survive_and_some_redraw(plugged_env: TubeClimbEnv) -> None:
    env = plugged_env
    n_holes = env.world.plate.n_holes
    redrawn = []
    for seed in range(300):
        _, info = env.reset(seed=seed)
        episode = info["episode"]
        if episode["plugging_seed"] != _first_plugging_seed(seed):
            redrawn.append(seed)
        plate = env.state["plate"]
        assert plate.n_plugged == round(FRACTION * n_holes)
        feet = np.asarray(episode["feet_ij"])
        assert bool(np.all(plate.is_free(feet)))  # the start stands on free holes
        assert info["action_mask"].any()  # and the first swing can move
    assert 0 < len(redrawn) < 30


def test_redraw_is_deterministic_for_a_seed(plugged_env: TubeClimbEnv, tmp_path: Path) -> None:
    other = TubeClimbEnv(_task(tmp_path), mask_cache=False)  # a second env, own generator
    redrawn = next(
        seed
        for seed in range(300)
        if plugged_env.reset(seed=seed)[1]["episode"]["plugging_seed"] != _first_plugging_seed(seed)
    )
    for seed in (redrawn, 5, redrawn):
        _, a = plugged_env.reset(seed=seed)
        _, b = other.reset(seed=seed)
        assert a["episode"] == b["episode"]
        assert np.array_equal(
            plugged_env.state["plate"].plugged_holes(), other.state["plate"].plugged_holes()
        )


def test_redraws_are_bounded_then_one_line_error(tmp_path: Path) -> None:
    data = copy.deepcopy(TINY)
    data["plugging"] = {"fraction": 0.95, "max_redraws": 2}
    data["start_goal"]["max_tries"] = 50
    path = tmp_path / "hopeless.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    env = TubeClimbEnv(path)
    with pytest.raises(ConfigError) as err:
        env.reset(seed=0)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{path}: plugging.fraction: 0.95")
    assert "3 random pluggings" in msg
