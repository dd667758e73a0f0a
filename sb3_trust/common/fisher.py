"""Fisher-vector products of the mean KL between the rollout policy and the current policy.

TRPO needs ``F v`` for the Fisher information ``F`` of the mean KL with respect to the actor's parameters
(the KL's Hessian at the old parameters). Two ways to get it:

- ``"analytic"``: ``F v = J^T M J v / B``, with ``J v`` by forward-mode differentiation of the distribution's
  parameters, ``M`` the closed-form Fisher metric of the distribution (:func:`fisher_outputs`), and ``J^T``
  by one ordinary backward pass. No second derivative is taken.
- ``"double_backprop"``: the gradient of ``(grad KL) . v``, differentiating through the KL twice (what
  sb3-contrib does). Works for any distribution; the analytic one falls back to it where no closed form is
  known.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

import torch as th
from stable_baselines3.common.distributions import Distribution, kl_divergence
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn
from torch.func import functional_call, jvp

from sb3_trust.common.distributions import fisher_outputs
from sb3_trust.common.math import flatten, unflatten_like

FisherVectorProduct = Callable[[th.Tensor], th.Tensor]
FVP_METHODS = ("analytic", "double_backprop")


def mean_kl(old: Distribution, new: Distribution) -> th.Tensor:
    """Mean over the batch of ``KL(old || new)``, each KL summed over action dimensions.

    SB3's ``kl_divergence`` returns one KL per action dimension for Gaussian and Bernoulli distributions;
    they are summed here (the KL of the joint distribution), where sb3-contrib's TRPO averages them.
    """
    kl = kl_divergence(old, new)
    return (kl.sum(dim=-1) if kl.dim() > 1 else kl).mean()


def detached_distribution(policy: ActorCriticPolicy, obs: th.Tensor | dict[str, th.Tensor]) -> Distribution:
    """The policy's current action distribution, evaluated without gradient and safe from later calls
    (SB3's ``get_distribution`` returns a shared object that the next call overwrites)."""
    with th.no_grad():
        return copy.copy(policy.get_distribution(obs))


class _DistributionParameters(nn.Module):
    """``obs -> parameters of the action distribution``, as a module so ``functional_call`` can swap weights."""

    def __init__(self, policy: ActorCriticPolicy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs: th.Tensor | dict[str, th.Tensor]) -> tuple[th.Tensor, ...]:
        found = fisher_outputs(self.policy.get_distribution(obs))
        assert found is not None  # the caller checked that the distribution has a closed form
        return tuple(found[0])


def make_fisher_vector_product(
    policy: ActorCriticPolicy,
    actor_params: list[nn.Parameter],
    obs: th.Tensor | dict[str, th.Tensor],
    damping: float,
    method: str = "analytic",
) -> tuple[FisherVectorProduct, str]:
    """``v -> (F + damping I) v`` at the policy's current parameters, on the observations ``obs``.

    :return: the product function and the method actually used (``"double_backprop"`` when ``"analytic"``
        was asked for a distribution without closed form)
    """
    distribution = policy.get_distribution(obs)
    found = fisher_outputs(distribution) if method == "analytic" else None
    if found is None:
        return _double_backprop_fvp(policy, actor_params, obs, damping), "double_backprop"

    outputs, metric = found
    batch_size = outputs[0].shape[0]
    names = {id(p): name for name, p in policy.named_parameters()}
    param_names = ["policy." + names[id(p)] for p in actor_params]
    module = _DistributionParameters(policy)
    primals = tuple(p.detach() for p in actor_params)

    def outputs_of(*values: th.Tensor) -> tuple[th.Tensor, ...]:
        # tie_weights=False: the aliases of a shared features extractor are one module object, so replacing
        # the parameter under one name replaces it under all (with tie_weights=True, torch 2.13 fails to
        # restore the original parameters of such a module after the call)
        return functional_call(module, dict(zip(param_names, values, strict=True)), (obs,), tie_weights=False)

    def fvp(vector: th.Tensor) -> th.Tensor:
        tangents = tuple(unflatten_like(vector, actor_params))
        _, jacobian_vector = jvp(outputs_of, primals, tangents)  # type: ignore[misc]
        weighted = metric(list(jacobian_vector))
        grads = th.autograd.grad(outputs, actor_params, grad_outputs=weighted, retain_graph=True)
        return flatten(grads) / batch_size + damping * vector

    return fvp, "analytic"


def _double_backprop_fvp(
    policy: ActorCriticPolicy, actor_params: list[nn.Parameter], obs: th.Tensor | dict[str, th.Tensor], damping: float
) -> FisherVectorProduct:
    old = detached_distribution(policy, obs)
    kl = mean_kl(old, policy.get_distribution(obs))
    grad_kl = flatten(th.autograd.grad(kl, actor_params, create_graph=True))

    def fvp(vector: th.Tensor) -> th.Tensor:
        grads = th.autograd.grad(grad_kl @ vector, actor_params, retain_graph=True)
        return flatten(grads) + damping * vector

    return fvp
