from sb3_trust.ppo.policies import MlpPolicy, MultiInputPolicy
from sb3_trust.ppo.ppo import PPO

__all__ = ["PPO", "MlpPolicy", "MultiInputPolicy"]
