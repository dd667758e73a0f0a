"""The specification's hyperparameter presets (its "Robotics Default" column and "Tuning tips").

Each preset is written in PPO's vocabulary, exactly as the specification gives it; values it does not name are
PPO's defaults (which are the specification's). :func:`preset_kwargs` turns a preset into constructor
arguments of TRPO, PPO or A2C.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

ALGORITHMS = ("trpo", "ppo", "a2c", "a3c")


@dataclass(frozen=True)
class Preset:
    """A named set of PPO hyperparameters and when to use it."""

    description: str
    values: Mapping[str, Any] = field(default_factory=dict)


_PPO_DEFAULTS: dict[str, Any] = {
    "learning_rate": 3e-4,
    "n_steps": 2048,
    "batch_size": 64,
    "n_epochs": 10,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.2,
    "vf_coef": 0.5,
    "ent_coef": 0.01,
    "max_grad_norm": 0.5,
}

PRESETS: Mapping[str, Preset] = MappingProxyType(
    {
        "default": Preset(
            "The specification's robotics defaults; a safe first run on any task.",
            MappingProxyType(dict(_PPO_DEFAULTS)),
        ),
        "manipulation": Preset(
            "Manipulation tasks with short episodes (reaching, pushing, Fetch).",
            MappingProxyType(
                {"learning_rate": 3e-4, "gamma": 0.99, "gae_lambda": 0.95, "clip_range": 0.2, "n_epochs": 10}
            ),
        ),
        "locomotion": Preset(
            "Locomotion tasks with long episodes (HalfCheetah, Hopper, Walker2d, Ant, Humanoid).",
            MappingProxyType(
                {"learning_rate": 1e-4, "gamma": 0.995, "gae_lambda": 0.97, "clip_range": 0.2, "n_epochs": 15}
            ),
        ),
        "stochastic": Preset(
            "Highly stochastic environments: lower GAE lambda, larger clip range, more exploration.",
            MappingProxyType(
                {"learning_rate": 3e-4, "gamma": 0.99, "gae_lambda": 0.9, "clip_range": 0.3, "ent_coef": 0.05}
            ),
        ),
    }
)

# PPO name -> the algorithm's argument of the same meaning; a name missing from a mapping is dropped.
_RENAMES: dict[str, dict[str, str]] = {
    "ppo": {name: name for name in _PPO_DEFAULTS},
    "trpo": {
        "learning_rate": "learning_rate",  # TRPO's learning rate is its critic's (the actor takes natural steps)
        "n_steps": "n_steps",
        "batch_size": "batch_size",  # the critic's minibatch
        "n_epochs": "n_critic_updates",  # epochs of critic regression per update
        "gamma": "gamma",
        "gae_lambda": "gae_lambda",
        "ent_coef": "ent_coef",  # entropy bonus in the surrogate objective
        # clip_range: dropped, TRPO's trust region is target_kl; vf_coef, max_grad_norm: no joint loss
    },
    "a2c": {
        "learning_rate": "learning_rate",
        "gamma": "gamma",
        "gae_lambda": "gae_lambda",
        "ent_coef": "ent_coef",
        "vf_coef": "vf_coef",
        "max_grad_norm": "max_grad_norm",
        # n_steps, batch_size, n_epochs, clip_range: dropped, A2C takes one step per short rollout
    },
}


# A3C's workers compute A2C's update: the same mapping
_RENAMES["a3c"] = _RENAMES["a2c"]


def preset_kwargs(algo: str, name: str) -> dict[str, Any]:
    """Constructor keyword arguments of ``algo`` for the preset ``name``.

    For ``"ppo"`` the preset's values as they are. For ``"trpo"``: ``learning_rate`` and ``batch_size`` become
    the critic's (TRPO's own meaning of them), ``n_epochs`` becomes ``n_critic_updates``, ``gamma``,
    ``gae_lambda``, ``n_steps`` and ``ent_coef`` keep their meaning, and ``clip_range``, ``vf_coef`` and
    ``max_grad_norm`` are dropped (TRPO bounds its step by ``target_kl``, and has no joint loss). For
    ``"a2c"``: ``learning_rate``, ``gamma``, ``gae_lambda``, ``ent_coef``, ``vf_coef`` and ``max_grad_norm``
    keep their meaning, and ``n_steps``, ``batch_size``, ``n_epochs`` and ``clip_range`` are dropped (A2C
    takes one gradient step per short rollout, unclipped).

    :param algo: ``"trpo"``, ``"ppo"``, ``"a2c"`` or ``"a3c"`` (A3C's workers compute A2C's update: A2C's
        mapping)
    :param name: a key of :data:`PRESETS`: ``"default"``, ``"manipulation"``, ``"locomotion"`` or
        ``"stochastic"``
    :return: keyword arguments for the algorithm's constructor, e.g. ``PPO("MlpPolicy", env, **kwargs)``
    :raises ValueError: for an unknown algorithm or preset, listing the valid names
    """
    if algo not in _RENAMES:
        raise ValueError(f"unknown algorithm {algo!r}: choose one of {', '.join(ALGORITHMS)}")
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}: choose one of {', '.join(PRESETS)}")
    renames = _RENAMES[algo]
    return {renames[key]: value for key, value in PRESETS[name].values.items() if key in renames}
