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
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.masks import LandingTable, Reason
from tubeclimb.env.metrics import EpisodeMetrics
from tubeclimb.env.observation import build_observation, observation_space
from tubeclimb.env.reward import (
    RewardTerms,
    centroid_distances,
    max_progress_of,
    motion_direction,
    step_reward,
)
from tubeclimb.env.termination import OscillationMonitor
from tubeclimb.env.world import World, build_world
from tubeclimb.geometry import triangle_margin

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


def support_margin(point: NDArray[np.float64], tri: NDArray[np.float64]) -> float:
    """Stability margin (mm) of ``point`` in triangle ``tri`` (3, 2): ``triangle_margin``.

    Inside a triangle the distance to its boundary is the least distance to its three edge
    lines, which plain floats compute several times faster than the array version; points
    outside (never a landable step's) go to :func:`tubeclimb.geometry.triangle_margin`.
    """
    (ax, ay), (bx, by), (cx, cy) = tri.tolist()
    px, py = float(point[0]), float(point[1])
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area == 0.0:
        return float(triangle_margin(point, tri))
    sign = 1.0 if area > 0 else -1.0
    best = math.inf
    for (x0, y0), (x1, y1) in (((ax, ay), (bx, by)), ((bx, by), (cx, cy)), ((cx, cy), (ax, ay))):
        ex, ey = x1 - x0, y1 - y0
        d = sign * (ex * (py - y0) - ey * (px - x0)) / math.hypot(ex, ey)
        if d <= 0.0:
            return float(triangle_margin(point, tri))
        best = min(best, d)
    return best


def segment_samples(start: NDArray[np.float64], end: NDArray[np.float64], step: float
                    ) -> NDArray[np.float64]:
    """``straight_trajectory(start, end[None], step)`` of one segment as (K, 2), mm.

    The same samples (same formula, first exactly ``start``, last exactly ``end``) without
    the batch machinery, which costs tens of microseconds per call on one segment.
    """
    (sx, sy), (ex, ey) = start.tolist(), end.tolist()
    dx, dy = ex - sx, ey - sy
    n = max(1, math.ceil(math.sqrt(dx * dx + dy * dy) / step - 1e-12))
    t = np.arange(n + 1, dtype=np.float64)[:, None] / n
    samples = start + t * np.array([dx, dy])
    samples[-1] = end
    return samples


