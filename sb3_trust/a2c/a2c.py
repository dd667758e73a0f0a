"""Advantage Actor-Critic (synchronous), to the specification."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance
from torch import nn
from torch.nn import functional as F

from sb3_trust.a2c.policies import CnnPolicy, MlpPolicy, MultiInputPolicy
from sb3_trust.common.fast_mlp import GaussianLogProb, PlainActorCritic, gaussian_entropy_value
from sb3_trust.common.on_policy import RolloutTensors, TrustOnPolicyAlgorithm
from sb3_trust.common.validation import check_number

SelfA2C = TypeVar("SelfA2C", bound="A2C")


@dataclass
class A2CGradients:
    """The losses of one A2C update, and where their gradient is (see :meth:`A2C.loss_gradients`)."""

    policy_loss: th.Tensor
    value_loss: th.Tensor
    entropy_loss: th.Tensor
    parameters: list[nn.Parameter]
    """every trainable parameter; their ``.grad`` holds the gradient of the loss"""
    fast: PlainActorCritic | None
    """the closed-form passes that wrote it (their ``flat_grad`` holds it flat), or None (autograd)"""


class A2C(TrustOnPolicyAlgorithm):
    """
    Advantage Actor-Critic (A2C), the synchronous variant of A3C

    Paper: https://arxiv.org/abs/1602.01783 (Mnih et al., 2016)
    Code: the specification's A2C (``shared/spec/on-policy-rl.txt``), with its code's mistakes fixed:
    log-probabilities come from the policy's distribution (discrete and continuous actions alike) and the
    optimizer covers every parameter.

    ``n_envs`` environments are stepped together (pass a ``VecEnv``: ``make_vec_env(env_id, n_envs=8,
    vec_env_cls=SubprocVecEnv)`` runs them in subprocesses); after every ``n_steps`` steps of each, one gradient
    step on ``policy_loss + vf_coef * value_loss + ent_coef * entropy_loss`` over the whole batch, with Adam at
    1e-3 and the specification's shared-backbone network (``MlpPolicy``: a 256-256 ReLU trunk, an actor head
    and a critic head).

    Advantages: ``gae_lambda=0`` is the specification's one-step TD error ``r + gamma V(s') - V(s)``;
    ``gae_lambda=1`` gives n-step returns to the end of the rollout; values in between, GAE(lambda). The default,
    ``gae_lambda=1.0`` with ``n_steps=5`` (5-step returns, as A3C and SB3), is chosen by measurement (README).

    :param policy: The policy model to use (``"MlpPolicy"``, ``"MultiInputPolicy"`` or a policy class)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: The learning rate, constant or a schedule of the progress remaining (1 to 0)
    :param n_steps: The number of steps to run for each environment per update
    :param gamma: Discount factor
    :param gae_lambda: GAE factor: 0 one-step TD advantages, 1 n-step returns
    :param ent_coef: Entropy coefficient of the loss (0: off, as in the specification)
    :param vf_coef: Value function coefficient of the loss (the specification's 0.5)
    :param max_grad_norm: Maximum norm of the gradient over all trainable parameters (``None``: no clipping, as
        in the specification)
    :param normalize_advantage: Whether to normalize the advantages over the batch
    :param use_sde: Whether to use generalized State Dependent Exploration (gSDE)
    :param sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: only at the rollout's start)
    :param rollout_buffer_class: Rollout buffer class to use. If ``None``, it will be automatically selected.
    :param rollout_buffer_kwargs: Keyword arguments to pass to the rollout buffer on creation
    :param non_finite: What a NaN or inf in an observation or reward does: ``"raise"`` stops training with an
        error naming the env, the time step and the field; ``"skip"`` leaves the transition out of training,
        ends its episode and resets that env (see :mod:`sb3_trust.common.non_finite`)
    :param stats_window_size: Window size for the rollout logging (episodes averaged)
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param policy_kwargs: additional arguments to be passed to the policy on creation
    :param verbose: the verbosity level: 0 no output, 1 info, 2 debug
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run.
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "CnnPolicy": CnnPolicy,
        "MultiInputPolicy": MultiInputPolicy,
    }

    def __init__(
        self,
        policy: str | type[ActorCriticPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        n_steps: int = 5,
        gamma: float = 0.99,
        gae_lambda: float = 1.0,
        ent_coef: float = 0.0,
        vf_coef: float = 0.5,
        max_grad_norm: float | None = None,
        normalize_advantage: bool = False,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rollout_buffer_class: type[RolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        non_finite: str = "raise",
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        check_number("ent_coef", ent_coef)
        check_number("vf_coef", vf_coef, low=0.0)
        check_number("max_grad_norm", max_grad_norm, low=0.0, low_open=True, allow_none=True)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            gamma=gamma,
            gae_lambda=gae_lambda,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            rollout_buffer_class=rollout_buffer_class,
            rollout_buffer_kwargs=rollout_buffer_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            device=device,
            seed=seed,
            _init_setup_model=False,
            supported_action_spaces=(spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary),
        )
        self.normalize_advantage = normalize_advantage
        self._validate_common(None, normalize_advantage, non_finite, minibatches=False)
        if _init_setup_model:
            self._setup_model()

    def train(self) -> None:
        """One gradient step on the whole rollout."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        gradients = self.loss_gradients(self.rollout_tensors())
        self._non_finite_steps.start_update()
        if self._gradient_step(self.policy.optimizer, gradients.parameters, self.max_grad_norm, gradients.fast):
            self._n_updates += 1
        self.logger.record("train/non_finite_steps", self._non_finite_steps.in_update)

        buffer = self.rollout_buffer
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record(
            "train/explained_variance", explained_variance(buffer.values.flatten(), buffer.returns.flatten())
        )
        self.logger.record("train/entropy_loss", gradients.entropy_loss.item())
        self.logger.record("train/policy_loss", gradients.policy_loss.item())
        self.logger.record("train/value_loss", gradients.value_loss.item())
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())

    def loss_gradients(self, data: RolloutTensors) -> A2CGradients:
        """The A2C loss of the rollout ``data`` and its gradient, written to the policy's ``.grad`` tensors
        (not clipped, no optimizer step): what :meth:`train` steps on, and what each A3C worker applies to the
        shared parameters.

        :param data: the rollout's observations, actions, advantages and returns as tensors
        :return: the three loss terms (policy, value, entropy), the parameters whose ``.grad`` was written, and
            the closed-form network used (``None``: autograd through the policy)
        """
        advantages = data.advantages
        if self.normalize_advantage:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

        fast = self.plain_actor_critic()
        if fast is None:
            self.policy.optimizer.zero_grad(set_to_none=True)
            values, log_prob, entropy = self.policy.evaluate_actions(data.observations, data.actions)
            values = values.flatten()
            policy_loss = -(advantages * log_prob).mean()
            # with returns = advantages + V_old, this is the specification's mean squared advantage
            value_loss = F.mse_loss(values, data.returns)
            entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
            loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
            loss.backward()
        else:  # the closed form overwrites every gradient: nothing to zero
            policy_loss, value_loss, entropy_loss = self._plain_gradients(fast, data, advantages)
        # (walking the modules for their parameters costs ~20 us; the closed form keeps the list)
        parameters = list(self.policy.parameters()) if fast is None else fast.parameters
        return A2CGradients(policy_loss, value_loss, entropy_loss, parameters, fast)

    def _plain_gradients(
        self, net: PlainActorCritic, data: RolloutTensors, advantages: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """The losses of :meth:`train` and their gradients (written to ``.grad``) in closed form, no autograd."""
        with th.no_grad():
            fwd = net.forward(net.inputs(data.observations))
            log_std = self.policy.log_std
            log_prob = GaussianLogProb(data.actions, fwd.mean, log_std)
            policy_loss = -(advantages * log_prob.value).mean()
            value_error = fwd.values - data.returns
            value_loss = value_error.square().mean()
            entropy_loss = -gaussian_entropy_value(log_std)
            n = len(value_error)
            grad_mean, grad_log_std = log_prob.backward(advantages * (-1.0 / n))
            # d entropy / d log_std = 1 per dimension
            net.backward(fwd, grad_mean, value_error[:, None] * (2.0 * self.vf_coef / n), grad_log_std - self.ent_coef)
        return policy_loss, value_loss, entropy_loss

    def learn(
        self: SelfA2C,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 100,
        tb_log_name: str = "A2C",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfA2C:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
