"""A2C: the specification's network and defaults, its loss by hand, one-step TD and n-step advantages."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import IdentityEnv, IdentityEnvMultiBinary, IdentityEnvMultiDiscrete
from stable_baselines3.common.vec_env import SubprocVecEnv
from torch import nn

from sb3_trust import A2C
from sb3_trust.common.policies import SharedMlpExtractor


def test_defaults_equal_the_specification():
    model = A2C("MlpPolicy", "CartPole-v1")
    assert model.learning_rate == 1e-3
    assert model.gamma == 0.99
    assert model.vf_coef == 0.5  # loss = actor + 0.5 * critic
    assert model.ent_coef == 0.0
    assert model.max_grad_norm is None  # the specification's A2C does not clip
    assert model.gae_lambda == 1.0
    assert model.n_steps == 5
    assert isinstance(model.policy.optimizer, th.optim.Adam)
    assert model.policy.optimizer.param_groups[0]["lr"] == 1e-3
    # one optimizer over every parameter (the spec's code called self.parameters() on a plain object)
    assert {id(p) for g in model.policy.optimizer.param_groups for p in g["params"]} == {
        id(p) for p in model.policy.parameters()
    }
    extractor = model.policy.mlp_extractor
    assert isinstance(extractor, SharedMlpExtractor)
    # shared backbone Linear(4, 256) ReLU Linear(256, 256) ReLU, then an actor head and a critic head
    assert [type(m) for m in extractor.shared_net] == [nn.Linear, nn.ReLU, nn.Linear, nn.ReLU]
    assert [m.out_features for m in extractor.shared_net if isinstance(m, nn.Linear)] == [256, 256]
    assert (model.policy.action_net.in_features, model.policy.action_net.out_features) == (256, 2)
    assert (model.policy.value_net.in_features, model.policy.value_net.out_features) == (256, 1)


def test_loss_is_policy_loss_plus_half_value_loss(monkeypatch):
    model = A2C("MlpPolicy", "CartPole-v1", n_steps=4, seed=0)
    expected: dict[str, object] = {}
    real_train, real_step = model.train, model.policy.optimizer.step

    def train() -> None:
        # the loss written out with SB3's distribution object, at the parameters the update starts from
        data = model.rollout_tensors()
        log_prob = model.policy.get_distribution(data.observations).log_prob(data.actions)
        values = model.policy.predict_values(data.observations).flatten()
        policy_loss = -(data.advantages * log_prob).mean()
        value_loss = ((values - data.returns) ** 2).mean()
        params = list(model.policy.parameters())
        expected["policy"], expected["value"] = policy_loss.item(), value_loss.item()
        expected["grads"] = th.autograd.grad(policy_loss + 0.5 * value_loss, params)
        real_train()

    def step(*args, **kwargs):
        expected["step_grads"] = [p.grad.clone() for p in model.policy.parameters()]
        return real_step(*args, **kwargs)

    model.train = train
    monkeypatch.setattr(model.policy.optimizer, "step", step)
    model.learn(4)
    logged = model.logger.name_to_value
    assert logged["train/policy_loss"] == pytest.approx(expected["policy"], rel=1e-5)
    assert logged["train/value_loss"] == pytest.approx(expected["value"], rel=1e-5)
    for got, want in zip(expected["step_grads"], expected["grads"], strict=True):  # type: ignore[call-overload]
        th.testing.assert_close(got, want, rtol=1e-4, atol=1e-7)


def test_one_step_td_advantage_with_gae_lambda_zero():
    model = A2C("MlpPolicy", "CartPole-v1", n_steps=5, gae_lambda=0.0, seed=0)
    model.train = lambda: None  # keep the rollout's own values
    model.learn(5)
    buffer = model.rollout_buffer
    with th.no_grad():
        last_value = model.policy.predict_values(th.as_tensor(model._last_obs)).item()
    values, rewards = buffer.values[:, 0], buffer.rewards[:, 0]
    next_values = np.append(values[1:], last_value)
    not_done = 1.0 - np.append(buffer.episode_starts[1:, 0], model._last_episode_starts[0])
    # A_t = r_t + gamma V(s_{t+1}) (1 - done_t) - V(s_t)
    np.testing.assert_allclose(buffer.advantages[:, 0], rewards + 0.99 * next_values * not_done - values, rtol=1e-5)


@pytest.mark.parametrize("env", [IdentityEnv(3), IdentityEnvMultiDiscrete(2), IdentityEnvMultiBinary(2)])
def test_discrete_action_spaces_run(env):
    model = A2C("MlpPolicy", env, seed=0)
    model.learn(50)
    assert model._n_updates == 10


def test_parallel_workers_in_subprocesses():
    env = make_vec_env("CartPole-v1", n_envs=2, vec_env_cls=SubprocVecEnv)
    try:
        model = A2C("MlpPolicy", env, seed=0)
        model.learn(100)
        assert model.num_timesteps == 100
        assert model._n_updates == 10  # 100 steps / (5 steps * 2 workers)
    finally:
        env.close()


@pytest.mark.parametrize("closed_form", [True, False])
def test_updates_equal_sb3_a2c_on_the_same_rollouts(autograd_only, closed_form: bool):
    # Given SB3's network, optimizer (RMSprop with SB3's settings; the specification's default is Adam) and
    # hyperparameters, sb3-trust's A2C updates equal SB3's on the same weights and rollouts, through the
    # closed-form gradients and through autograd. Several updates: RMSprop's first step is about
    # lr * sign(gradient) * 10, so one alone would hide a wrong gradient of the right sign.
    import stable_baselines3

    net = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
    rms_prop = dict(optimizer_class=th.optim.RMSprop, optimizer_kwargs=dict(alpha=0.99, eps=1e-5, weight_decay=0))
    args = dict(learning_rate=7e-4, n_steps=16, gae_lambda=1.0, ent_coef=0.01, vf_coef=0.5, max_grad_norm=0.5)
    reference = stable_baselines3.A2C("MlpPolicy", "HalfCheetah-v5", policy_kwargs=net, seed=0, **args)
    ours = A2C("MlpPolicy", "HalfCheetah-v5", policy_kwargs={**net, **rms_prop}, seed=0, **args)
    assert type(reference.policy.optimizer) is type(ours.policy.optimizer)
    assert reference.policy.optimizer.defaults == ours.policy.optimizer.defaults
    ours.policy.load_state_dict(reference.policy.state_dict())
    if not closed_form:
        autograd_only(ours)
    assert (ours.plain_actor_critic() is not None) == closed_form
    reference_train, reference.train = reference.train, lambda: None
    before = {name: p.detach().clone() for name, p in ours.policy.named_parameters()}
    by_name = dict(reference.policy.named_parameters())
    for update in range(8):
        # a rollout collected by SB3 with its current weights (equal to ours while the updates agree)
        reference.learn(16, reset_num_timesteps=update == 0)
        ours.set_logger(reference.logger)
        for name in ["observations", "actions", "values", "log_probs", "advantages", "returns"]:
            setattr(ours.rollout_buffer, name, getattr(reference.rollout_buffer, name).copy())
        reference_train()
        ours.train()
        for name, param in ours.policy.named_parameters():
            th.testing.assert_close(param, by_name[name], rtol=1e-4, atol=1e-6, msg=f"update {update}: {name}")
    assert all(not th.equal(param, before[name]) for name, param in ours.policy.named_parameters())
