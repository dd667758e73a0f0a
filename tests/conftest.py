"""Shared test set-up: one thread (the CI machine has two cores) and small helpers."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution

from sb3_trust.common.policies import structure_key

th.set_num_threads(1)


@pytest.fixture(autouse=True)
def _seed() -> None:
    th.manual_seed(0)


@pytest.fixture
def autograd_only() -> Callable[[Any], None]:
    """``autograd_only(model)``: ``model`` trains through autograd from now on, not the closed-form passes (its
    cache of them says there are none, for its current policy structure)."""

    def force(model: Any) -> None:
        model._plain_net = (model.policy, None, structure_key(model.policy))

    return force


@pytest.fixture
def replayed_randomness(
    monkeypatch: pytest.MonkeyPatch,
) -> Callable[..., contextlib.AbstractContextManager[None]]:
    """``replayed_randomness(noise, orders, n_envs=1)``: a context in which SB3 / sb3-contrib and sb3-trust draw
    the same randomness, so that their training runs can be compared number for number.

    - Gaussian action noise: each row of ``noise`` (shape ``(n_envs, action_dim)``), step by step. SB3 samples
      through ``DiagGaussianDistribution.sample`` every step; sb3-trust draws a rollout's noise at its start
      with ``np.random.standard_normal``.
    - Minibatch orders: the arrays of ``orders`` in turn, for SB3's ``np.random.permutation`` (its rollout
      buffer's ``get``) and for sb3-trust's ``th.randperm``. SB3 flattens a rollout env by env (row
      ``env * n_steps + step``), sb3-trust step by step (row ``step * n_envs + env``): with ``n_envs`` > 1 the
      orders reach sb3-trust translated, so that both visit the same transitions in the same order.
    """

    @contextlib.contextmanager
    def replay(noise: np.ndarray, orders: list[np.ndarray], n_envs: int = 1) -> Iterator[None]:
        rows, permutations = iter(noise), iter(orders)

        def randperm(n: int, device: Any = None) -> th.Tensor:
            order = next(permutations)  # SB3's rows
            n_steps = n // n_envs
            return th.as_tensor((order % n_steps) * n_envs + order // n_steps)

        def sample(self: Any) -> th.Tensor:
            return self.distribution.mean + self.distribution.stddev * th.as_tensor(next(rows))

        with monkeypatch.context() as patch:
            patch.setattr(DiagGaussianDistribution, "sample", sample)
            patch.setattr(np.random, "standard_normal", lambda shape: np.stack([next(rows) for _ in range(shape[0])]))
            patch.setattr(np.random, "permutation", lambda n: next(permutations))
            patch.setattr(th, "randperm", randperm)
            yield

    return replay
