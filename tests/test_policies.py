"""Policies: closed-form distributions equal SB3's, in-model normalization, save/load with statistics."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.policies import ActorCriticPolicy

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.common.normalization import RunningMeanStd
from sb3_trust.common.policies import MultiInputTrustActorCriticPolicy, TrustActorCriticPolicy

BOX = spaces.Box(-2.0, 2.0, (4,), np.float32)


@pytest.mark.parametrize("action_space", [spaces.Box(-1.0, 1.0, (3,), np.float32), spaces.Discrete(5)])
def test_closed_form_log_prob_and_entropy_equal_sb3_distributions(action_space):
    ours = TrustActorCriticPolicy(BOX, action_space, lambda _: 1e-3, log_std_init=-0.7)
    reference = ActorCriticPolicy(BOX, action_space, lambda _: 1e-3, net_arch=dict(pi=[256, 256], vf=[256, 256]))
    reference.load_state_dict(ours.state_dict())
    obs = th.as_tensor(np.stack([BOX.sample() for _ in range(32)]))
    actions = th.as_tensor(np.stack([action_space.sample() for _ in range(32)])).float()
    with th.no_grad():
        values, log_prob, entropy = ours.evaluate_actions(obs, actions)
        ref_values, ref_log_prob, ref_entropy = reference.evaluate_actions(obs, actions)
        _, _, forward_log_prob = ours(obs)
        sampled, _, _ = ours(obs)
    th.testing.assert_close(values, ref_values, rtol=1e-6, atol=1e-6)
    th.testing.assert_close(log_prob, ref_log_prob, rtol=1e-6, atol=1e-6)
    th.testing.assert_close(entropy, ref_entropy, rtol=1e-6, atol=1e-6)
    assert forward_log_prob.shape == ref_log_prob.shape
    assert sampled.shape == (32, *action_space.shape)


@pytest.mark.parametrize("n_actions", [2, 5])
@pytest.mark.parametrize("rows", [1, 16])
def test_categorical_rollout_draws_are_sb3s_draws(n_actions: int, rows: int):
    """The rollout's categorical sampler skips building torch's Categorical; from the same generator state it
    must draw the very actions SB3's CategoricalDistribution draws (else a seeded run would diverge from the
    first step). Logits include a near-certain action (30 apart) and a row of ties."""
    from stable_baselines3.common.distributions import CategoricalDistribution

    from sb3_trust.common.distributions import categorical_sample

    ours = TrustActorCriticPolicy(BOX, spaces.Discrete(n_actions), lambda _: 1e-3)
    obs = th.as_tensor(np.stack([BOX.sample() for _ in range(rows)]))
    logits = th.randn(200, rows, n_actions, generator=th.Generator().manual_seed(rows))
    logits[0, 0, 0] += 30.0
    logits[1] = 0.0
    for step_logits in logits:
        th.manual_seed(7)
        reference = CategoricalDistribution(n_actions).proba_distribution(step_logits).sample()
        th.manual_seed(7)
        assert th.equal(categorical_sample(step_logits), reference)
    with th.no_grad():
        th.manual_seed(3)
        reference_actions = ours.get_distribution(obs).get_actions(deterministic=False)
        reference_next = th.rand(1)
        th.manual_seed(3)
        actions = ours.sample_actions(obs)
        next_draw = th.rand(1)
    assert th.equal(actions, reference_actions)
    assert actions.shape == (rows,)
    assert th.equal(next_draw, reference_next)  # the generator is left where SB3 leaves it


@pytest.mark.parametrize("squash_output", [False, True])
@pytest.mark.parametrize("n_envs", [1, 4])
def test_gsde_rollout_actions_are_sb3s_sample(squash_output: bool, n_envs: int):
    """For gSDE the rollout's sampler skips the variance and torch Normal: its actions must be SB3's
    ``get_distribution(obs).get_actions()``, bit for bit, with one exploration matrix (resampled: n_envs 1) and
    with one per environment (SB3's reset_noise(n_envs) then multiplies each row by its own), with and without
    the tanh squashing; and neither draws a random number (the generator stays where SB3 leaves it)."""
    box_actions = spaces.Box(-1.0, 1.0, (3,), np.float32)
    ours = TrustActorCriticPolicy(
        BOX, box_actions, lambda _: 1e-3, use_sde=True, squash_output=squash_output, net_arch=[16, 16]
    )
    obs = th.as_tensor(np.stack([BOX.sample() for _ in range(n_envs)]))
    with th.no_grad():
        for noise_batch in (1, n_envs):
            th.manual_seed(noise_batch)
            ours.reset_noise(noise_batch)
            reference = ours.get_distribution(obs).get_actions(deterministic=False)
            reference_next = th.rand(1)
            th.manual_seed(noise_batch)
            ours.reset_noise(noise_batch)  # the same matrices again
            actions = ours.sample_actions(obs)
            next_draw = th.rand(1)
            assert th.equal(actions, reference)
            assert actions.shape == (n_envs, 3)
            assert th.equal(next_draw, reference_next)
            if squash_output:
                assert float(actions.abs().max()) < 1.0


def test_running_mean_std_merges_batches_exactly():
    data = np.random.default_rng(0).normal(3.0, 2.0, size=(1000, 2))
    rms = RunningMeanStd((2,))
    for chunk in np.array_split(data, 7):
        rms.update(chunk)
    # the initial pseudo-count of 1e-4 (mean 0, var 1) shifts the result by ~1e-7
    np.testing.assert_allclose(rms.mean.numpy(), data.mean(axis=0), rtol=1e-6)
    np.testing.assert_allclose(rms.var.numpy(), data.var(axis=0), rtol=1e-6)
    x = th.tensor([[3.0, 3.0]])
    expected = (x.numpy() - data.mean(axis=0)) / np.sqrt(data.var(axis=0) + 1e-8)
    np.testing.assert_allclose(rms.normalize(x).numpy(), expected, rtol=1e-5)


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_normalization_statistics_come_from_collected_observations_only(algo):
    kwargs = dict(n_steps=64) if algo is A2C else dict(n_steps=64, batch_size=32)
    model = algo("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(normalize_observations=True), **kwargs)
    model.learn(64)
    rms = model.policy.obs_normalizer.stats["obs"]
    collected = model.rollout_buffer.observations.reshape(-1, 3)
    np.testing.assert_allclose(rms.mean.numpy(), collected.mean(axis=0), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(rms.var.numpy(), collected.var(axis=0), rtol=1e-4)
    state = {k: v.clone() for k, v in model.policy.state_dict().items() if "normalizer" in k}
    model.predict(np.stack([model.observation_space.sample() * 10 for _ in range(8)]))
    model.train()  # gradient steps on the same rollout
    for key, value in model.policy.state_dict().items():
        if "normalizer" in key:
            assert th.equal(value, state[key]), key


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_save_load_keeps_normalization_and_predicts_identically_on_raw_obs(algo, tmp_path):
    kwargs = dict(n_steps=64) if algo is A2C else dict(n_steps=64, batch_size=32)
    policy_kwargs = dict(normalize_observations=True, normalize_rewards=True)
    model = algo("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=policy_kwargs, **kwargs)
    model.learn(128)
    raw_obs = np.stack([model.observation_space.sample() * 5 for _ in range(16)])
    expected, _ = model.predict(raw_obs, deterministic=True)
    model.save(tmp_path / "model.zip")
    loaded = algo.load(tmp_path / "model.zip")
    actions, _ = loaded.predict(raw_obs, deterministic=True)
    np.testing.assert_array_equal(actions, expected)
    assert loaded.policy.obs_normalizer.stats["obs"].count.item() == pytest.approx(128 + 1e-4)
    assert loaded.policy.reward_scaler.return_stats.count.item() == pytest.approx(128 + 1e-4)
    assert th.equal(
        loaded.policy.reward_scaler.return_stats.var, model.policy.reward_scaler.return_stats.var
    )  # reward-scaling statistics saved as well


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_dict_observations_normalize_each_array_entry_and_round_trip(algo, tmp_path):
    kwargs = dict(n_steps=32) if algo is A2C else dict(n_steps=32, batch_size=32)
    model = algo(
        "MultiInputPolicy",
        make_vec_env("FetchReachDense-v4"),
        seed=0,
        policy_kwargs=dict(normalize_observations=True, net_arch=dict(pi=[32], vf=[32])),
        **kwargs,
    )
    model.learn(32)
    stats = model.policy.obs_normalizer.stats
    assert set(stats) == {"observation", "achieved_goal", "desired_goal"}
    np.testing.assert_allclose(
        stats["desired_goal"].mean.numpy(),
        model.rollout_buffer.observations["desired_goal"].reshape(-1, 3).mean(axis=0),
        rtol=1e-4,
    )
    obs = model.env.reset()
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "dict.zip")
    actions, _ = algo.load(tmp_path / "dict.zip").predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, expected)


@pytest.mark.parametrize("algo", [PPO, A2C])
def test_numpy_actor_computes_the_torch_actor_mean(algo):
    # PPO: separate Tanh MLPs; A2C: the shared ReLU trunk; both with observation normalization
    model = algo("MlpPolicy", "HalfCheetah-v5", seed=0, n_steps=64, policy_kwargs=dict(normalize_observations=True))
    model.learn(64)  # non-trivial normalization statistics
    policy = model.policy
    actor = policy.numpy_actor()
    assert actor is not None
    obs = np.stack([model.observation_space.sample() for _ in range(8)]).clip(-5, 5)
    with th.no_grad():
        expected = policy.get_distribution(th.as_tensor(obs)).get_actions(deterministic=True).numpy()
    np.testing.assert_allclose(actor.mean(obs), expected, rtol=1e-5, atol=1e-6)
    np.random.seed(0)  # noqa: NPY002  (the global generator is the one SB3 seeds)
    first = actor.rollout_sampler(1, len(obs))(obs)
    np.random.seed(0)  # noqa: NPY002  (the global generator is the one SB3 seeds)
    np.testing.assert_array_equal(actor.rollout_sampler(1, len(obs))(obs), first)


def test_numpy_actor_declines_structures_it_does_not_cover():
    assert PPO("MlpPolicy", "CartPole-v1").policy.numpy_actor() is None  # categorical
    gsde = PPO("MlpPolicy", "Pendulum-v1", use_sde=True).policy.numpy_actor()
    assert gsde is not None  # gSDE's plain structure is covered (SdeRolloutSampler)
    assert gsde.sde is not None
    gsde_silu = PPO("MlpPolicy", "Pendulum-v1", use_sde=True, policy_kwargs=dict(activation_fn=th.nn.SiLU))
    assert gsde_silu.policy.numpy_actor() is None
    assert PPO("MultiInputPolicy", "FetchReach-v4").policy.numpy_actor() is not None  # a Dict of flat Box entries
    image = spaces.Dict({"vec": spaces.Box(-1, 1, (3,)), "img": spaces.Box(0, 255, (1, 36, 36), dtype=np.uint8)})
    with_image = MultiInputTrustActorCriticPolicy(image, spaces.Box(-1, 1, (2,)), lambda _: 3e-4)
    assert with_image.numpy_actor() is None  # its image entry goes through SB3's NatureCNN
    silu = PPO("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(activation_fn=th.nn.SiLU))
    assert silu.policy.numpy_actor() is None
    silu.learn(64)  # and the torch path takes over


def test_set_training_mode_reaches_a_torchscript_submodule():
    # a scripted module keeps its training flag in C++, behind its own __setattr__
    model = PPO("MlpPolicy", "Pendulum-v1")
    scripted = th.jit.script(th.nn.Sequential(th.nn.Dropout(0.5)))
    scripted.eval()
    model.policy.set_training_mode(True)  # the module list is cached before the new module arrives
    model.policy.set_training_mode(False)
    model.policy.add_module("scripted", scripted)
    model.policy.set_training_mode(True)  # a module added after construction is switched too
    assert scripted.training
    model.policy.set_training_mode(False)
    assert not scripted.training
    x = th.ones(1000)
    assert th.equal(scripted(x), x)  # dropout off
    model.policy.set_training_mode(True)
    assert scripted.training


def test_a_module_added_in_the_current_mode_is_switched_to_it():
    # predict() sets evaluation mode each call; a Dropout head added after one is in training mode (a new
    # module's default) and must be switched off, as SB3's set_training_mode (train(False) on every module) does
    model = PPO("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(net_arch=[16]))
    obs = np.zeros(3, dtype=np.float32)
    model.predict(obs, deterministic=True)
    dropout = th.nn.Dropout(0.5)
    model.policy.action_net = th.nn.Sequential(dropout, th.nn.Linear(16, 1))
    actions = {model.predict(obs, deterministic=True)[0].item() for _ in range(20)}
    assert not dropout.training
    assert len(actions) == 1


def test_fast_paths_follow_modules_replaced_or_frozen_after_construction():
    # The NumPy actor and the closed-form passes are built from the policy's modules and cached; replacing a
    # module, or freezing a parameter, after they are built must act as it does on SB3's autograd path.
    model = PPO(
        "MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32, n_epochs=1, seed=0, policy_kwargs=dict(net_arch=[16])
    )
    model.learn(64)  # both caches built
    policy = model.policy
    head = th.nn.Linear(16, 1)
    th.nn.init.zeros_(head.weight)
    th.nn.init.constant_(head.bias, 0.5)
    policy.action_net = head
    obs = np.zeros((1, 3), dtype=np.float32)
    actor = policy.numpy_actor()
    assert actor is not None
    np.testing.assert_allclose(actor.mean(obs), [[0.5]])  # the new head's output, not the old head's
    plain = model.plain_actor_critic()
    assert plain is not None
    assert plain.actor is not None
    assert plain.actor.layers[-1].linear is head
    # a parameter frozen after construction: the closed form no longer covers the trainable set, so training
    # falls back to autograd, which leaves it alone, as SB3 does
    policy.log_std.requires_grad_(False)
    frozen = policy.log_std.detach().clone()
    model.learn(64, reset_num_timesteps=False)
    assert model.plain_actor_critic() is None
    assert th.equal(policy.log_std, frozen)


def test_set_training_mode_reaches_every_submodule():
    policy = PPO("MlpPolicy", "Pendulum-v1").policy
    policy.set_training_mode(False)
    assert not any(module.training for module in policy.modules())
    policy.set_training_mode(False)  # already set: nothing to walk
    policy.set_training_mode(True)
    assert all(module.training for module in policy.modules())
