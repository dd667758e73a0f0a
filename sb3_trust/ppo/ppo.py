"""Proximal Policy Optimization, to the specification's defaults."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, explained_variance
from torch.nn import functional as F

from sb3_trust.common.fast_mlp import GaussianLogProb, PlainActorCritic, gaussian_entropy_value
from sb3_trust.common.on_policy import RolloutTensors, TrustOnPolicyAlgorithm, split_actor_critic_parameters
from sb3_trust.common.policies import TrustActorCriticPolicy
from sb3_trust.common.validation import ArgumentError, check_number
from sb3_trust.ppo.policies import CnnPolicy, MlpPolicy, MultiInputPolicy

SelfPPO = TypeVar("SelfPPO", bound="PPO")

# what normalize_advantage may name besides True (= "rollout") and False
ADVANTAGE_SCOPES = ("rollout", "minibatch")

# bounds of the KL-adaptive learning rate, and its factor (rsl_rl's values)
ADAPTIVE_LR_MIN, ADAPTIVE_LR_MAX, ADAPTIVE_LR_FACTOR = 1e-5, 1e-2, 1.5


class PPO(TrustOnPolicyAlgorithm):
    """
    Proximal Policy Optimization (clipped surrogate objective)

    Paper: https://arxiv.org/abs/1707.06347 (Schulman et al., 2017)
    Code: the specification's PPO (``shared/spec/on-policy-rl.txt``) with SB3's interface; options from SB3,
    CleanRL and rsl_rl (https://github.com/leggedrobotics/rsl_rl).

    Defaults are the specification's: learning rate 3e-4, 2048 steps per rollout, minibatches of 64, 10 epochs,
    gamma 0.99, GAE lambda 0.95, clip range 0.2, value coefficient 0.5, entropy coefficient 0.01, gradient
    norm clipped to 0.5 over every trainable parameter (log-std included), advantages normalized over the
    whole rollout, and the specification's network (``MlpPolicy``: separate 256-256 Tanh actor and critic).

    :param policy: The policy model to use (``"MlpPolicy"``, ``"MultiInputPolicy"`` or a policy class)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: The learning rate, constant or a schedule of the progress remaining (1 to 0)
    :param n_steps: The number of steps to run for each environment per update
    :param batch_size: Minibatch size
    :param n_epochs: Number of passes over the rollout per update
    :param gamma: Discount factor
    :param gae_lambda: Factor for the bias-variance trade-off of the Generalized Advantage Estimator
    :param clip_range: Clipping parameter of the probability ratio, constant or a schedule
    :param clip_range_vf: Clipping parameter of the value function around the rollout's values (in reward
        units), constant or a schedule; ``None`` (default) disables value clipping
    :param normalize_advantage: Whether to normalize the advantages (to mean 0, standard deviation 1), and
        over what: True or ``"rollout"`` (the specification's choice) over the whole rollout, once per update;
        ``"minibatch"`` over each minibatch, as SB3's PPO does (with it, training is SB3's, number for number,
        given the same random draws); False not at all
    :param ent_coef: Entropy coefficient of the loss
    :param vf_coef: Value function coefficient of the loss
    :param max_grad_norm: Maximum norm of the gradient over all trainable parameters (``None``: no clipping)
    :param use_sde: Whether to use generalized State Dependent Exploration (gSDE)
    :param sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: only at the rollout's start)
    :param rollout_buffer_class: Rollout buffer class to use. If ``None``, it will be automatically selected.
    :param rollout_buffer_kwargs: Keyword arguments to pass to the rollout buffer on creation
    :param target_kl: Early stopping: before each gradient step the approximate KL
        (``mean((r - 1) - log r)``, http://joschu.net/blog/kl-approx.html) between the rollout policy and the
        current one is measured on the minibatch, and the update stops when it exceeds ``1.5 * target_kl``
        (SB3's rule). ``None`` (default): no early stopping.
    :param desired_kl: KL-adaptive learning rate (rsl_rl's ``schedule="adaptive"``): after each gradient step the
        learning rate is divided by 1.5 when the approximate KL exceeds ``2 * desired_kl`` and multiplied by 1.5
        when it is below ``desired_kl / 2``, within [1e-5, 1e-2]. Replaces the ``learning_rate`` schedule after
        the first step. ``None`` (default): off.
    :param critic_learning_rate: A separate learning rate (constant or schedule) for the critic's parameters;
        ``None`` (default): the critic uses ``learning_rate``. Parameters shared by actor and critic take the
        actor's rate.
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
        learning_rate: float | Schedule = 3e-4,
        n_steps: int = 2048,
        batch_size: int = 64,
        n_epochs: int = 10,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule = 0.2,
        clip_range_vf: float | Schedule | None = None,
        normalize_advantage: bool | str = True,
        ent_coef: float = 0.01,
        vf_coef: float = 0.5,
        max_grad_norm: float | None = 0.5,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rollout_buffer_class: type[RolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        target_kl: float | None = None,
        desired_kl: float | None = None,
        critic_learning_rate: float | Schedule | None = None,
        non_finite: str = "raise",
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        check_number("n_epochs", n_epochs, low=1, integer=True)
        check_number("clip_range", clip_range, low=0.0, low_open=True, schedule=True)
        check_number("clip_range_vf", clip_range_vf, low=0.0, low_open=True, allow_none=True, schedule=True)
        check_number("ent_coef", ent_coef)
        check_number("vf_coef", vf_coef, low=0.0)
        check_number("max_grad_norm", max_grad_norm, low=0.0, low_open=True, allow_none=True)
        check_number("target_kl", target_kl, low=0.0, low_open=True, allow_none=True)
        check_number("desired_kl", desired_kl, low=0.0, low_open=True, allow_none=True)
        check_number(
            "critic_learning_rate", critic_learning_rate, low=0.0, low_open=True, allow_none=True, schedule=True
        )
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
        self.batch_size = batch_size
        self.n_epochs = n_epochs
        self.clip_range = clip_range
        self.clip_range_vf = clip_range_vf
        self.normalize_advantage = normalize_advantage
        self.target_kl = target_kl
        self.desired_kl = desired_kl
        self.critic_learning_rate = critic_learning_rate
        normalized = advantage_scope(normalize_advantage) is not None  # raises for a value it does not know
        self._validate_common(batch_size, normalized, non_finite)
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        self.clip_range = FloatSchedule(self.clip_range)
        if self.clip_range_vf is not None:
            self.clip_range_vf = FloatSchedule(self.clip_range_vf)
        self.critic_lr_schedule = (
            None if self.critic_learning_rate is None else FloatSchedule(self.critic_learning_rate)
        )
        self.adaptive_learning_rate: float | None = None
        if self.critic_lr_schedule is not None:
            # two parameter groups: [actor (and shared) parameters, critic-only parameters]
            actor, critic = split_actor_critic_parameters(self.policy)
            self.policy.optimizer = self.policy.optimizer_class(  # type: ignore[call-arg]
                [{"params": actor}, {"params": critic, "lr": self.critic_lr_schedule(1)}],  # type: ignore[arg-type]
                lr=self.lr_schedule(1),
                **self.policy.optimizer_kwargs,
            )

    def _update_learning_rate(self, optimizers: list[th.optim.Optimizer] | th.optim.Optimizer) -> None:
        progress = self._current_progress_remaining
        actor_lr = (
            self.adaptive_learning_rate if self.adaptive_learning_rate is not None else self.lr_schedule(progress)
        )
        self._set_learning_rates(actor_lr)
        self.logger.record("train/learning_rate", actor_lr)
        if self.critic_lr_schedule is not None:
            self.logger.record("train/critic_learning_rate", self.critic_lr_schedule(progress))

    def _set_learning_rates(self, actor_lr: float) -> None:
        groups = self.policy.optimizer.param_groups
        groups[0]["lr"] = actor_lr
        if self.critic_lr_schedule is not None:
            groups[1]["lr"] = self.critic_lr_schedule(self._current_progress_remaining)
        else:
            for group in groups[1:]:
                group["lr"] = actor_lr

    def train(self) -> None:
        """``n_epochs`` passes of minibatch gradient steps on the clipped surrogate, value and entropy losses."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        progress = self._current_progress_remaining
        clip_range = self.clip_range(progress)  # type: ignore[operator]
        clip_range_vf = None if self.clip_range_vf is None else self.clip_range_vf(progress)  # type: ignore[operator]

        self._non_finite_steps.start_update()
        data = self.rollout_tensors()
        advantages = data.advantages
        scope = advantage_scope(self.normalize_advantage)
        if scope == "rollout":
            # over the whole rollout, once (the specification's choice; SB3 normalizes per minibatch)
            advantages = _normalized(advantages)
        per_minibatch = scope == "minibatch"
        n_samples = len(data)
        batches_per_epoch = -(-n_samples // self.batch_size)
        parameters = [p for p in self.policy.parameters() if p.requires_grad]

        # the closed-form forward and backward passes when the policy has the plain structure, else autograd
        fast = self.plain_actor_critic()
        inputs = None if fast is None else fast.inputs(data.observations)

        log = _UpdateLog()
        gradient_steps = 0
        stopped = False
        for _ in range(self.n_epochs):
            # shuffled once per epoch, so that each minibatch is a slice (a view) rather than a gather
            permutation = th.randperm(n_samples, device=self.device)
            shuffled, shuffled_advantages = data.rows(permutation), advantages[permutation]
            shuffled_inputs = None if inputs is None else inputs[permutation]
            for start in range(0, n_samples, self.batch_size):
                rows = slice(start, start + self.batch_size)
                batch, batch_advantages = shuffled.rows(rows), shuffled_advantages[rows]
                if per_minibatch and len(batch_advantages) > 1:  # as SB3 (a minibatch of one is left as it is)
                    batch_advantages = _normalized(batch_advantages)
                if fast is not None and shuffled_inputs is not None:
                    step = self._plain_minibatch(
                        fast, shuffled_inputs[rows], batch, batch_advantages, clip_range, clip_range_vf
                    )
                else:
                    step = self._autograd_minibatch(batch, batch_advantages, clip_range, clip_range_vf)
                log.evaluated.append(step)
                # a float only when a rule needs it (a conversion per minibatch costs time)
                approx_kl = step.approx_kl().item() if self.target_kl or self.desired_kl else float("nan")
                if self.target_kl is not None and approx_kl > 1.5 * self.target_kl:
                    stopped = True
                    if self.verbose >= 1:
                        print(f"Early stopping after {gradient_steps} gradient steps: approx KL {approx_kl:.4f}")
                    break

                if fast is None:
                    self.policy.optimizer.zero_grad(set_to_none=True)
                step.backward()  # the closed form overwrites every gradient: nothing to zero
                if not self._gradient_step(self.policy.optimizer, parameters, self.max_grad_norm, fast):
                    continue  # NaN or inf gradient: discarded (and counted)
                gradient_steps += 1
                if self.desired_kl is not None:
                    self._adapt_learning_rate(approx_kl)

                log.stepped.append(step)
            if stopped:
                break

        self._n_updates += gradient_steps
        log.record(self.logger, clip_range, ent_coef=self.ent_coef, vf_coef=self.vf_coef)
        self.logger.record("train/non_finite_steps", self._non_finite_steps.in_update)
        self.logger.record("train/n_epochs", gradient_steps / batches_per_epoch)
        self.logger.record(
            "train/explained_variance",
            explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten()),
        )
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)

    def _autograd_minibatch(
        self, batch: RolloutTensors, advantages: th.Tensor, clip_range: float, clip_range_vf: float | None
    ) -> _Minibatch:
        """The minibatch's losses through the policy's modules; gradients by autograd."""
        values, log_prob, entropy = self.policy.evaluate_actions(batch.observations, batch.actions)
        values = values.flatten()
        log_ratio = log_prob - batch.old_log_prob
        ratio = th.exp(log_ratio)
        policy_loss = clipped_surrogate_loss(ratio, advantages, clip_range)
        value_loss = value_function_loss(values, batch.old_values, batch.returns, clip_range_vf)
        with th.no_grad():  # for the logged value loss
            if clip_range_vf is not None:
                values = batch.old_values + th.clamp(values - batch.old_values, -clip_range_vf, clip_range_vf)
            value_error = values - batch.returns
        # entropy bonus (SB3 estimates it by -log_prob where no closed form exists)
        entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
        loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
        return _Minibatch(
            ratio.detach(), log_ratio.detach(), advantages, value_error, entropy_loss.detach(), loss.backward
        )

    def _plain_minibatch(
        self,
        net: PlainActorCritic,
        inputs: th.Tensor,
        batch: RolloutTensors,
        advantages: th.Tensor,
        clip_range: float,
        clip_range_vf: float | None,
    ) -> _Minibatch:
        """The same losses as :meth:`_autograd_minibatch`, and their gradients, in closed form (no autograd)."""
        with th.no_grad():
            fwd = net.forward(inputs)
            log_std = self.policy.log_std
            log_prob = GaussianLogProb(batch.actions, fwd.mean, log_std)
            log_ratio = log_prob.value - batch.old_log_prob
            ratio = th.exp(log_ratio)
            surrogate = ratio * advantages
            clipped = th.clamp(ratio, 1 - clip_range, 1 + clip_range) * advantages
            values = fwd.values
            value_change = values - batch.old_values
            if clip_range_vf is not None:
                values = batch.old_values + th.clamp(value_change, -clip_range_vf, clip_range_vf)
            value_error = values - batch.returns
            entropy_loss = -gaussian_entropy_value(log_std)
            # the losses themselves are not needed for the gradient: _UpdateLog computes them once per update

        def backward() -> None:
            n = len(ratio)
            with th.no_grad():
                # d/d ratio of -mean(min(r A, clip(r) A)): -A / n where the unclipped term is the minimum
                # (where both are equal, inside the clip range, autograd splits A between them: the same sum);
                # times d ratio / d log p = r. (Not the surrogate r A itself: with r = inf and A = 0 autograd's
                # gradient is NaN, which the non-finite check must see; where(.., r A, 0) would give 0.)
                grad_log_prob = th.where(surrogate <= clipped, advantages, 0.0) * ratio * (-1.0 / n)
                grad_mean, grad_log_std = log_prob.backward(grad_log_prob)
                grad_values = value_error * (2.0 * self.vf_coef / n)
                if clip_range_vf is not None:
                    grad_values = grad_values * (value_change.abs() <= clip_range_vf)
                # d entropy / d log_std = 1 per dimension
                net.backward(fwd, grad_mean, grad_values[:, None], grad_log_std - self.ent_coef)

        return _Minibatch(ratio, log_ratio, advantages, value_error, entropy_loss, backward)

    def _adapt_learning_rate(self, approx_kl: float) -> None:
        assert self.desired_kl is not None  # checked by the caller
        lr = self.policy.optimizer.param_groups[0]["lr"]
        if approx_kl > 2.0 * self.desired_kl:
            lr = max(ADAPTIVE_LR_MIN, lr / ADAPTIVE_LR_FACTOR)
        elif approx_kl < 0.5 * self.desired_kl:
            lr = min(ADAPTIVE_LR_MAX, lr * ADAPTIVE_LR_FACTOR)
        self.adaptive_learning_rate = lr
        self._set_learning_rates(lr)

    @classmethod
    def load(cls: type[SelfPPO], path: Any, env: GymEnv | None = None, *args: Any, **kwargs: Any) -> SelfPPO:
        """:meth:`TrustOnPolicyAlgorithm.load`; a zip saved by SB3's PPO keeps SB3's meaning of
        ``normalize_advantage=True``, per minibatch (``"minibatch"``), unless ``normalize_advantage`` is passed."""
        model = super().load(path, env, *args, **kwargs)
        saved_by_sb3 = not isinstance(model.policy, TrustActorCriticPolicy)
        if saved_by_sb3 and "normalize_advantage" not in kwargs and model.normalize_advantage is True:
            model.normalize_advantage = "minibatch"
        return model

    def learn(
        self: SelfPPO,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "PPO",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfPPO:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )


@dataclass
class _Minibatch:
    """One minibatch's per-sample quantities (for the approximate KL and the logged losses) and the call that
    writes its gradients."""

    ratio: th.Tensor
    log_ratio: th.Tensor
    advantages: th.Tensor
    value_error: th.Tensor  # V - returns, V clipped around the old values with clip_range_vf
    entropy_loss: th.Tensor
    backward: Callable[[], None]

    def approx_kl(self) -> th.Tensor:
        """``mean((r - 1) - log r)``, the low-variance estimator of KL(old || new) SB3 uses."""
        return ((self.ratio - 1) - self.log_ratio).mean()


class _UpdateLog:
    """The logged means of an update, computed once from every minibatch's per-sample tensors.

    Each logged value is the mean over minibatches of a per-minibatch mean, as SB3 logs them; computing them
    at the end, on the concatenated samples, takes a dozen tensor operations per update instead of per minibatch.
    """

    def __init__(self) -> None:
        self.evaluated: list[_Minibatch] = []  # every minibatch whose KL was measured (approx_kl)
        self.stepped: list[_Minibatch] = []  # those whose gradient step was taken (losses, clip fraction)

    def record(self, logger: Any, clip_range: float, *, ent_coef: float, vf_coef: float) -> None:
        kl = _per_minibatch_mean([(m.ratio - 1) - m.log_ratio for m in self.evaluated]) if self.evaluated else None
        logger.record("train/approx_kl", float("nan") if kl is None else kl)
        if not self.stepped:
            for key in ("entropy_loss", "policy_gradient_loss", "value_loss", "clip_fraction", "loss"):
                logger.record(f"train/{key}", float("nan"))
            return
        # SB3 logs the total loss of the last minibatch
        last = self.stepped[-1]
        last_loss = (
            -clipped_surrogate(last.ratio, last.advantages, clip_range).mean()
            + ent_coef * last.entropy_loss
            + vf_coef * last.value_error.square().mean()
        )
        logger.record("train/loss", last_loss.item())
        ratio = th.cat([m.ratio for m in self.stepped])
        advantages = th.cat([m.advantages for m in self.stepped])
        sizes = [len(m.ratio) for m in self.stepped]
        logger.record("train/entropy_loss", th.stack([m.entropy_loss for m in self.stepped]).mean().item())
        logger.record(
            "train/policy_gradient_loss", _segment_mean(-clipped_surrogate(ratio, advantages, clip_range), sizes)
        )
        logger.record("train/value_loss", _segment_mean(th.cat([m.value_error for m in self.stepped]).square(), sizes))
        logger.record("train/clip_fraction", _segment_mean((th.abs(ratio - 1) > clip_range).float(), sizes))


def advantage_scope(normalize_advantage: Any) -> str | None:
    """``"rollout"``, ``"minibatch"`` or None (no normalization) for a value of PPO's ``normalize_advantage``.

    :raises ValueError: for anything else (a value set after construction or read from a zip)
    """
    if isinstance(normalize_advantage, str) and normalize_advantage in ADVANTAGE_SCOPES:
        return normalize_advantage
    if isinstance(normalize_advantage, bool | np.bool_):
        return "rollout" if normalize_advantage else None
    allowed = ", ".join(["True", "False", *map(repr, ADVANTAGE_SCOPES)])
    raise ArgumentError(f"normalize_advantage must be one of {allowed}, got {normalize_advantage!r}")


def _normalized(advantages: th.Tensor) -> th.Tensor:
    """Mean 0 and standard deviation 1 (unbiased, with SB3's 1e-8 against division by zero)."""
    return (advantages - advantages.mean()) / (advantages.std() + 1e-8)


def _per_minibatch_mean(parts: list[th.Tensor]) -> float:
    return _segment_mean(th.cat(parts), [len(p) for p in parts])


def _segment_mean(values: th.Tensor, sizes: list[int]) -> float:
    """The mean over segments (consecutive runs of ``sizes``) of each segment's mean."""
    if len(set(sizes)) == 1:
        return values.reshape(len(sizes), -1).mean(dim=1).mean().item()
    segments = th.repeat_interleave(th.arange(len(sizes)), th.as_tensor(sizes))
    sums = th.zeros(len(sizes), dtype=values.dtype).index_add_(0, segments, values)
    return (sums / th.as_tensor(sizes, dtype=values.dtype)).mean().item()


def clipped_surrogate(ratio: th.Tensor, advantages: th.Tensor, clip_range: float) -> th.Tensor:
    """Per sample ``min(r A, clip(r, 1 - eps, 1 + eps) A)``."""
    return th.min(ratio * advantages, th.clamp(ratio, 1 - clip_range, 1 + clip_range) * advantages)


def clipped_surrogate_loss(ratio: th.Tensor, advantages: th.Tensor, clip_range: float) -> th.Tensor:
    """PPO's clipped surrogate loss ``-mean(min(r A, clip(r, 1 - eps, 1 + eps) A))``."""
    return -clipped_surrogate(ratio, advantages, clip_range).mean()


def clip_fraction(ratio: th.Tensor, clip_range: float) -> th.Tensor:
    """The fraction of samples whose ratio lies outside ``[1 - eps, 1 + eps]``."""
    return (th.abs(ratio - 1) > clip_range).float().mean()


def value_function_loss(
    values: th.Tensor, old_values: th.Tensor, returns: th.Tensor, clip_range_vf: float | None
) -> th.Tensor:
    """``MSE(V, returns)``; with ``clip_range_vf``, ``V`` is first clipped to ``old_values +- clip_range_vf``
    (SB3's form of value clipping)."""
    if clip_range_vf is not None:
        values = old_values + th.clamp(values - old_values, -clip_range_vf, clip_range_vf)
    return F.mse_loss(values, returns)
