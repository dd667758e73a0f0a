"""TRPO: trust region respected, exact restore on rejection, determinism, spaces, validation, zips."""

from __future__ import annotations

import zipfile

import gymnasium as gym
import numpy as np
import pytest
import sb3_contrib
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import (
    IdentityEnv,
    IdentityEnvBox,
    IdentityEnvMultiBinary,
    IdentityEnvMultiDiscrete,
    SimpleMultiObsEnv,
)
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from torch import nn
from torch.nn.utils import parameters_to_vector

from sb3_trust import TRPO
from sb3_trust.common.fisher import detached_distribution, mean_kl
from sb3_trust.common.policies import TrustActorCriticPolicy

SMALL = dict(n_steps=256, batch_size=64, policy_kwargs=dict(net_arch=dict(pi=[32, 32], vf=[32, 32])))


class _KLRecorder(TRPO):
    """TRPO that measures, independently of its own logging, the KL between the policy before and after
    each update on the whole rollout."""

    def train(self) -> None:
        obs = self.rollout_tensors().observations
        before = detached_distribution(self.policy, obs)
        actor_before = parameters_to_vector(self.actor_params).detach().clone()
        super().train()
        with th.no_grad():
            kl = mean_kl(before, self.policy.get_distribution(obs), self.kl_action_reduction).item()
        moved = not th.equal(actor_before, parameters_to_vector(self.actor_params))
        self.measured.append((kl, moved, self.logger.name_to_value["train/kl_divergence"]))

    measured: list[tuple[float, bool, float]]


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_accepted_updates_stay_within_target_kl(env_id: str):
    model = _KLRecorder("MlpPolicy", env_id, target_kl=0.01, seed=1, **SMALL)
    model.measured = []
    model.learn(256 * 8)
    assert len(model.measured) == 8
    accepted = [(kl, logged) for kl, moved, logged in model.measured if moved]
    assert accepted, "no update was accepted in 8 updates"
    for kl, logged in accepted:
        # the line search accepts only KL <= target_kl; measured again here on the same rollout (float32)
        assert kl <= 0.01 * (1 + 1e-4)
        assert abs(kl - logged) <= 1e-6


def test_rejected_line_search_restores_actor_bit_identical(monkeypatch):
    model = TRPO("MlpPolicy", "Pendulum-v1", seed=0, **SMALL)
    # every candidate step "exceeds" the trust region, so all line-search steps are rejected
    monkeypatch.setattr("sb3_trust.trpo.trpo.mean_kl", lambda old, new, reduction: th.tensor(float("inf")))
    actor_before = [p.detach().clone() for p in model.actor_params]
    critic_before = parameters_to_vector(model.critic_params).detach().clone()
    model.learn(256)  # one rollout, one update
    for before, after in zip(actor_before, model.actor_params, strict=True):
        assert th.equal(before, after)
    assert not th.equal(critic_before, parameters_to_vector(model.critic_params))  # the critic still learns
    logged = model.logger.name_to_value
    assert logged["train/line_search_success"] == 0.0
    assert logged["train/kl_divergence"] == 0.0
    assert logged["train/surrogate_improvement"] == 0.0
    assert logged["train/line_search_steps"] == model.line_search_max_iter


def test_overflowing_line_search_steps_are_rejected_not_raised():
    # target_kl=1e30 makes the first candidate steps so long that log_std overflows and torch.distributions
    # refuses the scale (a ValueError mid-training before); they are rejected like any step outside the region
    model = TRPO("MlpPolicy", "Pendulum-v1", seed=0, target_kl=1e30, n_steps=2048, batch_size=64)
    actor_before = [p.detach().clone() for p in model.actor_params]
    model.learn(2048)
    for before, after in zip(actor_before, model.actor_params, strict=True):
        assert th.equal(before, after)  # 0.8**10 of an overflowing step still overflows: all ten rejected
    assert model.logger.name_to_value["train/line_search_success"] == 0.0


def test_other_value_errors_in_the_line_search_are_raised(monkeypatch):
    # only torch.distributions' refusal of a candidate's outputs counts as a rejection; a bug still surfaces
    model = TRPO("MlpPolicy", "Pendulum-v1", seed=0, **SMALL)
    surrogate = TRPO._surrogate
    calls = []

    def failing_candidates(self, data, advantages):
        calls.append(1)
        if len(calls) > 1:  # the first call is the objective before the step; the rest are candidates
            raise ValueError("a bug in a custom distribution")
        return surrogate(self, data, advantages)

    monkeypatch.setattr(TRPO, "_surrogate", failing_candidates)
    with pytest.raises(ValueError, match="a bug in a custom distribution"):
        model.learn(256)


