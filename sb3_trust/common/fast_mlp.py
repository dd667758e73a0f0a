"""Forward and backward passes of plain MLP actor-critics written out, for training steps without autograd.

A PPO minibatch of 64 through the specification's two 256-unit networks is about 0.45 ms of arithmetic; PyTorch
spends several times that recording and replaying the autograd graph of some eighty small operations. For the
structure that covers the specification's policies, a Gaussian actor and a critic that are each a stack of
``Linear`` layers with Tanh or ReLU between them (separate networks, or one shared trunk with two heads), the
gradients are a handful of matrix products, so :class:`PlainActorCritic` computes them directly: the same
numbers as autograd to float rounding (tests compare both on fixed data), written into each parameter's
``.grad`` so that gradient clipping and the optimizer run unchanged.

Everything else (categorical or gSDE actors, images, other activations, custom extractors or methods) returns
None from :meth:`PlainActorCritic.build` and trains through autograd.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor
from torch import nn
from torch.nn import functional as F

from sb3_trust.common.distributions import LOG_SQRT_2PI, gaussian_entropy_value
from sb3_trust.common.policies import SharedMlpExtractor, TrustActorCriticPolicy, flattens_only

_ACTIVATIONS = {nn.Tanh: "tanh", nn.ReLU: "relu"}


@dataclass
class _Layer:
    linear: nn.Linear
    activation: str | None  # "tanh", "relu" or None (a linear output)


class PlainMLP:
    """A stack of linear layers, each optionally followed by Tanh or ReLU, as views of the policy's modules."""

    def __init__(self, layers: list[_Layer]) -> None:
        self.layers = layers

    @classmethod
    def from_modules(cls, trunk: nn.Sequential | None, head: nn.Linear | None = None) -> PlainMLP | None:
        modules = [] if trunk is None else list(trunk)
        layers: list[_Layer] = []
        for module in modules:
            if type(module) is nn.Linear:
                layers.append(_Layer(module, None))
            elif type(module) in _ACTIVATIONS and layers and layers[-1].activation is None:
                layers[-1].activation = _ACTIVATIONS[type(module)]
            else:
                return None
        if head is not None:
            layers.append(_Layer(head, None))
        return cls(layers)

    def parameters(self) -> list[th.Tensor]:
        return [p for layer in self.layers for p in (layer.linear.weight, layer.linear.bias)]

    def forward(self, x: th.Tensor) -> list[th.Tensor]:
        """``[x, h_1, ..., h_L]``: the input and every layer's output (after its activation)."""
        outputs = [x]
        for layer in self.layers:
            h = F.linear(x, layer.linear.weight, layer.linear.bias)
            if layer.activation == "tanh":
                h = h.tanh_()
            elif layer.activation == "relu":
                h = h.relu_()
            outputs.append(h)
            x = h
        return outputs

    def backward(self, outputs: list[th.Tensor], grad: th.Tensor, *, input_grad: bool = False) -> th.Tensor | None:
        """Gradients of every weight and bias from ``grad`` (d loss / d output), written into their ``.grad``
        tensors (which must exist: :meth:`PlainActorCritic.backward` provides them); returns d loss / d input
        when ``input_grad``."""
        for i in range(len(self.layers) - 1, -1, -1):
            layer = self.layers[i]
            h = outputs[i + 1]
            # the kernels autograd itself runs for these activations: grad * (1 - h^2) and grad * (h > 0)
            if layer.activation == "tanh":
                grad = th.ops.aten.tanh_backward(grad, h)
            elif layer.activation == "relu":
                grad = th.ops.aten.threshold_backward(grad, h, 0.0)
            weight, bias = layer.linear.weight, layer.linear.bias
            th.mm(grad.t(), outputs[i], out=weight.grad)
            th.sum(grad, 0, out=bias.grad)
            if i > 0 or input_grad:
                grad = grad @ weight
        return grad if input_grad else None


