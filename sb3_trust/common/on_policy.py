"""What TRPO, PPO and A2C share: rollout collection, advantages, flat rollout tensors, parameter split.

Rollout collection follows SB3's ``OnPolicyAlgorithm.collect_rollouts`` step for step (callbacks, episode
statistics, clipping, truncation bootstrapping) but does per step only what must be done per step: one actor
forward pass and the environment step. Values, log-probabilities, the values of truncated episodes' final
observations, normalization statistics and reward scaling are computed for the whole rollout at its end, in
batched passes, then GAE. The policy's parameters do not change during collection, so batching gives the same
values and log-probabilities as SB3's per-step computation.
"""

from __future__ import annotations

import io
import os
import pathlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictRolloutBuffer, RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback, ConvertCallback
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor, VecNormalize
from stable_baselines3.common.vec_env.patch_gym import _patch_env
from torch import nn

from sb3_trust.common.advantages import compute_gae
from sb3_trust.common.distributions import fisher_outputs
from sb3_trust.common.fast_mlp import PlainActorCritic
from sb3_trust.common.messages import first_line
from sb3_trust.common.model_zip import algorithm_of_class, check_model_zip, resolve_model_path
from sb3_trust.common.non_finite import (
    NON_FINITE_CHOICES,
    NonFiniteError,
    NonFiniteSteps,
    all_finite,
    env_name,
    non_finite_entries,
)
from sb3_trust.common.optim import adam_step
from sb3_trust.common.policies import (
    GaussianRolloutNoise,
    TrustActorCriticPolicy,
    own_behaviour,
    same_structure,
    structure_key,
)
from sb3_trust.common.safe_load import SafeLoadMixin
from sb3_trust.common.validation import (
    MAX_SEED,
    ROLLOUT_BUFFER_ARGUMENTS,
    ArgumentError,
    check_base_arguments,
    check_bool,
    check_choice,
    check_class,
    check_keywords,
    check_number,
    check_policy,
    check_rollout_size,
    warn_truncated_minibatch,
)
from sb3_trust.common.vec_env import LeanDummyVecEnv, vec_env_stepper

# rows per batched forward pass at the end of a rollout, and bytes of float32 input (bound memory for large
# n_steps * n_envs and for images)
_EVAL_CHUNK = 8192
_EVAL_BYTES = 64 * 2**20

TensorObs = th.Tensor | dict[str, th.Tensor]
SelfTrustOnPolicyAlgorithm = TypeVar("SelfTrustOnPolicyAlgorithm", bound="TrustOnPolicyAlgorithm")


@dataclass
class RolloutTensors:
    """A rollout flattened to ``n_steps * n_envs`` rows (row ``t * n_envs + e``), as tensors."""

    observations: TensorObs
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor

    def __len__(self) -> int:
        return len(self.actions)

    def rows(self, index: th.Tensor | slice) -> RolloutTensors:
        obs = self.observations
        return RolloutTensors(
            observations={k: v[index] for k, v in obs.items()} if isinstance(obs, dict) else obs[index],
            actions=self.actions[index],
            old_values=self.old_values[index],
            old_log_prob=self.old_log_prob[index],
            advantages=self.advantages[index],
            returns=self.returns[index],
        )


def _flat_obs(observations: np.ndarray | dict[str, np.ndarray], device: th.device) -> TensorObs:
    if isinstance(observations, dict):
        return {k: th.as_tensor(v.reshape(-1, *v.shape[2:]), device=device) for k, v in observations.items()}
    return th.as_tensor(observations.reshape(-1, *observations.shape[2:]), device=device)


def _observation_rows(obs: np.ndarray | dict[str, np.ndarray]) -> int:
    return len(next(iter(obs.values()))) if isinstance(obs, dict) else len(obs)