def test_update_logs_every_documented_key():
    model = TRPO("MlpPolicy", "Pendulum-v1", seed=0, **SMALL)
    model.learn(512)
    logged = model.logger.name_to_value
    for key in [
        "train/kl_divergence",
        "train/surrogate_improvement",
        "train/line_search_success",
        "train/line_search_steps",
        "train/cg_residual",
        "train/value_loss",
        "train/explained_variance",
        "train/std",
        "train/learning_rate",
    ]:
        assert key in logged, key
        assert np.isfinite(logged[key]), key
    assert 1 <= logged["train/line_search_steps"] <= model.line_search_max_iter


def test_same_seed_gives_identical_parameters():
    def run() -> th.Tensor:
        model = TRPO("MlpPolicy", "Pendulum-v1", seed=7, **SMALL)
        model.learn(768)
        return parameters_to_vector(model.policy.parameters()).detach()

    assert th.equal(run(), run())


@pytest.mark.parametrize(
    "env",
    [
        IdentityEnv(4),
        IdentityEnvBox(),
        IdentityEnvMultiDiscrete(3),
        IdentityEnvMultiBinary(3),
    ],
    ids=["Discrete", "Box", "MultiDiscrete", "MultiBinary"],
)
def test_action_spaces_run_updates(env):
    model = TRPO("MlpPolicy", env, seed=0, n_steps=128, batch_size=32)
    model.learn(384)  # 3 rollouts of 128 steps, each followed by an update
    assert model._n_updates == 3
    assert np.isfinite(model.logger.name_to_value["train/value_loss"])


def test_dict_observations_and_gsde_run_updates():
    model = TRPO("MultiInputPolicy", SimpleMultiObsEnv(random_start=True), seed=0, n_steps=128, batch_size=32)
    model.learn(384)
    assert model._n_updates == 3
    sde = TRPO("MlpPolicy", "Pendulum-v1", use_sde=True, sde_sample_freq=4, seed=0, **SMALL)
    sde.learn(512)
    assert sde._n_updates == 2
    assert sde.logger.name_to_value["train/kl_divergence"] <= sde.target_kl * (1 + 1e-4)


class _OddlyNamedExtractor(nn.Module):
    """The actor's trunk is called `value_like_actor`: sb3-contrib's name filter (`"value" in name`) would
    leave it out of the trust-region step."""

    def __init__(self, feature_dim: int) -> None:
        super().__init__()
        self.value_like_actor = nn.Sequential(nn.Linear(feature_dim, 16), nn.Tanh())
        self.critic_trunk = nn.Sequential(nn.Linear(feature_dim, 16), nn.Tanh())
        self.latent_dim_pi = self.latent_dim_vf = 16

    def forward(self, features):
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features):
        return self.value_like_actor(features)

    def forward_critic(self, features):
        return self.critic_trunk(features)


class _OddlyNamedPolicy(TrustActorCriticPolicy):
    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = _OddlyNamedExtractor(self.features_dim)


def test_actor_parameters_come_from_structure_of_a_custom_policy():
    model = TRPO(_OddlyNamedPolicy, "Pendulum-v1", seed=0, n_steps=256, batch_size=64)
    names = {id(p): n for n, p in model.policy.named_parameters()}
    assert sorted(names[id(p)] for p in model.actor_params) == [
        "action_net.bias",
        "action_net.weight",
        "log_std",
        "mlp_extractor.value_like_actor.0.bias",
        "mlp_extractor.value_like_actor.0.weight",
    ]
    assert sorted(names[id(p)] for p in model.critic_params) == [
        "mlp_extractor.critic_trunk.0.bias",
        "mlp_extractor.critic_trunk.0.weight",
        "value_net.bias",
        "value_net.weight",
    ]
    trunk_before = model.policy.mlp_extractor.value_like_actor[0].weight.detach().clone()
    model.learn(512)
    assert model.logger.name_to_value["train/line_search_success"] == 1.0
    assert not th.equal(trunk_before, model.policy.mlp_extractor.value_like_actor[0].weight)


