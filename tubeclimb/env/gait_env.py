"""TubeClimbEnv: the gait-planning MDP of the paper's section 4.4 as a gymnasium environment.

One step is one foot move. The swing leg cycles lf, rf, rb, lb. Action ``a`` puts the swing
foot in hole ``foot + offsets[a]`` (``Workspace.offsets``, N actions). The base stays still
while the foot swings (the landing stance must be feasible there); after landing the base moves
to the planned target (:mod:`tubeclimb.env.masks`), along a straight trajectory whose samples are
all feasible, so that the next support triangle holds it with margin >= threshold.

- Observation: see :mod:`tubeclimb.env.observation` (``SWING_ONEHOT``, ``MASK_SLICE``).
- ``action_masks()`` gives the landability flags; every ``reset``/``step`` info carries the mask
  of the resulting state as ``info["action_mask"]``.
- Reward: :mod:`tubeclimb.env.reward`. Termination:
  success (base within ``success_tolerance_mm`` of the goal), failure by oscillation
  (:mod:`tubeclimb.env.termination`), failure "stuck" (the next swing leg has no landable
  action), failure "invalid_action" (an unmasked agent chose a non-landable foot-point: the
  state does not change, the reward is ``-invalid_action_penalty`` and the episode ends);
  truncation after ``max_steps`` moves.
- Metrics: :mod:`tubeclimb.env.metrics`, per step in ``info`` and ``info["episode_metrics"]``
  at the end of an episode.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from tubeclimb.config.base import PROJECT_ROOT
from tubeclimb.config.task import TaskConfig, load_task
from tubeclimb.env.compiled.step import (
    N_NUMBERS,
    build_observation_nb,
    split_trajectory,
    step_geometry_nb,
)
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.masks import LandingTable
from tubeclimb.env.metrics import EpisodeMetrics
from tubeclimb.env.observation import SWING_ONEHOT, observation_space
from tubeclimb.env.reasons import Reason
from tubeclimb.env.reward import RewardTerms, step_reward
from tubeclimb.env.termination import OscillationMonitor
from tubeclimb.env.world import World, build_world
from tubeclimb.robot.headings import heading_entries

#: The default task: the CPR1000-like square training patch.
DEFAULT_TASK = PROJECT_ROOT / "envs" / "tasks" / "square_patch.yaml"

SUCCESS = "success"
STUCK = "stuck"
INVALID = "invalid_action"
TRUNCATED = "max_steps"


def load_env_task(config: str | Path | TaskConfig | None) -> tuple[TaskConfig, Path, str]:
    """A task from a path, a task name (``envs/tasks/<name>.yaml``) or a model.

    Returns the task, the folder its relative paths resolve against, and the name of its source
    (the file, or ``task <name>``) for one-line errors.
    """
    if isinstance(config, TaskConfig):
        return config, PROJECT_ROOT, f"task {config.name}"
    path = DEFAULT_TASK if config is None else Path(config)
    if path.suffix not in (".yaml", ".yml") and not path.exists():
        path = PROJECT_ROOT / "envs" / "tasks" / f"{config}.yaml"
    task, base_dir = load_task(path)
    return task, base_dir, str(path)


class TubeClimbEnv(gym.Env[NDArray[np.float32], np.int64]):
    """Free-gait foot-point selection on a tube sheet (mm, rad; see the module docstring).

    ``config``: task YAML path, task name or :class:`TaskConfig`. ``verify_with_pybullet`` and
    ``mask_cache`` override the task's settings.
    """

    metadata = {"render_modes": ["rgb_array", "pybullet"], "render_fps": 4}
    #: ``(start, stop)`` of the swing-leg one-hot in the observation. Declared so that agents
    #: (MD3QN's ``per_leg=None``) turn per-leg networks on only for envs that say they carry
    #: one, never on the guess that some [0, 1]-bounded entries are a one-hot.
    swing_onehot_slice: tuple[int, int] = (SWING_ONEHOT.start, SWING_ONEHOT.stop)
    #: gymnasium's ``Env`` types it by the observation type only; here it is always a Box.
    observation_space: spaces.Box  # type: ignore[assignment]

    def __init__(
        self,
        config: str | Path | TaskConfig | None = None,
        render_mode: str | None = None,
        verify_with_pybullet: bool | None = None,
        mask_cache: bool | None = None,
    ) -> None:
        task, base_dir, source = load_env_task(config)
        updates: dict[str, Any] = {}
        if verify_with_pybullet is not None:
            updates["verify_with_pybullet"] = verify_with_pybullet
        if mask_cache is not None:
            updates["mask_cache"] = mask_cache
        if updates:
            task = task.model_copy(update=updates)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.task = task
        self.render_mode = render_mode
        self.world: World = build_world(task, base_dir)
        #: Names the task in one-line errors (the file, or ``task <name>``).
        self.task_source = source
        #: The world of the task's own heading; ``self.world`` follows the current heading.
        self.task_world: World = self.world
        self.lattice = self.world.plate.lattice
        self.pitch = float(self.lattice.pitch)
        x0, y0, x1, y1 = self.world.plate.bounds
        self._bound = float(np.hypot(x1 - x0, y1 - y0) / self.pitch + 30.0)
        self._use_world(self.world)
        self._stable_margin = (
            task.stable_margin_mm
            if task.stable_margin_mm is not None
            else task.stability_threshold_mm
        )
        self._monitor = OscillationMonitor(task.termination)
        self._support_legs = [[leg for leg in range(4) if leg != k] for k in range(4)]
        #: The step's numbers (:mod:`tubeclimb.env.compiled.step`), reused from step to step.
        self._numbers = np.empty(N_NUMBERS)
        self._table: LandingTable | None = None
        self._last_start: tuple[EpisodeSpec, Any, LandingTable] | None = None
        #: The task's evaluation cases, computed on first use (per environment: the world is
        #: shared and frozen).
        self._eval: list[EpisodeSpec] | None = None
        self._plate: Any = self.world.plate

    # ------------------------------------------------------------------ headings
    def _use_world(self, world: World) -> None:
        """Take the heading-dependent parts (oracle, action set, frame) from ``world``."""
        self.world = world
        self.oracle = world.oracle
        self.yaw = float(world.task.base_yaw_rad)
        self.n_actions = self.oracle.n_actions
        self.action_space = spaces.Discrete(self.n_actions)
        self.observation_space = observation_space(self.n_actions, self._bound)
        # Constant per heading: each leg's valid offsets (for d_max).
        offsets_xy, valid = self.oracle.offsets_xy, self.oracle.leg_valid
        self._leg_offsets = [np.ascontiguousarray(offsets_xy[valid[k]]) for k in range(4)]
        self._cos_yaw, self._sin_yaw = math.cos(self.yaw), math.sin(self.yaw)
        #: The observation's heading entries (the yaw modulo the lattice symmetry).
        self._heading_cs = heading_entries(self.lattice.kind, self.yaw)

    def set_heading(
        self,
        yaw: float,
        base: NDArray[np.float64] | None = None,
        feet_ij: NDArray[np.int64] | None = None,
    ) -> NDArray[np.float32] | None:
        """Turn the gait state to base yaw ``yaw`` (rad); returns the new observation.

        Used after a turn in place (:mod:`tubeclimb.planners.turn_in_place`): ``base`` (mm) and
        ``feet_ij`` are the stance the turn ended in (default: unchanged); the swing leg and the
        goal stay. At a symmetry angle of the lattice the action count stays and action ``i``
        is the same base-frame move; at other headings the action set is that heading's own
        (``n_actions`` and the spaces change: a policy trained for another count cannot be
        used there). Metrics are distances, the same at every heading.
        """
        yaw = float(yaw)
        if yaw != self.yaw:
            self._use_world(self.task_world.at_heading(yaw))
            self._last_start = None
        if base is not None:
            self._base = np.array(base, dtype=np.float64)
        if feet_ij is not None:
            self._feet = np.array(feet_ij, dtype=np.int64).reshape(4, 2)
            self._feet_xy = self.lattice.to_xy(self._feet)
        if self._table is None:
            return None
        self._table = self._evaluate()
        return self._obs()

    @property
    def heading(self) -> float:
        """The base yaw of the current state, rad."""
        return self.yaw

    # ------------------------------------------------------------------ public helpers
    def evaluation_episodes(self) -> list[EpisodeSpec]:
        """The task's fixed evaluation cases (``reset(options={"eval_index": i})`` plays one)."""
        if self._eval is None:
            self._eval = self.world.sampler.evaluation_episodes(self._start_ok, self.task_source)
        return self._eval

    def action_masks(self) -> NDArray[np.bool_]:
        """Landability flags of the current state (sb3-contrib's MaskablePPO convention)."""
        assert self._table is not None, "call reset() first"
        return self._table.action_mask()

    @property
    def landing_table(self) -> LandingTable:
        """The full landability table of the current state (reasons, targets)."""
        assert self._table is not None, "call reset() first"
        return self._table

    @property
    def state(self) -> dict[str, Any]:
        """Copies of the state: base (mm), feet ij, swing leg, goal (mm), plate."""
        return {
            "base": self._base.copy(),
            "feet_ij": self._feet.copy(),
            "swing": self._swing,
            "goal": self._goal.copy(),
            "plate": self._plate,
            "yaw": self.yaw,
        }

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode: drawn from the task, or ``options["episode"]`` / ``["eval_index"]``."""
        super().reset(seed=seed)
        options = options or {}
        # The heading is part of the state: ``options["yaw"]`` starts at another base yaw
        # (its own evaluation cases and draws), otherwise at the task's.
        world = self.task_world.at_heading(float(options.get("yaw", self.task.base_yaw_rad)))
        if world is not self.world:
            self._use_world(world)
            self._eval = None
            self._last_start = None
        if "eval_index" in options:
            spec = self.evaluation_episodes()[int(options["eval_index"])]
            plate = self.world.plate_for(spec.plugging_seed)
        elif "episode" in options:
            spec = options["episode"]
            plate = self.world.plate_for(spec.plugging_seed)
        else:
            spec, plate = self.world.sampler.sample(
                self.np_random, self._start_ok, self.task_source
            )
        self._plate = plate
        self._base = np.array(spec.start_base, dtype=np.float64)
        self._feet = np.array(spec.feet_ij, dtype=np.int64)
        self._feet_xy = self.lattice.to_xy(self._feet)
        self._goal = np.array(spec.goal, dtype=np.float64)
        self._start = self._base.copy()
        line = self._goal - self._start
        norm = float(np.hypot(*line))
        self._line_dir = line / norm if norm > 0 else np.array([np.cos(self.yaw), np.sin(self.yaw)])
        self._swing = int(spec.swing)
        self._steps = 0
        self._done = False
        self._trace = [self._base.copy()]
        self._monitor.reset(norm)
        self._metrics = EpisodeMetrics(self._start, self._goal, self._stable_margin)
        last = self._last_start
        if last is not None and last[0] is spec and last[1] is plate:
            self._table = last[2]  # computed by the start test a moment ago
        else:
            self._table = self._evaluate()
        self._last_start = None
        info = {
            "action_mask": self._table.action_mask(),
            "swing_leg": self._swing,
            "episode": spec.as_dict(),
            "distance_to_goal": norm,
            "yaw": self.yaw,
        }
        return self._obs(), info

    def step(
        self, action: int | np.integer
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Move the swing foot to foot-point ``action`` (see the module docstring)."""
        table = self._table
        assert table is not None, "call reset() first"
        a = int(action)
        if not (0 <= a < self.n_actions) or not table.mask[a]:
            return self._invalid(a)
        task = self.task
        k = self._swing
        nxt = (k + 1) % 4
        new_ij = table.target_ij(a)
        target = table.base_target[a].copy()
        numbers = self._numbers
        feet_new = self._feet_xy.copy()  # updated for the move below
        trajectory, deviations = split_trajectory(
            step_geometry_nb(
                self._base,
                self._goal,
                self._line_dir,
                self._start,
                feet_new,
                k,
                new_ij,
                self.oracle.basis,
                target,
                self._leg_offsets[k],
                self.world.planner.trajectory_step,
                numbers,
            )
        )
        progress, d_max, margin, l_cb, l_cl, dist, stride = numbers.tolist()
        info: dict[str, Any] = {}
        if task.verify_with_pybullet:
            info["pybullet"] = self._verify(feet_new, target)

        old_ij = self._feet[k].copy()
        self._feet[k] = new_ij
        self._feet_xy = feet_new
        self._base = target
        self._swing = nxt
        self._steps += 1
        self._trace.append(target)
        terms = step_reward(task.reward, self.pitch, progress, d_max, l_cb, l_cl)

        reason: str | None = None
        terminal = 0.0
        if dist <= task.termination.success_tolerance_mm:
            reason = SUCCESS
            terminal = task.reward.success_reward
        else:
            reason = self._monitor.update(k, old_ij, new_ij, dist)
        self._table = self._evaluate()
        if reason is None and self._table.n_landable == 0:
            reason = STUCK
        if reason is not None and reason != SUCCESS:
            terminal = -task.reward.failure_penalty
        terms = terms.with_terminal(terminal)
        reward = terms.total
        self._metrics.record_step(stride, margin, trajectory, reward, deviations)
        if task.verify_with_pybullet and not all(info["pybullet"]["ok"]):
            self._metrics.pybullet_rejections += 1
        terminated = reason is not None
        truncated = not terminated and self._steps >= task.termination.max_steps
        info.update(
            {
                "action_mask": self._table.action_mask(),
                "swing_leg": nxt,
                "stride_length": stride,
                "stability_margin": margin,
                "stable": margin >= self._stable_margin,
                # (x, y) pairs, mm: a tuple, not an array, because its length varies from step to
                # step and gymnasium's vector envs stack array infos into one fixed-shape array.
                "base_trajectory": tuple(map(tuple, trajectory.tolist())),
                "reward_terms": terms.as_dict(),
                "distance_to_goal": dist,
            }
        )
        if terminated or truncated:
            self._finish(info, TRUNCATED if reason is None else reason)  # terminated: a reason
        return self._obs(), float(reward), terminated, truncated, info

    def render(self) -> NDArray[np.uint8] | None:
        """``rgb_array``: the matplotlib top view; ``pybullet``: the PyBullet camera view."""
        if self.render_mode is None:
            return None
        from tubeclimb.env.render import pybullet_view, top_view

        scene = self.scene()
        if self.render_mode == "pybullet":
            return pybullet_view(scene)
        return top_view(scene)

    def scene(self) -> Any:
        """The current state as a :class:`tubeclimb.env.render.Scene`."""
        from tubeclimb.env.render import Scene

        return Scene(
            plate=self._plate,
            robot=self.world.robot,
            base=self._base.copy(),
            yaw=self.yaw,
            feet_xy=self._feet_xy.copy(),
            swing=self._swing,
            goal=self._goal.copy(),
            start=self._start.copy(),
            trace=np.asarray(self._trace),
            title=f"{self.task.name}: step {self._steps}",
        )

    # ------------------------------------------------------------------ internals
    def _evaluate(self) -> LandingTable:
        return self.oracle.evaluate(
            self._plate, self._base, self._feet, self._swing, self._goal, self._feet_xy
        )

    def _start_ok(self, spec: EpisodeSpec, plate: Any) -> bool:
        """A start is usable when the first swing leg has a landable foot-point."""
        table = self.oracle.evaluate(plate, spec.start_base, spec.feet_ij, 0, spec.goal)
        self._last_start = (spec, plate, table)
        return table.n_landable > 0

    def _obs(self) -> NDArray[np.float32]:
        """The observation of the state (:mod:`tubeclimb.env.observation`), compiled."""
        assert self._table is not None
        obs = np.empty(self.observation_space.shape, dtype=np.float32)
        build_observation_nb(
            obs,
            self._base,
            self._cos_yaw,
            self._sin_yaw,
            self._goal,
            self._feet_xy,
            self._swing,
            self._table.mask,
            self.pitch,
            self._bound,
        )
        obs[2], obs[3] = self._heading_cs  # yaw modulo the lattice symmetry: (1, 0) at yaw 0
        return obs

    def _invalid(self, a: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """An action that is not landable: penalty, no state change, the episode ends."""
        assert self._table is not None
        penalty = -self.task.reward.invalid_action_penalty
        self._metrics.record_invalid(penalty)
        reason = "out of range" if not (0 <= a < self.n_actions) else (self._table_reason(a))
        info: dict[str, Any] = {
            "action_mask": self._table.action_mask(),
            "swing_leg": self._swing,
            "invalid_reason": reason,
            "reward_terms": RewardTerms(terminal=penalty).as_dict(),
            "distance_to_goal": float(np.hypot(*(self._goal - self._base))),
        }
        self._finish(info, INVALID)
        return self._obs(), float(penalty), True, False, info

    def _table_reason(self, a: int) -> str:
        assert self._table is not None
        return Reason(int(self._table.reasons[a])).name.lower()

    def _finish(self, info: dict[str, Any], reason: str) -> None:
        success = reason == SUCCESS
        info["termination_reason"] = reason
        info["is_success"] = success
        info["episode_metrics"] = self._metrics.summary(success, reason)

    def _verify(self, feet_new: NDArray[np.float64], target: NDArray[np.float64]) -> dict:
        """Re-check the landing stance and the stance after the base motion in PyBullet."""
        pb = self.world.pybullet_checker()
        land = pb.check(self._base, self.yaw, feet_new)
        after = pb.check(target, self.yaw, feet_new)
        return {
            "ok": (bool(land.feasible), bool(after.feasible)),
            "reasons": (land.reason, after.reason),
        }
