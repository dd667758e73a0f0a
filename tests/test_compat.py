"""What SB3 users customise keeps working: overridden policy methods, custom modules, CnnPolicy, the same run for
a Box and a one-key Dict, SB3's warnings and errors; and the specification's policies still on the fast paths."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import sb3_contrib
import stable_baselines3
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import get_flattened_obs_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, NatureCNN
from torch import nn

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.common.on_policy import _action_sampler, _chunk_rows, _PolicyEachStep, _TorchGaussianSampler
from sb3_trust.common.policies import RolloutSampler, SdeRolloutSampler, TrustActorCriticPolicy, own_behaviour
from sb3_trust.common.validation import ArgumentError

NET = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)

# --- policies that override a method: sb3-trust makes SB3's calls -------------------------------------------


class ConstantValueForward:
    """SB3's own tests/test_gae.py: ``forward`` returns a constant value (the rollout's values come from it)."""

    def forward(self, obs, deterministic=False):
        actions, values, log_prob = super().forward(obs, deterministic)  # type: ignore[misc]
        return actions, th.full_like(values, 3.0), log_prob


class ShiftedPredictValues:
    """The bootstrap values (truncations, the last observation) come from ``predict_values``."""

    def predict_values(self, obs):
        return super().predict_values(obs) + 2.0  # type: ignore[misc]


class HalvedEvaluatedValues:
    """Training's values come from ``evaluate_actions``."""

    def evaluate_actions(self, obs, actions):
        values, log_prob, entropy = super().evaluate_actions(obs, actions)  # type: ignore[misc]
        return 0.5 * values, log_prob, entropy


class NarrowerDistribution:
    """TRPO's surrogate and trust region come from ``get_distribution`` (SB3's PPO does not call it)."""

    def get_distribution(self, obs):
        distribution = super().get_distribution(obs)  # type: ignore[misc]
        inner = distribution.distribution
        distribution.distribution = th.distributions.Normal(inner.loc, 0.5 * inner.scale)
        return distribution


class ClippedPredict:
    """``_predict`` serves ``predict`` only: training is unchanged, and must stay SB3's."""

    def _predict(self, observation, deterministic=False):
        return super()._predict(observation, deterministic).clamp(-0.5, 0.5)  # type: ignore[misc]


class DoubledFeatures:
    """Every pass goes through ``extract_features``."""

    def extract_features(self, obs, features_extractor=None):
        return super().extract_features(2.0 * obs, features_extractor)  # type: ignore[misc]


OVERRIDES = [
    ConstantValueForward,
    ShiftedPredictValues,
    HalvedEvaluatedValues,
    NarrowerDistribution,
    ClippedPredict,
    DoubledFeatures,
]


def policy_pair(mixin: type) -> tuple[type, type]:
    """The same override on sb3-trust's policy and on SB3's."""
    return type(f"Ours{mixin.__name__}", (mixin, TrustActorCriticPolicy), {}), type(
        f"Theirs{mixin.__name__}", (mixin, ActorCriticPolicy), {}
    )


class RolloutRecorder(BaseCallback):
    """Copies of every rollout's values, log-probabilities, advantages and returns."""

    def __init__(self) -> None:
        super().__init__()
        self.rollouts: list[dict[str, np.ndarray]] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer
        self.rollouts.append({k: getattr(buffer, k).copy() for k in ("values", "log_probs", "advantages", "returns")})


def run_side_by_side(
    replayed_randomness: Callable[..., Any],
    reference_class: type,
    ours_class: type,
    policies: tuple[type, type],
    *,
    reference_args: dict[str, Any],
    ours_args: dict[str, Any],
    reference_orders: list[np.ndarray],
    ours_orders: list[np.ndarray],
    noise: np.ndarray,
    steps: int = 512,
) -> tuple[RolloutRecorder, RolloutRecorder, dict[str, th.Tensor], dict[str, th.Tensor], Any]:
    """Train the reference and sb3-trust from the same weights with the same draws: their rollouts and params."""
    initial = reference_class(policies[1], "Pendulum-v1", **reference_args).policy.state_dict()
    initial["value_net.bias"].fill_(50.0)  # values far from 0: bootstrapping truncated episodes matters
    results = []
    for algo, policy, args, orders in [
        (reference_class, policies[1], reference_args, reference_orders),
        (ours_class, policies[0], ours_args, ours_orders),
    ]:
        recorder = RolloutRecorder()
        with replayed_randomness(noise, orders):
            model = algo(policy, "Pendulum-v1", **args)
            model.policy.load_state_dict(initial)
            model.learn(steps, callback=recorder)
        results.append((recorder, {name: p.detach().clone() for name, p in model.policy.named_parameters()}, model))
    (reference, reference_params, _), (ours, ours_params, model) = results
    return reference, ours, reference_params, ours_params, model


