"""The tuning objective: train a trial's hyperparameters on several seeds (and envs), evaluate as it learns.

A trial trains through :mod:`sb3_trust.training` (``build_model``, ``evaluation_env``, ``evaluate``), the code that
``sb3-trust train`` runs, so a tuned config and a trained run cannot drift apart. Its ``n_seeds`` models (per
env id) are trained side by side in ``n_evaluations`` chunks; after each chunk every model is evaluated
deterministically on its own evaluation environment, and the mean over seeds (over envs, of per-env normalized
returns, when there are several) is reported to the pruner.

Objective value (``objective``): ``best``, the default, is the best of these per-evaluation means. RL Zoo's tuner
returns the last evaluation, so one unlucky evaluation at the end sinks a good config; the best evaluation is what
an ``EvalCallback`` keeps, and averaging over seeds *before* taking the maximum keeps the maximum from rewarding
single lucky runs. ``last`` is RL Zoo's: the last mean, for tasks where an early evaluation can score well for the
wrong reason (Ant's robot standing still earns about 1,000 before it learns to walk, and many trials lose that as
they train) or where what counts is the return at the end of the budget. Whichever scores, the last mean is
recorded too (user attribute ``final_return``), with every evaluation (``evaluations``) and, per env id, each
seed's last evaluation (``final_returns``, in the order of ``seeds``), the spread the mean hides.
"""

from __future__ import annotations

import math
import os
import socket
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import optuna
from optuna.exceptions import UpdateFinishedTrialError
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from sb3_trust.config import RunConfig
from sb3_trust.training import build_model, evaluate, evaluation_env
from sb3_trust.tuning.spaces import SearchSpace

OBJECTIVES = ("best", "last")  # a trial's value: the best of its evaluations, or the last
RETRIED_TRIAL_KEY = "failed_trial"  # set by Optuna's retry callback on a retried trial: the original number
BASE_KEY = "base"  # user attribute of the enqueued base trial (trial 0): it trains the base's hyperparameters


class TrialFailed(Exception):
    """A trial diverged or raised; its reason is in the trial's ``fail_reason`` user attribute."""


class TrialDiverged(ArithmeticError):
    """An evaluation return was NaN or infinite."""


@dataclass(frozen=True, kw_only=True)
class Objective:
    """What a trial does, the same in every worker process (it is pickled to them)."""

    space: SearchSpace
    base_runs: tuple[RunConfig, ...]
    """The base run of each env id (the preset, config file and overrides resolved; ``seed`` unset)."""
    n_seeds: int = 1
    n_evaluations: int = 5
    n_eval_episodes: int = 5
    objective: str = "best"
    """The trial's value: ``best`` (the best per-evaluation mean) or ``last`` (the last one)."""
    seed: int = 0
    same_seeds: bool = False
    """Every trial trains seeds ``seed .. seed + n_seeds - 1`` (paired comparisons), not seeds of its own."""
    device: str = "auto"
    normalization: Mapping[str, tuple[float, float]] | None = None
    """Per env id, the returns mapped to 0 and 1 (random policy, reference); needed with several env ids."""

    def __call__(self, trial: optuna.Trial) -> float:
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
        hyperparameters = self.space.suggest(trial)
        if trial.user_attrs.get(BASE_KEY):
            # the base itself, exactly (a schedule or a None the space cannot hold included); the sampler has
            # the nearest point of the space in its parameters
            hyperparameters = {}
            self.space.record(trial, self.space.base_values())
        number = _original_number(trial)
        seeds = trial_seeds(number, n_seeds=self.n_seeds, seed=self.seed, same=self.same_seeds)
        trial.set_user_attr("seeds", seeds)
        try:
            return self.train_and_evaluate(trial, hyperparameters, seeds)
        except (optuna.TrialPruned, UpdateFinishedTrialError):
            raise  # pruned; or failed by another worker meanwhile (its heartbeat starved), which the worker handles
        except Exception as error:  # a diverging trial must not end the study: record why, and go on
            reason = f"{type(error).__name__}: {error}".splitlines()[0]
            trial.set_user_attr("fail_reason", reason)
            raise TrialFailed(reason) from error

    def train_and_evaluate(
        self, trial: optuna.Trial, hyperparameters: Mapping[str, Any], seeds: Sequence[int]
    ) -> float:
        runs = [
            replace(base, seed=seed, hyperparameters=with_overrides(base.hyperparameters, hyperparameters))
            for base in self.base_runs
            for seed in seeds
        ]
        models: list[BaseAlgorithm] = []
        eval_envs: list[VecEnv] = []
        try:
            for run in runs:
                models.append(build_model(run, device=self.device))
                _schedule_over_whole_run(models[-1], run.n_timesteps)
                assert run.seed is not None  # set above
                eval_envs.append(evaluation_env(run, run.seed))
            scores: list[float] = []
            for index in range(self.n_evaluations):
                returns: dict[str, list[float]] = {}
                for run, model, eval_env in zip(runs, models, eval_envs, strict=True):
                    remaining = evaluation_timestep(index, run.n_timesteps, self.n_evaluations) - model.num_timesteps
                    if remaining > 0:
                        model.learn(remaining, reset_num_timesteps=False)
                    result = evaluate(model, eval_env, n_episodes=self.n_eval_episodes, deterministic=True)
                    if not math.isfinite(result.mean_reward):
                        raise TrialDiverged(
                            f"evaluation return {result.mean_reward} after {model.num_timesteps} steps of seed "
                            f"{run.seed} on {run.env_id}"
                        )
                    returns.setdefault(run.env_id, []).append(result.mean_reward)
                scores.append(self.score(returns))
                trial.report(scores[-1], step=index)
                # the last evaluation ends the trial anyway: a complete trial tells the sampler more than a pruned one;
                # nor is the base (trial 0): the study then never ends below it
                prunable = index < self.n_evaluations - 1 and not trial.user_attrs.get(BASE_KEY)
                if prunable and trial.should_prune():
                    trial.set_user_attr("evaluations", scores)
                    trial.set_user_attr("pruned_at_step", models[0].num_timesteps)
                    raise optuna.TrialPruned(f"evaluation {index + 1}: {scores[-1]:.4g} is below the pruner's bar")
        finally:
            for env in [*(model.get_env() for model in models), *eval_envs]:
                if env is not None:
                    env.close()
        trial.set_user_attr("evaluations", scores)
        trial.set_user_attr("final_return", scores[-1])
        trial.set_user_attr("final_returns", returns)  # per env id, each seed's last evaluation (order of "seeds")
        best = int(np.argmax(scores))
        trial.set_user_attr("best_evaluation_timestep", evaluation_timestep(best, runs[0].n_timesteps, len(scores)))
        return max(scores) if self.objective == "best" else scores[-1]

    def score(self, returns: Mapping[str, Sequence[float]]) -> float:
        """Mean over seeds; with several env ids, the mean over envs of ``(mean - random) / (reference - random)``."""
        means = {env_id: float(np.mean(values)) for env_id, values in returns.items()}
        if self.normalization is None:
            (mean,) = means.values()
            return mean
        return float(np.mean([normalized_return(means[env_id], *self.normalization[env_id]) for env_id in means]))


