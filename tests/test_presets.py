"""Presets hold exactly the specification's table, and map to each algorithm's arguments."""

from __future__ import annotations

import pytest

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.presets import PRESETS, preset_kwargs

# The specification's "Tuning tips" (on-policy-rl.txt), and its PPO defaults for "default"
SPEC = {
    "default": dict(
        learning_rate=3e-4,
        n_steps=2048,
        batch_size=64,
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        vf_coef=0.5,
        ent_coef=0.01,
        max_grad_norm=0.5,
    ),
    "manipulation": dict(learning_rate=3e-4, gamma=0.99, gae_lambda=0.95, clip_range=0.2, n_epochs=10),
    "locomotion": dict(learning_rate=1e-4, gamma=0.995, gae_lambda=0.97, clip_range=0.2, n_epochs=15),
    "stochastic": dict(learning_rate=3e-4, gamma=0.99, gae_lambda=0.9, clip_range=0.3, ent_coef=0.05),
}


def test_presets_equal_the_specification_table():
    assert set(PRESETS) == {"default", "manipulation", "locomotion", "stochastic"}
    for name, values in SPEC.items():
        assert dict(PRESETS[name].values) == values, name
        assert PRESETS[name].description


def test_ppo_kwargs_are_the_preset_values():
    assert preset_kwargs("ppo", "locomotion") == SPEC["locomotion"]


def test_trpo_and_a2c_mapping():
    assert preset_kwargs("trpo", "locomotion") == dict(
        learning_rate=1e-4, gamma=0.995, gae_lambda=0.97, n_critic_updates=15
    )
    assert preset_kwargs("trpo", "stochastic") == dict(learning_rate=3e-4, gamma=0.99, gae_lambda=0.9, ent_coef=0.05)
    assert preset_kwargs("a2c", "stochastic") == dict(learning_rate=3e-4, gamma=0.99, gae_lambda=0.9, ent_coef=0.05)
    assert preset_kwargs("a2c", "default") == dict(
        learning_rate=3e-4, gamma=0.99, gae_lambda=0.95, vf_coef=0.5, ent_coef=0.01, max_grad_norm=0.5
    )


@pytest.mark.parametrize(("algo", "cls"), [("trpo", TRPO), ("ppo", PPO), ("a2c", A2C)])
@pytest.mark.parametrize("name", list(SPEC))
def test_every_preset_builds_every_algorithm(algo, cls, name):
    kwargs = preset_kwargs(algo, name)
    if algo == "ppo" or algo == "trpo":
        kwargs.setdefault("n_steps", 2048)
    model = cls("MlpPolicy", "Pendulum-v1", **kwargs)
    for key, value in kwargs.items():
        got = getattr(model, key)
        assert (got(1.0) if callable(got) else got) == value, key


def test_unknown_names_raise_value_error_listing_valid_ones():
    with pytest.raises(
        ValueError, match="unknown preset 'fast': choose one of default, manipulation, locomotion, stochastic"
    ):
        preset_kwargs("ppo", "fast")
    with pytest.raises(ValueError, match="unknown algorithm 'sac': choose one of trpo, ppo, a2c"):
        preset_kwargs("sac", "default")