def assert_same_training(
    reference: RolloutRecorder, ours: RolloutRecorder, ref_params, our_params, tol: float, rollout_tol: float = 1e-4
):
    assert len(ours.rollouts) == len(reference.rollouts) == 2
    for got, expected in zip(ours.rollouts, reference.rollouts, strict=True):
        for key in expected:
            np.testing.assert_allclose(got[key], expected[key], rtol=1e-5, atol=rollout_tol, err_msg=key)
    for name, param in our_params.items():
        th.testing.assert_close(param, ref_params[name], rtol=1e-4, atol=tol, msg=lambda m, name=name: f"{name}: {m}")


@pytest.mark.parametrize("mixin", OVERRIDES, ids=lambda m: m.__name__)
def test_ppo_with_an_overridden_method_trains_as_sb3s_ppo(replayed_randomness, mixin):
    # Two rollouts of 256 steps (Pendulum-v1's 200-step time limit truncates inside them) and two updates of
    # 2 epochs of 2 minibatches, from the same weights, action noise and minibatch orders: the rollouts' values,
    # log-probabilities, advantages and returns, and every parameter after training, are SB3's.
    policies = policy_pair(mixin)
    args = dict(n_steps=256, batch_size=128, n_epochs=2, ent_coef=0.01, seed=0, policy_kwargs=NET)
    rng = np.random.default_rng(0)
    orders = [rng.permutation(256) for _ in range(4)]
    reference, ours, ref_params, our_params, model = run_side_by_side(
        replayed_randomness,
        stable_baselines3.PPO,
        PPO,
        policies,
        reference_args=args,
        ours_args={**args, "normalize_advantage": "minibatch"},  # SB3's scope of normalize_advantage=True
        reference_orders=orders,
        ours_orders=orders,
        noise=rng.standard_normal((512, 1, 1)),
    )
    assert not own_behaviour(model.policy)  # the override took it off the fast paths
    assert_same_training(reference, ours, ref_params, our_params, tol=5e-7)  # here: about 1e-7 (fused Adam)
    if mixin is ConstantValueForward:
        assert np.all(ours.rollouts[0]["values"] == 3.0)  # SB3's rollout takes its values from forward()


@pytest.mark.parametrize("mixin", [ConstantValueForward, NarrowerDistribution, ShiftedPredictValues])
def test_trpo_with_an_overridden_method_trains_as_sb3_contribs_trpo(replayed_randomness, mixin):
    policies = policy_pair(mixin)
    args = dict(n_steps=256, batch_size=64, n_critic_updates=3, seed=0, policy_kwargs=NET)
    rng = np.random.default_rng(1)
    noise = rng.standard_normal((512, 1, 1))
    # per update, sb3-contrib shuffles the whole rollout once for the policy step, then once per critic epoch
    full = [rng.permutation(256) for _ in range(2)]
    critic = [[rng.permutation(256) for _ in range(3)] for _ in range(2)]
    reference, ours, ref_params, our_params, model = run_side_by_side(
        replayed_randomness,
        sb3_contrib.TRPO,
        TRPO,
        policies,
        reference_args=args,
        # sb3-contrib's Fisher-vector product: the analytic one rounds differently (about 1e-5 on log_std here)
        ours_args={**args, "fisher_vector_product": "double_backprop"},
        reference_orders=[*full[:1], *critic[0], *full[1:], *critic[1]],
        ours_orders=[*critic[0], *critic[1]],
        noise=noise,
    )
    assert not own_behaviour(model.policy)
    # float32 rounding of the conjugate-gradient step, which the step size sqrt(2 target_kl / sHs) scales up: on a
    # Xeon the largest difference was 3e-6 (log_std), on an AMD EPYC 1.6e-5 (log_std, 0.3% of its value) and, in
    # the second rollout, 1.1e-4 on a return of -0.37 (from the critic after the first update). An override that
    # were bypassed (a constant value of 3, a halved standard deviation) differs by order 1.
    assert_same_training(reference, ours, ref_params, our_params, tol=5e-5, rollout_tol=5e-4)


