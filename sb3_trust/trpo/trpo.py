"""Trust Region Policy Optimization."""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F

from sb3_trust.common.fisher import (
    ACTION_REDUCTIONS,
    FVP_METHODS,
    detached_distribution,
    make_fisher_vector_product,
    mean_kl,
)
from sb3_trust.common.math import assign_flat, conjugate_gradient, flatten
from sb3_trust.common.on_policy import RolloutTensors, TrustOnPolicyAlgorithm, split_actor_critic_parameters
from sb3_trust.common.validation import ArgumentError, check_choice, check_number
from sb3_trust.trpo.policies import CnnPolicy, MlpPolicy, MultiInputPolicy

SelfTRPO = TypeVar("SelfTRPO", bound="TRPO")


class TRPO(TrustOnPolicyAlgorithm):
    """
    Trust Region Policy Optimization (TRPO)

    Paper: https://arxiv.org/abs/1502.05477 (Schulman et al., 2015); practical algorithm as in John Schulman's
    thesis, http://joschu.net/docs/thesis.pdf (sub-sampled Fisher-vector products, p. 40-42).
    Code: sb3-contrib's TRPO's arguments, default values and update (tested to give the same step from the same
    weights and rollout), and it loads its zips.

    Each update takes the natural-gradient step of the surrogate objective: the Fisher-vector product of the
    mean KL (damped by ``cg_damping``) is inverted by conjugate gradient, the step is scaled to the largest
    one the quadratic model allows under ``target_kl``, then shrunk by a backtracking line search until the
    measured KL is within ``target_kl`` and the surrogate improved; if no step qualifies the actor is left
    exactly as it was. The critic is trained separately, by minibatch regression on the GAE returns.

    :param policy: The policy model to use (``"MlpPolicy"``, ``"MultiInputPolicy"`` or an ``ActorCriticPolicy``
        class)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: The critic's learning rate, constant or a schedule of the progress remaining (1 to 0)
    :param n_steps: The number of steps to run for each environment per update
    :param batch_size: Minibatch size for the critic's regression
    :param gamma: Discount factor
    :param cg_max_steps: Maximum number of conjugate-gradient iterations
    :param cg_damping: Damping added to the Fisher matrix (``F + cg_damping * I``)
    :param line_search_shrinking_factor: Step-size reduction factor of the line search, in (0, 1)
    :param line_search_max_iter: Maximum number of line-search steps
    :param n_critic_updates: Number of passes (epochs) over the rollout for the critic per update
    :param gae_lambda: Factor for the bias-variance trade-off of the Generalized Advantage Estimator
    :param use_sde: Whether to use generalized State Dependent Exploration (gSDE)
    :param sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: only at the rollout's start)
    :param rollout_buffer_class: Rollout buffer class to use. If ``None``, it will be automatically selected.
    :param rollout_buffer_kwargs: Keyword arguments to pass to the rollout buffer on creation
    :param normalize_advantage: Whether to normalize the advantages over the rollout
    :param target_kl: Bound on the mean KL divergence between the policy before and after an update, with the
        KL of a multi-dimensional action reduced over its dimensions as ``kl_action_reduction`` says
    :param sub_sampling_factor: Use every n-th sample of the rollout for the Fisher-vector products (the
        gradient and the line search use the whole rollout)
    :param ent_coef: Entropy bonus added to the surrogate objective (0: off, as in the paper)
    :param kl_action_reduction: How the KL of a ``d``-dimensional Gaussian (or Bernoulli) action is reduced over
        its dimensions: ``"mean"`` (default; sb3-contrib's, so its settings carry over) bounds the KL per action
        dimension, i.e. the joint KL by ``d * target_kl``; ``"sum"`` bounds the KL of the joint distribution
        (the paper's and OpenAI baselines'). The Fisher matrix follows the same reduction, so ``"sum"`` with
        ``target_kl`` and ``cg_damping`` multiplied by ``d`` takes exactly the steps of ``"mean"``.
    :param fisher_vector_product: ``"analytic"`` (closed-form Fisher metric of the distribution and
        forward-mode Jacobian products, no double backpropagation) or ``"double_backprop"`` (through the KL)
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
    policy: ActorCriticPolicy

    def __init__(
        self,
        policy: str | type[ActorCriticPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        n_steps: int = 2048,
        batch_size: int = 128,
        gamma: float = 0.99,
        cg_max_steps: int = 15,
        cg_damping: float = 0.1,
        line_search_shrinking_factor: float = 0.8,
        line_search_max_iter: int = 10,
        n_critic_updates: int = 10,
        gae_lambda: float = 0.95,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rollout_buffer_class: type[RolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        normalize_advantage: bool = True,
        target_kl: float = 0.01,
        sub_sampling_factor: int = 1,
        ent_coef: float = 0.0,
        kl_action_reduction: str = "mean",
        fisher_vector_product: str = "analytic",
        non_finite: str = "raise",
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        check_number("target_kl", target_kl, low=0.0, low_open=True)
        check_number("cg_max_steps", cg_max_steps, low=1, integer=True)
        check_number("cg_damping", cg_damping, low=0.0)
        check_number(
            "line_search_shrinking_factor", line_search_shrinking_factor, low=0, high=1, low_open=True, high_open=True
        )
        check_number("line_search_max_iter", line_search_max_iter, low=1, integer=True)
        check_number("n_critic_updates", n_critic_updates, low=0, integer=True)
        check_number("sub_sampling_factor", sub_sampling_factor, low=1, integer=True)
        check_number("ent_coef", ent_coef, low=0.0)
        check_choice("fisher_vector_product", fisher_vector_product, FVP_METHODS)
        check_choice("kl_action_reduction", kl_action_reduction, ACTION_REDUCTIONS)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            gamma=gamma,
            gae_lambda=gae_lambda,
            ent_coef=ent_coef,
            vf_coef=0.0,  # the critic is trained by its own regression, not through a joint loss
            max_grad_norm=0.0,  # no gradient clipping: the trust region bounds the actor's step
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
        self.cg_max_steps = cg_max_steps
        self.cg_damping = cg_damping
        self.line_search_shrinking_factor = line_search_shrinking_factor
        self.line_search_max_iter = line_search_max_iter
        self.n_critic_updates = n_critic_updates
        self.normalize_advantage = normalize_advantage
        self.target_kl = target_kl
        self.sub_sampling_factor = sub_sampling_factor
        self.fisher_vector_product = fisher_vector_product
        self.kl_action_reduction = kl_action_reduction
        self._validate_common(batch_size, normalize_advantage, non_finite)
        if self.env is not None and sub_sampling_factor > self.n_steps * self.env.num_envs:
            raise ArgumentError(
                f"sub_sampling_factor must be at most n_steps * n_envs = {self.n_steps * self.env.num_envs} (every "
                f"n-th sample of the rollout), got {sub_sampling_factor}"
            )
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        self.actor_params, self.critic_params = split_actor_critic_parameters(self.policy)
        if not self.critic_params:
            raise ArgumentError("TRPO needs a policy whose value function has parameters of its own")
        # The critic's optimizer: the policy's optimizer class, over the critic's parameters only
        self.policy.optimizer = self.policy.optimizer_class(  # type: ignore[call-arg]
            self.critic_params, lr=self.lr_schedule(1), **self.policy.optimizer_kwargs
        )

    def _excluded_save_params(self) -> list[str]:
        # rebuilt from the policy's structure by _setup_model on load; pickling them would store the actor's
        # and critic's tensors a second time in the zip's data
        return [*super()._excluded_save_params(), "actor_params", "critic_params"]

    def train(self) -> None:
        """One TRPO update of the actor, then ``n_critic_updates`` epochs of critic regression."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        self._non_finite_steps.start_update()
        data = self.rollout_tensors()
        stats = self._update_actor(data)
        value_losses = self._update_critic(data)
        self._n_updates += 1

        buffer = self.rollout_buffer
        self.logger.record("train/kl_divergence", stats["kl"])
        self.logger.record("train/surrogate_improvement", stats["improvement"])
        self.logger.record("train/policy_objective", stats["objective"])
        self.logger.record("train/line_search_success", stats["success"])
        self.logger.record("train/line_search_steps", stats["steps"])
        self.logger.record("train/cg_residual", stats["cg_residual"])
        self.logger.record("train/value_loss", float(np.mean(value_losses)) if value_losses else float("nan"))
        self.logger.record(
            "train/explained_variance", explained_variance(buffer.values.flatten(), buffer.returns.flatten())
        )
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/non_finite_steps", self._non_finite_steps.in_update)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")

    def _surrogate(self, data: RolloutTensors, advantages: th.Tensor) -> tuple[th.Tensor, Distribution]:
        """Importance-weighted advantage (plus the entropy bonus when ``ent_coef > 0``), and the distribution
        it was computed from."""
        distribution = self.policy.get_distribution(data.observations)
        ratio = th.exp(distribution.log_prob(data.actions) - data.old_log_prob)
        objective = (ratio * advantages).mean()
        if self.ent_coef > 0:
            objective = objective + self.ent_coef * distribution.entropy().mean()  # type: ignore[union-attr]
        return objective, distribution

    def _update_actor(self, data: RolloutTensors) -> dict[str, float]:
        advantages = data.advantages
        if self.normalize_advantage:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        actor_params = self.actor_params
        old_distribution = detached_distribution(self.policy, data.observations)

        objective, _ = self._surrogate(data, advantages)
        policy_gradient = flatten(th.autograd.grad(objective, actor_params))
        stats = {"kl": 0.0, "improvement": 0.0, "objective": objective.item(), "success": 0.0, "cg_residual": 0.0}
        if not self._non_finite_steps.accept(float(th.linalg.vector_norm(policy_gradient)), "policy gradient"):
            return {**stats, "steps": 0.0}  # discarded: the actor stays as it was

        fvp_data = data if self.sub_sampling_factor == 1 else data.rows(slice(None, None, self.sub_sampling_factor))
        fvp, _ = make_fisher_vector_product(
            self.policy,
            actor_params,
            fvp_data.observations,
            self.cg_damping,
            self.fisher_vector_product,
            self.kl_action_reduction,
        )
        step_direction, cg_residual = conjugate_gradient(fvp, policy_gradient, self.cg_max_steps)
        # largest step along step_direction with 0.5 * s^T F s <= target_kl (quadratic model of the KL)
        s_f_s = float(step_direction @ fvp(step_direction))
        max_step = float(np.sqrt(2.0 * self.target_kl / max(s_f_s, 1e-12)))

        original = flatten(actor_params).detach().clone()
        stats["cg_residual"] = cg_residual
        stats["steps"] = float(self.line_search_max_iter)
        with th.no_grad():
            coefficient = 1.0
            for step in range(1, self.line_search_max_iter + 1):
                candidate = original + coefficient * max_step * step_direction
                coefficient *= self.line_search_shrinking_factor
                if not bool(th.isfinite(candidate).all()):
                    continue  # a step so long it overflows (a huge target_kl, say): rejected like any other
                assign_flat(actor_params, candidate)
                try:
                    new_objective, distribution = self._surrogate(data, advantages)
                except ValueError as error:
                    # torch.distributions' argument validation refused the candidate's outputs (NaN, or an
                    # infinite or zero scale): rejected. Any other ValueError is a real error.
                    if not str(error).startswith("Expected parameter"):
                        raise
                    continue
                kl = mean_kl(old_distribution, distribution, self.kl_action_reduction)
                if kl <= self.target_kl and new_objective > objective:
                    stats.update(
                        kl=kl.item(),
                        improvement=(new_objective - objective).item(),
                        objective=new_objective.item(),
                        success=1.0,
                        steps=float(step),
                    )
                    break
            else:
                # no acceptable step: restore the actor exactly
                assign_flat(actor_params, original)
        return stats

    def _update_critic(self, data: RolloutTensors) -> list[float]:
        value_losses = []
        n_samples = len(data)
        obs = data.observations
        # closed-form passes for a plain critic network of its own (a shared trunk is the actor's: autograd)
        fast = self.plain_actor_critic()
        inputs = None if fast is None or fast.trunk is not None else fast.inputs(obs)
        for _ in range(self.n_critic_updates):
            permutation = th.randperm(n_samples, device=self.device)
            # shuffled once per epoch, so that each minibatch of the closed form is a slice (a view)
            shuffled_inputs = None if inputs is None else inputs[permutation]
            shuffled_returns = data.returns[permutation]
            for start in range(0, n_samples, self.batch_size):
                index = permutation[start : start + self.batch_size]
                returns = shuffled_returns[start : start + self.batch_size]
                if fast is not None and shuffled_inputs is not None:  # overwrites every critic gradient
                    with th.no_grad():
                        fwd = fast.forward(shuffled_inputs[start : start + self.batch_size], actor=False)
                        error = fwd.values - returns
                        value_loss = error.square().mean()
                        fast.backward(fwd, None, error[:, None] * (2.0 / len(error)))
                else:
                    self.policy.optimizer.zero_grad(set_to_none=True)
                    batch_obs = {k: v[index] for k, v in obs.items()} if isinstance(obs, dict) else obs[index]
                    value_loss = F.mse_loss(self.policy.predict_values(batch_obs).flatten(), returns)
                    # gradients reach only the critic's parameters: a parameter shared with the actor is
                    # moved by the trust-region step alone
                    value_loss.backward(inputs=self.critic_params)
                if self._gradient_step(
                    self.policy.optimizer, self.critic_params, None, fast if inputs is not None else None
                ):
                    value_losses.append(value_loss.item())
        return value_losses

    def set_parameters(
        self, load_path_or_dict: str | dict[str, Any], exact_match: bool = True, device: th.device | str = "auto"
    ) -> None:
        if isinstance(load_path_or_dict, dict):
            params = load_path_or_dict
        else:
            _, params, _ = load_from_zip_file(load_path_or_dict, device=device, load_data=False)  # tensors only
        optimizer_state = params.get("policy.optimizer")
        if isinstance(optimizer_state, dict):
            params = {**params, "policy.optimizer": self._critic_optimizer_state(optimizer_state)}
        super().set_parameters(params, exact_match=exact_match, device=device)

    def _critic_optimizer_state(self, state: dict[str, Any]) -> dict[str, Any]:
        """Adapt an optimizer state over all of the policy's parameters (as sb3-contrib's TRPO saves it) to
        sb3-trust's critic optimizer, keeping the critic's moments; any other state is returned unchanged."""
        groups = state.get("param_groups", [])
        all_params = list(self.policy.parameters())
        if (
            len(groups) != 1
            or len(groups[0]["params"]) != len(all_params)
            or len(all_params) == len(self.critic_params)
        ):
            return state
        position = {id(p): i for i, p in enumerate(all_params)}
        old_ids = [groups[0]["params"][position[id(p)]] for p in self.critic_params]
        return {
            "state": {new: state["state"][old] for new, old in enumerate(old_ids) if old in state["state"]},
            "param_groups": [{**groups[0], "params": list(range(len(old_ids)))}],
        }

    def learn(
        self: SelfTRPO,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "TRPO",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTRPO:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
