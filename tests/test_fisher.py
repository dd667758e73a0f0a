"""Fisher-vector products against the explicitly built Fisher matrix (the KL's Hessian) of tiny policies."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common import policies as sb3_policies
from torch import nn
from torch.func import functional_call
from torch.nn.utils import parameters_to_vector

from sb3_trust.common.fisher import detached_distribution, make_fisher_vector_product, mean_kl
from sb3_trust.common.math import unflatten_like
from sb3_trust.common.on_policy import split_actor_critic_parameters
from sb3_trust.common.policies import SharedActorCriticPolicy, TrustActorCriticPolicy

OBS_SPACE = spaces.Box(-1.0, 1.0, (3,), np.float32)
ACTION_SPACES = {
    "gaussian": (spaces.Box(-1.0, 1.0, (2,), np.float32), False),
    "gsde": (spaces.Box(-1.0, 1.0, (2,), np.float32), True),
    "categorical": (spaces.Discrete(3), False),
    "multi_categorical": (spaces.MultiDiscrete([2, 3]), False),
    "bernoulli": (spaces.MultiBinary(3), False),
}


@pytest.fixture
def _keep_float64(monkeypatch):
    """SB3's preprocessing casts Box observations to float32; these tests run in float64 to compare to 1e-9."""
    monkeypatch.setattr(sb3_policies, "preprocess_obs", lambda obs, space, normalize_images=True: obs)


def _tiny_policy(action_space: spaces.Space, use_sde: bool) -> TrustActorCriticPolicy:
    policy = TrustActorCriticPolicy(
        OBS_SPACE, action_space, lambda _: 1e-3, net_arch=dict(pi=[4], vf=[4]), use_sde=use_sde, log_std_init=-0.3
    ).double()
    with th.no_grad():  # move away from the orthogonal init's tiny action head so the Fisher is not near 0
        for p in policy.parameters():
            p.add_(0.3 * th.randn_like(p))
    return policy


class _Distribution(nn.Module):
    def __init__(self, policy: TrustActorCriticPolicy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs):
        return self.policy.get_distribution(obs)


def _explicit_fisher(policy, actor_params, obs, reduction: str = "sum") -> th.Tensor:
    """Hessian of theta -> mean KL(pi_old || pi_theta) at theta_old, built entry by entry by autograd."""
    old = detached_distribution(policy, obs)
    names = {id(p): n for n, p in policy.named_parameters()}
    keys = ["policy." + names[id(p)] for p in actor_params]
    module = _Distribution(policy)

    def kl_of(theta: th.Tensor) -> th.Tensor:
        values = unflatten_like(theta, actor_params)
        return mean_kl(old, functional_call(module, dict(zip(keys, values, strict=True)), (obs,)), reduction)

    theta0 = parameters_to_vector(actor_params).detach()
    return th.autograd.functional.hessian(kl_of, theta0)


@pytest.mark.usefixtures("_keep_float64")
@pytest.mark.parametrize("reduction", ["sum", "mean"])
@pytest.mark.parametrize("kind", list(ACTION_SPACES))
def test_fisher_vector_products_equal_explicit_fisher(kind: str, reduction: str):
    action_space, use_sde = ACTION_SPACES[kind]
    policy = _tiny_policy(action_space, use_sde)
    actor_params, _ = split_actor_critic_parameters(policy)
    obs = th.rand(7, 3, dtype=th.float64) * 2 - 1
    fisher = _explicit_fisher(policy, actor_params, obs, reduction)
    assert fisher.abs().max() > 1e-3  # a Fisher worth comparing against
    v = th.randn(fisher.shape[0], dtype=th.float64)
    damping = 0.1
    expected = fisher @ v + damping * v
    analytic, used = make_fisher_vector_product(policy, actor_params, obs, damping, "analytic", reduction)
    assert used == "analytic"
    double_backprop, used = make_fisher_vector_product(policy, actor_params, obs, damping, "double_backprop", reduction)
    assert used == "double_backprop"
    th.testing.assert_close(analytic(v), expected, rtol=1e-9, atol=1e-10)
    th.testing.assert_close(double_backprop(v), expected, rtol=1e-9, atol=1e-10)


