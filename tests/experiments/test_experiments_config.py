"""Agent configs: every shipped file loads, the mapping to SB3 names, --set validation."""

from __future__ import annotations

import inspect

import pytest
from sb3_contrib import MaskablePPO

from tubeclimb.agents import MD3QN, VARIANTS
from tubeclimb.config.agent import (
    DQNFamilyConfig,
    MaskablePPOConfig,
    known_agents,
    load_agent_config,
)
from tubeclimb.config.base import ConfigError


def test_every_variant_has_a_config_with_its_flags() -> None:
    assert set(known_agents()) == {*VARIANTS, "maskable_ppo"}
    for name, flags in VARIANTS.items():
        cfg = load_agent_config(name)
        assert isinstance(cfg, DQNFamilyConfig)
        assert {k: getattr(cfg, k) for k in flags} == flags, name
    assert isinstance(load_agent_config("maskable_ppo"), MaskablePPOConfig)


def test_sb3_kwargs_are_constructor_arguments_and_masking_follows_the_flag() -> None:
    for name, algo in [*((n, MD3QN) for n in VARIANTS), ("maskable_ppo", MaskablePPO)]:
        cfg = load_agent_config(name)
        accepted = set(inspect.signature(algo.__init__).parameters)
        assert set(cfg.sb3_kwargs()) <= accepted, name
        # run settings are not algorithm arguments (they configure envs, callbacks, networks)
        assert not {"total_timesteps", "net_arch", "n_envs", "eval_freq"} & set(cfg.sb3_kwargs())
        expected = VARIANTS[name]["use_masking"] if name in VARIANTS else True
        assert cfg.uses_masking is expected, name


def test_dqn_family_shares_hyperparameters_except_flags() -> None:
    dumps = [load_agent_config(n).model_dump() for n in VARIANTS]
    ignore = {"dueling", "double_q", "use_masking", "description"}
    reference = {k: v for k, v in dumps[0].items() if k not in ignore}
    assert all({k: v for k, v in d.items() if k not in ignore} == reference for d in dumps)


def test_paper_names_map_to_sb3_arguments() -> None:
    cfg = load_agent_config(
        "md3qn",
        [
            "discount=0.9",
            "replay_size=1234",
            "target_update_freq=7",
            "epsilon_min=0.02",
            "epsilon_start=0.8",
            "epsilon_decay=0.99",
            "learning_starts=null",
            "batch_size=16",
        ],
    )
    kwargs = cfg.sb3_kwargs()
    assert kwargs["gamma"] == 0.9
    assert kwargs["buffer_size"] == 1234
    assert kwargs["target_update_interval"] == 7
    assert kwargs["exploration_final_eps"] == 0.02
    assert kwargs["exploration_initial_eps"] == 0.8
    assert kwargs["exploration_decay"] == 0.99
    assert kwargs["learning_starts"] == 16  # Algorithm 2: learn once the pool holds a batch


def test_overrides_parse_yaml_values() -> None:
    cfg = load_agent_config(
        "md3qn", ["net_arch=[32, 16]", "use_masking=false", "learning_rate=1e-3"]
    )
    assert cfg.net_arch == [32, 16] and cfg.use_masking is False and cfg.learning_rate == 1e-3


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("lr=0.1", "--set lr: unknown key"),
        ("batch_size=-1", "batch_size: Input should be greater than 0"),
        ("tau", "expected key=value"),
        ("epsilon_decay_unit=hour", "epsilon_decay_unit"),
    ],
)
def test_bad_overrides_are_one_line_errors(override: str, expected: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_agent_config("md3qn", [override])
    message = str(info.value)
    assert expected in message and "\n" not in message


def test_unknown_key_error_lists_allowed_keys() -> None:
    with pytest.raises(ConfigError, match="allowed: .*learning_rate.*tau"):
        load_agent_config("md3qn", ["taux=1"])


def test_unknown_agent_lists_known_ones() -> None:
    with pytest.raises(ConfigError, match="known agents: .*md3qn"):
        load_agent_config("md4qn")


@pytest.mark.parametrize("timesteps", [0, -5])
def test_non_positive_timesteps_is_a_one_line_error_before_any_run_folder(
    tmp_path, capsys, monkeypatch, timesteps: int
) -> None:
    from tubeclimb.cli import main

    monkeypatch.setenv("TUBECLIMB_RUNS", str(tmp_path))
    status = main(["train", "--agent", "md3qn", "--env", "tiny", "--timesteps", str(timesteps)])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert err == (
        f"tubeclimb: error: --timesteps: total_timesteps: Input should be greater than 0 "
        f"(got {timesteps})"
    )
    assert not any(tmp_path.iterdir())
