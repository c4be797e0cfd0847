"""MD3QN (Mask-D3QN): SB3's DQN with double targets, a dueling head, per-leg networks and masks.

Paper §4.4 and Algorithm 2. One class covers the family; the flags select the variant
(see :mod:`tubeclimb.agents.variants`): ``MD3QN(dueling=False, double_q=False,
use_masking=False, per_leg=False)`` is SB3's ``DQN`` step for step, bit for bit, given the
same ``tau``, ``train_freq`` and ``target_update_interval`` (MD3QN's defaults are the
project's, 0.005, 1 and 1; DQN's are 1.0, 4 and 10000), the same optimizer settings (MD3QN's
policy defaults to the fused Adam kernel) and one environment (with several, also
``exploration_per_env=False``: the epsilon coins differ otherwise, see below). SB3's own DQN
tests run it so, with DQN's defaults (``make sb3-suite``, ``tests/sb3_suite``).

What changes against ``DQN`` and where:

- acting (``predict``, ``_sample_action``): with ``use_masking`` the greedy argmax and the
  epsilon-random choice run over valid actions only, in the warm-up phase too; the epsilon
  coin is drawn per environment (SB3 draws one for the whole batch of envs; so does
  ``exploration_per_env=False``);
- target (``next_state_values``, :mod:`tubeclimb.agents.training_step`): with ``double_q``
  the online network picks the next action (among valid ones when masking) and the target
  network values it; a next state without any valid action is worth 0, never ``-inf``/NaN;
- storage: with ``use_masking`` a :class:`MaskableReplayBuffer` (``Dict`` observations:
  :class:`MaskableDictReplayBuffer`) keeps the next-state masks;
- per-leg training (``per_leg`` with ``leg_batches``, the default): the paper's four networks
  are trained as four separate networks. Algorithm 2 takes a gradient step after every foot
  move; here each step trains the network of the leg that just moved, on a batch of that
  leg's own transitions (:class:`LegReplayBuffer`), and the other three get no gradient, so
  they do not move (not even by Adam momentum), except for the hidden layers they share
  with ``share_trunk``, which every step trains. Each network sees a quarter of the gradient
  steps, with full batches. ``leg_batches=False`` trains on mixed batches instead, each row
  through its own leg's network;
- soft target updates: as in SB3, ``_on_step`` runs ``target <- tau * online + (1 - tau) *
  target`` every ``target_update_interval`` environment steps (here in two multi-tensor calls
  instead of two per tensor, same arithmetic; with per-leg training, per leg when its target
  is next read, in closed form: :mod:`tubeclimb.agents.targets`). That is Algorithm 2's
  "if t mod freq = 0: update the target with tau": ``freq`` maps to
  ``target_update_interval``, ``tau`` to ``tau`` (``tau=1`` is the classic hard copy). SB3
  calls ``_on_step`` right after storing a transition, before that step's gradient update,
  where Algorithm 2 updates the target after it: the target lags one gradient step more,
  immaterial for a small ``tau``;
- epsilon: SB3's linear schedule by default; with ``exploration_decay`` the paper's
  multiplicative decay ``eps = max(eps_min, eps_start * rate ** count)``, ``count`` being the
  environment steps (or episodes) done so far, both restored on load, so a resumed run continues.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import polyak_update

from tubeclimb.agents import training_step
from tubeclimb.agents.acting import (
    acting_masks,
    decayed_exploration_rate,
    epsilon_greedy,
    warmup_actions,
)
from tubeclimb.agents.buffers import (
    MASK_INFO_KEY,
    LegReplayBuffer,
    MaskableDictReplayBuffer,
    MaskableReplayBuffer,
)
from tubeclimb.agents.next_masks import infos_with_next_masks
from tubeclimb.agents.options import (
    HEAD_FLAGS,
    check_exploration_decay,
    check_leg_options,
    checked_mask_slice,
    checked_policy_kwargs,
    resolved_leg_options,
)
from tubeclimb.agents.policies import (
    MaskedQNetwork,
    MD3QNCnnPolicy,
    MD3QNMultiInputPolicy,
    MD3QNPolicy,
)
from tubeclimb.agents.targets import LazyLegTargets
from tubeclimb.agents.torch_speed import clip_grad_norm_, soft_update
from tubeclimb.agents.variants import variant_name

SelfMD3QN = TypeVar("SelfMD3QN", bound="MD3QN")


class MD3QN(DQN):
    """Masked dueling double DQN with per-leg networks.

    All SB3 ``DQN`` arguments apply, restated in the signature as SB3's algorithms do (so
    tools that read it, such as the config checks, see them); ``tau``, ``train_freq`` and
    ``target_update_interval`` default to the project's values (0.005, 1, 1: Algorithm 2's
    update after every step), not DQN's (1.0, 4, 10000).

    :param dueling: dueling head ``V + A - mean(A)``.
    :param double_q: double-Q target (online network chooses, target network values).
    :param use_masking: act and bootstrap over valid actions only. Masks when acting:
        ``env.action_masks()`` (sb3-contrib's protocol); in :meth:`predict`, ``action_masks``
        or, without them, the observation's flags at ``mask_slice``. Next-state masks for the
        targets: ``info["action_mask"]`` where the env reports it, else ``action_masks()``
        after the step (see :meth:`_store_transition`).
    :param per_leg: one network per leg, routed by the swing-leg one-hot (the paper's four).
        None (default): on where the env declares its one-hot (attribute
        ``swing_onehot_slice``, as TubeClimb's envs do), off elsewhere: an observation's
        bounds cannot tell a one-hot from other [0, 1] entries. True on an observation that
        cannot hold the one-hot at ``swing_slice`` is a ``ValueError``.
    :param share_trunk: with ``per_leg``, shared hidden layers and per-leg output layers
        (True without per-leg networks is a ``ValueError``).
    :param leg_batches: with ``per_leg``, each gradient step trains the network of the leg that
        just moved, on a batch of that leg's own transitions (Algorithm 2 updates per foot; the
        other legs' networks get no gradient and do not move, except the trunk they share
        with ``share_trunk``). False: mixed batches, every row through its own leg's network.
        None (default): True with per-leg networks, False without; True without them is a
        ``ValueError``.
    :param swing_slice: ``(start, stop)`` of the swing-leg one-hot in the observation; None
        (default): the env's declared slice, else ``(12, 16)`` (TubeClimb's layout).
    :param mask_slice: ``(start, stop)`` of the N landability flags in a flat observation
        (TubeClimb's ``MASK_SLICE``), or None. With it, :meth:`predict` without
        ``action_masks`` masks with these flags, so SB3's ``evaluate_policy`` and
        ``EvalCallback`` score the masked agent as it acts (raw flags: under observation
        normalisation pass ``action_masks`` instead).
    :param exploration_per_env: one epsilon coin per observation of a batch (per environment);
        False: one coin for the whole batch, as SB3's ``DQN.predict`` (the same draw with one
        observation).
    :param exploration_decay: multiplicative epsilon decay rate (paper); None keeps SB3's
        linear ``exploration_fraction`` schedule.
    :param exploration_decay_unit: what ``count`` in ``rate ** count`` counts: env "step"s or
        finished "episode"s.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MD3QNPolicy,
        "CnnPolicy": MD3QNCnnPolicy,
        "MultiInputPolicy": MD3QNMultiInputPolicy,
        "MD3QNPolicy": MD3QNPolicy,
    }
    policy: MD3QNPolicy
    action_space: spaces.Discrete  # DQN acts on Discrete spaces only (SB3 checks it)
    q_net: MaskedQNetwork
    q_net_target: MaskedQNetwork

    def __init__(
        self,
        policy: str | type[MD3QNPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 32,
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        target_update_interval: int = 1,
        exploration_fraction: float = 0.1,
        exploration_initial_eps: float = 1.0,
        exploration_final_eps: float = 0.05,
        max_grad_norm: float = 10,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        dueling: bool = True,
        double_q: bool = True,
        use_masking: bool = True,
        per_leg: bool | None = None,
        share_trunk: bool = False,
        leg_batches: bool | None = None,
        swing_slice: tuple[int, int] | None = None,
        mask_slice: tuple[int, int] | None = None,
        exploration_per_env: bool = True,
        exploration_decay: float | None = None,
        exploration_decay_unit: Literal["step", "episode"] = "step",
        _init_setup_model: bool = True,
    ) -> None:
        policy_kwargs = checked_policy_kwargs(policy_kwargs)
        if per_leg is not None:
            check_leg_options(per_leg, share_trunk, leg_batches)
        check_exploration_decay(exploration_decay, exploration_decay_unit)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            n_steps=n_steps,
            target_update_interval=target_update_interval,
            exploration_fraction=exploration_fraction,
            exploration_initial_eps=exploration_initial_eps,
            exploration_final_eps=exploration_final_eps,
            max_grad_norm=max_grad_norm,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.dueling = dueling
        self.double_q = double_q
        self.use_masking = use_masking
        self.per_leg = per_leg
        self.share_trunk = share_trunk
        self.leg_batches = leg_batches
        self.swing_slice = swing_slice
        self.mask_slice = mask_slice
        self.exploration_per_env = exploration_per_env
        self.exploration_decay = exploration_decay
        self.exploration_decay_unit = exploration_decay_unit
        if _init_setup_model:
            self._setup_model()

    @property
    def trains_per_leg(self) -> bool:
        """Whether gradient steps sample one leg's transitions (``per_leg`` and ``leg_batches``)."""
        return bool(self.per_leg) and bool(self.leg_batches)

    @property
    def variant_name(self) -> str:
        """``md3qn``, ``d3qn``, ``dqn``, ...: names TensorBoard runs and run folders."""
        return variant_name(self.dueling, self.double_q, self.use_masking)

    # ------------------------------------------------------------------ setup
    def _setup_model(self) -> None:
        self.per_leg, self.swing_slice, self.leg_batches = resolved_leg_options(
            self.per_leg,
            self.swing_slice,
            self.share_trunk,
            self.leg_batches,
            self.env,
            self.observation_space,
        )  # before the buffers, which read them
        self.mask_slice = checked_mask_slice(
            self.mask_slice, self.observation_space, self.action_space
        )
        # The policy's copy of the head flags (saved with it, so a policy loads alone too).
        self.policy_kwargs.update({key: getattr(self, key) for key in HEAD_FLAGS})
        if self.use_masking:
            masked_buffer = (
                MaskableDictReplayBuffer
                if isinstance(self.observation_space, spaces.Dict)
                else MaskableReplayBuffer
            )
            self._require_buffer(masked_buffer, "use_masking", "it stores next-state masks")
        if self.trains_per_leg:
            self._require_buffer(LegReplayBuffer, "leg_batches", "it samples one leg")
            self.replay_buffer_kwargs = {
                **self.replay_buffer_kwargs,
                "swing_slice": self.swing_slice,
            }
        super()._setup_model()
        # Loading copies weights into these same tensors, so the lists stay valid.
        self._online_parameters: list[th.Tensor] = list(self.q_net.parameters())
        self._target_parameters: list[th.Tensor] = list(self.q_net_target.parameters())
        #: With per-leg training and no shared trunk, the Polyak steps wait per leg until the
        #: leg's target is read or its online network changes (:mod:`tubeclimb.agents.targets`).
        self._lazy_targets: LazyLegTargets | None = None
        if self.trains_per_leg and not self.share_trunk:
            self._lazy_targets = LazyLegTargets(
                [list(net.parameters()) for net in self.q_net.q_net.legs],
                [list(net.parameters()) for net in self.q_net_target.q_net.legs],
                self.tau,
            )

    def flush_targets(self) -> None:
        """Bring every target network up to date (see :mod:`tubeclimb.agents.targets`): what
        the step-by-step soft updates would hold now. Saving does it itself."""
        if self._lazy_targets is not None:
            self._lazy_targets.flush_all()

    def get_parameters(self) -> dict[str, dict]:
        """SB3's ``get_parameters`` (what ``save`` stores), the targets up to date first."""
        self.flush_targets()
        return super().get_parameters()

    def _require_buffer(self, cls: type[ReplayBuffer], flag: str, why: str) -> None:
        """Use ``cls`` as the replay buffer unless the caller gave one, which must be one."""
        if self.replay_buffer_class is None:
            if self.n_steps > 1:
                raise ValueError(f"{flag} supports 1-step returns only (n_steps=1)")
            self.replay_buffer_class = cls
        elif not issubclass(self.replay_buffer_class, cls):
            raise ValueError(f"{flag} needs a {cls.__name__} ({why})")

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_online_parameters",
            "_target_parameters",
            "_lazy_targets",
        ]

    # ----------------------------------------------------------------- acting
    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """``DQN.predict`` (epsilon-greedy, greedy with ``deterministic``) with MaskablePPO's
        signature. With ``use_masking``, ``action_masks`` (N,) or (n, N), else the flags at
        ``mask_slice``, restrict the greedy and the random choice (:mod:`~.acting`)."""
        masks = acting_masks(observation, action_masks, self.use_masking, self.mask_slice)
        if deterministic:
            return self.policy.predict(observation, state, episode_start, True, action_masks=masks)
        return epsilon_greedy(
            self.policy,
            self.action_space,
            observation,
            state,
            episode_start,
            masks,
            self.exploration_rate,
            self.exploration_per_env,
        )

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """SB3's ``_store_transition``; a masked buffer also gets the next-state masks: from
        ``info["action_mask"]`` where the env reports them (TubeClimb), else from
        ``action_masks()`` after the step (:mod:`tubeclimb.agents.next_masks`, which also says
        what stands in for the mask of a terminal state, gone with the automatic reset)."""
        if isinstance(replay_buffer, MaskableReplayBuffer | MaskableDictReplayBuffer) and not all(
            MASK_INFO_KEY in info for info in infos
        ):
            assert self.env is not None
            infos = infos_with_next_masks(
                infos, dones, get_action_masks(self.env), self.mask_slice, self._vec_normalize_env
            )
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: Any = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Warm-up: uniform among valid actions; afterwards :meth:`predict` with the env masks."""
        assert self.env is not None, "MD3QN acts in its env"
        masks = get_action_masks(self.env) if self.use_masking else None
        self._update_exploration_rate(before_acting=True)
        if self.num_timesteps < learning_starts:
            action = warmup_actions(self.action_space, masks, n_envs)
        else:
            assert self._last_obs is not None, "self._last_obs was not set"
            action, _ = self.predict(self._last_obs, deterministic=False, action_masks=masks)
        return action, action

    def _on_step(self) -> None:
        """DQN's ``_on_step``: the Polyak step every ``target_update_interval`` env steps, then
        epsilon (SB3's linear schedule, or the multiplicative decay)."""
        self._n_calls += 1
        # Each call is one env.step(), i.e. n_envs transitions (as in SB3).
        if self._n_calls % max(self.target_update_interval // self.n_envs, 1) == 0:
            if self._lazy_targets is not None:
                self._lazy_targets.step()
            else:
                soft_update(self._online_parameters, self._target_parameters, self.tau)
            polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._update_exploration_rate()
        self.logger.record("rollout/exploration_rate", self.exploration_rate)

    def _update_exploration_rate(self, before_acting: bool = False) -> None:
        """Epsilon's one rule: SB3's linear schedule, or with ``exploration_decay`` the
        multiplicative decay (:func:`~tubeclimb.agents.acting.decayed_exploration_rate`).

        Applied after every env step (``_on_step``, as in SB3) and, ``before_acting``, for the
        decay only: SB3 counts an episode that ends only after ``_on_step``, and a ``learn``
        call (a resumed run) acts before its first ``_on_step``; the decayed rate is then
        brought up to date where it is used. The linear schedule keeps SB3's timing (DQN's
        rate before the first ``_on_step`` of a run is its initial 0)."""
        if self.exploration_decay is None:
            if not before_acting:
                self.exploration_rate = self.exploration_schedule(self._current_progress_remaining)
            return
        count = self.num_timesteps if self.exploration_decay_unit == "step" else self._episode_num
        self.exploration_rate = decayed_exploration_rate(
            self.exploration_initial_eps, self.exploration_final_eps, self.exploration_decay, count
        )

    # --------------------------------------------------------------- training
    def next_state_values(
        self, next_observations: th.Tensor, next_action_masks: th.Tensor | None
    ) -> th.Tensor:
        """Bootstrap values (B, 1) of the next states, per the double / masking flags
        (:func:`~tubeclimb.agents.training_step.next_state_values`)."""
        online = self.q_net if self.double_q else None
        masks = next_action_masks if self.use_masking else None
        return training_step.next_state_values(
            self.q_net_target, online, next_observations, masks, self._lazy_targets
        )

    def current_q_values(
        self, observations: th.Tensor, actions: th.Tensor, leg: int | None = None
    ) -> th.Tensor:
        """Online Q-values (B, 1) of the stored actions, the ones the loss regresses.

        ``leg``: the swing leg of every row, when the batch is one leg's (read from the
        observations otherwise)."""
        legs = None if leg is None else np.full(observations.shape[0], leg)
        return self.q_net.action_values(observations, actions, legs)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """SB3's DQN update (:func:`~tubeclimb.agents.training_step.td_loss`) with
        :meth:`next_state_values` as the bootstrap and :meth:`current_q_values` as the regressed
        side; SB3's gradient clipping, without its multiply-by-one."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = []
        for _ in range(gradient_steps):
            env_index = self._n_updates % self.n_envs if self.trains_per_leg else None
            replay_data, leg = training_step.sample_batch(
                self.replay_buffer, batch_size, self._vec_normalize_env, env_index
            )
            if self._lazy_targets is not None and leg is not None:
                self._lazy_targets.flush([leg])  # its online network changes below
            loss = training_step.td_loss(
                replay_data, leg, self.gamma, self.next_state_values, self.current_q_values
            )
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            clip_grad_norm_(self._online_parameters, self.max_grad_norm)
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))

    def learn(
        self: SelfMD3QN,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMD3QN:
        """SB3's ``learn``; TensorBoard runs are named after the variant (``md3qn_1``, ...)."""
        if self.use_masking and self.env is not None and not is_masking_supported(self.env):
            raise ValueError("use_masking needs an environment with an action_masks() method")
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name or self.variant_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
