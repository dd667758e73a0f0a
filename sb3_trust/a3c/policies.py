"""A3C's policies: A2C's, the specification's shared-backbone network (256-256 ReLU trunk, actor and critic
heads)."""

from sb3_trust.common.policies import MultiInputSharedActorCriticPolicy, SharedActorCriticPolicy

MlpPolicy = SharedActorCriticPolicy
MultiInputPolicy = MultiInputSharedActorCriticPolicy

__all__ = ["MlpPolicy", "MultiInputPolicy"]
