"""Learning checks: each algorithm reaches a stated deterministic evaluation return within a stated budget.

Budgets, hyperparameters and thresholds come from calibration runs over seeds 0-4 with this code
(deterministic evaluation, 10 episodes, 20 for Fetch, on a separate environment seeded 10_000 + seed); each
threshold leaves a margin below the worst seed seen. The tests run seed 0. Per-seed results are in the comments.
Together they take about 1.5 minutes on one core.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from sb3_trust import A2C, PPO, TRPO

pytestmark = pytest.mark.learning

SMALL_NET = dict(net_arch=[64, 64])


def _train_and_evaluate(algo, env_id: str, budget: int, n_envs: int, seed: int = 0, **hyperparameters):
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed)
    policy = "MultiInputPolicy" if env_id.startswith("Fetch") else "MlpPolicy"
    model = algo(policy, env, seed=seed, **hyperparameters)
    model.learn(budget)
    eval_env = Monitor(gym.make(env_id))
    eval_env.reset(seed=10_000 + seed)
    successes: list[float] = []

    def record(local, _globals) -> None:
        if local["done"]:
            successes.append(float(local["info"].get("is_success", np.nan)))

    n_episodes = 20 if env_id.startswith("Fetch") else 10
    mean, _ = evaluate_policy(model, eval_env, n_eval_episodes=n_episodes, deterministic=True, callback=record)
    return mean, float(np.mean(successes))


def test_trpo_cartpole():
    # 50k steps, 4 envs. Calibration (seeds 0-4): 500, 458, 500, 441, 500 -> threshold 400
    mean, _ = _train_and_evaluate(
        TRPO, "CartPole-v1", 50_000, n_envs=4, n_steps=128, batch_size=128, gae_lambda=0.95,
        n_critic_updates=10, learning_rate=1e-3, target_kl=0.02, policy_kwargs=SMALL_NET,
    )  # fmt: skip
    assert mean >= 400


def test_trpo_pendulum():
    # 60k steps, 4 envs. Calibration with the NumPy rollout actor (seeds 0-4): -369, -242, -172, -534, -149
    # (random policy ~ -1200) -> threshold -700
    mean, _ = _train_and_evaluate(
        TRPO, "Pendulum-v1", 60_000, n_envs=4, n_steps=256, batch_size=256, gamma=0.9, gae_lambda=0.95,
        n_critic_updates=20, learning_rate=1e-3, target_kl=0.02,
        policy_kwargs=dict(net_arch=[64, 64], normalize_observations=True, log_std_init=-0.5),
    )  # fmt: skip
    assert mean >= -700


def test_ppo_cartpole():
    # 50k steps, 8 envs, RL Zoo's CartPole settings. Calibration: 500, 454, 500, 500, 500 -> threshold 400
    mean, _ = _train_and_evaluate(
        PPO, "CartPole-v1", 50_000, n_envs=8, n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98,
        n_epochs=20, ent_coef=0.0, learning_rate=1e-3, clip_range=0.2, policy_kwargs=SMALL_NET,
    )  # fmt: skip
    assert mean >= 400


def test_ppo_pendulum():
    # 40k steps, 4 envs, RL Zoo's Pendulum settings (gSDE). Calibration: -133, -207, -128, -293, -115 -> -450
    mean, _ = _train_and_evaluate(
        PPO, "Pendulum-v1", 40_000, n_envs=4, n_steps=1024, gae_lambda=0.95, gamma=0.9, n_epochs=10,
        ent_coef=0.0, learning_rate=1e-3, clip_range=0.2, use_sde=True, sde_sample_freq=4,
        policy_kwargs=SMALL_NET,
    )  # fmt: skip
    assert mean >= -450


def test_a2c_cartpole():
    # 100k steps, 8 workers, the defaults with separate 64-64 Tanh networks.
    # Calibration with this code (seeds 0-4): 130, 500, 500, 500, 500 (random ~ 20) -> threshold 100
    # (before the float64 GAE scan of 2026-12-14: 222, 500, 500, 263, 500; seed 0 is the low one either way)
    mean, _ = _train_and_evaluate(
        A2C, "CartPole-v1", 100_000, n_envs=8,
        policy_kwargs=dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=th.nn.Tanh),
    )  # fmt: skip
    assert mean >= 100


def test_a2c_pendulum():
    # 100k steps, 8 workers, RL Zoo's A2C Pendulum settings (RMSprop, gSDE) with lr 1.5e-3.
    # Calibration: -688, -470, -649, -353, -164 (random ~ -1200) -> threshold -850
    mean, _ = _train_and_evaluate(
        A2C, "Pendulum-v1", 100_000, n_envs=8, ent_coef=0.0, max_grad_norm=0.5, n_steps=8, gae_lambda=0.9,
        vf_coef=0.4, gamma=0.9, learning_rate=1.5e-3, use_sde=True,
        policy_kwargs=dict(
            net_arch=[64, 64], normalize_observations=True, log_std_init=-2, ortho_init=False,
            optimizer_class=th.optim.RMSprop, optimizer_kwargs=dict(alpha=0.99, eps=1e-5, weight_decay=0),
        ),
    )  # fmt: skip
    assert mean >= -850


def test_ppo_fetch_reach_dense_success():
    # 12k steps, 4 envs, MultiInputPolicy with in-model normalization.
    # Calibration: success rate 1.0 on all 5 seeds (20 episodes each) -> threshold 0.8
    _, success = _train_and_evaluate(
        PPO, "FetchReachDense-v4", 12_000, n_envs=4, n_steps=256, batch_size=256, gamma=0.95, n_epochs=10,
        ent_coef=0.0, learning_rate=1e-3, policy_kwargs=dict(net_arch=[64, 64], normalize_observations=True),
    )  # fmt: skip
    assert success >= 0.8