@pytest.mark.parametrize("mixin", [ConstantValueForward, HalvedEvaluatedValues, DoubledFeatures])
def test_a2c_with_an_overridden_method_trains_as_sb3s_a2c(replayed_randomness, mixin):
    # SB3's optimizer (RMSprop) and settings given to sb3-trust's A2C; 2 rollouts of 256 steps, 2 updates
    policies = policy_pair(mixin)
    rms_prop = dict(optimizer_class=th.optim.RMSprop, optimizer_kwargs=dict(alpha=0.99, eps=1e-5, weight_decay=0))
    args = dict(n_steps=256, learning_rate=7e-4, ent_coef=0.01, max_grad_norm=0.5, seed=0)
    rng = np.random.default_rng(2)
    reference, ours, ref_params, our_params, model = run_side_by_side(
        replayed_randomness,
        stable_baselines3.A2C,
        A2C,
        policies,
        reference_args={**args, "policy_kwargs": NET},
        ours_args={**args, "policy_kwargs": {**NET, **rms_prop}},
        # SB3's A2C takes its one minibatch through the buffer's shuffle; the order does not change the update
        reference_orders=[rng.permutation(256) for _ in range(2)],
        ours_orders=[],
        noise=rng.standard_normal((512, 1, 1)),
    )
    assert not own_behaviour(model.policy)
    # float32 rounding of the conjugate-gradient step, which the step size sqrt(2 target_kl / sHs) scales up: on a
    # Xeon the largest difference was 3e-6 (log_std), on an AMD EPYC 1.6e-5 (log_std, 0.3% of its value) and, in
    # the second rollout, 1.1e-4 on a return of -0.37 (from the critic after the first update). An override that
    # were bypassed (a constant value of 3, a halved standard deviation) differs by order 1.
    assert_same_training(reference, ours, ref_params, our_params, tol=5e-5, rollout_tol=5e-4)


# --- custom modules: SB3's calls, autograd ---------------------------------------------------------------


class TinyExtractor(BaseFeaturesExtractor):
    """A user's features extractor: one Tanh layer of 16 units."""

    def __init__(self, observation_space: spaces.Space, features_dim: int = 16) -> None:
        super().__init__(observation_space, features_dim)
        self.net = nn.Sequential(nn.Linear(get_flattened_obs_dim(observation_space), features_dim), nn.Tanh())

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations)


