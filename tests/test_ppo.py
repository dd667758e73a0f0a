"""PPO: the clipped loss by hand, the specification's defaults, gradient clipping, options, logs, zips."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import IdentityEnv, SimpleMultiObsEnv
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from torch import nn

from sb3_trust import PPO
from sb3_trust.ppo.ppo import clip_fraction, clipped_surrogate_loss, value_function_loss

SMALL = dict(n_steps=128, batch_size=32, n_epochs=2, policy_kwargs=dict(net_arch=dict(pi=[32], vf=[32])))


def test_clipped_surrogate_loss_gradient_and_clip_fraction_by_hand():
    ratio = th.tensor([0.5, 1.0, 1.5, 1.1], requires_grad=True)
    advantages = th.tensor([1.0, -1.0, 2.0, -2.0])
    loss = clipped_surrogate_loss(ratio, advantages, clip_range=0.2)
    fraction = clip_fraction(ratio.detach(), clip_range=0.2)
    # per sample min(r A, clip(r, 0.8, 1.2) A):
    #   0.5 * 1 = 0.5   vs 0.8 * 1 = 0.8    -> 0.5  (unclipped term, gradient A = 1)
    #   1.0 * -1 = -1.0 vs 1.0 * -1 = -1.0  -> -1.0 (inside the range, gradient A = -1)
    #   1.5 * 2 = 3.0   vs 1.2 * 2 = 2.4    -> 2.4  (clipped: no gradient)
    #   1.1 * -2 = -2.2 vs 1.1 * -2 = -2.2  -> -2.2 (inside, gradient A = -2)
    # loss = -(0.5 - 1.0 + 2.4 - 2.2) / 4 = 0.075; d loss / d r = -A / 4 where the ratio term is active
    assert loss.item() == pytest.approx(0.075, abs=1e-7)
    loss.backward()
    np.testing.assert_allclose(ratio.grad.numpy(), [-0.25, 0.25, 0.0, 0.5], atol=1e-7)
    # |r - 1| > 0.2 for samples 0 and 2
    assert fraction == 0.5


def test_value_loss_with_and_without_clipping_by_hand():
    values = th.tensor([1.0, 3.0])
    old_values = th.tensor([0.0, 2.5])
    returns = th.tensor([2.0, 2.0])
    # unclipped: ((1 - 2)^2 + (3 - 2)^2) / 2 = 1
    assert value_function_loss(values, old_values, returns, None).item() == pytest.approx(1.0)
    # clipped to old +- 0.2: [0.2, 2.7] -> ((0.2 - 2)^2 + (2.7 - 2)^2) / 2 = (3.24 + 0.49) / 2 = 1.865
    assert value_function_loss(values, old_values, returns, 0.2).item() == pytest.approx(1.865)


def test_defaults_equal_the_specification():
    model = PPO("MlpPolicy", "Pendulum-v1")
    assert isinstance(model, OnPolicyAlgorithm)
    assert model.learning_rate == 3e-4
    assert model.n_steps == 2048
    assert model.batch_size == 64
    assert model.n_epochs == 10
    assert model.gamma == 0.99
    assert model.gae_lambda == 0.95
    assert model.clip_range(1.0) == 0.2
    assert model.clip_range_vf is None
    assert model.vf_coef == 0.5
    assert model.ent_coef == 0.01
    assert model.max_grad_norm == 0.5
    assert model.normalize_advantage is True
    assert model.target_kl is None
    assert isinstance(model.policy.optimizer, th.optim.Adam)
    policy = model.policy
    # separate actor and critic MLPs: Linear(3, 256) Tanh Linear(256, 256) Tanh, linear heads
    for net in (policy.mlp_extractor.policy_net, policy.mlp_extractor.value_net):
        assert [type(m) for m in net] == [nn.Linear, nn.Tanh, nn.Linear, nn.Tanh]
        assert (net[0].in_features, net[0].out_features, net[2].out_features) == (3, 256, 256)
    assert (policy.action_net.in_features, policy.action_net.out_features) == (256, 1)
    assert (policy.value_net.in_features, policy.value_net.out_features) == (256, 1)
    # state-independent log-std initialised to 0
    assert isinstance(policy.log_std, nn.Parameter)
    assert th.equal(policy.log_std.detach(), th.zeros(1))
    # no parameter is shared between actor and critic
    actor = {id(p) for p in policy.mlp_extractor.policy_net.parameters()}
    assert not actor & {id(p) for p in policy.mlp_extractor.value_net.parameters()}


def test_net_arch_and_activation_can_be_changed():
    model = PPO(
        "MlpPolicy", "CartPole-v1", policy_kwargs=dict(net_arch=dict(pi=[8], vf=[16, 16]), activation_fn=nn.ReLU)
    )
    assert [m.out_features for m in model.policy.mlp_extractor.policy_net if isinstance(m, nn.Linear)] == [8]
    assert [m.out_features for m in model.policy.mlp_extractor.value_net if isinstance(m, nn.Linear)] == [16, 16]
    assert isinstance(model.policy.mlp_extractor.policy_net[1], nn.ReLU)


def test_gradient_clipping_bounds_the_norm_over_all_parameters_log_std_included(monkeypatch):
    model = PPO("MlpPolicy", "Pendulum-v1", max_grad_norm=1e-3, seed=0, **SMALL)
    norms, log_std_grads = [], []
    step = model.policy.optimizer.step

    def recording_step(*args, **kwargs):
        grads = [p.grad for p in model.policy.parameters() if p.grad is not None]
        norms.append(th.linalg.vector_norm(th.cat([g.flatten() for g in grads])).item())
        log_std_grads.append(model.policy.log_std.grad.abs().sum().item())
        return step(*args, **kwargs)

    monkeypatch.setattr(model.policy.optimizer, "step", recording_step)
    model.learn(128)
    assert len(norms) == 2 * 4  # 2 epochs of 128 / 32 minibatches
    assert max(norms) <= 1e-3 * (1 + 1e-5)
    assert min(log_std_grads) > 0  # log-std takes part in the (clipped) gradient


def test_target_kl_stops_before_the_step_that_would_exceed_it():
    # The first minibatch has ratio 1 (KL 0) and is always stepped; with a tiny target the next check stops.
    model = PPO("MlpPolicy", "Pendulum-v1", target_kl=1e-9, learning_rate=1e-2, seed=0, **SMALL)
    model.learn(128)
    logged = model.logger.name_to_value
    assert model._n_updates == 1  # gradient steps actually taken
    assert logged["train/n_epochs"] == pytest.approx(1 / 4)  # 1 of the 4 minibatches of an epoch
    assert logged["train/n_updates"] == 1


def test_schedules_kl_adaptive_rate_and_separate_critic_rate():
    model = PPO(
        "MlpPolicy",
        "Pendulum-v1",
        learning_rate=lambda p: 1e-3 * p,
        clip_range=lambda p: 0.1 + 0.1 * p,
        seed=0,
        **SMALL,
    )
    seen = []

    class Record(BaseCallback):
        def _on_rollout_start(self) -> None:  # after the previous update
            logged = self.model.logger.name_to_value
            if "train/learning_rate" in logged:
                seen.append((logged["train/learning_rate"], logged["train/clip_range"]))

        def _on_step(self) -> bool:
            return True

    model.learn(384, callback=Record())
    # 3 rollouts of 128 of 384 steps: updates at progress remaining 2/3 and 1/3 before the last rollout starts
    np.testing.assert_allclose(seen, [(1e-3 * 2 / 3, 0.1 + 0.1 * 2 / 3), (1e-3 / 3, 0.1 + 0.1 / 3)], rtol=1e-6)

    adaptive = PPO("MlpPolicy", "Pendulum-v1", desired_kl=1e-6, learning_rate=1e-3, seed=0, **SMALL)
    adaptive.learn(128)
    # 8 steps, each adapting with the KL measured on its minibatch before it: the first sees KL 0 (< 5e-7) and
    # multiplies by 1.5; after a step at ~1e-3 the KL is far above 2e-6, so the other 7 divide by 1.5
    assert adaptive.policy.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3 * 1.5 / 1.5**7, rel=1e-6)

    split = PPO("MlpPolicy", "Pendulum-v1", learning_rate=1e-4, critic_learning_rate=1e-3, seed=0, **SMALL)
    groups = split.policy.optimizer.param_groups
    assert [g["lr"] for g in groups] == [1e-4, 1e-3]
    critic = {id(p) for p in groups[1]["params"]}
    assert id(split.policy.value_net.weight) in critic
    assert id(split.policy.log_std) not in critic
    split.learn(128)
    assert [g["lr"] for g in split.policy.optimizer.param_groups] == [1e-4, 1e-3]


def test_value_clipping_option_runs_and_is_logged():
    model = PPO("MlpPolicy", "Pendulum-v1", clip_range_vf=0.5, seed=0, **SMALL)
    model.learn(128)
    assert model.logger.name_to_value["train/clip_range_vf"] == 0.5


def test_logs_every_documented_key():
    model = PPO("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    model.learn(128)
    logged = model.logger.name_to_value
    for key in [
        "train/policy_gradient_loss",
        "train/value_loss",
        "train/entropy_loss",
        "train/approx_kl",
        "train/clip_fraction",
        "train/explained_variance",
        "train/learning_rate",
        "train/n_epochs",
    ]:
        assert np.isfinite(logged[key]), key
    assert logged["train/n_epochs"] == 2


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(n_epochs=0), "n_epochs must be an integer in [1, inf)"),
        (dict(clip_range=0.0), "clip_range must be a number in (0, inf)"),
        (dict(batch_size=0), "batch_size"),
        (dict(target_kl=-0.1), "target_kl"),
        (dict(max_grad_norm=0.0), "max_grad_norm"),
        (dict(gae_lambda=1.2), "gae_lambda must be a number in [0, 1]"),
        (
            dict(normalize_advantage="batch"),
            "normalize_advantage must be one of True, False, 'rollout', 'minibatch', got 'batch'",
        ),
    ],
)
def test_invalid_hyperparameters_raise_value_error(kwargs, message):
    with pytest.raises(ValueError, match="^" + _re_escape(message)):
        PPO("MlpPolicy", "Pendulum-v1", **kwargs)


def _re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_same_seed_is_deterministic_and_discrete_dict_spaces_run():
    def run() -> th.Tensor:
        model = PPO("MlpPolicy", "CartPole-v1", seed=3, **SMALL)
        model.learn(256)
        return th.cat([p.detach().flatten() for p in model.policy.parameters()])

    assert th.equal(run(), run())
    PPO("MlpPolicy", IdentityEnv(3), seed=0, **SMALL).learn(128)
    PPO("MultiInputPolicy", SimpleMultiObsEnv(random_start=True), seed=0, **SMALL).learn(128)
    PPO("MlpPolicy", make_vec_env("Pendulum-v1", n_envs=2), use_sde=True, seed=0, **SMALL).learn(256)


def test_logged_means_are_means_over_minibatches_of_minibatch_means():
    # two minibatches of unequal size (3 and 1 samples), computed by hand
    from sb3_trust.ppo.ppo import _Minibatch, _UpdateLog

    class Logger:
        def __init__(self) -> None:
            self.values: dict[str, float] = {}

        def record(self, key: str, value: float) -> None:
            self.values[key] = value

    def minibatch(ratio: list[float], advantages: list[float], value_error: list[float], entropy: float):
        r = th.tensor(ratio)
        return _Minibatch(r, th.log(r), th.tensor(advantages), th.tensor(value_error), th.tensor(-entropy), print)

    log, logger = _UpdateLog(), Logger()
    first = minibatch([1.0, 1.5, 0.5], [1.0, 2.0, -1.0], [1.0, 2.0, 3.0], 1.0)
    second = minibatch([1.1], [4.0], [2.0], 3.0)
    log.evaluated += [first, second]
    log.stepped += [first, second]
    log.record(logger, clip_range=0.2, ent_coef=0.01, vf_coef=0.5)
    v = logger.values
    # policy: first -mean(min(1*1, 1*1), min(1.5*2, 1.2*2), min(0.5*-1, 0.8*-1)) = -(1 + 2.4 - 0.8) / 3; second -4.4
    assert v["train/policy_gradient_loss"] == pytest.approx((-(1 + 2.4 - 0.8) / 3 - 4.4) / 2, rel=1e-6)
    assert v["train/value_loss"] == pytest.approx(((1 + 4 + 9) / 3 + 4) / 2, rel=1e-6)
    assert v["train/clip_fraction"] == pytest.approx((2 / 3 + 0) / 2, rel=1e-6)
    assert v["train/entropy_loss"] == pytest.approx(-2.0)
    # SB3's train/loss is the last minibatch's: -4.4 + 0.01 * -3 + 0.5 * 2^2 = -2.43
    assert v["train/loss"] == pytest.approx(-4.4 - 0.03 + 2.0, rel=1e-6)
    kl_first = np.mean([r - 1 - np.log(r) for r in (1.0, 1.5, 0.5)])
    assert v["train/approx_kl"] == pytest.approx((kl_first + (0.1 - np.log(1.1))) / 2, rel=1e-5)


@pytest.mark.parametrize("closed_form", [True, False])
def test_update_equals_sb3_ppo_on_the_same_rollout(monkeypatch, autograd_only, closed_form: bool):
    # With advantage normalization off (its scope is the one documented difference: the specification
    # normalizes over the rollout, SB3 per minibatch), one update of sb3-trust's PPO equals one of SB3's PPO
    # on the same weights, rollout and minibatches, through the closed-form gradients and through autograd:
    # 3 epochs of 4 minibatches, 12 Adam steps with clipping, each side's own optimizer code.
    import stable_baselines3

    net = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
    args = dict(n_steps=256, batch_size=64, n_epochs=3, ent_coef=0.01, normalize_advantage=False, seed=0)
    reference = stable_baselines3.PPO("MlpPolicy", "HalfCheetah-v5", policy_kwargs=net, **args)
    ours = PPO("MlpPolicy", "HalfCheetah-v5", policy_kwargs=net, **args)
    ours.policy.load_state_dict(reference.policy.state_dict())
    if not closed_form:
        autograd_only(ours)
    assert (ours.plain_actor_critic() is not None) == closed_form
    reference_train, reference.train = reference.train, lambda: None
    reference.learn(256)  # one rollout, collected by SB3, not trained on yet
    for name in ["observations", "actions", "values", "log_probs", "advantages", "returns"]:
        setattr(ours.rollout_buffer, name, getattr(reference.rollout_buffer, name).copy())

    # SB3 shuffles with np.random.permutation once per epoch; sb3-trust gets the same orders through th.randperm
    orders: list[np.ndarray] = []
    permutation = np.random.permutation
    monkeypatch.setattr(np.random, "permutation", lambda n: orders.append(permutation(n)) or orders[-1])
    reference_train()
    assert len(orders) == 3
    replay = iter(orders)
    monkeypatch.setattr(th, "randperm", lambda n, device=None: th.as_tensor(next(replay)))
    ours.set_logger(reference.logger)
    before = {name: p.detach().clone() for name, p in ours.policy.named_parameters()}
    ours.train()

    by_name = dict(reference.policy.named_parameters())
    for name, param in ours.policy.named_parameters():
        assert not th.equal(param, before[name]), name  # every parameter was trained
        th.testing.assert_close(param, by_name[name], rtol=1e-4, atol=1e-6, msg=name)


@pytest.mark.parametrize(
    ("ours_normalization", "sb3_normalization", "n_envs"),
    [("minibatch", True, 1), (False, False, 1), ("minibatch", True, 2)],
)
def test_training_equals_sb3_ppo_given_the_same_noise_and_minibatches(
    replayed_randomness, ours_normalization, sb3_normalization, n_envs
):
    # End to end: rollout collection (the NumPy actor, the lean VecEnv, time-limit bootstrapping on
    # Pendulum-v1's 200-step episodes), GAE and the closed-form updates give SB3's PPO's parameters when both
    # draw the same action noise and minibatch orders, from the same weights, with the advantages normalized
    # per minibatch on both sides (normalize_advantage="minibatch" here, True in SB3) or not at all, with one
    # environment or two in a DummyVecEnv. Two rollouts of 256 steps and two updates (8 Adam steps) each.
    from stable_baselines3 import PPO as SB3PPO

    net = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
    args = dict(n_steps=256 // n_envs, batch_size=128, n_epochs=2, ent_coef=0.01, seed=0, policy_kwargs=net)
    rng = np.random.default_rng(0)
    noise = rng.standard_normal((512 // n_envs, n_envs, 1))  # every action's standard normal draw, step by step
    orders = [rng.permutation(256) for _ in range(4)]  # every epoch's minibatch order
    initial = SB3PPO("MlpPolicy", "Pendulum-v1", **args).policy.state_dict()
    initial["value_net.bias"].fill_(50.0)  # values far from 0: bootstrapping truncated episodes matters

    def trained(algo: type, normalize_advantage: bool | str) -> dict[str, th.Tensor]:
        with replayed_randomness(noise, orders, n_envs):
            env = make_vec_env("Pendulum-v1", n_envs=n_envs)
            model = algo("MlpPolicy", env, normalize_advantage=normalize_advantage, **args)
            model.policy.load_state_dict(initial)
            model.learn(512)
        return {name: p.detach().clone() for name, p in model.policy.named_parameters()}

    reference, ours = trained(SB3PPO, sb3_normalization), trained(PPO, ours_normalization)
    for name, param in ours.items():
        assert not th.equal(param, initial[name]), name  # trained
        th.testing.assert_close(param, reference[name], rtol=1e-5, atol=5e-7, msg=name)  # here: within 1e-7


@pytest.mark.parametrize("n_envs", [1, 2])
@pytest.mark.parametrize("sampler", ["numpy", "torch"])
def test_gsde_training_equals_sb3_ppo_given_the_same_minibatches(replayed_randomness, monkeypatch, n_envs, sampler):
    # gSDE end to end: rollout actions as SB3's sample() computes them (mean plus latent times exploration
    # matrix), the exploration matrices redrawn every 4 steps from the same torch generator as SB3 redraws them,
    # the batched log-probabilities and values, the updates (gSDE's state-dependent entropy through SB3's
    # evaluate_actions): SB3's PPO's parameters, from the same weights and minibatch orders, with one environment
    # or two. Two rollouts of 256 steps and two updates (8 Adam steps). The torch sampler (taken where the NumPy
    # actor does not apply) gives SB3's actions bit for bit; the NumPy actor's equal them to float32 rounding
    # (test_fast_paths), which Pendulum's dynamics grow along the 512 steps: here within 1e-5 of SB3's weights.
    from stable_baselines3 import PPO as SB3PPO

    from sb3_trust.common.policies import TrustActorCriticPolicy

    if sampler == "torch":
        monkeypatch.setattr(TrustActorCriticPolicy, "numpy_actor", lambda self: None)
    net = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
    args = dict(
        n_steps=256 // n_envs,
        batch_size=128,
        n_epochs=2,
        ent_coef=0.01,
        use_sde=True,
        sde_sample_freq=4,
        seed=0,
        policy_kwargs=net,
    )
    rng = np.random.default_rng(0)
    orders = [rng.permutation(256) for _ in range(4)]  # every epoch's minibatch order
    initial = SB3PPO("MlpPolicy", "Pendulum-v1", **args).policy.state_dict()

    def trained(algo: type, normalize_advantage: bool | str) -> dict[str, th.Tensor]:
        with replayed_randomness(np.zeros((0, n_envs, 1)), orders, n_envs):
            model = algo(
                "MlpPolicy", make_vec_env("Pendulum-v1", n_envs=n_envs), normalize_advantage=normalize_advantage, **args
            )
            model.policy.load_state_dict(initial)
            th.manual_seed(1)  # the exploration matrices' generator, wherever building the policies left it
            model.learn(512)
        return {name: p.detach().clone() for name, p in model.policy.named_parameters()}

    reference, ours = trained(SB3PPO, True), trained(PPO, "minibatch")
    tolerance = dict(rtol=1e-5, atol=5e-7) if sampler == "torch" else dict(rtol=1e-4, atol=3e-5)
    for name, param in ours.items():
        assert not th.equal(param, initial[name]), name  # trained
        th.testing.assert_close(param, reference[name], msg=name, **tolerance)


def test_an_sb3_zip_keeps_sb3s_per_minibatch_normalization(tmp_path):
    # SB3's normalize_advantage=True normalizes each minibatch; sb3-trust's True the whole rollout. A zip saved
    # by SB3's PPO is loaded with SB3's meaning, unless the caller says otherwise; sb3-trust's own zips keep theirs.
    from stable_baselines3 import PPO as SB3PPO

    SB3PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32).save(tmp_path / "sb3.zip")
    assert PPO.load(tmp_path / "sb3.zip").normalize_advantage == "minibatch"
    assert PPO.load(tmp_path / "sb3.zip", normalize_advantage=True).normalize_advantage is True
    PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32).save(tmp_path / "ours.zip")
    assert PPO.load(tmp_path / "ours.zip").normalize_advantage is True


def test_a_normalize_advantage_set_after_construction_is_checked_when_training():
    model = PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32)
    model.normalize_advantage = "Minibatch"
    with pytest.raises(ValueError, match=r"^normalize_advantage must be one of True, False, 'rollout', 'minibatch'"):
        model.learn(64)
