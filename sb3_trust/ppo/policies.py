"""PPO's policies: the specification's actor-critic (separate 256-256 Tanh actor and critic)."""

from sb3_trust.common.policies import (
    CnnTrustActorCriticPolicy,
    MultiInputTrustActorCriticPolicy,
    TrustActorCriticPolicy,
)

CnnPolicy = CnnTrustActorCriticPolicy
MlpPolicy = TrustActorCriticPolicy
MultiInputPolicy = MultiInputTrustActorCriticPolicy

__all__ = ["CnnPolicy", "MlpPolicy", "MultiInputPolicy"]
