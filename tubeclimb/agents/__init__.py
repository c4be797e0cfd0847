"""The gait planner: MD3QN (Mask-D3QN) and its DQN-family variants on stable-baselines3.

- :class:`MD3QN`: the algorithm (SB3 ``DQN`` subclass; flags select DQN, Double DQN,
  Dueling DQN, D3QN, MD3QN).
- :class:`MD3QNPolicy` / :class:`MaskedQNetwork`: dueling, per-leg Q-networks, masked argmax
  (``MlpPolicy``); :class:`MD3QNCnnPolicy` (``CnnPolicy``) and :class:`MD3QNMultiInputPolicy`
  (``MultiInputPolicy``): the same networks behind SB3's image and ``Dict`` extractors.
- :class:`LegReplayBuffer`: replay memory that samples one swing leg's transitions (the
  per-leg training of the paper's four networks); :class:`MaskableReplayBuffer` adds the
  next-state action masks, :class:`MaskableDictReplayBuffer` the same for ``Dict`` observations.
"""

from tubeclimb.agents.buffers import (
    LegReplayBuffer,
    MaskableDictReplayBuffer,
    MaskableReplayBuffer,
    MaskableReplayBufferSamples,
)
from tubeclimb.agents.md3qn import MD3QN
from tubeclimb.agents.policies import (
    MaskedQNetwork,
    MD3QNCnnPolicy,
    MD3QNMultiInputPolicy,
    MD3QNPolicy,
)
from tubeclimb.agents.variants import VARIANTS, variant_name

__all__ = [
    "MD3QN",
    "VARIANTS",
    "LegReplayBuffer",
    "MD3QNCnnPolicy",
    "MD3QNMultiInputPolicy",
    "MD3QNPolicy",
    "MaskableDictReplayBuffer",
    "MaskableReplayBuffer",
    "MaskableReplayBufferSamples",
    "MaskedQNetwork",
    "variant_name",
]
