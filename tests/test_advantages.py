"""GAE against hand-computed values, including a terminated and a truncated episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env

from sb3_trust import PPO
from sb3_trust.common.advantages import compute_gae

GAMMA, LAM = 0.9, 0.8


def test_gae_with_terminated_episode():
    # Column 0: observations 0, 1 form one episode that terminates after step 1; 2, 3 start another,
    # cut by the end of the rollout and bootstrapped with last_values = 3.0.
    rewards = np.array([[1.0], [2.0], [3.0], [4.0]], dtype=np.float32)
    values = np.array([[0.5], [1.0], [1.5], [2.0]], dtype=np.float32)
    episode_starts = np.array([[1.0], [0.0], [1.0], [0.0]], dtype=np.float32)
    advantages, returns = compute_gae(rewards, values, episode_starts, np.array([3.0]), np.array([0.0]), GAMMA, LAM)
    # t=3: delta = 4 + 0.9 * 3.0 - 2.0 = 4.7;                 A3 = 4.7
    # t=2: delta = 3 + 0.9 * 2.0 - 1.5 = 3.3;                 A2 = 3.3 + 0.72 * 4.7 = 6.684
    # t=1: terminal (obs 2 starts an episode): delta = 2 - 1.0 = 1.0; A1 = 1.0
    # t=0: delta = 1 + 0.9 * 1.0 - 0.5 = 1.4;                 A0 = 1.4 + 0.72 * 1.0 = 2.12
    np.testing.assert_allclose(advantages[:, 0], [2.12, 1.0, 6.684, 4.7], rtol=1e-6)
    np.testing.assert_allclose(returns[:, 0], [2.62, 2.0, 8.184, 6.7], rtol=1e-6)


def test_gae_with_truncated_episode_bootstrapped_in_reward():
    # Same as above but the first episode is truncated after step 1 with V(final obs) = 5.0, which the
    # rollout adds to the reward: r1 = 2 + 0.9 * 5.0 = 6.5.
    rewards = np.array([[1.0], [6.5], [3.0], [4.0]], dtype=np.float32)
    values = np.array([[0.5], [1.0], [1.5], [2.0]], dtype=np.float32)
    episode_starts = np.array([[1.0], [0.0], [1.0], [0.0]], dtype=np.float32)
    advantages, _ = compute_gae(rewards, values, episode_starts, np.array([3.0]), np.array([0.0]), GAMMA, LAM)
    # t=1: delta = 6.5 - 1.0 = 5.5; A1 = 5.5.  t=0: A0 = 1.4 + 0.72 * 5.5 = 5.36
    np.testing.assert_allclose(advantages[:, 0], [5.36, 5.5, 6.684, 4.7], rtol=1e-6)


def test_gae_lambda_zero_is_one_step_td_error_and_one_is_discounted_return():
    rewards = np.array([[1.0], [2.0], [3.0]], dtype=np.float32)
    values = np.array([[0.5], [1.0], [1.5]], dtype=np.float32)
    starts = np.array([[1.0], [0.0], [0.0]], dtype=np.float32)
    td, _ = compute_gae(rewards, values, starts, np.array([2.0]), np.array([0.0]), GAMMA, 0.0)
    # delta_t = r_t + 0.9 V_{t+1} - V_t: [1 + 0.9 - 0.5, 2 + 1.35 - 1.0, 3 + 1.8 - 1.5]
    np.testing.assert_allclose(td[:, 0], [1.4, 2.35, 3.3], rtol=1e-6)
    _, returns = compute_gae(rewards, values, starts, np.array([2.0]), np.array([0.0]), GAMMA, 1.0)
    # lambda = 1: G_2 = 3 + 0.9 * 2 = 4.8, G_1 = 2 + 0.9 * 4.8 = 6.32, G_0 = 1 + 0.9 * 6.32 = 6.688
    np.testing.assert_allclose(returns[:, 0], [6.688, 6.32, 4.8], rtol=1e-6)


def test_gae_columns_are_independent_environments():
    rewards = np.array([[1.0, 0.0], [2.0, 1.0]], dtype=np.float32)
    values = np.zeros((2, 2), dtype=np.float32)
    starts = np.array([[1.0, 1.0], [0.0, 1.0]], dtype=np.float32)
    advantages, _ = compute_gae(rewards, values, starts, np.zeros(2), np.zeros(2), 0.5, 1.0)
    # env 0: A1 = 2, A0 = 1 + 0.5 * 2 = 2;  env 1: episode boundary before step 1: A1 = 1, A0 = 0
    np.testing.assert_allclose(advantages, [[2.0, 0.0], [2.0, 1.0]])


class _ConstantEnv(gym.Env):
    """Reward 1 every step; terminates after `terminate_after` steps if set (a time limit truncates otherwise)."""

    observation_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, terminate_after: int | None = None) -> None:
        self.terminate_after = terminate_after
        self.t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        terminated = self.terminate_after is not None and self.t >= self.terminate_after
        return np.zeros(1, np.float32), 1.0, terminated, False, {}


def _model_with_constant_value(terminate: bool, value: float) -> PPO:
    env = make_vec_env(
        lambda: gym.wrappers.TimeLimit(_ConstantEnv(3 if terminate else None), max_episode_steps=3), n_envs=1
    )
    model = PPO("MlpPolicy", env, n_steps=6, batch_size=6, gamma=0.5, gae_lambda=1.0, seed=0)
    with th.no_grad():
        model.policy.value_net.weight.zero_()
        model.policy.value_net.bias.fill_(value)
    return model


@pytest.mark.parametrize("terminate", [False, True])
def test_rollout_bootstraps_truncation_but_not_termination(terminate: bool):
    # V = 2.0 everywhere. Episodes last 3 steps (steps 0-2 and 3-5).
    # Truncated by the time limit: the last reward gets gamma * V(final obs) = 0.5 * 2 = 1.0 added -> 2.0,
    # and since 2 = 1 / (1 - 0.5) is the exact value of an endless stream of rewards 1, every advantage is 0.
    # Terminated: no bootstrap; A2 = 1 - 2 = -1, A1 = 1 + 0.5 * 0 ... computed below.
    model = _model_with_constant_value(terminate, 2.0)
    model.learn(6)
    buffer = model.rollout_buffer
    np.testing.assert_array_equal(buffer.episode_starts[:, 0], [1, 0, 0, 1, 0, 0])
    if terminate:
        np.testing.assert_allclose(buffer.rewards[:, 0], [1, 1, 1, 1, 1, 1])
        # A2 = r2 - V2 = -1; A1 = r1 + 0.5 V2 - V1 + 0.5 A2 = 1 + 1 - 2 - 0.5 = -0.5; A0 = 0 + 0.5 * -0.5 = -0.25
        np.testing.assert_allclose(buffer.advantages[:, 0], [-0.25, -0.5, -1.0, -0.25, -0.5, -1.0], atol=1e-6)
    else:
        np.testing.assert_allclose(buffer.rewards[:, 0], [1, 1, 2, 1, 1, 2])
        np.testing.assert_allclose(buffer.advantages[:, 0], np.zeros(6), atol=1e-6)


def test_scan_equals_the_step_by_step_recurrence_on_long_rollouts():
    # the straightforward loop the scan replaces, on 2048 steps x 3 envs with random episode boundaries
    rng = np.random.default_rng(0)
    rewards = rng.normal(size=(2048, 3)).astype(np.float32)
    values = rng.normal(size=(2048, 3)).astype(np.float32)
    episode_starts = (rng.random((2048, 3)) < 0.01).astype(np.float32)
    last_values, last_dones = rng.normal(size=3).astype(np.float32), np.array([0.0, 1.0, 0.0])
    expected = np.zeros((2048, 3))
    next_value, next_non_terminal, gae = last_values.astype(np.float64), 1.0 - last_dones, np.zeros(3)
    for t in reversed(range(2048)):
        delta = rewards[t] + 0.99 * next_value * next_non_terminal - values[t]
        gae = delta + 0.99 * 0.95 * next_non_terminal * gae
        expected[t] = gae
        next_value, next_non_terminal = values[t], 1.0 - episode_starts[t]
    advantages, returns = compute_gae(rewards, values, episode_starts, last_values, last_dones, 0.99, 0.95)
    np.testing.assert_allclose(advantages, expected, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(returns, expected + values, rtol=1e-5, atol=1e-5)
