"""The config loader turns every user mistake into one line naming the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import Field

from tubeclimb.config import ConfigError, StrictModel, load_model


class Inner(StrictModel):
    pitch: float = Field(gt=0, description="hole pitch, mm")


class Outer(StrictModel):
    name: str
    lattice: Inner


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plate.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_valid_file_loads(tmp_path: Path) -> None:
    cfg = load_model(Outer, write(tmp_path, "name: a\nlattice:\n  pitch: 27.43\n"))
    assert cfg.lattice.pitch == pytest.approx(27.43)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: a\nlattice:\n  pitch: -1\n", "lattice.pitch: Input should be greater than 0"),
        ("name: a\nlattice:\n  pitch: 1\n  pich: 2\n", "lattice.pich: unknown key"),
        ("name: a\n", "lattice: Field required"),
        ("name: [a\n", "malformed YAML"),
        ("- 1\n- 2\n", "top level must be a mapping"),
    ],
)
def test_mistakes_give_one_line_naming_file_and_key(
    tmp_path: Path, text: str, expected: str
) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_model(Outer, path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert expected in message


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="nowhere.yaml: file not found"):
        load_model(Outer, tmp_path / "nowhere.yaml")


class Numbers(StrictModel):
    rate: float = 1.0
    count: int = 1
    pair: tuple[float, float] = (0.0, 0.0)
    widths: list[int] = Field(default_factory=list)
    flag: bool = False
    maybe: float | None = None


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("rate: .inf\n", "rate"),
        ("rate: -.inf\n", "rate"),
        ("rate: .nan\n", "rate"),
        ("pair: [1.0, .nan]\n", "pair.1"),
        ("maybe: .inf\n", "maybe"),
    ],
)
def test_non_finite_numbers_are_rejected(tmp_path: Path, text: str, key: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_model(Numbers, write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message and f": {key}: " in message and "finite" in message


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("rate: true\n", "rate"),
        ("count: false\n", "count"),
        ("pair: [1.0, true]\n", "pair"),
        ("widths: [64, true]\n", "widths"),
        ("maybe: true\n", "maybe"),
    ],
)
def test_a_boolean_is_not_a_number(tmp_path: Path, text: str, key: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_model(Numbers, write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message and f": {key}: a boolean is not a number" in message


def test_booleans_and_numbers_where_declared_still_load(tmp_path: Path) -> None:
    cfg = load_model(Numbers, write(tmp_path, "rate: 1e-3\ncount: 3\nflag: true\nmaybe: 2\n"))
    assert (cfg.rate, cfg.count, cfg.flag, cfg.maybe) == (0.001, 3, True, 2.0)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("name: a\nlattice:\n  pitch: 1\nname: b\n", 4),
        ("name: a\nlattice:\n  pitch: 1\n  pitch: 2\n", 4),
        ("name: a\nlattice: {pitch: 1, pitch: 2}\n", 2),
    ],
)
def test_duplicate_keys_are_rejected(tmp_path: Path, text: str, line: int) -> None:
    with pytest.raises(ConfigError) as info:
        load_model(Outer, write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message and "duplicate key" in message and f"(line {line}," in message


def test_yaml_with_utf8_bom_loads(tmp_path: Path) -> None:
    path = tmp_path / "plate.yaml"
    path.write_bytes(b"\xef\xbb\xbfname: a\nlattice:\n  pitch: 27.43\n")
    assert load_model(Outer, path).name == "a"


@pytest.mark.parametrize(
    "data", [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", b"name: \xff\xfe\n"], ids=["nul", "latin"]
)
def test_binary_file_is_a_one_line_error(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "task.yaml"
    path.write_bytes(data)
    with pytest.raises(ConfigError) as info:
        load_model(Outer, path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: not a")


# ---------------------------------------------------------------- agent configs: one base file
#: The DQN family's shared hyperparameters as every variant file spelled them out (commit
#: 4403661, before the base file), typed here by hand: the expectation the merge must meet.
DQN_FAMILY_BEFORE = {
    "algo": "md3qn",
    "per_leg": True,
    "share_trunk": False,
    "leg_batches": True,
    "learning_rate": 5.0e-4,
    "batch_size": 64,
    "discount": 0.95,
    "epsilon_start": 1.0,
    "epsilon_decay": 0.9997,
    "epsilon_decay_unit": "step",
    "epsilon_min": 0.05,
    "target_update_freq": 1,
    "tau": 0.005,
    "max_steps_per_episode": None,
    "max_episodes": 20000,
    "replay_size": 50000,
    "learning_starts": 1000,
    "train_freq": 1,
    "gradient_steps": 1,
    "max_grad_norm": 10.0,
    "total_timesteps": 80000,
    "n_envs": 1,
    "net_arch": [64, 64],
    "activation": "relu",
    "eval_freq": 4000,
    "checkpoint_freq": 25000,
    "device": "cpu",
}
#: (dueling, double_q, use_masking) of each variant file before the change, by hand.
FLAGS_BEFORE = {
    "md3qn": (True, True, True),
    "d3qn": (True, True, False),
    "dqn": (False, False, False),
    "double_dqn": (False, True, False),
    "dueling_dqn": (True, False, False),
}


@pytest.mark.parametrize("name", sorted(FLAGS_BEFORE))
def test_each_variant_resolves_to_the_config_it_spelled_out_before(name: str) -> None:
    from tubeclimb.config.agent import AGENTS_DIR, load_agent_config, resolve_agent_data

    dueling, double_q, use_masking = FLAGS_BEFORE[name]
    before = {
        **DQN_FAMILY_BEFORE,
        "dueling": dueling,
        "double_q": double_q,
        "use_masking": use_masking,
    }
    merged = resolve_agent_data(AGENTS_DIR / f"{name}.yaml")
    assert "base" not in merged
    # The merged file: the same keys and values, except leg_batches now null (= per_leg).
    assert set(merged) - {"description"} == set(before)
    assert {k: v for k, v in merged.items() if k not in ("description", "leg_batches")} == {
        k: v for k, v in before.items() if k != "leg_batches"
    }
    # The validated config (what config.yml records and training uses): exactly as before.
    dumped = load_agent_config(name).model_dump(mode="json")
    assert {k: dumped[k] for k in before} == before


def test_variant_files_name_only_what_differs() -> None:
    from tubeclimb.config.agent import AGENTS_DIR
    from tubeclimb.config.base import load_yaml

    for name in FLAGS_BEFORE:
        own = load_yaml(AGENTS_DIR / f"{name}.yaml")
        assert set(own) == {"base", "description", "dueling", "double_q", "use_masking"}, name


def test_per_leg_false_alone_is_consistent_and_leg_batches_follows() -> None:
    from tubeclimb.config.agent import load_agent_config

    assert load_agent_config("md3qn", ["per_leg=false"]).leg_batches is False
    assert load_agent_config("md3qn").leg_batches is True
    assert load_agent_config("md3qn", ["leg_batches=false"]).leg_batches is False


def _agent_file(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_file_overrides_its_base_and_bases_chain(tmp_path: Path) -> None:
    from tubeclimb.config.agent import resolve_agent_data

    _agent_file(tmp_path, "root", "algo: md3qn\nlearning_rate: 0.1\nbatch_size: 8\ntau: 0.5\n")
    _agent_file(tmp_path, "mid", "base: root.yaml\nbatch_size: 16\n")
    leaf = _agent_file(tmp_path, "leaf", "base: ./mid.yaml\ntau: 0.25\nmax_episodes: null\n")
    assert resolve_agent_data(leaf) == {
        "algo": "md3qn",
        "learning_rate": 0.1,
        "batch_size": 16,
        "tau": 0.25,
        "max_episodes": None,
    }


@pytest.mark.parametrize(
    ("files", "start", "expected"),
    [
        (
            {"a": "base: b.yaml\n", "b": "base: a.yaml\n"},
            "a",
            "a.yaml: base: cycle of base configs (a.yaml -> b.yaml -> a.yaml)",
        ),
        ({"a": "base: a.yaml\n"}, "a", "a.yaml: base: cycle of base configs (a.yaml -> a.yaml)"),
        ({"a": "base: ./nowhere.yaml\n"}, "a", "a.yaml: base: './nowhere.yaml' not found"),
        ({"a": "base: no_such_base\n"}, "a", "a.yaml: base: 'no_such_base' not found"),
        ({"a": "base: [x]\n"}, "a", "a.yaml: base: must name a base config"),
    ],
)
def test_base_cycles_and_missing_bases_are_one_line_errors_naming_the_file(
    tmp_path: Path, files: dict[str, str], start: str, expected: str
) -> None:
    from tubeclimb.config.agent import load_agent_config

    for name, text in files.items():
        _agent_file(tmp_path, name, text)
    with pytest.raises(ConfigError) as info:
        load_agent_config(tmp_path / f"{start}.yaml")
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(tmp_path)) and expected in message


def test_a_base_is_not_an_agent() -> None:
    from tubeclimb.config.agent import known_agents, load_agent_config

    assert "dqn_family" not in known_agents()
    with pytest.raises(ConfigError, match="dqn_family.yaml: a base config, not an agent"):
        load_agent_config("base/dqn_family")
