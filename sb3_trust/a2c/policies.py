"""A2C's policies: the specification's shared-backbone network (256-256 ReLU trunk, actor and critic heads)."""

from sb3_trust.common.policies import (
    CnnSharedActorCriticPolicy,
    MultiInputSharedActorCriticPolicy,
    SharedActorCriticPolicy,
)

CnnPolicy = CnnSharedActorCriticPolicy
MlpPolicy = SharedActorCriticPolicy
MultiInputPolicy = MultiInputSharedActorCriticPolicy

__all__ = ["CnnPolicy", "MlpPolicy", "MultiInputPolicy"]