@pytest.mark.usefixtures("_keep_float64")
def test_fisher_vector_product_is_linear_and_repeatable():
    policy = _tiny_policy(*ACTION_SPACES["gaussian"])
    actor_params, _ = split_actor_critic_parameters(policy)
    obs = th.rand(5, 3, dtype=th.float64)
    fvp, _ = make_fisher_vector_product(policy, actor_params, obs, 0.0, "analytic")
    n = sum(p.numel() for p in actor_params)
    u, w = th.randn(n, dtype=th.float64), th.randn(n, dtype=th.float64)
    th.testing.assert_close(fvp(2.0 * u + w), 2.0 * fvp(u) + fvp(w))
    th.testing.assert_close(fvp(u), fvp(u), rtol=0, atol=0)


def test_actor_critic_split_follows_structure_not_names():
    # Separate networks: the actor is the policy net, action head and log-std; the critic the rest.
    policy = TrustActorCriticPolicy(OBS_SPACE, ACTION_SPACES["gaussian"][0], lambda _: 1e-3)
    actor, critic = split_actor_critic_parameters(policy)
    named = {id(p): n for n, p in policy.named_parameters()}
    assert sorted(named[id(p)] for p in actor) == sorted(
        ["log_std", "action_net.weight", "action_net.bias"]
        + [n for n, _ in policy.named_parameters() if n.startswith("mlp_extractor.policy_net")]
    )
    assert sorted(named[id(p)] for p in critic) == sorted(
        ["value_net.weight", "value_net.bias"]
        + [n for n, _ in policy.named_parameters() if n.startswith("mlp_extractor.value_net")]
    )
    # A shared trunk belongs to the actor (the distribution depends on it); only the value head is the critic's.
    shared = SharedActorCriticPolicy(OBS_SPACE, spaces.Discrete(3), lambda _: 1e-3)
    actor, critic = split_actor_critic_parameters(shared)
    named = {id(p): n for n, p in shared.named_parameters()}
    assert sorted(named[id(p)] for p in critic) == ["value_net.bias", "value_net.weight"]
    assert any(named[id(p)].startswith("mlp_extractor.shared_net") for p in actor)


def test_fisher_vector_product_leaves_shared_extractor_parameters_in_place():
    # A Dict policy shares one features extractor (with a CNN) between actor and critic under three
    # attribute names; the forward-mode product must put back the very same parameter objects.
    from stable_baselines3.common.envs import SimpleMultiObsEnv

    from sb3_trust import TRPO

    # built through the algorithm, which transposes the image to channel-first for SB3's CNN
    policy = TRPO("MultiInputPolicy", SimpleMultiObsEnv(random_start=True), n_steps=64, batch_size=32).policy
    actor, _ = split_actor_critic_parameters(policy)
    samples = [policy.observation_space.sample() for _ in range(4)]
    obs, _ = policy.obs_to_tensor({k: np.stack([s[k] for s in samples]) for k in samples[0]})
    before = {name: id(p) for name, p in policy.named_parameters()}
    fvp, used = make_fisher_vector_product(policy, actor, obs, 0.1, "analytic")
    fvp(th.randn(sum(p.numel() for p in actor)))
    assert used == "analytic"
    assert {name: id(p) for name, p in policy.named_parameters()} == before


@pytest.mark.parametrize("policy_class", [TrustActorCriticPolicy, SharedActorCriticPolicy])
def test_hand_written_mlp_jacobian_vector_product_equals_torch_func(policy_class):
    from sb3_trust.common.fisher import _functional_jacobian_vector_product, _mlp_jacobian_vector_product

    # float32, with observation normalization: Tanh separate networks and the shared ReLU trunk
    policy = policy_class(OBS_SPACE, ACTION_SPACES["gaussian"][0], lambda _: 1e-3, normalize_observations=True)
    policy.update_normalization(np.random.default_rng(0).normal(0.3, 2.0, size=(100, 3)))
    with th.no_grad():
        policy.action_net.weight.normal_()
    actor, _ = split_actor_critic_parameters(policy)
    obs = th.rand(16, 3) * 4 - 2
    tangents = [th.randn_like(p) for p in actor]
    by_hand = _mlp_jacobian_vector_product(policy, actor, obs)
    assert by_hand is not None
    for got, want in zip(
        by_hand(tangents), _functional_jacobian_vector_product(policy, actor, obs)(tangents), strict=True
    ):
        th.testing.assert_close(got, want, rtol=1e-5, atol=1e-5)