def test_sub_sampling_and_entropy_bonus():
    model = TRPO("MlpPolicy", "Pendulum-v1", sub_sampling_factor=4, ent_coef=0.01, seed=0, **SMALL)
    model.learn(512)
    assert model.logger.name_to_value["train/kl_divergence"] <= model.target_kl * (1 + 1e-4)
    # the entropy bonus enters the surrogate: objective(ent_coef=c) = objective(0) + c * mean entropy
    data = model.rollout_tensors()
    adv = data.advantages
    with th.no_grad():
        with_bonus = model._surrogate(data, adv)[0].item()
        model.ent_coef = 0.0
        without = model._surrogate(data, adv)[0].item()
        entropy = model.policy.get_distribution(data.observations).entropy().mean().item()
    assert with_bonus == pytest.approx(without + 0.01 * entropy, rel=1e-6)


def test_is_an_sb3_on_policy_algorithm():
    assert issubclass(TRPO, OnPolicyAlgorithm)
    assert set(TRPO.policy_aliases) >= {"MlpPolicy", "MultiInputPolicy"}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(target_kl=0.0), "target_kl must be a number in (0, inf)"),
        (dict(target_kl=-1.0), "target_kl"),
        (dict(cg_max_steps=0), "cg_max_steps must be an integer in [1, inf)"),
        (dict(cg_max_steps=2.5), "cg_max_steps"),
        (dict(cg_damping=-0.1), "cg_damping"),
        (dict(line_search_shrinking_factor=1.0), "line_search_shrinking_factor must be a number in (0, 1)"),
        (dict(line_search_shrinking_factor=0.0), "line_search_shrinking_factor"),
        (dict(line_search_max_iter=0), "line_search_max_iter"),
        (dict(n_critic_updates=-1), "n_critic_updates"),
        (dict(sub_sampling_factor=0), "sub_sampling_factor"),
        (dict(fisher_vector_product="exact"), "fisher_vector_product must be one of 'analytic', 'double_backprop'"),
        (dict(kl_action_reduction="max"), "kl_action_reduction must be one of 'mean', 'sum'"),
        (dict(gamma=1.5), "gamma must be a number in [0, 1]"),
        (dict(learning_rate=float("nan")), "learning_rate"),
        (dict(n_steps=0), "n_steps"),
    ],
)
def test_invalid_hyperparameters_raise_value_error_before_any_step(kwargs, message):
    class _NoStep(gym.Env):
        observation_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

        def step(self, action):
            raise AssertionError("the environment must not be stepped")

        def reset(self, **kw):
            raise AssertionError("the environment must not be reset")

    with pytest.raises(ValueError, match="^" + _escape(message)):
        TRPO("MlpPolicy", make_vec_env(_NoStep), **kwargs)


def _escape(text: str) -> str:
    import re

    return re.escape(text)


def test_save_load_round_trip_predicts_identical_actions(tmp_path):
    model = TRPO("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(normalize_observations=True), **_no_pk())
    model.learn(512)
    obs = np.stack([model.observation_space.sample() * 3 for _ in range(16)])
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "trpo.zip")
    loaded = TRPO.load(tmp_path / "trpo.zip")
    actions, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, expected)
    assert loaded.cg_max_steps == model.cg_max_steps
    with zipfile.ZipFile(tmp_path / "trpo.zip") as archive:
        data = archive.read("data").decode()
    assert "actor_params" not in data  # the parameter split is rebuilt on load, not pickled
    assert {id(p) for p in loaded.actor_params} <= {id(p) for p in loaded.policy.parameters()}
    # and the loaded model keeps training
    loaded.set_env(make_vec_env("Pendulum-v1"))
    loaded.learn(256)


def _no_pk() -> dict:
    return {k: v for k, v in SMALL.items() if k != "policy_kwargs"}


def test_loads_sb3_contrib_zip_and_predicts_the_same(tmp_path):
    reference = sb3_contrib.TRPO("MlpPolicy", "Pendulum-v1", seed=0, n_steps=256, batch_size=64)
    reference.learn(512)
    reference.save(tmp_path / "contrib.zip")
    obs = np.stack([reference.observation_space.sample() for _ in range(16)])
    expected, _ = reference.predict(obs, deterministic=True)
    loaded = TRPO.load(tmp_path / "contrib.zip", env=make_vec_env("Pendulum-v1"))
    actions, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, expected)
    # the critic's Adam moments came across: the optimizer holds state for every critic parameter
    assert len(loaded.policy.optimizer.state) == len(loaded.critic_params)
    loaded.learn(256, reset_num_timesteps=False)


