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

from sb3_trust.common.distributions import fisher_outputs, kl_terms_per_sample
from sb3_trust.common.math import flatten, unflatten_like
from sb3_trust.common.policies import TrustActorCriticPolicy

FisherVectorProduct = Callable[[th.Tensor], th.Tensor]
FVP_METHODS = ("analytic", "double_backprop")


ACTION_REDUCTIONS = ("mean", "sum")


def mean_kl(old: Distribution, new: Distribution, action_reduction: str = "sum") -> th.Tensor:
    """Mean over the batch of ``KL(old || new)``.

    SB3's ``kl_divergence`` returns one KL per action dimension for Gaussian and Bernoulli distributions.
    ``action_reduction="sum"`` adds them up (the KL of the joint action distribution, as in the TRPO paper and
    OpenAI baselines); ``"mean"`` averages them (sb3-contrib's TRPO: ``kl_divergence(...).mean()``), which is
    the joint KL divided by the number of action dimensions.
    """
    kl = kl_divergence(old, new)
    if kl.dim() > 1:
        kl = kl.mean(dim=-1) if action_reduction == "mean" else kl.sum(dim=-1)
    return kl.mean()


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
    action_reduction: str = "sum",
) -> tuple[FisherVectorProduct, str]:
    """``v -> (F + damping I) v`` at the policy's current parameters, on the observations ``obs``, for the
    Fisher matrix ``F`` of :func:`mean_kl` with the same ``action_reduction``.

    :return: the product function and the method actually used (``"double_backprop"`` when ``"analytic"``
        was asked for a distribution without closed form)
    """
    distribution = policy.get_distribution(obs)
    found = fisher_outputs(distribution) if method == "analytic" else None
    if found is None:
        return _double_backprop_fvp(policy, actor_params, obs, damping, action_reduction), "double_backprop"

    outputs, metric = found
    # the mean over the batch, and with action_reduction="mean" over the KL's per-sample terms
    normalizer = outputs[0].shape[0] * (kl_terms_per_sample(distribution) if action_reduction == "mean" else 1)
    jacobian_vector_product = _mlp_jacobian_vector_product(policy, actor_params, obs)
    if jacobian_vector_product is None:
        jacobian_vector_product = _functional_jacobian_vector_product(policy, actor_params, obs)

    def fvp(vector: th.Tensor) -> th.Tensor:
        weighted = metric(jacobian_vector_product(unflatten_like(vector, actor_params)))
        grads = th.autograd.grad(outputs, actor_params, grad_outputs=weighted, retain_graph=True)
        return flatten(grads) / normalizer + damping * vector

    return fvp, "analytic"


JacobianVectorProduct = Callable[[list[th.Tensor]], list[th.Tensor]]


def _functional_jacobian_vector_product(
    policy: ActorCriticPolicy, actor_params: list[nn.Parameter], obs: th.Tensor | dict[str, th.Tensor]
) -> JacobianVectorProduct:
    """``J v`` for any policy, by ``torch.func.jvp`` through ``get_distribution`` with swapped parameters."""
    names = {id(p): name for name, p in policy.named_parameters()}
    param_names = ["policy." + names[id(p)] for p in actor_params]
    module = _DistributionParameters(policy)
    primals = tuple(p.detach() for p in actor_params)

    def outputs_of(*values: th.Tensor) -> tuple[th.Tensor, ...]:
        # tie_weights=False: the aliases of a shared features extractor are one module object, so replacing
        # the parameter under one name replaces it under all (with tie_weights=True, torch 2.13 fails to
        # restore the original parameters of such a module after the call)
        return functional_call(module, dict(zip(param_names, values, strict=True)), (obs,), tie_weights=False)

    def jacobian_vector_product(tangents: list[th.Tensor]) -> list[th.Tensor]:
        _, jacobian_vector = jvp(outputs_of, primals, tuple(tangents))  # type: ignore[misc]
        return list(jacobian_vector)

    return jacobian_vector_product


def _mlp_jacobian_vector_product(
    policy: ActorCriticPolicy, actor_params: list[nn.Parameter], obs: th.Tensor | dict[str, th.Tensor]
) -> JacobianVectorProduct | None:
    """``J v`` written out for the plain MLP Gaussian actor (``plain_gaussian_trunk``): tangents pushed
    through each layer by hand, ``dz = dh W^T + h dW^T + db`` then the activation's derivative, on activations
    computed once. Same numbers as ``torch.func.jvp`` without its per-call cost. None for other policies."""
    if not isinstance(policy, TrustActorCriticPolicy):
        return None
    trunk = policy.plain_gaussian_trunk()
    if trunk is None:
        return None
    linears: list[nn.Linear] = [m for m in trunk if isinstance(m, nn.Linear)] + [policy.action_net]  # type: ignore[list-item]
    structure = [p for layer in linears for p in (layer.weight, layer.bias)] + [policy.log_std]
    if {id(p) for p in structure} != {id(p) for p in actor_params} or len(structure) != len(actor_params):
        return None
    position = {id(p): i for i, p in enumerate(actor_params)}

    with th.no_grad():  # inputs of every linear layer and the derivative of the activation after it
        h = policy.plain_inputs(obs, policy.log_std.dtype)
        inputs: list[th.Tensor] = []
        derivatives: list[th.Tensor | None] = []
        modules = list(trunk)
        for i, module in enumerate(modules):
            if isinstance(module, nn.Linear):
                inputs.append(h)
                h = module(h)
                following = modules[i + 1] if i + 1 < len(modules) else None
                if isinstance(following, nn.Tanh):
                    h = th.tanh(h)
                    derivatives.append(1.0 - h.square())
                elif isinstance(following, nn.ReLU):
                    derivatives.append((h > 0).to(h.dtype))
                    h = th.relu(h)
                else:
                    derivatives.append(None)
        inputs.append(h)  # input of the mean head
        derivatives.append(None)
        scale = th.exp(policy.log_std).expand(h.shape[0], -1)

    def jacobian_vector_product(tangents: list[th.Tensor]) -> list[th.Tensor]:
        dh: th.Tensor | None = None
        for layer, h_in, derivative in zip(linears, inputs, derivatives, strict=True):
            d_weight = tangents[position[id(layer.weight)]]
            d_bias = tangents[position[id(layer.bias)]]
            dz = th.addmm(d_bias, h_in, d_weight.T)
            if dh is not None:
                dz = dz + dh @ layer.weight.detach().T
            dh = dz if derivative is None else dz * derivative
        assert dh is not None
        d_log_std = tangents[position[id(policy.log_std)]]
        return [dh, scale * d_log_std]

    return jacobian_vector_product


def _double_backprop_fvp(
    policy: ActorCriticPolicy,
    actor_params: list[nn.Parameter],
    obs: th.Tensor | dict[str, th.Tensor],
    damping: float,
    action_reduction: str,
) -> FisherVectorProduct:
    old = detached_distribution(policy, obs)
    kl = mean_kl(old, policy.get_distribution(obs), action_reduction)
    grad_kl = flatten(th.autograd.grad(kl, actor_params, create_graph=True))

    def fvp(vector: th.Tensor) -> th.Tensor:
        grads = th.autograd.grad(grad_kl @ vector, actor_params, retain_graph=True)
        return flatten(grads) + damping * vector

    return fvp
