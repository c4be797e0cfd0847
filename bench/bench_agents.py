"""Agent benchmark: training steps/s of MD3QN against vanilla SB3 DQN, same env, same settings.

Both learn with ``agents/md3qn.yaml``'s settings (batch, one gradient step per env step, Polyak
target update every step, same replay size and network widths) from a short warm-up on; only
the algorithm differs. Two environments:

- ``task``: the default task itself, what ``make train`` runs (the env's cost included);
- ``replay``: transitions recorded from that task and played back whatever the action, with the
  same observation and action sizes: the env costs ~nothing, so the ratio is the algorithms'.

``md3qn_shared`` (one network instead of four per-leg ones) shows what the per-leg networks
cost. Every model is built and warmed up once, then timed in short chunks of ``learn`` calls,
the models of one environment taking turns (order rotated each round), so a change of machine
load hits all of them alike; figures are medians over the rounds. Two ratios are given: of the
medians, and the median of the per-round ratios (adjacent chunks). When the default ``make
train`` run folder exists, the wall-clock time it needed to reach 95 % evaluation success is
reported too.

    python bench/bench_agents.py     # writes runs/bench/agents.json, prints a table (< 60 s)
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from common import write_report  # noqa: E402
from stable_baselines3 import DQN  # noqa: E402

from tubeclimb.agents import MD3QN  # noqa: E402
from tubeclimb.config.agent import DQNFamilyConfig, load_agent_config  # noqa: E402
from tubeclimb.config.base import runs_dir  # noqa: E402
from tubeclimb.env import SWING_ONEHOT, TubeClimbEnv  # noqa: E402

ROUNDS = 7
WARMUP = 100  # env steps before timing (warm-up actions, first gradient steps)
TASK_STEPS = 60  # timed steps per chunk on the task
REPLAY_STEPS = 80  # timed steps per chunk on the replayed env
RECORDED = 1000  # transitions recorded for the replayed env
SUCCESS_TARGET = 0.95


class ReplayedEnv(gym.Env):
    """Plays recorded transitions in order, ignoring the action: each step returns the recorded
    next state (the terminal one at an episode end, as the task does), reward, end and mask."""

    def __init__(self, record: dict[str, np.ndarray], spaces: tuple[gym.Space, gym.Space]) -> None:
        self.observation_space, self.action_space = spaces
        self.record = record
        self.i = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        super().reset(seed=seed)
        return self.record["obs"][self.i], {"action_mask": self.record["mask"][self.i]}

    def step(self, action: Any) -> tuple:
        i, rec = self.i, self.record
        self.i = (i + 1) % len(rec["obs"])
        info = {"action_mask": rec["next_mask"][i]}
        return rec["next_obs"][i], float(rec["reward"][i]), bool(rec["done"][i]), False, info

    def action_masks(self) -> np.ndarray:
        return self.record["mask"][self.i]


def record_task(n: int) -> tuple[dict[str, np.ndarray], tuple[gym.Space, gym.Space]]:
    """Random masked transitions of the default task."""
    env = TubeClimbEnv()
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=0)
    keys = ("obs", "mask", "next_obs", "next_mask", "reward", "done")
    rows: dict[str, list[Any]] = {key: [] for key in keys}
    for _ in range(n):
        rows["obs"].append(obs)
        rows["mask"].append(info["action_mask"])
        obs, reward, terminated, truncated, info = env.step(
            rng.choice(np.flatnonzero(info["action_mask"]))
        )
        rows["next_obs"].append(obs)
        rows["next_mask"].append(info["action_mask"])
        rows["reward"].append(reward)
        rows["done"].append(terminated or truncated)
        if terminated or truncated:
            obs, info = env.reset()
    record = {k: np.asarray(v) for k, v in rows.items()}
    return record, (env.observation_space, env.action_space)


def settings(cfg: DQNFamilyConfig) -> dict[str, Any]:
    """The SB3 arguments both algorithms share; a constant epsilon of epsilon_min for both."""
    kwargs = cfg.sb3_kwargs()  # the paper's names already mapped to SB3's
    common = (
        "learning_rate",
        "batch_size",
        "gamma",
        "train_freq",
        "gradient_steps",
        "target_update_interval",
        "tau",
    )
    return {
        **{key: kwargs[key] for key in common},
        "buffer_size": 5000,
        "learning_starts": min(cfg.batch_size, WARMUP),
        "exploration_initial_eps": cfg.epsilon_min,
        "exploration_final_eps": cfg.epsilon_min,
        # MD3QN's policy default, given to SB3's DQN too (SB3 would loop over tensors).
        "policy_kwargs": {"net_arch": list(cfg.net_arch), "optimizer_kwargs": {"fused": True}},
        "device": "cpu",
        "seed": 0,
    }


def chunk_rate(model: Any, steps: int) -> float:
    """Training steps/s of one ``learn`` chunk continuing where the model stopped."""
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def timed_rounds(models: dict[str, Any], steps: int) -> dict[str, list[float]]:
    """Steps/s of every model in ``ROUNDS`` rounds of one chunk each, taking turns."""
    for model in models.values():
        model.learn(WARMUP)
    names = list(models)
    rates: dict[str, list[float]] = {name: [] for name in names}
    for r in range(ROUNDS):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            rates[name].append(chunk_rate(models[name], steps))
    return rates


def time_to_success(run: Path) -> dict[str, Any]:
    """Wall-clock seconds and steps of the first evaluation reaching SUCCESS_TARGET."""
    npz, monitor = run / "evaluations.npz", run / "0.monitor.csv"
    if not npz.is_file() or not monitor.is_file():
        return {}
    with np.load(npz) as data:
        hits = (
            np.flatnonzero(data["success_rate"] >= SUCCESS_TARGET) if "success_rate" in data else []
        )
        if not len(hits):
            return {"make_train_best_success": float(np.max(data.get("success_rate", [np.nan])))}
        step = int(data["timesteps"][hits[0]])
    lengths, times = np.loadtxt(monitor, delimiter=",", skiprows=2, usecols=(1, 2), ndmin=2).T
    reached = np.searchsorted(np.cumsum(lengths), step)
    seconds = float(times[min(reached, len(times) - 1)])
    return {"make_train_steps_to_95pct": step, "make_train_seconds_to_95pct": seconds}


def main() -> dict[str, Any]:
    th.set_num_threads(1)
    begin = time.perf_counter()
    cfg = load_agent_config("md3qn")
    assert isinstance(cfg, DQNFamilyConfig)
    shared = settings(cfg)
    record, spaces = record_task(RECORDED)
    slice_ = (SWING_ONEHOT.start, SWING_ONEHOT.stop)
    models = {
        "sb3_dqn": lambda env: DQN("MlpPolicy", env, **shared),
        "md3qn": lambda env: MD3QN("MlpPolicy", env, swing_slice=slice_, **shared),
        "md3qn_shared": lambda env: MD3QN("MlpPolicy", env, per_leg=False, **shared),
    }
    envs = {
        "task": (lambda: TubeClimbEnv(), TASK_STEPS),
        "replay": (lambda: ReplayedEnv(record, spaces), REPLAY_STEPS),
    }
    results: dict[str, Any] = {}
    for env_name, (make_env, steps) in envs.items():
        chosen = [m for m in models if env_name == "replay" or m != "md3qn_shared"]
        rates = timed_rounds({m: models[m](make_env()) for m in chosen}, steps)
        for name, samples in rates.items():
            results[f"{env_name}_{name}_steps_per_s"] = statistics.median(samples)
        base = results[f"{env_name}_sb3_dqn_steps_per_s"]
        for name in chosen[1:]:
            rate = results[f"{env_name}_{name}_steps_per_s"]
            results[f"{env_name}_ratio_{name}_vs_dqn"] = rate / base
            paired = [a / b for a, b in zip(rates[name], rates["sb3_dqn"], strict=True)]
            results[f"{env_name}_paired_ratio_{name}_vs_dqn"] = statistics.median(paired)
    results["target_ratio"] = 0.8
    results["n_actions"] = int(spaces[1].n)
    results["rounds"] = ROUNDS
    results.update(time_to_success(runs_dir() / "md3qn" / "square_patch_0"))
    results["bench_seconds"] = time.perf_counter() - begin
    write_report("agents", results)
    return results


if __name__ == "__main__":
    main()
