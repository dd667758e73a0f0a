from sb3_trust.ppo.policies import CnnPolicy, MlpPolicy, MultiInputPolicy
from sb3_trust.ppo.ppo import PPO

__all__ = ["PPO", "CnnPolicy", "MlpPolicy", "MultiInputPolicy"]