def with_overrides(hyperparameters: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """``overrides`` on top of ``hyperparameters``, ``policy_kwargs`` merged key by key."""
    merged = {**hyperparameters, **overrides}
    if "policy_kwargs" in overrides:
        merged["policy_kwargs"] = {**(hyperparameters.get("policy_kwargs") or {}), **overrides["policy_kwargs"]}
    return merged


def _original_number(trial: optuna.Trial) -> int:
    """The trial's number, or for a retry of a killed worker's trial, the number of the trial it retries (so
    that the retry runs the same seeds)."""
    running = trial.study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))
    frozen = next((other for other in running if other.number == trial.number), None)
    return int(frozen.system_attrs.get(RETRIED_TRIAL_KEY, trial.number)) if frozen is not None else trial.number


def trial_seeds(number: int, *, n_seeds: int, seed: int = 0, same: bool = False) -> list[int]:
    """The seeds of trial ``number``: ``seed + number * n_seeds + k`` for ``k < n_seeds`` (no two trials share
    one, and rerunning a trial number reruns it exactly), or with ``same`` ``seed + k`` for every trial (trials
    then differ only by their hyperparameters: paired comparisons of a few points); modulo 2**32, the range
    SB3's seeding accepts."""
    first = seed if same else seed + number * n_seeds
    return [(first + k) % 2**32 for k in range(n_seeds)]


def evaluation_timestep(index: int, n_timesteps: int, n_evaluations: int) -> int:
    """Planned step of evaluation ``index`` (0-based): evenly spaced, the last one at ``n_timesteps``."""
    return round(n_timesteps * (index + 1) / n_evaluations)


def normalized_return(value: float, random_return: float, reference_return: float) -> float:
    """``value`` on a scale where the random policy scores 0 and the reference return 1."""
    return (value - random_return) / (reference_return - random_return)


def _schedule_over_whole_run(model: BaseAlgorithm, n_timesteps: int) -> None:
    """Let schedules (``lin_3e-4``) run over the whole trial although it is learned in chunks.

    ``learn(chunk, reset_num_timesteps=False)`` computes the progress remaining against the end of the chunk,
    so a linear schedule would restart at every evaluation; this pins the total to the run's ``n_timesteps``.
    """
    update = model._update_current_progress_remaining

    def update_over_whole_run(num_timesteps: int, total_timesteps: int) -> None:
        update(num_timesteps, n_timesteps)

    model._update_current_progress_remaining = update_over_whole_run  # type: ignore[method-assign]


def random_return(run: RunConfig, *, n_episodes: int, seed: int = 0) -> float:
    """Mean return of uniformly random actions on ``run``'s environment (the 0 of normalized returns)."""
    env = evaluation_env(run, seed)
    env.action_space.seed(seed)
    returns: list[float] = []
    try:
        env.reset()
        while len(returns) < n_episodes:
            _, _, dones, infos = env.step(np.array([env.action_space.sample()]))
            if dones[0]:
                returns.append(float(infos[0]["episode"]["r"]))
    finally:
        env.close()
    return float(np.mean(returns))


__all__ = [
    "BASE_KEY",
    "Objective",
    "TrialDiverged",
    "TrialFailed",
    "evaluation_timestep",
    "normalized_return",
    "random_return",
    "trial_seeds",
    "with_overrides",
]