class TwoTowers(nn.Module):
    """A user's mlp_extractor: an actor tower and a critic tower of different depths."""

    def __init__(self, features_dim: int) -> None:
        super().__init__()
        self.latent_dim_pi, self.latent_dim_vf = 32, 16
        self.actor = nn.Sequential(nn.Linear(features_dim, 32), nn.ReLU())
        self.critic = nn.Sequential(nn.Linear(features_dim, 16), nn.Tanh(), nn.Linear(16, 16), nn.Tanh())

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.actor(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return self.critic(features)


class CustomTowers:
    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = TwoTowers(self.features_dim)


@pytest.mark.parametrize("custom", ["features_extractor", "mlp_extractor"])
def test_custom_modules_train_as_under_sb3(replayed_randomness, custom):
    if custom == "features_extractor":
        policies: tuple[type, type] = (TrustActorCriticPolicy, ActorCriticPolicy)
        kwargs: dict[str, Any] = dict(features_extractor_class=TinyExtractor, **NET)
    else:
        policies, kwargs = policy_pair(CustomTowers), {}
    args = dict(n_steps=256, batch_size=128, n_epochs=2, ent_coef=0.01, seed=0, policy_kwargs=kwargs)
    rng = np.random.default_rng(3)
    orders = [rng.permutation(256) for _ in range(4)]
    reference, ours, ref_params, our_params, model = run_side_by_side(
        replayed_randomness,
        stable_baselines3.PPO,
        PPO,
        policies,
        reference_args=args,
        ours_args={**args, "normalize_advantage": "minibatch"},
        reference_orders=orders,
        ours_orders=orders,
        noise=rng.standard_normal((512, 1, 1)),
    )
    assert not own_behaviour(model.policy)  # a user's module class: its forward is not one the fast paths know
    assert model.plain_actor_critic() is None  # trained through autograd
    assert_same_training(reference, ours, ref_params, our_params, tol=5e-7)


# --- the specification's policies stay on the fast paths ---------------------------------------------------


@pytest.fixture
def policy_calls(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """Counts of calls to the policy methods the fast paths replace (wrapped with functools.wraps, which keeps
    each method's module, so the wrapping itself does not take the policy off the fast paths)."""
    calls = dict.fromkeys(["forward", "evaluate_actions", "predict_values"], 0)
    for name in calls:
        original = getattr(TrustActorCriticPolicy, name)

        def counted(*args: Any, _name: str = name, _original: Any = original, **kwargs: Any) -> Any:
            calls[_name] += 1
            return _original(*args, **kwargs)

        monkeypatch.setattr(TrustActorCriticPolicy, name, functools.wraps(original)(counted))
    return calls


@pytest.mark.parametrize(
    ("algo", "env_id", "policy"),
    [
        (PPO, "Pendulum-v1", "MlpPolicy"),
        (TRPO, "Pendulum-v1", "MlpPolicy"),
        (A2C, "Pendulum-v1", "MlpPolicy"),
        (PPO, "FetchReachDense-v4", "MultiInputPolicy"),
    ],
)
def test_the_specifications_policies_take_the_fast_paths(policy_calls, algo, env_id, policy):
    # If a change silently takes them off (a type check that fails, a method resolution that changed), the
    # NumPy actor, the batched critic pass and the closed-form updates stop, and this fails.
    args = dict(n_steps=64, seed=0) if algo is A2C else dict(n_steps=64, batch_size=32, seed=0)
    model = algo(policy, env_id, **args)
    assert own_behaviour(model.policy)
    assert type(_action_sampler(model.policy, model.device, 64, 1)) is RolloutSampler
    assert model.plain_actor_critic() is not None
    model.learn(128)
    # every step's action from the NumPy actor, values and updates in closed form: not one module-level call
    assert policy_calls == {"forward": 0, "evaluate_actions": 0, "predict_values": 0}


def test_an_overridden_forward_is_called_every_step(policy_calls):
    # the other way round: a policy off the fast paths is called as SB3 calls it, once per step
    model = PPO(policy_pair(ConstantValueForward)[0], "Pendulum-v1", n_steps=64, batch_size=32, seed=0)
    model.learn(128)
    assert policy_calls["forward"] == 128  # two rollouts of 64 steps
    assert policy_calls["evaluate_actions"] == 2 * 10 * 2  # 2 updates x 10 epochs x 2 minibatches (autograd)
    assert policy_calls["predict_values"] == 2  # the last observation's value after each rollout (no truncation)


def _register_hook(model: Any) -> Callable[[], None]:
    handle = model.policy.action_net.register_forward_hook(lambda module, args, output: output)
    return handle.remove


def _global_hook(model: Any) -> Callable[[], None]:
    handle = nn.modules.module.register_module_forward_hook(lambda module, args, output: output)
    return handle.remove


def _gradient_hook(model: Any) -> Callable[[], None]:
    handle = model.policy.log_std.register_hook(lambda grad: grad)
    return handle.remove


def _linear_subclass(model: Any) -> Callable[[], None]:
    class ScaledLinear(nn.Linear):
        def forward(self, x: th.Tensor) -> th.Tensor:
            return 2.0 * super().forward(x)

    original = model.policy.action_net
    model.policy.action_net = ScaledLinear(original.in_features, original.out_features)

    def restore() -> None:
        model.policy.action_net = original

    return restore


def _instance_method(model: Any) -> Callable[[], None]:
    policy = model.policy
    policy.predict_values = lambda obs: TrustActorCriticPolicy.predict_values(policy, obs) + 1.0

    def restore() -> None:
        del policy.__dict__["predict_values"]

    return restore


def _class_method(model: Any) -> Callable[[], None]:
    original = TrustActorCriticPolicy.evaluate_actions

    def evaluate_actions(self: Any, obs: Any, actions: Any) -> Any:
        return original(self, obs, actions)

    TrustActorCriticPolicy.evaluate_actions = evaluate_actions  # type: ignore[method-assign]

    def restore() -> None:
        TrustActorCriticPolicy.evaluate_actions = original  # type: ignore[method-assign]

    return restore


@pytest.mark.parametrize(
    "change",
    [_register_hook, _global_hook, _gradient_hook, _linear_subclass, _instance_method, _class_method],
    ids=lambda f: f.__name__.strip("_"),
)
@pytest.mark.parametrize("use_sde", [False, True], ids=["gaussian", "gsde"])
def test_each_change_after_construction_takes_the_policy_off_the_fast_paths_and_back(change, use_sde):
    model = PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32, seed=0, use_sde=use_sde)
    sampler = SdeRolloutSampler if use_sde else RolloutSampler
    assert type(_action_sampler(model.policy, model.device, 64, 1)) is sampler
    assert (model.plain_actor_critic() is not None) is not use_sde  # no closed-form training for gSDE
    restore = change(model)
    try:
        assert not own_behaviour(model.policy)
        assert type(_action_sampler(model.policy, model.device, 64, 1)) is _PolicyEachStep
        assert model.plain_actor_critic() is None
        assert model.policy.numpy_actor() is None
        model.learn(64)  # SB3's calls, autograd
    finally:
        restore()
    assert own_behaviour(model.policy)
    assert type(_action_sampler(model.policy, model.device, 64, 1)) is sampler
    assert (model.plain_actor_critic() is not None) is not use_sde


def test_a_module_with_its_own_train_is_switched_through_it():
    # SB3's set_training_mode is policy.train(mode), which calls each module's train(): a module that overrides
    # it (to keep a batch norm frozen, say) must see the call, not only have its flag set
    seen: list[bool] = []

    class Frozen(nn.Identity):
        def train(self, mode: bool = True) -> Frozen:
            seen.append(mode)
            return super().train(False)

    model = PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32)
    model.policy.frozen = Frozen()
    model.policy.set_training_mode(True)
    model.policy.set_training_mode(False)
    assert seen == [True, False]
    assert not model.policy.frozen.training
    assert model.policy.action_net.training is False


