from sb3_trust.trpo.policies import MlpPolicy, MultiInputPolicy
from sb3_trust.trpo.trpo import TRPO

__all__ = ["TRPO", "MlpPolicy", "MultiInputPolicy"]
