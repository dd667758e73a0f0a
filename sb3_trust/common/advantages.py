"""Generalized advantage estimation (Schulman et al., 2016, https://arxiv.org/abs/1506.02438)."""

from __future__ import annotations

import numpy as np


def compute_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    episode_starts: np.ndarray,
    last_values: np.ndarray,
    last_dones: np.ndarray,
    gamma: float,
    gae_lambda: float,
) -> tuple[np.ndarray, np.ndarray]:
    """GAE(lambda) advantages and lambda-returns for a rollout of ``T`` steps from ``N`` environments.

    Arrays are ``(T, N)``; ``episode_starts[t]`` is 1 where observation ``t`` opened an episode, so
    ``1 - episode_starts[t + 1]`` says whether step ``t``'s successor belongs to the same episode. A
    truncated episode (time limit) is expected to arrive with ``gamma * V(final observation)`` already added to
    its last reward, as SB3's rollout does, and is then cut like a terminal one.

    ``gae_lambda=0`` gives the one-step TD error ``r + gamma V(s') - V(s)``; ``gae_lambda=1`` gives the
    discounted return to the end of the rollout (bootstrapped) minus ``V(s)``.

    :return: ``(advantages, returns)`` with ``returns = advantages + values``, both float32 ``(T, N)``
    """
    n_steps = rewards.shape[0]
    advantages = np.zeros_like(rewards, dtype=np.float32)
    next_values = np.asarray(last_values, dtype=np.float32)
    next_non_terminal = 1.0 - np.asarray(last_dones, dtype=np.float32)
    last_gae = np.zeros_like(next_values)
    for t in reversed(range(n_steps)):
        # delta_t = r_t + gamma * V(s_{t+1}) * [s_{t+1} in the same episode] - V(s_t)
        delta = rewards[t] + gamma * next_values * next_non_terminal - values[t]
        # A_t = delta_t + gamma * lambda * A_{t+1}, cut at episode boundaries
        last_gae = delta + gamma * gae_lambda * next_non_terminal * last_gae
        advantages[t] = last_gae
        next_values = values[t]
        next_non_terminal = 1.0 - episode_starts[t]
    return advantages, advantages + values.astype(np.float32)
