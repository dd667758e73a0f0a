"""The fast paths compute what a plain computation computes.

Each fast path (closed-form training passes, the rollout sampler's log-probabilities, the batched end-of-rollout
pass, the lean DummyVecEnv) is compared with a straightforward reference on fixed data: autograd through the
policy's modules, SB3's distribution objects, SB3's RolloutBuffer GAE, SB3's DummyVecEnv. Tolerances are 1e-5
(relative to the largest entry for gradients).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.common.vec_env import LeanDummyVecEnv


def _grads(params: list[th.nn.Parameter]) -> list[th.Tensor]:
    return [p.grad.clone() for p in params]  # type: ignore[union-attr]


def _assert_grads_close(fast: list[th.Tensor], reference: list[th.Tensor]) -> None:
    assert len(fast) == len(reference)
    for got, expected in zip(fast, reference, strict=True):
        scale = float(expected.abs().max()) + 1e-12
        assert float((got - expected).abs().max()) / scale < 1e-5


def _clear(params: list[th.nn.Parameter]) -> None:
    for p in params:
        p.grad = None


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"clip_range_vf": 0.05},
        {"policy_kwargs": {"normalize_observations": True}},
        {"policy_kwargs": {"net_arch": {"pi": [32], "vf": [16, 16]}, "activation_fn": th.nn.ReLU}},
    ],
    ids=["spec", "value-clipping", "normalized-obs", "relu-other-widths"],
)
def test_ppo_closed_form_minibatch_equals_autograd(kwargs: dict[str, Any]):
    model = PPO("MlpPolicy", "Pendulum-v1", seed=1, n_steps=256, batch_size=64, **kwargs)
    model.learn(512)  # trained once: ratios differ from 1, some are clipped
    net = model.plain_actor_critic()
    assert net is not None
    data = model.rollout_tensors()
    index = th.arange(64)
    batch, advantages = data.rows(index), data.advantages[index] * 3.0  # larger steps: more clipping
    clip_range_vf = None if model.clip_range_vf is None else model.clip_range_vf(1.0)
    params = list(model.policy.parameters())

    _clear(params)
    reference = model._autograd_minibatch(batch, advantages, 0.1, clip_range_vf)
    reference.backward()
    expected = _grads(params)
    _clear(params)
    fast = model._plain_minibatch(net, net.inputs(data.observations)[index], batch, advantages, 0.1, clip_range_vf)
    fast.backward()

    _assert_grads_close(_grads(params), expected)
    clipped = (reference.ratio - 1).abs() > 0.1
    assert 0 < int(clipped.sum()) < 64  # both branches of the clipped objective are exercised
    for name in ("ratio", "log_ratio", "value_error"):
        th.testing.assert_close(getattr(fast, name), getattr(reference, name), rtol=1e-5, atol=1e-6)
    assert fast.entropy_loss.item() == pytest.approx(reference.entropy_loss.item(), rel=1e-6)
    assert fast.approx_kl().item() == pytest.approx(reference.approx_kl().item(), rel=1e-4, abs=1e-8)


def test_ppo_overflowing_ratio_gives_nan_gradients_on_both_paths():
    # one sample's ratio overflows to inf and its advantage is 0: autograd's gradient is inf * 0 = NaN, and
    # the closed form must give NaN too, so that the non-finite check discards the step on either path
    model = PPO("MlpPolicy", "Pendulum-v1", seed=1, n_steps=256, batch_size=64)
    model.learn(256)
    net = model.plain_actor_critic()
    assert net is not None
    data = model.rollout_tensors()
    index = th.arange(64)
    batch, advantages = data.rows(index), data.advantages[index].clone()
    batch.old_log_prob[0], advantages[0] = -1e4, 0.0
    params = list(model.policy.parameters())
    _clear(params)
    model._autograd_minibatch(batch, advantages, 0.2, None).backward()
    assert not all(bool(g.isfinite().all()) for g in _grads(params))
    _clear(params)
    model._plain_minibatch(net, net.inputs(data.observations)[index], batch, advantages, 0.2, None).backward()
    assert not bool(net.flat_grad.isfinite().all())


@pytest.mark.parametrize("net_arch", [None, {"pi": [64, 64], "vf": [64, 64]}], ids=["shared-trunk", "separate"])
def test_a2c_closed_form_gradients_equal_autograd(net_arch: dict[str, list[int]] | None):
    model = A2C(
        "MlpPolicy", "Pendulum-v1", seed=2, n_steps=32, policy_kwargs={"net_arch": net_arch} if net_arch else {}
    )
    model.learn(64)
    net = model.plain_actor_critic()
    assert net is not None
    assert (net.trunk is not None) == (net_arch is None)
    data = model.rollout_tensors()
    params = list(model.policy.parameters())

    _clear(params)
    values, log_prob, entropy = model.policy.evaluate_actions(data.observations, data.actions)
    assert entropy is not None
    loss = (
        -(data.advantages * log_prob).mean()
        - model.ent_coef * entropy.mean()
        + model.vf_coef * th.nn.functional.mse_loss(values.flatten(), data.returns)
    )
    loss.backward()
    expected = _grads(params)
    _clear(params)
    policy_loss, value_loss, entropy_loss = model._plain_gradients(net, data, data.advantages)
    _assert_grads_close(_grads(params), expected)
    total = policy_loss + model.ent_coef * entropy_loss + model.vf_coef * value_loss
    assert total.item() == pytest.approx(loss.item(), rel=1e-5)


def test_trpo_closed_form_critic_regression_equals_autograd(autograd_only):
    def critic_after_regression(fast: bool) -> list[th.Tensor]:
        model = TRPO("MlpPolicy", "Pendulum-v1", seed=3, n_steps=256, batch_size=64, n_critic_updates=3)
        model.learn(256)
        if not fast:
            autograd_only(model)
        th.manual_seed(0)  # the same minibatch permutations on both sides
        model._update_critic(model.rollout_tensors())
        return [p.detach().clone() for p in model.critic_params]

    fast, reference = critic_after_regression(True), critic_after_regression(False)
    for got, expected in zip(fast, reference, strict=True):
        np.testing.assert_allclose(got.numpy(), expected.numpy(), rtol=1e-4, atol=1e-5)


def test_structures_without_closed_form_train_through_autograd():
    assert PPO("MlpPolicy", "CartPole-v1").plain_actor_critic() is None  # categorical
    assert PPO("MlpPolicy", "Pendulum-v1", use_sde=True).plain_actor_critic() is None
    assert A2C("MultiInputPolicy", "FetchReach-v4").plain_actor_critic() is not None  # a Dict of flat Box entries
    silu = PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32, policy_kwargs={"activation_fn": th.nn.SiLU})
    assert silu.plain_actor_critic() is None
    before = [p.detach().clone() for p in silu.policy.parameters()]
    silu.learn(64)
    assert any(not th.equal(b, p) for b, p in zip(before, silu.policy.parameters(), strict=True))


class _RecordSteps(BaseCallback):
    """Keeps what SB3's collect_rollouts hands callbacks at every step."""

    def __init__(self) -> None:
        super().__init__()
        self.steps: list[dict[str, Any]] = []

    def _on_step(self) -> bool:
        keys = ("new_obs", "rewards", "dones", "infos", "actions")
        self.steps.append({k: self.locals[k] for k in keys})
        return True


