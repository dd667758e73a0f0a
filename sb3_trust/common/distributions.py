"""Closed-form log-probabilities, entropies and Fisher metrics of SB3's action distributions.

SB3 builds a ``torch.distributions`` object (with argument validation) for every forward pass. For the
distributions on the hot path, a diagonal Gaussian with state-independent log-std and a categorical, the
same numbers are a few tensor operations; tests check them against SB3's objects to 1e-6.

The Fisher metric part serves TRPO: the Fisher information of the mean KL with respect to the network's
parameters is ``J^T M J / B`` where ``J`` is the Jacobian of the distribution's parameters (Gaussian mean and
std, categorical or Bernoulli logits) with respect to the network's, and ``M`` the Fisher information of the
distribution with respect to its own parameters, known in closed form. Applying ``M`` needs no second
derivative of the KL.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch as th
from stable_baselines3.common.distributions import (
    BernoulliDistribution,
    CategoricalDistribution,
    DiagGaussianDistribution,
    Distribution,
    MultiCategoricalDistribution,
    StateDependentNoiseDistribution,
)

LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def gaussian_log_prob(actions: th.Tensor, mean: th.Tensor, log_std: th.Tensor) -> th.Tensor:
    """Sum over action dimensions of ``log N(actions; mean, exp(log_std)^2)``."""
    z = (actions - mean) * th.exp(-log_std)
    return (-0.5 * z.square() - log_std - LOG_SQRT_2PI).sum(dim=-1)


def gaussian_entropy(log_std: th.Tensor, batch_size: int) -> th.Tensor:
    """Entropy of a diagonal Gaussian whose log-std does not depend on the state, repeated per sample."""
    return gaussian_entropy_value(log_std).expand(batch_size)


def gaussian_entropy_value(log_std: th.Tensor) -> th.Tensor:
    """That entropy once (the same for every sample); d entropy / d log_std is 1 per dimension."""
    return log_std.sum() + log_std.numel() * (0.5 + LOG_SQRT_2PI)


def categorical_log_prob_entropy(logits: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """Log-probability of integer ``actions`` (any shape broadcastable to ``(batch,)``) and entropy."""
    log_p = th.log_softmax(logits, dim=-1)
    log_prob = log_p.gather(-1, actions.long().reshape(-1, 1)).squeeze(-1)
    entropy = -(log_p.exp() * log_p).sum(dim=-1)
    return log_prob, entropy


def categorical_sample(logits: th.Tensor) -> th.Tensor:
    """One action per row of ``logits``, the draw of ``torch.distributions.Categorical(logits=logits).sample()``
    (SB3's ``CategoricalDistribution``) bit for bit: the same normalization, the same probabilities, the same
    ``torch.multinomial`` call on the generator, without building the distribution and validating its arguments
    (a third of the time for one row)."""
    normalized = logits - logits.logsumexp(dim=-1, keepdim=True)
    probs = th.softmax(normalized, dim=-1)
    return th.multinomial(probs.reshape(-1, probs.shape[-1]), 1, True).T.reshape(probs.shape[:-1])


# --- Fisher metric of the distribution with respect to its own parameters --------------------------------

MetricFn = Callable[[list[th.Tensor]], list[th.Tensor]]


def fisher_outputs(distribution: Distribution) -> tuple[list[th.Tensor], MetricFn] | None:
    """The distribution's parameters as tensors that depend on the network, and ``u -> M u`` for them.

    Per sample, with sums over action dimensions as SB3's KL does:

    - diagonal Gaussian (also gSDE's, a Gaussian per sample): outputs ``(mean, std)``,
      ``M = diag(1 / std^2, 2 / std^2)``;
    - categorical over ``k`` actions: outputs the log-probabilities ``l`` (SB3's normalized logits),
      ``M = diag(p) - p p^T``;
    - several categoricals (``MultiDiscrete``): the block-diagonal sum of the above;
    - independent Bernoullis (``MultiBinary``): outputs the logits, ``M = diag(p (1 - p))``.

    Returns ``None`` for a distribution this module does not know; callers then fall back to
    double backpropagation through the KL.
    """
    if isinstance(distribution, DiagGaussianDistribution | StateDependentNoiseDistribution):
        normal = distribution.distribution
        inv_var = normal.scale.detach().square().reciprocal()

        def gaussian_metric(u: list[th.Tensor]) -> list[th.Tensor]:
            return [u[0] * inv_var, 2.0 * u[1] * inv_var]

        return [normal.loc, normal.scale], gaussian_metric

    if isinstance(distribution, CategoricalDistribution):
        return [distribution.distribution.logits], _categorical_metric([distribution.distribution.probs.detach()])

    if isinstance(distribution, MultiCategoricalDistribution):
        parts = distribution.distribution
        return [d.logits for d in parts], _categorical_metric([d.probs.detach() for d in parts])

    if isinstance(distribution, BernoulliDistribution):
        probs = distribution.distribution.probs.detach()
        weight = probs * (1.0 - probs)
        return [distribution.distribution.logits], lambda u: [u[0] * weight]

    return None


def kl_terms_per_sample(distribution: Distribution) -> int:
    """How many terms SB3's ``kl_divergence`` returns per sample: one per action dimension for diagonal
    Gaussians (gSDE included) and Bernoullis, one for categoricals (``MultiDiscrete``'s already summed)."""
    if isinstance(distribution, DiagGaussianDistribution | StateDependentNoiseDistribution):
        return int(distribution.distribution.loc.shape[-1])
    if isinstance(distribution, BernoulliDistribution):
        return int(distribution.distribution.logits.shape[-1])
    return 1


def _categorical_metric(probs: list[th.Tensor]) -> MetricFn:
    def metric(u: list[th.Tensor]) -> list[th.Tensor]:
        return [p * (ui - (p * ui).sum(dim=-1, keepdim=True)) for p, ui in zip(probs, u, strict=True)]

    return metric