class PlainActorCritic:
    """Closed-form passes of a policy whose actor and critic are plain MLPs (see module docstring).

    ``mean`` is the Gaussian actor's mean, ``values`` the critic's output (one column); the log-std is the
    policy's ``log_std`` parameter, handled by the caller.
    """

    def __init__(
        self, policy: TrustActorCriticPolicy, actor: PlainMLP, critic: PlainMLP, trunk: PlainMLP | None = None
    ) -> None:
        self.policy = policy
        self.trunk = trunk  # a shared trunk: actor and critic are then its two heads
        self.actor: PlainMLP | None = actor
        self.critic = critic
        self.parameters = [p for p in policy.parameters() if p.requires_grad]
        # every parameter's gradient is a view of one flat buffer: its norm and clipping are one operation each
        self.flat_grad = th.zeros(sum(p.numel() for p in self.parameters), device=policy.device)
        self._grad_views: list[th.Tensor] = []
        offset = 0
        for p in self.parameters:
            self._grad_views.append(self.flat_grad[offset : offset + p.numel()].view_as(p))
            offset += p.numel()

    def attach_gradients(self) -> None:
        """Make each parameter's ``.grad`` its view of :attr:`flat_grad` (again, after a ``zero_grad``)."""
        for p, view in zip(self.parameters, self._grad_views, strict=True):
            if p.grad is not view:
                p.grad = view

    @classmethod
    def build(cls, policy: ActorCriticPolicy) -> PlainActorCritic | None:
        # plain_gaussian_trunk: the policy's own behaviour, the actor's plain structure (exact classes)
        if not isinstance(policy, TrustActorCriticPolicy) or policy.plain_gaussian_trunk() is None:
            return None
        if policy.vf_features_extractor is not policy.pi_features_extractor and not flattens_only(
            policy.vf_features_extractor, policy.observation_space
        ):
            return None
        if type(policy.value_net) is not nn.Linear or (
            type(policy.mlp_extractor) is MlpExtractor and type(policy.mlp_extractor.value_net) is not nn.Sequential
        ):
            return None
        extractor = policy.mlp_extractor
        assert isinstance(policy.action_net, nn.Linear)  # checked by plain_gaussian_trunk
        trunk = None
        if isinstance(extractor, SharedMlpExtractor):
            trunk = PlainMLP.from_modules(extractor.shared_net)
            actor, critic = (
                PlainMLP.from_modules(None, policy.action_net),
                PlainMLP.from_modules(None, policy.value_net),
            )
            if trunk is None:
                return None
        else:
            actor = PlainMLP.from_modules(extractor.policy_net, policy.action_net)
            critic = PlainMLP.from_modules(extractor.value_net, policy.value_net)
        if actor is None or critic is None:
            return None
        # the passes must account for every trainable parameter (no extra modules in a subclass)
        covered = {id(p) for net in (trunk, actor, critic) if net is not None for p in net.parameters()}
        covered.add(id(policy.log_std))
        if covered != {id(p) for p in policy.parameters() if p.requires_grad}:
            return None
        return cls(policy, actor, critic, trunk)

    def inputs(self, obs: th.Tensor | dict[str, th.Tensor]) -> th.Tensor:
        """The network input for raw observations (:meth:`TrustActorCriticPolicy.plain_inputs`): in-model
        normalization (fixed during training), flattened, a Dict's entries concatenated."""
        return self.policy.plain_inputs(obs)

    def forward(self, x: th.Tensor, *, actor: bool = True) -> Pass:
        """Mean and values for inputs ``x`` (from :meth:`inputs`); ``actor=False`` skips the actor."""
        trunk_outputs = None if self.trunk is None else self.trunk.forward(x)
        head_input = x if trunk_outputs is None else trunk_outputs[-1]
        critic_outputs = self.critic.forward(head_input)
        actor_outputs = self.actor.forward(head_input) if actor and self.actor is not None else None
        return Pass(trunk_outputs, actor_outputs, critic_outputs)

    def backward(
        self,
        fwd: Pass,
        grad_mean: th.Tensor | None,
        grad_values: th.Tensor,
        grad_log_std: th.Tensor | None = None,
    ) -> None:
        """Write d loss / d parameter to ``.grad`` from d loss / d mean, d loss / d values (shape ``(B, 1)``) and
        d loss / d log_std. Without ``grad_mean`` (critic regression) only the critic's gradients are written."""
        self.attach_gradients()
        if grad_log_std is not None:
            self.policy.log_std.grad.copy_(grad_log_std)  # type: ignore[union-attr]
        shared = fwd.trunk_outputs is not None
        grad_latent = self.critic.backward(fwd.critic_outputs, grad_values, input_grad=shared)
        if grad_mean is not None:
            assert self.actor is not None
            assert fwd.actor_outputs is not None
            grad_actor_latent = self.actor.backward(fwd.actor_outputs, grad_mean, input_grad=shared)
            if grad_latent is not None and grad_actor_latent is not None:  # a shared trunk: both heads feed it
                grad_latent = grad_latent + grad_actor_latent
        if fwd.trunk_outputs is not None:
            assert self.trunk is not None
            assert grad_latent is not None
            self.trunk.backward(fwd.trunk_outputs, grad_latent)


@dataclass
class Pass:
    """The layer outputs of one forward pass of :class:`PlainActorCritic` (what the backward pass needs)."""

    trunk_outputs: list[th.Tensor] | None
    actor_outputs: list[th.Tensor] | None
    critic_outputs: list[th.Tensor]

    @property
    def mean(self) -> th.Tensor:
        assert self.actor_outputs is not None
        return self.actor_outputs[-1]

    @property
    def values(self) -> th.Tensor:
        """The critic's output, flattened to ``(B,)``."""
        return self.critic_outputs[-1].flatten()


class GaussianLogProb:
    """``log N(actions; mean, exp(log_std)^2)`` summed over action dimensions, and its backward pass.

    With ``z = (a - mean) / std``: ``d log p / d mean = z / std`` and ``d log p / d log_std = z^2 - 1``.
    """

    def __init__(self, actions: th.Tensor, mean: th.Tensor, log_std: th.Tensor) -> None:
        self.inv_std = th.exp(-log_std)
        self.z = (actions - mean) * self.inv_std
        self.z_squared = self.z.square()
        self.value = -0.5 * self.z_squared.sum(1) - (log_std.sum() + mean.shape[1] * LOG_SQRT_2PI)

    def backward(self, grad_log_prob: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """d loss / d mean and d loss / d log_std from d loss / d log p (one value per sample)."""
        g = grad_log_prob[:, None]
        return g * self.z * self.inv_std, (g * (self.z_squared - 1.0)).sum(0)


__all__ = ["GaussianLogProb", "Pass", "PlainActorCritic", "PlainMLP", "gaussian_entropy_value"]