def test_rollout_buffer_equals_a_per_step_reference():
    """Values, log-probabilities (from the sampler's noise), truncation bootstrap and GAE against SB3's
    distribution objects and SB3's RolloutBuffer on the same rollout (Pendulum truncates every 200 steps)."""
    n_envs, n_steps = 2, 300
    env = make_vec_env("Pendulum-v1", n_envs=n_envs, seed=4)
    model = PPO("MlpPolicy", env, seed=4, n_steps=n_steps, batch_size=100, gamma=0.97, gae_lambda=0.9)
    model._setup_learn(n_steps * n_envs)
    recorder = _RecordSteps()
    recorder.init_callback(model)
    assert model.collect_rollouts(model.env, recorder, model.rollout_buffer, n_steps)  # type: ignore[arg-type]
    assert len(recorder.steps) == n_steps  # on_step at every step
    buffer, policy = model.rollout_buffer, model.policy

    obs = th.as_tensor(buffer.observations.reshape(-1, 3))
    actions = th.as_tensor(buffer.actions.reshape(-1, 1))
    with th.no_grad():
        values, log_prob, _ = ActorCriticPolicy.evaluate_actions(policy, obs, actions)  # SB3's distribution objects
    np.testing.assert_allclose(buffer.values.reshape(-1), values.numpy().reshape(-1), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(buffer.log_probs.reshape(-1), log_prob.numpy(), rtol=1e-5, atol=1e-5)

    # truncation bootstrap and GAE as SB3 computes them, from the raw per-step data the callback saw
    reference = RolloutBuffer(n_steps, model.observation_space, model.action_space, n_envs=n_envs, gamma=0.97)
    reference.gae_lambda = 0.9
    episode_starts = np.ones(n_envs, dtype=np.float32)
    truncations = 0
    for t, step in enumerate(recorder.steps):
        rewards = np.array(step["rewards"], dtype=np.float32)
        for i, done in enumerate(step["dones"]):
            info = step["infos"][i]
            if done and info.get("TimeLimit.truncated", False):
                final = th.as_tensor(info["terminal_observation"][None])
                with th.no_grad():
                    rewards[i] += 0.97 * ActorCriticPolicy.predict_values(policy, final).item()
                truncations += 1
        reference.add(
            buffer.observations[t],
            buffer.actions[t],
            rewards,
            episode_starts,
            th.as_tensor(buffer.values[t]),
            th.as_tensor(buffer.log_probs[t]),
        )
        episode_starts = np.array(step["dones"], dtype=np.float32)
    assert truncations == 2  # one per env, at step 200
    with th.no_grad():
        last_values = ActorCriticPolicy.predict_values(policy, th.as_tensor(recorder.steps[-1]["new_obs"]))
    reference.compute_returns_and_advantage(last_values, np.array(recorder.steps[-1]["dones"]))
    np.testing.assert_allclose(buffer.rewards, reference.rewards, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(buffer.advantages, reference.advantages, rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(buffer.returns, reference.returns, rtol=1e-5, atol=1e-4)


def _step_both(env_id: str, steps: int, wrapper: Any = None) -> tuple[list[Any], list[Any]]:
    def make() -> gym.Env:
        env = gym.make(env_id)
        return env if wrapper is None else wrapper(env)

    results = []
    for cls in (DummyVecEnv, LeanDummyVecEnv):
        venv = cls([make, make])
        venv.seed(7)
        venv.action_space.seed(7)
        out = [venv.reset()]
        for _ in range(steps):
            out.append(venv.step(np.stack([venv.action_space.sample() for _ in range(2)])))
        results.append(out)
    return results[0], results[1]


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])  # terminations; truncations at 200
def test_lean_dummy_vec_env_returns_what_dummy_vec_env_returns(env_id: str):
    reference, lean = _step_both(env_id, 450)
    np.testing.assert_array_equal(reference[0], lean[0])
    ends = 0
    for (obs, rew, done, infos), (obs2, rew2, done2, infos2) in zip(reference[1:], lean[1:], strict=True):
        np.testing.assert_array_equal(obs, obs2)
        np.testing.assert_array_equal(rew, rew2)
        np.testing.assert_array_equal(done, done2)
        for info, info2 in zip(infos, infos2, strict=True):
            assert info.keys() == info2.keys()
            assert info["TimeLimit.truncated"] == info2["TimeLimit.truncated"]
            if "terminal_observation" in info:
                np.testing.assert_array_equal(info["terminal_observation"], info2["terminal_observation"])
                ends += 1
    assert ends >= 4


class _SameInfoDict(gym.Wrapper):
    """An env that returns one dict object at every step (what SB3's deep copy guards against)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.info: dict[str, Any] = {}

    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, _ = self.env.step(action)
        self.info["step_reward"] = reward
        return obs, reward, terminated, truncated, self.info


def test_lean_dummy_vec_env_keeps_reused_info_dicts_apart():
    _, lean = _step_both("Pendulum-v1", 200, wrapper=_SameInfoDict)  # lean[t]: step t's (obs, rew, done, infos)
    first, last = lean[1][3][0], lean[200][3][0]
    assert first is not last
    assert first["step_reward"] != last["step_reward"]
    assert "terminal_observation" in last  # step 200 truncates
    assert all("terminal_observation" not in step[3][0] for step in lean[1:200])  # never leaks into others


@pytest.mark.parametrize("n_steps", [4, 256])  # the actor's weights as views (short rollouts) or C-order copies
@pytest.mark.parametrize("n_envs", [1, 3])  # one environment runs on 1-D rows
def test_rollout_sampler_log_probs_are_those_of_its_actions(n_steps: int, n_envs: int):
    model = PPO("MlpPolicy", "HalfCheetah-v5", seed=5)
    actor = model.policy.numpy_actor()
    assert actor is not None
    sampler = actor.rollout_sampler(n_steps=n_steps, n_envs=n_envs)
    obs = np.stack([model.observation_space.sample() for _ in range(n_envs)]).clip(-5, 5)
    for t in range(4):
        actions = sampler(obs)
        assert actions.shape == (n_envs, 6)
        assert actions.dtype == np.float32
        with th.no_grad():
            _, log_prob, _ = ActorCriticPolicy.evaluate_actions(model.policy, th.as_tensor(obs), th.as_tensor(actions))
        np.testing.assert_allclose(sampler.log_probs[t], log_prob.numpy(), rtol=1e-5, atol=1e-5)
    np.random.seed(0)  # noqa: NPY002  (the global generator is the one SB3 seeds)
    first = actor.rollout_sampler(2, n_envs)(obs)
    np.random.seed(0)  # noqa: NPY002
    np.testing.assert_array_equal(actor.rollout_sampler(2, n_envs)(obs), first)


@pytest.mark.parametrize("squash_output", [False, True])
@pytest.mark.parametrize("n_envs", [1, 3])
@pytest.mark.parametrize("per_env_matrices", [False, True])
def test_sde_rollout_sampler_gives_sb3s_gsde_actions(squash_output: bool, n_envs: int, per_env_matrices: bool):
    # gSDE on the NumPy actor: each step's actions are what SB3's StateDependentNoiseDistribution samples from
    # the torch modules' latent with the same exploration matrices (one, or one per env after reset_noise(n_envs)),
    # to float32 rounding; in-model normalization with statistics away from 0 and 1; matrices redrawn between
    # steps are the ones the next step uses.
    from sb3_trust.common.on_policy import _action_sampler
    from sb3_trust.common.policies import SdeRolloutSampler

    kwargs = dict(normalize_observations=True, squash_output=squash_output)
    model = PPO("MlpPolicy", "HalfCheetah-v5", use_sde=True, seed=5, policy_kwargs=kwargs)
    policy = model.policy
    rng = np.random.default_rng(0)
    policy.update_normalization(rng.normal(2.0, 3.0, (64, 17)).astype(np.float32))
    sampler = _action_sampler(policy, model.device, 8, n_envs)
    assert type(sampler) is SdeRolloutSampler
    obs = rng.normal(2.0, 3.0, (n_envs, 17)).astype(np.float32)
    previous = None
    for _ in range(3):
        policy.reset_noise(n_envs if per_env_matrices else 1)
        actions = sampler(obs)
        with th.no_grad():
            expected = policy.get_distribution(th.as_tensor(obs)).get_actions(deterministic=False).numpy()
        assert actions.shape == (n_envs, 6)
        assert actions.dtype == np.float32
        np.testing.assert_allclose(actions, expected, rtol=1e-5, atol=1e-5)
        if squash_output:
            assert np.abs(actions).max() <= 1.0  # tanh (saturates to 1 in float32, as torch's does)
        assert previous is None or not np.allclose(actions, previous)  # new matrices, new actions
        previous = actions


@pytest.mark.parametrize("algo", [PPO, TRPO])
@pytest.mark.parametrize(("env_id", "use_sde"), [("Pendulum-v1", True), ("CartPole-v1", False)])
def test_stored_log_probs_are_the_behaviours_when_statistics_change(algo: type, env_id: str, use_sde: bool):
    # gSDE's NumPy sampler and the categorical torch sampler leave the log-probabilities to the batched pass at
    # the rollout's end, after which the in-model statistics change. The stored ones must be the behaviour's
    # (the policy before the update: PPO's ratio and TRPO's surrogate divide by them) and the stored values the
    # updated policy's (training starts from it). Before this was fixed gSDE stored the updated policy's
    # log-probabilities, hundreds of nats away from the behaviour's after a first rollout of raw observations,
    # and PPO's gradients overflowed to NaN in its first update (Walker2d-v5, lr 1.8e-3, log_std_init 0.6).
    def make() -> Any:
        kwargs = dict(normalize_observations=True)
        return algo("MlpPolicy", env_id, n_steps=256, use_sde=use_sde, seed=0, policy_kwargs=kwargs)

    class Check(BaseCallback):
        """At the first rollout's end: ``behaviour`` is the policy that collected it (the initial parameters and
        statistics: mean 0, variance 1)."""

        def __init__(self, behaviour: Any) -> None:
            super().__init__()
            self.behaviour = behaviour

        def _on_rollout_end(self) -> None:
            buffer = self.model.rollout_buffer
            obs = th.as_tensor(buffer.observations.reshape(-1, *buffer.observations.shape[2:]))
            actions = th.as_tensor(buffer.actions.reshape(len(obs), -1))
            if not use_sde:
                actions = actions.flatten()
            with th.no_grad():
                _, behaviour, _ = self.behaviour.evaluate_actions(obs, actions)
                updated_values, updated, _ = self.model.policy.evaluate_actions(obs, actions)
            np.testing.assert_allclose(buffer.log_probs.flatten(), behaviour.numpy(), rtol=1e-5, atol=1e-5)
            np.testing.assert_allclose(buffer.values.flatten(), updated_values.flatten().numpy(), rtol=1e-5, atol=1e-5)
            self.largest_change = float((updated - behaviour).abs().max())  # the statistics did move them

        def _on_step(self) -> bool:
            return True

    model, behaviour = make(), make().policy
    behaviour.load_state_dict(model.policy.state_dict())
    check = Check(behaviour)
    model.learn(256, callback=check)
    # far beyond the comparison's 1e-5 tolerance, so it tells the two apart (measured: CartPole 1.4e-3, its
    # near-uniform initial logits; Pendulum's gSDE more)
    assert check.largest_change > 1e-3


def test_gsde_structures_the_numpy_sampler_does_not_cover_sample_through_torch():
    # a features extractor of its own class (a subclass of flattening: it may compute something else)
    # and a distribution subclass are not what SdeRolloutSampler computes: the torch sampler draws their actions
    from stable_baselines3.common.distributions import StateDependentNoiseDistribution
    from stable_baselines3.common.torch_layers import FlattenExtractor

    from sb3_trust.common.on_policy import _action_sampler
    from sb3_trust.common.policies import SdeRolloutSampler

    class Extractor(FlattenExtractor):
        pass

    custom = PPO("MlpPolicy", "Pendulum-v1", use_sde=True, policy_kwargs=dict(features_extractor_class=Extractor))
    assert custom.policy.numpy_actor() is None
    sampler = _action_sampler(custom.policy, custom.device, 8, 1)
    assert type(sampler) is not SdeRolloutSampler

    class Noise(StateDependentNoiseDistribution):
        pass

    model = PPO("MlpPolicy", "Pendulum-v1", use_sde=True, seed=0)
    model.policy.action_dist.__class__ = Noise
    assert model.policy.plain_sde_trunk() is None
    assert type(_action_sampler(model.policy, model.device, 8, 1)) is not SdeRolloutSampler
    model.learn(64)


def test_gsde_sampler_follows_a_replaced_distribution_object():
    # the cached NumPy actor reads gSDE's exploration matrices from the distribution object it was built with:
    # a policy whose action_dist is replaced afterwards (a copy with its own matrices, or a subclass) must be
    # sampled from the new object, not the old one
    import copy

    from stable_baselines3.common.distributions import StateDependentNoiseDistribution

    from sb3_trust.common.on_policy import _action_sampler
    from sb3_trust.common.policies import SdeRolloutSampler

    model = PPO("MlpPolicy", "HalfCheetah-v5", use_sde=True, seed=3)
    policy = model.policy
    old = policy.action_dist
    assert policy.numpy_actor() is not None  # built, and cached with the old distribution
    policy.action_dist = copy.copy(old)
    policy.reset_noise()  # new matrices on the new object; the old object keeps its own
    assert not th.equal(policy.action_dist.exploration_mat, old.exploration_mat)
    sampler = _action_sampler(policy, model.device, 8, 1)
    assert type(sampler) is SdeRolloutSampler
    obs = np.random.default_rng(0).normal(size=(1, 17)).astype(np.float32)
    with th.no_grad():
        expected = policy.get_distribution(th.as_tensor(obs)).get_actions(deterministic=False).numpy()
    np.testing.assert_allclose(sampler(obs), expected, rtol=1e-5, atol=1e-5)

    class Noise(StateDependentNoiseDistribution):
        pass

    replaced = copy.copy(policy.action_dist)
    replaced.__class__ = Noise
    policy.action_dist = replaced
    assert policy.numpy_actor() is None
    assert type(_action_sampler(policy, model.device, 8, 1)) is not SdeRolloutSampler


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_same_seed_gives_identical_parameters_on_the_fast_path(algo: type):
    def train() -> list[th.Tensor]:
        model = algo("MlpPolicy", "Pendulum-v1", seed=6, n_steps=128, **({} if algo is A2C else {"batch_size": 64}))
        model.learn(256)
        return [p.detach().clone() for p in model.policy.parameters()]

    for a, b in zip(train(), train(), strict=True):
        assert th.equal(a, b)


def test_features_on_the_fast_path_subprocesses_progress_bar_and_callbacks():
    env = make_vec_env("Pendulum-v1", n_envs=2, seed=8, vec_env_cls=SubprocVecEnv)
    try:
        model = PPO("MlpPolicy", env, seed=8, n_steps=64, batch_size=64)
        recorder = _RecordSteps()
        model.learn(256, callback=recorder, progress_bar=True)
        assert model.num_timesteps == 256
        assert len(recorder.steps) == 128
        assert all(len(step["infos"]) == 2 for step in recorder.steps)
    finally:
        env.close()


def _two_group_adam(**kwargs: Any) -> th.optim.Adam:
    generator = th.Generator().manual_seed(0)
    params = [th.nn.Parameter(th.randn(shape, generator=generator)) for shape in [(4, 3), (4,), (2, 4), (2,)]]
    return th.optim.Adam(
        [{"params": params[:2]}, {"params": params[2:], "lr": 1e-3, "weight_decay": 0.1}], lr=3e-4, **kwargs
    )


@pytest.mark.parametrize("kwargs", [{"fused": True, "eps": 1e-5}, {"fused": True, "amsgrad": True}, {}])
def test_adam_step_equals_torch_adam_bit_for_bit(kwargs: dict[str, Any]):
    # the direct fused call (the first case) and the fallback to Adam.step (amsgrad, not fused) against
    # torch.optim.Adam.step on a copy: parameters and optimizer state equal exactly after 5 steps, the first of
    # which creates the state, with the learning rate of the first group changed in between
    from sb3_trust.common.optim import _direct_step, adam_step

    ours, reference = _two_group_adam(**kwargs), _two_group_adam(**kwargs)
    generator = th.Generator().manual_seed(1)
    direct_steps = 0
    for i in range(5):
        for a, b in zip(ours.param_groups, reference.param_groups, strict=True):
            for p, q in zip(a["params"], b["params"], strict=True):
                p.grad = th.randn(p.shape, generator=generator)
                q.grad = p.grad.clone()
        ours.param_groups[0]["lr"] = reference.param_groups[0]["lr"] = 3e-4 * (i + 1)
        direct = _direct_step(ours)  # steps (and returns True) when it can; never before the state exists
        if not direct:
            adam_step(ours)  # then this falls back to Adam.step
        direct_steps += direct
        reference.step()
    # with fused=True and the defaults, every step after the first is direct; otherwise none
    assert direct_steps == (4 if kwargs.get("fused") and not kwargs.get("amsgrad") else 0)
    for a, b in zip(ours.param_groups, reference.param_groups, strict=True):
        for p, q in zip(a["params"], b["params"], strict=True):
            assert th.equal(p, q)
            for key, value in reference.state[q].items():
                assert th.equal(ours.state[p][key], value), key


def test_adam_step_falls_back_when_the_kernel_check_fails(monkeypatch):
    from sb3_trust.common import optim

    assert optim.direct_step_matches_adam()  # this torch's kernels are the expected ones: the direct path runs
    optimizer = _two_group_adam(fused=True)
    for group in optimizer.param_groups:
        for p in group["params"]:
            p.grad = th.ones_like(p)
    optimizer.step()  # creates the state
    assert optim._direct_step(optimizer)
    monkeypatch.setattr(optim, "direct_step_matches_adam", lambda: False)  # as on a torch whose kernels differ
    assert not optim._direct_step(optimizer)


def test_adam_step_calls_registered_hooks_through_adam_step():
    # a global step hook (or one on the optimizer) means Adam.step, which calls it; the one-time kernel check
    # declines rather than call the user's hook on its own throwaway optimizers
    from torch.optim.optimizer import register_optimizer_step_pre_hook

    from sb3_trust.common import optim

    optimizer = _two_group_adam(fused=True)
    for group in optimizer.param_groups:
        for p in group["params"]:
            p.grad = th.ones_like(p)
    optimizer.step()  # creates the state
    seen: list[int] = []
    handle = register_optimizer_step_pre_hook(lambda opt, args, kwargs: seen.append(id(opt)))
    try:
        assert not optim.direct_step_matches_adam.__wrapped__()  # the uncached check, hooks present
        assert seen == []
        optim.adam_step(optimizer)
        assert seen == [id(optimizer)]
    finally:
        handle.remove()
    local = optimizer.register_step_pre_hook(lambda opt, args, kwargs: seen.append(0))
    optim.adam_step(optimizer)
    assert seen[-1] == 0
    local.remove()
    assert optim._direct_step(optimizer)


class _MatrixActionEnv(gym.Env):
    """Actions are 2x3 matrices in [-1, 1]; the reward is minus their squared norm. Checks what it receives."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (2, 3), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return self.np_random.uniform(-1, 1, 4).astype(np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        assert action.shape == (2, 3), action.shape
        assert np.all(np.abs(action) <= 1.0)  # clipped to the bounds
        self.t += 1
        obs = self.np_random.uniform(-1, 1, 4).astype(np.float32)
        return obs, -float(np.square(action).sum()), False, self.t >= 20, {}


@pytest.mark.parametrize("algo", [PPO, TRPO, A2C])
def test_box_actions_of_several_dimensions_reach_the_env_in_their_shape(algo):
    # the NumPy actor samples them flat, (n_envs, 6); SB3 hands the env (2, 3), as must sb3-trust
    kwargs = {} if algo is A2C else {"batch_size": 32}
    model = algo("MlpPolicy", _MatrixActionEnv(), n_steps=64, seed=0, policy_kwargs=dict(net_arch=[16]), **kwargs)
    model.learn(128)
    assert model.rollout_buffer.actions.shape == (64, 1, 6)  # stored flat, as SB3's buffer does
    action, _ = model.predict(np.zeros(4, dtype=np.float32), deterministic=True)
    assert action.shape == (2, 3)