def test_statistics_of_a_policy_off_the_fast_paths_follow_its_rollouts_by_one():
    # The stored values and log-probabilities come from the policy's own calls during collection, with the
    # statistics as they were; the observations of a rollout join the statistics when the next one starts, so
    # that each update starts from the policy that collected its rollout.
    policy = policy_pair(ConstantValueForward)[0]
    model = PPO(policy, "Pendulum-v1", n_steps=64, batch_size=32, policy_kwargs=dict(normalize_observations=True))
    stats = model.policy.obs_normalizer.stats["obs"]
    model.learn(64)
    assert float(stats.count) == pytest.approx(1e-4)  # the first rollout is not merged yet
    model.learn(64, reset_num_timesteps=False)
    assert float(stats.count) == pytest.approx(64 + 1e-4)  # merged when the second started


# --- the same run for a Box and the same observation as a one-key Dict -------------------------------------


class VectorEnv(gym.Env):
    """Four-dimensional observations in a one-key Dict; Box actions; reward -|a - obs[:2]|."""

    observation_space = spaces.Dict({"vec": spaces.Box(-1.0, 1.0, (4,), np.float32)})
    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self._observe(), {}

    def _observe(self) -> dict[str, np.ndarray]:
        self.state = self.np_random.uniform(-1, 1, 4).astype(np.float32)
        return {"vec": self.state}

    def step(self, action):
        reward = -float(np.abs(action - self.state[:2]).sum())
        return self._observe(), reward, False, False, {}


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_a_box_and_a_one_key_dict_give_the_same_run(algo):
    # SB3's tests/test_dict_env.py::test_consistency, for sb3-trust: the networks, the action noise, the
    # updates are the same whether the observation arrives flat or as a one-key Dict
    kwargs: dict[str, Any] = dict(n_steps=64, policy_kwargs=dict(net_arch=[8, 8]), gamma=0.5, seed=1)
    if algo is not A2C:
        kwargs["batch_size"] = 32
    dict_env = gym.wrappers.TimeLimit(VectorEnv(), 100)
    obs, _ = dict_env.reset(seed=0)
    # each built then trained, in turn: the seed resets the global generators the action noise comes from
    dict_model = algo("MultiInputPolicy", dict_env, **kwargs).learn(128)
    flat_model = algo("MlpPolicy", gym.wrappers.FlattenObservation(dict_env), **kwargs).learn(128)
    np.testing.assert_allclose(
        dict_model.predict(obs, deterministic=True)[0], flat_model.predict(obs["vec"], deterministic=True)[0], atol=1e-6
    )