class TubeClimbEnv(gym.Env[NDArray[np.float32], np.int64]):
    """Free-gait foot-point selection on a tube sheet (mm, rad; see the module docstring).

    ``config``: task YAML path, task name or :class:`TaskConfig`. ``verify_with_pybullet`` and
    ``mask_cache`` override the task's settings.
    """

    metadata = {"render_modes": ["rgb_array", "pybullet"], "render_fps": 4}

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
        self.world.sampler.source = source
        self.oracle = self.world.oracle
        self.lattice = self.world.plate.lattice
        self.pitch = float(self.lattice.pitch)
        self.yaw = float(task.base_yaw_rad)
        self.n_actions = self.oracle.n_actions
        x0, y0, x1, y1 = self.world.plate.bounds
        self._bound = float(np.hypot(x1 - x0, y1 - y0) / self.pitch + 30.0)
        self.action_space = spaces.Discrete(self.n_actions)
        self.observation_space = observation_space(self.n_actions, self._bound)
        self._stable_margin = (
            task.stable_margin_mm if task.stable_margin_mm is not None
            else task.stability_threshold_mm
        )
        self._monitor = OscillationMonitor(task.termination)
        # Constant per task: each leg's valid offsets (for d_max), each swing's support legs.
        offsets_xy, valid = self.oracle.offsets_xy, self.oracle.leg_valid
        self._leg_offsets = [np.ascontiguousarray(offsets_xy[valid[k]]) for k in range(4)]
        self._support_legs = [[leg for leg in range(4) if leg != k] for k in range(4)]
        self._table: LandingTable | None = None
        self._last_start: tuple[EpisodeSpec, Any, LandingTable] | None = None
        self._plate: Any = self.world.plate

    # ------------------------------------------------------------------ public helpers
    def evaluation_episodes(self) -> list[EpisodeSpec]:
        """The task's fixed evaluation cases (``reset(options={"eval_index": i})`` plays one)."""
        if self.world._eval is None:
            self.world._eval = self.world.sampler.evaluation_episodes(self._start_ok)
        return self.world._eval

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
        }

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode: drawn from the task, or ``options["episode"]`` / ``["eval_index"]``."""
        super().reset(seed=seed)
        options = options or {}
        if "eval_index" in options:
            spec = self.evaluation_episodes()[int(options["eval_index"])]
            plate = self.world.plate_for(spec.plugging_seed)
        elif "episode" in options:
            spec = options["episode"]
            plate = self.world.plate_for(spec.plugging_seed)
        else:
            spec, plate = self.world.sampler.sample(self.np_random, self._start_ok)
        self._plate = plate
        self._base = np.array(spec.start_base, dtype=np.float64)
        self._feet = np.array(spec.feet_ij, dtype=np.int64)
        self._feet_xy = self.lattice.to_xy(self._feet)
        self._goal = np.array(spec.goal, dtype=np.float64)
        self._start = self._base.copy()
        line = self._goal - self._start
        norm = float(np.hypot(*line))
        self._line_dir = line / norm if norm > 0 else np.array([np.cos(self.yaw), np.sin(self.yaw)])
        self._swing = 0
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
        }
        return self._obs(), info

    def step(
        self, action: int | np.integer
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Move the swing foot to foot-point ``action`` (see the module docstring)."""
        assert self._table is not None, "call reset() first"
        a = int(action)
        table = self._table
        if not (0 <= a < self.n_actions) or not table.mask[a]:
            return self._invalid(a)
        task = self.task
        k = self._swing
        feet_xy = self._feet_xy
        old_ij = self._feet[k].copy()
        new_ij = table.targets_ij[a].copy()
        new_xy = self.lattice.to_xy(new_ij)
        u = motion_direction(self._base, self._goal, self._line_dir)
        (nx, ny), (ox, oy) = new_xy.tolist(), feet_xy[k].tolist()
        progress = (nx - ox) * float(u[0]) + (ny - oy) * float(u[1])
        d_max = max_progress_of(self._leg_offsets[k], u)
        target = table.base_target[a].copy()
        trajectory = segment_samples(self._base, target, self.world.planner.trajectory_step)
        feet_new = feet_xy.copy()
        feet_new[k] = new_xy
        info: dict[str, Any] = {}
        if task.verify_with_pybullet:
            info["pybullet"] = self._verify(feet_new, target)

        self._feet[k] = new_ij
        self._feet_xy = feet_new
        self._base = target
        self._swing = (k + 1) % 4
        self._steps += 1
        self._trace.append(target.copy())
        support = feet_new[self._support_legs[self._swing]]
        margin = support_margin(target, support)
        l_cb, l_cl = centroid_distances(support, target, self._start, self._goal)
        terms = step_reward(task.reward, self.pitch, progress, d_max, l_cb, l_cl)
        tx, ty = target.tolist()
        dist = math.hypot(float(self._goal[0]) - tx, float(self._goal[1]) - ty)

        reason: str | None = None
        terminal = 0.0
        if dist <= task.termination.success_tolerance_mm:
            reason = SUCCESS
            terminal = task.reward.success_reward
        else:
            reason = self._monitor.update(k, old_ij, new_ij, dist)
        self._table = self._evaluate()
        if reason is None and not self._table.mask.any():
            reason = STUCK
        if reason is not None and reason != SUCCESS:
            terminal = -task.reward.failure_penalty
        terms = RewardTerms(terms.step, terms.progress, terms.centroid_base,
                            terms.centroid_line, terminal)
        reward = terms.total
        stride = math.hypot(nx - ox, ny - oy)
        self._metrics.record_step(stride, margin, trajectory, reward)
        if task.verify_with_pybullet and not all(info["pybullet"]["ok"]):
            self._metrics.pybullet_rejections += 1
        terminated = reason is not None
        truncated = not terminated and self._steps >= task.termination.max_steps
        info.update({
            "action_mask": self._table.action_mask(),
            "swing_leg": self._swing,
            "stride_length": stride,
            "stability_margin": margin,
            "stable": margin >= self._stable_margin,
            "base_trajectory": trajectory,
            "reward_terms": terms.as_dict(),
            "distance_to_goal": dist,
        })
        if terminated or truncated:
            self._finish(info, reason if terminated else TRUNCATED)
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
            plate=self._plate, robot=self.world.robot, base=self._base.copy(), yaw=self.yaw,
            feet_xy=self._feet_xy.copy(), swing=self._swing, goal=self._goal.copy(),
            start=self._start.copy(), trace=np.asarray(self._trace),
            title=f"{self.task.name}: step {self._steps}",
        )

    # ------------------------------------------------------------------ internals
    def _evaluate(self) -> LandingTable:
        return self.oracle.evaluate(self._plate, self._base, self._feet, self._swing, self._goal)

    def _start_ok(self, spec: EpisodeSpec, plate: Any) -> bool:
        """A start is usable when the first swing leg has a landable foot-point."""
        table = self.oracle.evaluate(plate, spec.start_base, spec.feet_ij, 0, spec.goal)
        self._last_start = (spec, plate, table)
        return bool(table.mask.any())

    def _obs(self) -> NDArray[np.float32]:
        assert self._table is not None
        return build_observation(
            self._base, self.yaw, self._goal, self._feet_xy, self._swing,
            self._table.mask, self.pitch, self._bound,
        )

    def _invalid(self, a: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """An action that is not landable: penalty, no state change, the episode ends."""
        assert self._table is not None
        penalty = -self.task.reward.invalid_action_penalty
        self._metrics.record_invalid(penalty)
        reason = "out of range" if not (0 <= a < self.n_actions) else (
            self._table_reason(a))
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
