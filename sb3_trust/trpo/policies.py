"""TRPO's policies: the specification's actor-critic (separate 256-256 Tanh actor and critic)."""

from sb3_trust.common.policies import MultiInputTrustActorCriticPolicy, TrustActorCriticPolicy

MlpPolicy = TrustActorCriticPolicy
MultiInputPolicy = MultiInputTrustActorCriticPolicy

__all__ = ["MlpPolicy", "MultiInputPolicy"]
