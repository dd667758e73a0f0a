"""Running statistics kept inside the policy, so ``model.save()`` stores them with the weights.

The statistics live in ``torch`` buffers: they are part of the policy's ``state_dict`` (saved and loaded with
the zip) but are not parameters, so no optimizer or gradient ever touches them. They change only when the
algorithm calls :meth:`update` with freshly collected data.
"""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
from torch import nn

from sb3_trust.common.validation import ArgumentError


class RunningMeanStd(nn.Module):
    """Mean and variance of a stream of arrays, merged batch by batch (Chan et al., 1979).

    Statistics are accumulated in float64; a float32 copy of ``mean`` and ``1 / std`` is cached for the
    forward pass, so normalizing costs one subtraction and one multiplication.

    :param shape: shape of one sample
    :param epsilon: initial pseudo-count, and the variance floor used when dividing
    """

    mean: th.Tensor
    var: th.Tensor
    count: th.Tensor
    _mean32: th.Tensor
    _inv_std32: th.Tensor

    def __init__(self, shape: tuple[int, ...] = (), epsilon: float = 1e-8) -> None:
        super().__init__()
        self.epsilon = epsilon
        self.register_buffer("mean", th.zeros(shape, dtype=th.float64))
        self.register_buffer("var", th.ones(shape, dtype=th.float64))
        self.register_buffer("count", th.tensor(1e-4, dtype=th.float64))
        self.register_buffer("_mean32", th.zeros(shape, dtype=th.float32), persistent=False)
        self.register_buffer("_inv_std32", th.ones(shape, dtype=th.float32), persistent=False)
        self.register_load_state_dict_post_hook(lambda module, _keys: module._refresh_cache())
        self._refresh_cache()

    def _refresh_cache(self) -> None:
        with th.no_grad():
            self._mean32.copy_(self.mean)
            self._inv_std32.copy_(th.rsqrt(self.var + self.epsilon))

    @th.no_grad()
    def update(self, batch: np.ndarray) -> None:
        """Merge a batch of samples (first axis = samples) into the statistics."""
        batch = np.asarray(batch, dtype=np.float64).reshape((-1, *self.mean.shape))
        batch_count = batch.shape[0]
        if batch_count == 0:
            return
        batch_mean = th.as_tensor(batch.mean(axis=0), dtype=th.float64)  # 0-d for scalar statistics
        batch_var = th.as_tensor(batch.var(axis=0), dtype=th.float64)
        total = self.count + batch_count
        delta = batch_mean - self.mean
        m2 = self.var * self.count + batch_var * batch_count + delta.square() * self.count * batch_count / total
        self.mean.add_(delta * batch_count / total)
        self.var.copy_(m2 / total)
        self.count.copy_(total)
        self._refresh_cache()

    def normalize(self, x: th.Tensor, clip: float | None = None) -> th.Tensor:
        out = (x - self._mean32) * self._inv_std32
        return out if clip is None else out.clamp(-clip, clip)

    @property
    def std(self) -> th.Tensor:
        return th.sqrt(self.var + self.epsilon)


def _normalizable(space: spaces.Space) -> bool:
    return isinstance(space, spaces.Box) and np.issubdtype(space.dtype, np.floating)


class ObservationNormalizer(nn.Module):
    """Normalizes observations with running statistics: one :class:`RunningMeanStd` per float ``Box``
    (for a ``Dict`` space, one per float ``Box`` entry; integer, discrete and image entries pass through).

    :param observation_space: the policy's observation space
    :param clip: normalized values are clipped to ``[-clip, clip]`` (as SB3's ``VecNormalize``)
    """

    def __init__(self, observation_space: spaces.Space, clip: float = 10.0) -> None:
        super().__init__()
        self.clip = clip
        self.is_dict = isinstance(observation_space, spaces.Dict)
        if isinstance(observation_space, spaces.Dict):
            self.stats = nn.ModuleDict(
                {
                    key: RunningMeanStd(space.shape)  # type: ignore[arg-type]
                    for key, space in observation_space.spaces.items()
                    if _normalizable(space)
                }
            )
        elif _normalizable(observation_space):
            self.stats = nn.ModuleDict({"obs": RunningMeanStd(observation_space.shape)})  # type: ignore[arg-type]
        else:
            raise ArgumentError(
                f"normalize_observations needs a float Box or a Dict with float Box entries, got {observation_space}"
            )

    def update(self, observations: np.ndarray | dict[str, np.ndarray]) -> None:
        if isinstance(observations, dict):
            for key, rms in self.stats.items():
                rms.update(observations[key])  # type: ignore[operator]
        else:
            self.stats["obs"].update(observations)  # type: ignore[operator]

    def forward(self, observations: th.Tensor | dict[str, th.Tensor]) -> th.Tensor | dict[str, th.Tensor]:
        if isinstance(observations, dict):
            out = dict(observations)
            for key, rms in self.stats.items():
                out[key] = rms.normalize(observations[key].float(), self.clip)  # type: ignore[operator]
            return out
        return self.stats["obs"].normalize(observations.float(), self.clip)  # type: ignore[operator]


class RewardScaler(nn.Module):
    """Return-based reward scaling (as SB3's ``VecNormalize(norm_reward=True)``): rewards are divided by the
    running standard deviation of the discounted return, which keeps value targets near unit scale.

    The per-environment discounted return is transient; the running variance is a buffer, saved with the
    policy.
    """

    def __init__(self, clip: float = 10.0) -> None:
        super().__init__()
        self.clip = clip
        self.return_stats = RunningMeanStd(())
        self._returns: np.ndarray | None = None

    def scale_rollout(self, rewards: np.ndarray, episode_ends: np.ndarray, gamma: float) -> np.ndarray:
        """Scale a rollout's rewards ``(n_steps, n_envs)``: the discounted return of each environment is
        carried through the rollout (and across rollouts), merged into the statistics, and every reward is
        divided by the resulting standard deviation. ``episode_ends[t]`` is 1 where step ``t`` ended an
        episode (its return restarts from 0)."""
        if self._returns is None or self._returns.shape != rewards.shape[1:]:
            self._returns = np.zeros(rewards.shape[1:], dtype=np.float64)
        returns = np.empty(rewards.shape, dtype=np.float64)
        running = self._returns
        for t in range(len(rewards)):
            running = running * gamma + rewards[t]
            returns[t] = running
            running = running * (1.0 - episode_ends[t])
        self._returns = running
        self.return_stats.update(returns.reshape(-1))
        std = float(self.return_stats.std)
        return np.clip(rewards / std, -self.clip, self.clip).astype(np.float32)