# --- SB3's warnings and errors ------------------------------------------------------------------------------


def test_the_old_net_arch_format_warns_as_sb3_and_builds_the_same_network():
    with pytest.warns(UserWarning, match=r"net_arch=dict\(pi=\.\.\., vf=\.\.\.\) instead of net_arch=\[dict"):
        old = PPO("MlpPolicy", "CartPole-v1", policy_kwargs=dict(net_arch=[dict(pi=[8], vf=[4])]))
    new = PPO("MlpPolicy", "CartPole-v1", policy_kwargs=dict(net_arch=dict(pi=[8], vf=[4])))
    assert [p.shape for p in old.policy.parameters()] == [p.shape for p in new.policy.parameters()]


@pytest.mark.parametrize("algo", [PPO, TRPO])
def test_a_batch_size_that_does_not_divide_the_rollout_warns(algo):
    # 64 steps in minibatches of 60: one of 60, then a truncated one of 4 (and 100 > 64: one of 64)
    with pytest.warns(
        UserWarning, match="after every 1 untruncated mini-batches, there will be a truncated mini-batch of size 4"
    ):
        algo("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=60)
    with pytest.warns(UserWarning, match="there will be a truncated mini-batch of size 64"):
        algo("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=100)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        algo("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32)


def test_invalid_arguments_raise_an_error_that_is_also_sb3s_assertion_error():
    # SB3 asserts these; code written for SB3 (its tests, tuners that prune on AssertionError) catches that
    with pytest.raises(AssertionError, match="clip_range_vf"):
        PPO("MlpPolicy", "Pendulum-v1", clip_range_vf=-0.2)
    with pytest.raises(ValueError, match=r"normalize_advantage needs n_steps \* n_envs >= 2"):
        TRPO("MlpPolicy", "Pendulum-v1", n_steps=1)
    assert issubclass(ArgumentError, ValueError)
    assert issubclass(ArgumentError, AssertionError)


# --- CnnPolicy ----------------------------------------------------------------------------------------------


class BrightSide(gym.Env):
    """36x36 one-channel images (channel last, as cameras give them) whose left or right half is bright; action
    0 (left) or 1 (right) earns 1 when it names the bright side. Eight steps per episode: at most 8."""

    observation_space = spaces.Box(0, 255, (36, 36, 1), np.uint8)
    action_space = spaces.Discrete(2)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t = 0
        return self._draw(), {}

    def _draw(self) -> np.ndarray:
        self.side = int(self.np_random.integers(2))
        image = np.zeros((36, 36, 1), np.uint8)
        image[:, 18 * self.side : 18 * (self.side + 1)] = 255
        return image

    def step(self, action):
        reward = float(action == self.side)
        self.t += 1
        return self._draw(), reward, False, self.t >= 8, {}


@pytest.mark.learning
@pytest.mark.parametrize("seed", [0, 1])
def test_cnn_policy_learns_a_pixel_task(seed):
    # Budget 512 steps (4 rollouts of 128): seeds 0-8 all reached the maximum 8.0 here, and at half the budget
    # 4 of 5 seeds did (seed 4: 3.4); threshold 7.0
    model = PPO("CnnPolicy", BrightSide(), n_steps=128, batch_size=64, n_epochs=4, seed=seed)
    assert isinstance(model.policy.features_extractor, NatureCNN)
    assert model.policy.mlp_extractor.latent_dim_pi == 512  # SB3's default: no hidden layer after NatureCNN
    model.learn(512)
    mean_reward, _ = evaluate_policy(model, BrightSide(), n_eval_episodes=20)
    assert mean_reward >= 7.0


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_cnn_policy_runs_and_round_trips_a_zip(tmp_path, algo):
    kwargs = dict(n_steps=32, seed=0) if algo is A2C else dict(n_steps=32, batch_size=32, seed=0)
    model = algo("CnnPolicy", BrightSide(), **kwargs).learn(32)
    obs = np.stack([BrightSide().reset(seed=s)[0] for s in range(4)])  # channel last: transposed by predict
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "cnn.zip")
    np.testing.assert_array_equal(algo.load(tmp_path / "cnn.zip").predict(obs, deterministic=True)[0], expected)