def _chunk_rows(obs: np.ndarray | dict[str, np.ndarray]) -> int:
    """Rows per batched forward pass: at most 8192, and at most about 64 MB of float32 input (images)."""
    arrays = obs.values() if isinstance(obs, dict) else [obs]
    row_bytes = 4 * sum(int(np.prod(a.shape[1:])) for a in arrays)
    return max(1, min(_EVAL_CHUNK, _EVAL_BYTES // max(row_bytes, 1)))


def _rows_of(obs: np.ndarray | dict[str, np.ndarray], start: int, stop: int, device: th.device) -> TensorObs:
    if isinstance(obs, dict):
        return {k: th.as_tensor(v[start:stop], device=device) for k, v in obs.items()}
    return th.as_tensor(obs[start:stop], device=device)


def _flat_rows(rollout: np.ndarray | dict[str, np.ndarray]) -> np.ndarray | dict[str, np.ndarray]:
    """A rollout's ``(n_steps, n_envs, ...)`` observations as ``(n_steps * n_envs, ...)`` rows (views)."""
    if isinstance(rollout, dict):
        return {k: v.reshape(-1, *v.shape[2:]) for k, v in rollout.items()}
    return rollout.reshape(-1, *rollout.shape[2:])


def _as_rows(obs: Any, like: np.ndarray | dict[str, np.ndarray]) -> np.ndarray | dict[str, np.ndarray]:
    """Observations of several environments (``last_obs``) as rows shaped like ``like``'s."""

    def rows(value: Any, example: np.ndarray) -> np.ndarray:
        return np.reshape(value, (-1, *example.shape[1:])).astype(example.dtype, copy=False)

    if isinstance(like, dict):
        return {k: rows(obs[k], v) for k, v in like.items()}
    return rows(obs, like)


def _concatenate_rows(parts: list[np.ndarray | dict[str, np.ndarray]]) -> np.ndarray | dict[str, np.ndarray]:
    first = parts[0]
    if isinstance(first, dict):
        return {k: np.concatenate([p[k] for p in parts]) for k in first}
    return np.concatenate(parts)  # type: ignore[arg-type]


def _stack_obs(observations: list[Any]) -> np.ndarray | dict[str, np.ndarray]:
    if isinstance(observations[0], dict):
        return {k: np.stack([o[k] for o in observations]) for k in observations[0]}
    return np.stack(observations)


def split_actor_critic_parameters(policy: ActorCriticPolicy) -> tuple[list[nn.Parameter], list[nn.Parameter]]:
    """Split a policy's parameters into those the action distribution depends on (the actor's) and the rest.

    Found from the autograd graph of the distribution on a sample observation, not from parameter names, so
    a custom ``ActorCriticPolicy`` (another trunk, a shared backbone) is split correctly: parameters shared
    by actor and critic count as the actor's.
    """
    sample = _stack_obs([policy.observation_space.sample() for _ in range(2)])
    obs, _ = policy.obs_to_tensor(sample)
    params = [p for p in policy.parameters() if p.requires_grad]
    if isinstance(obs, th.Tensor) and obs.is_floating_point():
        obs = obs.to(params[0].dtype)  # a policy converted with .double() gets double observations
    with th.enable_grad():
        distribution = policy.get_distribution(obs)
        found = fisher_outputs(distribution)
        outputs = found[0] if found is not None else [distribution.log_prob(distribution.get_actions().detach())]
        grads = th.autograd.grad(sum(o.sum() for o in outputs), params, allow_unused=True)  # type: ignore[arg-type]
    actor = [p for p, g in zip(params, grads, strict=True) if g is not None]
    actor_ids = {id(p) for p in actor}
    critic = [p for p in params if id(p) not in actor_ids]
    return actor, critic


class TrustOnPolicyAlgorithm(SafeLoadMixin, OnPolicyAlgorithm):
    """SB3's ``OnPolicyAlgorithm`` with sb3-trust's rollout collection and loading that never unpickles
    (:mod:`sb3_trust.common.safe_load`); TRPO, PPO and A2C derive from it."""

    policy: ActorCriticPolicy

    def __init__(self, policy: Any, env: Any, **kwargs: Any) -> None:
        # the arguments SB3's __init__ acts on at once, checked before it sees them (each subclass has checked
        # its own first); the subclasses pass every argument by keyword
        check_base_arguments(
            policy,
            self.policy_aliases,
            env,
            use_sde=kwargs.get("use_sde", False),
            verbose=kwargs.get("verbose", 0),
            device=kwargs.get("device", "auto"),
            rollout_buffer_kwargs=kwargs.get("rollout_buffer_kwargs"),
        )
        super().__init__(policy, env, **kwargs)

    @staticmethod
    def _wrap_env(env: GymEnv, verbose: int = 0, monitor_wrapper: bool = True) -> VecEnv:
        """SB3's wrapping, with :class:`LeanDummyVecEnv` in place of ``DummyVecEnv`` for a single env."""
        if not isinstance(env, VecEnv):
            env = _patch_env(env)
            if monitor_wrapper and not is_wrapped(env, Monitor):
                if verbose >= 1:
                    print("Wrapping the env with a `Monitor` wrapper")
                env = Monitor(env)
            if verbose >= 1:
                print("Wrapping the env in a LeanDummyVecEnv.")
            single = env
            env = LeanDummyVecEnv([lambda: single])
        return OnPolicyAlgorithm._wrap_env(env, verbose, monitor_wrapper)

    def _validate_common(
        self, batch_size: Any, normalize_advantage: Any, non_finite: Any = "raise", *, minibatches: bool = True
    ) -> None:
        """Checks shared by all three algorithms; run in ``__init__`` before any environment step.

        :param normalize_advantage: whether advantages are normalized (PPO passes this for its scopes)
        :param minibatches: whether the algorithm takes ``batch_size`` (A2C does not)
        """
        check_choice("non_finite", non_finite, NON_FINITE_CHOICES)
        self.non_finite = non_finite
        self._non_finite_steps = NonFiniteSteps(type(self).__name__)
        self._skipped_rows: np.ndarray | None = None
        check_number("n_steps", self.n_steps, low=1, integer=True)
        check_number("gamma", self.gamma, low=0.0, high=1.0)
        check_number("gae_lambda", self.gae_lambda, low=0.0, high=1.0)
        check_number("learning_rate", self.learning_rate, low=0.0, low_open=True, schedule=True)
        check_bool("normalize_advantage", normalize_advantage)
        check_number("sde_sample_freq", self.sde_sample_freq, low=-1, integer=True)
        check_number("stats_window_size", self._stats_window_size, low=1, high=sys.maxsize, integer=True)
        # python_number: SB3 passes the seed to random.seed, which takes no NumPy integers
        check_number("seed", self.seed, low=0, high=MAX_SEED, integer=True, allow_none=True, python_number=True)
        if not (self.tensorboard_log is None or isinstance(self.tensorboard_log, str | os.PathLike)):
            raise ArgumentError(f"tensorboard_log must be a folder path or None, got {self.tensorboard_log!r}")
        check_class("rollout_buffer_class", self.rollout_buffer_class, RolloutBuffer, allow_none=True)
        check_keywords(
            "rollout_buffer_kwargs",
            self.rollout_buffer_kwargs,
            self.rollout_buffer_class or RolloutBuffer,
            reserved={key: "the algorithm" for key in ROLLOUT_BUFFER_ARGUMENTS},
        )
        check_policy(
            self.policy_class,
            self.policy_kwargs,
            use_sde=self.use_sde,
            observation_space=getattr(self, "observation_space", None),
        )
        if normalize_advantage and self.env is not None and self.n_steps * self.env.num_envs < 2:
            raise ArgumentError(
                "normalize_advantage needs n_steps * n_envs >= 2 (a standard deviation of one sample), got "
                f"n_steps={self.n_steps} and n_envs={self.env.num_envs}"
            )
        if minibatches:
            check_number("batch_size", batch_size, low=1, integer=True)
            if self.env is not None:
                warn_truncated_minibatch(batch_size, self.n_steps, self.env.num_envs)
        if self.env is not None:
            check_rollout_size(self.n_steps, self.env.num_envs, self.observation_space, self.action_space)

    def _maybe_recommend_cpu(self, mlp_class_name: str | None = None) -> None:
        # SB3's warning for an MLP policy on a GPU, which knows SB3's MLP policy class only
        super()._maybe_recommend_cpu(mlp_class_name or self.policy_aliases["MlpPolicy"].__name__)

    def plain_actor_critic(self) -> PlainActorCritic | None:
        """The closed-form training passes for the current policy, when its structure allows them (cached while
        the policy's modules and trainable parameters stay the same: :func:`structure_key`)."""
        key = structure_key(self.policy)
        cached = getattr(self, "_plain_net", None)
        if cached is None or cached[0] is not self.policy or not same_structure(key, cached[2]):
            cached = (self.policy, PlainActorCritic.build(self.policy), key)
            self._plain_net = cached
        return cached[1]

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_plain_net", "_non_finite_steps", "_skipped_rows"]

    # --- collection --------------------------------------------------------------------------------------

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """Fill ``rollout_buffer`` with ``n_rollout_steps`` steps per environment, then compute advantages.

        Callbacks see every step (``on_step`` with ``new_obs``, ``rewards``, ``dones``, ``infos`` and
        ``actions`` in ``locals``). For the library's own policies (:func:`own_behaviour`) values and
        log-probabilities are filled in after the last step, in batched passes; any other policy is called as
        SB3 calls it (``policy(obs)`` every step, ``predict_values`` for each truncated episode's final
        observation at its step and for the last observation), and ``values`` and ``log_probs`` are in the
        step's ``locals`` too.

        :return: False if a callback stopped training, True otherwise
        """
        if self._last_obs is None:
            raise RuntimeError("collect_rollouts needs a first observation: call learn(), which resets the env")
        policy = self.policy
        policy.set_training_mode(False)
        self._merge_pending_statistics(rollout_buffer)
        rollout_buffer.reset()
        if self.use_sde:
            policy.reset_noise(env.num_envs)
        callback.on_rollout_start()

        sample_actions = _action_sampler(policy, self.device, n_rollout_steps, env.num_envs)
        each_step = sample_actions if isinstance(sample_actions, _PolicyEachStep) else None
        is_box = isinstance(self.action_space, spaces.Box)
        low = high = np.zeros(0)
        # the samplers return Gaussian actions flat, (n_envs, d); a Box of several dimensions gets them in its shape
        action_rows: tuple[int, ...] = (env.num_envs, *(self.action_space.shape or ()))
        reshape_actions = is_box and len(action_rows) > 2
        if is_box:
            # the bounds as full (n_envs, ...) arrays: np.minimum/np.maximum on equal shapes take a third of
            # the time they take broadcasting (n_envs, d) against (d,), and a third of np.clip's
            low = np.ascontiguousarray(np.broadcast_to(self.action_space.low, action_rows))  # type: ignore[attr-defined]
            high = np.ascontiguousarray(np.broadcast_to(self.action_space.high, action_rows))  # type: ignore[attr-defined]
        truncated_final_obs: list[tuple[int, int, Any]] = []
        # transitions left out of training (non_finite="skip"): rows (step, env)
        skipped = np.zeros((n_rollout_steps, env.num_envs), dtype=bool)

        step_env = vec_env_stepper(env)
        # SB3 wraps "no callback" in a ConvertCallback of None, whose on_step reads nothing: the locals need
        # not be collected for it every step (about 1 us)
        callback_reads_locals = not (type(callback) is ConvertCallback and callback.callback is None)
        store = _step_store(rollout_buffer)
        new_obs: Any = self._last_obs
        dones: np.ndarray = self._last_episode_starts  # type: ignore[assignment]
        for step in range(n_rollout_steps):
            if self.use_sde and self.sde_sample_freq > 0 and step % self.sde_sample_freq == 0:
                policy.reset_noise(env.num_envs)

            actions = sample_actions(self._last_obs)
            if each_step is not None:  # SB3's locals of the step
                values, log_probs = each_step.values[step], each_step.log_probs[step]
            if reshape_actions:
                actions = actions.reshape(action_rows)
            clipped_actions = actions
            if is_box:
                clipped_actions = (
                    policy.unscale_action(actions)
                    if policy.squash_output
                    else np.minimum(np.maximum(actions, low), high)
                )

            new_obs, rewards, dones, infos = step_env(clipped_actions)
            self.num_timesteps += env.num_envs
            if not all_finite(new_obs, rewards):
                self._non_finite_transitions(env, step, new_obs, rewards, dones, skipped, truncated_final_obs)

            if callback_reads_locals:
                callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)

            store(step, self._last_obs, actions, rewards, self._last_episode_starts)  # type: ignore[arg-type]
            if np.count_nonzero(dones):  # np.count_nonzero: a third of dones.any()'s time
                for idx in np.flatnonzero(dones):
                    info = infos[idx]
                    final_obs = info.get("terminal_observation")
                    if final_obs is None or not info.get("TimeLimit.truncated", False) or skipped[step, idx]:
                        continue
                    if not all_finite(final_obs, np.zeros(1)):  # its value would bootstrap the return
                        self._non_finite_final_observation(env, step, int(idx), skipped)
                        continue
                    truncated_final_obs.append((step, int(idx), final_obs))
            if each_step is not None:  # the values of this step's truncations, at this step, as SB3
                each_step.bootstrap(truncated_final_obs)
            self._last_obs = new_obs
            self._last_episode_starts = dones

        rollout_buffer.pos = rollout_buffer.buffer_size
        rollout_buffer.full = True
        self._skipped_rows = skipped.reshape(-1) if skipped.any() else None
        if self.non_finite == "skip":
            self.logger.record("rollout/skipped_transitions", int(skipped.sum()))
        self._finish_rollout(rollout_buffer, new_obs, dones, truncated_final_obs, sample_actions)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _merge_pending_statistics(self, buffer: RolloutBuffer) -> None:
        """Merge the observations of a rollout collected through SB3's per-step calls into the in-model
        statistics (see :meth:`_finish_rollout`), before the buffer is reset for the next one."""
        if self.__dict__.pop("_pending_statistics", False) and isinstance(self.policy, TrustActorCriticPolicy):
            self.policy.update_normalization(buffer.observations)

    def _non_finite_transitions(
        self,
        env: VecEnv,
        step: int,
        new_obs: Any,
        rewards: np.ndarray,
        dones: np.ndarray,
        skipped: np.ndarray,
        truncated_final_obs: list[tuple[int, int, Any]],
    ) -> None:
        """A step returned NaN or inf: raise, or (``non_finite="skip"``) leave its transitions out of training,
        end their episodes at the last finite observation and reset their environments (in place)."""
        for idx, (field, value) in non_finite_entries(new_obs, rewards).items():
            if self.non_finite == "raise":
                raise NonFiniteError(
                    f"{env_name(env, idx)} (env {idx} of {env.num_envs}) returned {value} in its {field} at time "
                    f"step {self.num_timesteps}; pass non_finite='skip' to leave such transitions out of training"
                )
            skipped[step, idx] = True
            rewards[idx] = 0.0
            if not self._last_episode_starts[idx]:  # type: ignore[index]
                # the episode ends at the last finite observation: bootstrap the step before it with its value
                self._last_episode_starts[idx] = True  # type: ignore[index]
                if step > 0:
                    last = self._last_obs
                    final = {k: v[idx] for k, v in last.items()} if isinstance(last, dict) else last[idx]  # type: ignore[index]
                    truncated_final_obs.append((step - 1, idx, final))
            reset_obs = _reset_env(env, idx)
            if isinstance(new_obs, dict):
                for key, value in new_obs.items():
                    value[idx] = reset_obs[key]
            else:
                new_obs[idx] = reset_obs
            dones[idx] = True

    def _non_finite_final_observation(self, env: VecEnv, step: int, idx: int, skipped: np.ndarray) -> None:
        if self.non_finite == "raise":
            raise NonFiniteError(
                f"{env_name(env, idx)} (env {idx} of {env.num_envs}) returned NaN or inf in the final observation "
                f"of an episode cut by its time limit at time step {self.num_timesteps}; pass non_finite='skip' to "
                "leave such transitions out of training"
            )
        skipped[step, idx] = True  # no bootstrap from it: the transition is left out

    def _gradient_step(
        self,
        optimizer: th.optim.Optimizer,
        parameters: list[nn.Parameter],
        max_grad_norm: float | None,
        fast: PlainActorCritic | None = None,
    ) -> bool:
        """Clip the gradients (``max_grad_norm``) and step ``optimizer``, unless the gradient norm is NaN or inf:
        then the step is discarded and counted (see :mod:`sb3_trust.common.non_finite`). True if stepped."""
        if fast is not None:
            norm = th.linalg.vector_norm(fast.flat_grad)
        else:
            norm = th.nn.utils.get_total_norm([p.grad for p in parameters if p.grad is not None], foreach=True)
        if not self._non_finite_steps.accept(norm.item()):
            return False
        if max_grad_norm is not None:
            if fast is not None:
                fast.flat_grad.mul_(th.clamp(max_grad_norm / (norm + 1e-6), max=1.0))
            else:
                th.nn.utils.clip_grads_with_norm_(parameters, max_grad_norm, norm, foreach=True)
        adam_step(optimizer)
        return True

    def _finish_rollout(
        self,
        buffer: RolloutBuffer,
        last_obs: Any,
        last_dones: np.ndarray,
        truncated_final_obs: list[tuple[int, int, Any]],
        sampler: Any = None,
    ) -> None:
        """End-of-rollout work: statistics, values and log-probabilities (batched, unless ``sampler`` computed
        them step by step as SB3 does, or knew the log-probabilities beforehand), bootstrapping, GAE."""
        policy = self.policy
        each_step = sampler if isinstance(sampler, _PolicyEachStep) else None
        log_probs = getattr(sampler, "log_probs", None)
        rollout_values = None
        if each_step is None and log_probs is None:
            # The behaviour's log-probabilities, which PPO's ratio and TRPO's surrogate divide by: evaluated
            # before the statistics change below, with those the actions were drawn with (the diagonal
            # Gaussian's sampler knew them from its noise). After the update they can be far off: in a first
            # rollout drawn from raw observations gSDE's latent-scaled noise put actions hundreds of standard
            # deviations from the updated mean, and PPO's gradients overflowed (NaN) in its first update.
            rollout_values, log_probs = self._evaluated_rollout(buffer)
        if isinstance(policy, TrustActorCriticPolicy):
            if each_step is None:
                # Statistics change only here, between collection and training, so that the policy that
                # training starts from is exactly the one whose values are stored below.
                if policy.obs_normalizer is not None:
                    rollout_values = None  # the updated critic's, computed below
                policy.update_normalization(buffer.observations)
            else:
                # the stored values and log-probabilities came from the policy's own calls during collection,
                # with the statistics as they were: training must start from that policy, so this rollout's
                # observations join the statistics when the next rollout starts
                self.__dict__["_pending_statistics"] = True
            if policy.reward_scaler is not None:
                buffer.rewards[:] = self._scale_rewards(policy, buffer.rewards, buffer.episode_starts, last_dones)

        if each_step is not None:
            buffer.values[:] = each_step.values
            buffer.log_probs[:] = each_step.log_probs
            last_values = each_step.last_values(last_obs)
            truncation_values = np.asarray(each_step.truncation_values, dtype=np.float32)
        else:
            assert log_probs is not None  # the sampler's, or evaluated above
            buffer.log_probs[:] = log_probs.reshape(buffer.log_probs.shape)
            last_values, truncation_values = self._batched_values(
                buffer, last_obs, [o for _, _, o in truncated_final_obs], rollout_values
            )
        # Time-limit truncation: bootstrap with the value of the final observation (SB3 issue #633)
        for (step, idx, _), value in zip(truncated_final_obs, truncation_values, strict=True):
            buffer.rewards[step, idx] += self.gamma * value

        buffer.advantages[:], buffer.returns[:] = compute_gae(
            buffer.rewards,
            buffer.values,
            buffer.episode_starts,
            last_values,
            last_dones,
            self.gamma,
            self.gae_lambda,
        )

    def _evaluated_rollout(self, buffer: RolloutBuffer) -> tuple[np.ndarray, np.ndarray]:
        """The values of the rollout's observations and the log-probabilities of its actions under the policy as
        it is now: batched ``evaluate_actions`` passes."""
        rollout_obs = _flat_rows(buffer.observations)
        n_rows = buffer.buffer_size * buffer.n_envs
        actions = self._actions_tensor(buffer.actions.reshape(n_rows, *buffer.actions.shape[2:]))
        values, log_probs = np.empty(n_rows, dtype=np.float32), np.empty(n_rows, dtype=np.float32)
        chunk = _chunk_rows(rollout_obs)
        with th.no_grad():
            for start in range(0, n_rows, chunk):
                rows = _rows_of(rollout_obs, start, start + chunk, self.device)
                chunk_values, chunk_log_prob, _ = self.policy.evaluate_actions(rows, actions[start : start + chunk])
                values[start : start + chunk] = chunk_values.flatten().cpu().numpy()
                log_probs[start : start + chunk] = chunk_log_prob.cpu().numpy()
        return values, log_probs

    def _batched_values(
        self, buffer: RolloutBuffer, last_obs: Any, final_obs: list[Any], rollout_values: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Batched critic passes over every observation whose value is needed: the rollout's (into the buffer,
        unless ``rollout_values`` has them), each environment's last observation and the final observations of
        time-limit truncations. Returns the last two's values."""
        policy = self.policy
        fast = self.plain_actor_critic()
        rollout_obs = _flat_rows(buffer.observations)

        def values_of(obs: np.ndarray | dict[str, np.ndarray]) -> np.ndarray:
            n, chunk = _observation_rows(obs), _chunk_rows(obs)
            values = np.empty(n, dtype=np.float32)
            with th.no_grad():
                for start in range(0, n, chunk):
                    rows = _rows_of(obs, start, start + chunk, self.device)
                    if fast is not None:  # the critic's closed-form pass: no module-call overhead
                        chunk_values = fast.forward(fast.inputs(rows), actor=False).values
                    else:
                        chunk_values = policy.predict_values(rows)
                    values[start : start + chunk] = chunk_values.flatten().cpu().numpy()
            return values

        if rollout_values is None:
            rollout_values = values_of(rollout_obs)
        buffer.values[:] = rollout_values.reshape(buffer.values.shape)
        extra = _concatenate_rows([_as_rows(o, rollout_obs) for o in [last_obs, *final_obs]])
        extra_values = values_of(extra)
        return extra_values[: buffer.n_envs], extra_values[buffer.n_envs :]

    def _scale_rewards(
        self, policy: TrustActorCriticPolicy, rewards: np.ndarray, episode_starts: np.ndarray, last_dones: np.ndarray
    ) -> np.ndarray:
        scaler = policy.reward_scaler
        assert scaler is not None  # checked by the caller
        # step t ends an episode when step t + 1 starts one
        ends = np.concatenate([episode_starts[1:], last_dones[None].astype(np.float32)])
        return scaler.scale_rollout(rewards, ends, self.gamma)

    def _actions_tensor(self, actions: np.ndarray) -> th.Tensor:
        tensor = th.as_tensor(actions, device=self.device)
        if isinstance(self.action_space, spaces.Discrete):
            return tensor.long().flatten()
        if isinstance(self.action_space, spaces.MultiDiscrete):
            return tensor.long()
        return tensor.float()  # Box, and MultiBinary (Bernoulli log-probabilities need float values)

    def rollout_tensors(self) -> RolloutTensors:
        """The current rollout buffer, flattened, as tensors on the algorithm's device."""
        buffer = self.rollout_buffer

        def flat(array: np.ndarray) -> th.Tensor:
            return th.as_tensor(array.reshape(-1), device=self.device)

        tensors = RolloutTensors(
            observations=_flat_obs(buffer.observations, self.device),
            actions=self._actions_tensor(buffer.actions.reshape(-1, *buffer.actions.shape[2:])),
            old_values=flat(buffer.values),
            old_log_prob=flat(buffer.log_probs),
            advantages=flat(buffer.advantages),
            returns=flat(buffer.returns),
        )
        skipped = getattr(self, "_skipped_rows", None)
        if skipped is not None and len(skipped) == len(tensors):
            tensors = tensors.rows(th.as_tensor(np.flatnonzero(~skipped), device=self.device))
        return tensors

    # --- loading -----------------------------------------------------------------------------------------

    @classmethod
    def load(
        cls: type[SelfTrustOnPolicyAlgorithm],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        *,
        trust_pickles: bool = False,
        **kwargs: Any,
    ) -> SelfTrustOnPolicyAlgorithm:
        """Load a model zip of this algorithm (sb3-trust's, or SB3's or sb3-contrib's of the same algorithm).

        By default nothing in the file is unpickled, so loading it cannot run code from it
        (:mod:`sb3_trust.common.safe_load`); ``trust_pickles=True`` is SB3's ``load``, which unpickles the
        zip's classes, spaces and schedules: only for files you trust that the safe path refuses (a custom
        policy class, a callable schedule). The other arguments are SB3's.

        The zip is checked first (:func:`~sb3_trust.common.model_zip.check_model_zip`): a missing file raises
        :class:`FileNotFoundError`; a truncated, damaged or foreign file, a zip of another algorithm or of an
        incompatible version, an item the safe path cannot read, raise :class:`ValueError` with one line
        saying which.
        """
        if isinstance(path, str | pathlib.Path):
            path = resolve_model_path(path)
            label = str(path)
        else:
            path, label = io.BytesIO(path.read()), "the model file"
        check_model_zip(
            path,
            algorithm=algorithm_of_class(cls),
            custom_objects=custom_objects,
            name=label,
            trust_pickles=trust_pickles,
        )
        try:
            return super().load(
                path,
                env=env,
                device=device,
                custom_objects=custom_objects,
                print_system_info=print_system_info,
                force_reset=force_reset,
                trust_pickles=trust_pickles,
                **kwargs,
            )
        except RuntimeError as error:  # load_state_dict: names or shapes of the saved tensors differ
            raise ValueError(
                f"{label} is from an incompatible version: its parameters do not fit {cls.__name__}'s policy "
                f"({first_line(error)})"
            ) from error
        except (TypeError, AttributeError, AssertionError, KeyError) as error:
            # a saved value of the wrong kind reaches the constructor or _setup_model deep inside SB3's load
            problem = first_line(error)
            raise ValueError(f"{label} holds saved data that {cls.__name__} cannot use ({problem})") from error


def _action_sampler(
    policy: ActorCriticPolicy, device: th.device, n_steps: int, n_envs: int
) -> Callable[[Any], np.ndarray]:
    """``observations -> sampled actions`` for each of the ``n_steps`` steps of a rollout, as NumPy arrays.

    For a policy whose behaviour is the library's own (:func:`own_behaviour`): the NumPy actor where its
    structure allows it; else, for a state-independent diagonal Gaussian, the policy's mean plus noise drawn
    for the whole rollout (:class:`GaussianRolloutNoise`, as the NumPy actor draws it); else the distribution's
    sample. Those know nothing of values, which the rollout's end computes in batched passes. Any other policy
    is called as SB3 calls it, every step (:class:`_PolicyEachStep`).
    """
    if not own_behaviour(policy):
        return _PolicyEachStep(policy, device, n_steps, n_envs)
    if isinstance(policy, TrustActorCriticPolicy):
        numpy_actor = policy.numpy_actor()
        if numpy_actor is not None:
            return numpy_actor.rollout_sampler(n_steps, n_envs)
    if type(policy.action_dist) is DiagGaussianDistribution and not policy.use_sde:
        return _TorchGaussianSampler(policy, device, n_steps, n_envs)

    if isinstance(policy, TrustActorCriticPolicy):
        torch_sample = policy.sample_actions
    else:

        def torch_sample(obs: TensorObs) -> th.Tensor:
            actions = policy.get_distribution(obs).get_actions(deterministic=False)
            return actions.reshape((-1, *policy.action_space.shape))  # type: ignore[misc]

    def sample(obs: Any) -> np.ndarray:
        with th.no_grad():
            return torch_sample(obs_as_tensor(obs, device)).cpu().numpy()

    return sample


class _TorchGaussianSampler:
    """A diagonal Gaussian policy's actions, the mean through the policy's modules (images, Dict entries that
    are not flat, ...), the noise from :class:`GaussianRolloutNoise` (log-probabilities known beforehand)."""

    def __init__(self, policy: ActorCriticPolicy, device: th.device, n_steps: int, n_envs: int) -> None:
        self.policy, self.device = policy, device
        noise = GaussianRolloutNoise(n_steps, n_envs, policy.log_std.detach().cpu().numpy())
        self.log_probs = noise.log_probs
        self._scaled_noise = iter(noise.scaled)

    def __call__(self, obs: Any) -> np.ndarray:
        with th.no_grad():
            distribution = self.policy.get_distribution(obs_as_tensor(obs, self.device))
            assert isinstance(distribution, DiagGaussianDistribution)  # checked by _action_sampler
            mean = distribution.distribution.mean
        return mean.cpu().numpy() + next(self._scaled_noise)


class _PolicyEachStep:
    """SB3's calls for a policy the fast paths were not written for (:func:`own_behaviour`): ``policy(obs)``
    every step for the actions, values and log-probabilities; ``predict_values`` for the final observation of
    each episode a time limit truncates, at that step; and for the last observation after the rollout."""

    def __init__(self, policy: ActorCriticPolicy, device: th.device, n_steps: int, n_envs: int) -> None:
        self.policy, self.device = policy, device
        self.values = np.zeros((n_steps, n_envs), dtype=np.float32)
        self.log_probs = np.zeros((n_steps, n_envs), dtype=np.float32)
        self.truncation_values: list[float] = []
        self._step = 0

    def __call__(self, obs: Any) -> np.ndarray:
        with th.no_grad():
            actions, values, log_probs = self.policy(obs_as_tensor(obs, self.device))
        self.values[self._step] = values.flatten().cpu().numpy()
        self.log_probs[self._step] = log_probs.flatten().cpu().numpy()
        self._step += 1
        return actions.cpu().numpy()

    def bootstrap(self, truncated_final_obs: list[tuple[int, int, Any]]) -> None:
        """The values of the final observations added to ``truncated_final_obs`` since the last call."""
        for _, _, final_obs in truncated_final_obs[len(self.truncation_values) :]:
            terminal_obs = self.policy.obs_to_tensor(final_obs)[0]
            with th.no_grad():
                self.truncation_values.append(float(self.policy.predict_values(terminal_obs)[0].item()))

    def last_values(self, last_obs: Any) -> np.ndarray:
        with th.no_grad():
            return self.policy.predict_values(obs_as_tensor(last_obs, self.device)).flatten().cpu().numpy()


def _reset_env(env: VecEnv, idx: int) -> Any:
    """Reset environment ``idx`` of ``env`` alone and return its first observation as ``env.step`` would
    (normalized by a ``VecNormalize`` in the chain); other observation-changing wrappers cannot be reset this way."""
    normalizers = []
    inner: VecEnv = env
    while isinstance(inner, VecEnvWrapper):
        if isinstance(inner, VecNormalize):
            normalizers.append(inner)
        elif not isinstance(inner, VecMonitor):
            raise NonFiniteError(
                f"non_finite='skip' cannot reset one environment through {type(inner).__name__}; use "
                "non_finite='raise', or a VecEnv without it"
            )
        inner = inner.venv
    result = env.env_method("reset", indices=[idx])[0]
    obs = result[0] if isinstance(result, tuple) else result  # gymnasium: (obs, info)
    for normalizer in reversed(normalizers):
        obs = normalizer.normalize_obs(obs)
    return obs


def _step_store(buffer: RolloutBuffer) -> Callable[[int, Any, np.ndarray, np.ndarray, np.ndarray], None]:
    """``store(step, obs, actions, rewards, episode_starts)``: one step's row of ``buffer``. Arrays arrive as
    ``(n_envs, ...)``, reshaped to the buffer's rows where they differ (Discrete observations and actions
    arrive as ``(n_envs,)``)."""
    observations, actions_rows = buffer.observations, buffer.actions
    rewards_rows, starts_rows = buffer.rewards, buffer.episode_starts
    action_shape = actions_rows.shape[1:]
    if isinstance(buffer, DictRolloutBuffer):
        dict_rows = buffer.observations
        obs_shapes = {key: rows.shape[1:] for key, rows in dict_rows.items()}

        def store_obs(step: int, obs: Any) -> None:
            for key, value in obs.items():
                dict_rows[key][step] = value.reshape(obs_shapes[key])

    else:
        obs_shape = observations.shape[1:]

        def store_obs(step: int, obs: Any) -> None:
            observations[step] = obs if obs.shape == obs_shape else obs.reshape(obs_shape)

    def store(step: int, obs: Any, actions: np.ndarray, rewards: np.ndarray, starts: np.ndarray) -> None:
        store_obs(step, obs)
        actions_rows[step] = actions if actions.shape == action_shape else actions.reshape(action_shape)
        rewards_rows[step] = rewards
        starts_rows[step] = starts

    return store
