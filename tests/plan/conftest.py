"""Shared plan fixtures: one clean motion played in the tiny task's environment.

The clean motion is the greedy search planner (no training needed) walking 200 mm along +x
on the CI plate, replayed through the environment; the broken plans of the tests are hand-made
variations of its stances or of its JSON.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.search_model import SearchModel
from tubeclimb.mission.builder import PlanBuilder, Stance
from tubeclimb.mission.io import plan_text
from tubeclimb.mission.play import env_builder, play_episode
from tubeclimb.mission.schema import Plan
from tubeclimb.planners.search import greedy_plan


@pytest.fixture(scope="session")
def plan_env() -> TubeClimbEnv:
    return TubeClimbEnv("tiny")


@pytest.fixture(scope="session")
def clean_stances(plan_env: TubeClimbEnv) -> list[Stance]:
    first = plan_env.evaluation_episodes()[0]
    spec = EpisodeSpec(first.start_base, first.feet_ij, first.start_base + np.array([200.0, 0.0]))
    # The goal lies beyond what the CI plate's edge lets the base reach: the walk stops there
    # ("stuck"), and its stances up to then are a clean motion all the same.
    plan_env.reset(options={"episode": spec})
    actions = iter(greedy_plan(SearchModel(plan_env, spec)).actions)
    stances, _ = play_episode(plan_env, lambda env, obs: next(actions), {"episode": spec})
    assert len(stances) >= 6, "the scripted walk should make several foot moves"
    return stances


@pytest.fixture(scope="session")
def builder(plan_env: TubeClimbEnv, clean_stances: list[Stance]) -> PlanBuilder:
    return env_builder(plan_env)


@pytest.fixture(scope="session")
def clean_plan(builder: PlanBuilder, clean_stances: list[Stance]) -> Plan:
    return builder.build(clean_stances)


@pytest.fixture()
def clean_dict(clean_plan: Plan) -> dict[str, Any]:
    """A fresh, editable JSON copy of the clean plan."""
    return json.loads(plan_text(clean_plan))