@pytest.mark.parametrize("reduction", ["mean", "sum"])
def test_update_equals_sb3_contrib(reduction: str):
    # sb3-contrib averages the KL over the d action dimensions. kl_action_reduction="mean" (default) does the
    # same, so identical arguments give the identical step; "sum" (the joint distribution's KL) has a Fisher
    # matrix d times larger, and target_kl = d * theirs, cg_damping = d * theirs give the very same step.
    # Same weights, same rollout (collected by sb3-contrib), one update each: the actors must agree.
    d = 6 if reduction == "sum" else 1  # HalfCheetah-v5 has 6 action dimensions
    net = dict(net_arch=dict(pi=[32, 32], vf=[32, 32]))
    reference = sb3_contrib.TRPO("MlpPolicy", "HalfCheetah-v5", seed=0, n_steps=512, batch_size=128, policy_kwargs=net)
    ours = TRPO(
        "MlpPolicy", "HalfCheetah-v5", seed=0, n_steps=512, batch_size=128, policy_kwargs=net,
        target_kl=d * reference.target_kl, cg_damping=d * reference.cg_damping, kl_action_reduction=reduction,
    )  # fmt: skip
    ours.policy.load_state_dict(reference.policy.state_dict())
    reference_train, reference.train = reference.train, lambda: None
    reference.learn(512)  # one rollout, collected by sb3-contrib, not trained on yet
    for name in [
        "observations",
        "actions",
        "rewards",
        "episode_starts",
        "values",
        "log_probs",
        "advantages",
        "returns",
    ]:
        setattr(ours.rollout_buffer, name, getattr(reference.rollout_buffer, name).copy())
    ours.set_logger(reference.logger)
    before = [p.detach().clone() for p in ours.actor_params]
    reference_train()
    contrib_kl = reference.logger.name_to_value["train/kl_divergence_loss"]
    ours.train()
    by_name = dict(reference.policy.named_parameters())
    for name, param in ours.policy.named_parameters():
        if any(param is p for p in ours.actor_params):
            th.testing.assert_close(param, by_name[name], rtol=1e-4, atol=1e-6)
    assert any(not th.equal(b, p) for b, p in zip(before, ours.actor_params, strict=True))  # a step was taken
    # the logged KL is in each reduction's own units, d times sb3-contrib's for "sum"; sb3-contrib measures
    # KL(new || old), we measure the paper's KL(old || new): equal to second order, here within 5%
    assert ours.logger.name_to_value["train/kl_divergence"] == pytest.approx(d * contrib_kl, rel=5e-2)


def test_training_equals_sb3_contrib_given_the_same_noise_and_minibatches(replayed_randomness):
    # End to end, as for PPO (tests/test_ppo.py): collection with time-limit bootstrapping, GAE, advantage
    # normalization, the analytic Fisher-vector product, conjugate gradient, line search and the closed-form
    # critic regression give sb3-contrib's TRPO's parameters given the same action noise and minibatch orders.
    # Two rollouts and two updates each.
    net = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
    args = dict(n_steps=256, batch_size=64, n_critic_updates=3, seed=0, policy_kwargs=net)
    rng = np.random.default_rng(1)
    noise = rng.standard_normal((512, 1, 1))
    # per update, sb3-contrib shuffles the whole rollout once for the policy step, then once per critic epoch
    full, critic = (
        [rng.permutation(256) for _ in range(2)],
        [[rng.permutation(256) for _ in range(3)] for _ in range(2)],
    )
    initial = sb3_contrib.TRPO("MlpPolicy", "Pendulum-v1", **args).policy.state_dict()
    initial["value_net.bias"].fill_(50.0)  # values far from 0: bootstrapping truncated episodes matters

    def trained(algo: type, orders: list[np.ndarray]) -> dict[str, th.Tensor]:
        with replayed_randomness(noise, orders):
            model = algo("MlpPolicy", "Pendulum-v1", **args)
            model.policy.load_state_dict(initial)
            model.learn(512)
        return {name: p.detach().clone() for name, p in model.policy.named_parameters()}

    reference = trained(sb3_contrib.TRPO, [*full[:1], *critic[0], *full[1:], *critic[1]])
    ours = trained(TRPO, [*critic[0], *critic[1]])
    for name, param in ours.items():
        assert not th.equal(param, initial[name]), name  # trained
        # the analytic and the autograd Fisher-vector products round differently: within 1e-6 here
        th.testing.assert_close(param, reference[name], rtol=1e-4, atol=5e-6, msg=name)
