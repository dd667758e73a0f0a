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
    rewards = np.asarray(rewards, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    # [s_{t+1} in the same episode as s_t], and V(s_{t+1}) (the last values after the final step)
    next_non_terminal = np.concatenate([1.0 - episode_starts[1:], 1.0 - np.asarray(last_dones)[None]])
    next_values = np.concatenate([values[1:], np.asarray(last_values, dtype=np.float64).reshape(1, -1)])
    # delta_t = r_t + gamma * V(s_{t+1}) * [same episode] - V(s_t), all steps at once
    deltas = rewards + gamma * next_values * next_non_terminal - values
    # A_t = delta_t + gamma * lambda * [same episode] * A_{t+1}: a linear recurrence, solved by a scan
    advantages = discounted_scan(deltas, gamma * gae_lambda * next_non_terminal).astype(np.float32)
    return advantages, advantages + values.astype(np.float32)


def discounted_scan(terms: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """``y_t = terms_t + factors_t * y_{t+1}`` for ``t = T-1 .. 0`` with ``y_T = 0``, along axis 0.

    A Python loop over ``T`` steps costs microseconds per step; the recurrence is associative in the pairs
    ``(factor, term)``, so log2(T) whole-array passes (a Hillis-Steele scan, from the end) give the same values
    up to the order of float64 additions.
    """
    y = terms[::-1].copy()
    f = factors[::-1].copy()
    shift = 1
    while shift < len(y):
        y[shift:] = y[shift:] + f[shift:] * y[:-shift]
        f[shift:] = f[shift:] * f[:-shift]
        shift *= 2
    return y[::-1]