@pytest.mark.parametrize(
    ("reference", "ours"), [(stable_baselines3.PPO, PPO), (stable_baselines3.A2C, A2C), (sb3_contrib.TRPO, TRPO)]
)
def test_cnn_zips_of_sb3_and_sb3_contrib_load_and_predict_the_same(tmp_path, reference, ours):
    model = reference("CnnPolicy", BrightSide(), n_steps=32, seed=0)
    obs = np.stack([BrightSide().reset(seed=s)[0] for s in range(4)])
    expected, _ = model.predict(obs, deterministic=True)
    probabilities = model.policy.get_distribution(model.policy.obs_to_tensor(obs)[0]).distribution.probs
    model.save(tmp_path / "cnn.zip")
    # SB3 writes an image space's bounds only in part: the safe loader takes the space from the env passed in
    loaded = ours.load(tmp_path / "cnn.zip", env=BrightSide())
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
    got = loaded.policy.get_distribution(loaded.policy.obs_to_tensor(obs)[0]).distribution.probs
    th.testing.assert_close(got, probabilities)


class CameraAndJoints(gym.Env):
    """A Dict of a camera image and joint angles, Box actions: MultiInputPolicy with an image key."""

    observation_space = spaces.Dict(
        {"camera": spaces.Box(0, 255, (36, 36, 3), np.uint8), "joints": spaces.Box(-1.0, 1.0, (3,), np.float32)}
    )
    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), -float(np.square(action).sum()), False, False, {}


def test_multi_input_policy_with_an_image_key_trains_through_autograd():
    model = PPO("MultiInputPolicy", CameraAndJoints(), n_steps=32, batch_size=16, seed=0)
    assert own_behaviour(model.policy)  # SB3's CombinedExtractor with its NatureCNN: the library's modules
    assert model.plain_actor_critic() is None  # no closed form through a CNN
    # actions: the mean through the CNN, the noise drawn for the rollout as the NumPy actor draws it
    assert type(_action_sampler(model.policy, model.device, 32, 1)) is _TorchGaussianSampler
    before = [p.detach().clone() for p in model.policy.features_extractor.parameters()]
    model.learn(64)
    assert any(not th.equal(b, p) for b, p in zip(before, model.policy.features_extractor.parameters(), strict=True))


def test_batched_passes_bound_their_input_size():
    # at most 8192 rows and at most about 64 MB of float32 input per pass
    assert _chunk_rows(np.zeros((10, 17), np.float64)) == 8192
    # an 84x84x4 Atari stack: 28,224 floats = 112,896 bytes a row; 64 * 2**20 // 112,896 = 594 rows
    assert _chunk_rows(np.zeros((10, 4, 84, 84), np.uint8)) == 594
    assert _chunk_rows({"camera": np.zeros((2, 3, 36, 36)), "joints": np.zeros((2, 3))}) == 64 * 2**20 // (4 * 3891)


def test_an_image_model_trains_and_evaluates_on_the_command_line(tmp_path, capsys):
    # `sb3-trust train` then `sb3-trust eval --json` on channel-last images: both transpose them as SB3 does
    import json

    from sb3_trust.cli import main

    gym.register("sb3trust-test/BrightSide-v0", entry_point=BrightSide)
    folder = tmp_path / "run"
    args = ["--algo", "ppo", "--env", "sb3trust-test/BrightSide-v0", "--n-timesteps", "64", "--output", str(folder)]
    assert main(["train", *args, "-p", "n_steps=32", "batch_size=32", "policy=CnnPolicy", "--no-progress-bar"]) == 0
    capsys.readouterr()
    assert main(["eval", str(folder / "model.zip"), "--n-episodes", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["n_episodes"] == 2
    assert 0.0 <= result["mean_reward"] <= 8.0


def test_a_policy_saved_before_sb3_1_7_loads_with_sb3s_warning(tmp_path):
    # SB3 < 1.7.0 saved no pi_features_extractor (SB3 issue #1233): SB3's load takes the parameters without
    # exact matching and warns; so does the safe loader
    model = PPO("CnnPolicy", BrightSide(), n_steps=32, batch_size=32, policy_kwargs=dict(net_arch=[32]), seed=0)
    obs = np.stack([BrightSide().reset(seed=s)[0] for s in range(4)])
    expected, _ = model.predict(obs, deterministic=True)
    del model.policy.pi_features_extractor
    model.save(tmp_path / "old.zip")
    with pytest.warns(UserWarning, match="saved by SB3 before 1.7.0"):
        loaded = PPO.load(tmp_path / "old.zip", env=BrightSide())
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
