"""sb3-trust: trust-region and proximal on-policy RL (TRPO, PPO, A2C, A3C) for Stable-Baselines3."""

import contextlib
import io

import gymnasium as gym

# gymnasium-robotics registers the Fetch environments; importing it here means `import sb3_trust` is the only
# step a user needs before `gym.make("FetchReach-v4")`. Its import prints a notice about the Adroit hand
# environments' rewards to stderr on every import (farama_notifications); it does not concern the
# environments used here, so it is kept off the output of every script and command line that imports us.
with contextlib.redirect_stderr(io.StringIO()):
    import gymnasium_robotics

from sb3_trust.a2c import A2C
from sb3_trust.a3c import A3C
from sb3_trust.common.checkpoints import ResumableCheckpointCallback, TrainingInterrupted, load_checkpoint
from sb3_trust.common.non_finite import NonFiniteError
from sb3_trust.common.vec_env import LeanDummyVecEnv
from sb3_trust.ppo import PPO
from sb3_trust.trpo import TRPO

gym.register_envs(gymnasium_robotics)

__version__ = "0.1.0"

__all__ = [
    "A2C",
    "A3C",
    "PPO",
    "TRPO",
    "LeanDummyVecEnv",
    "NonFiniteError",
    "ResumableCheckpointCallback",
    "TrainingInterrupted",
    "__version__",
    "load_checkpoint",
]
